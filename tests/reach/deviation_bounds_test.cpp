#include "reach/deviation_bounds.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "common/input_error.hpp"
#include "reach/rational.hpp"

namespace dtmr::reach {
namespace {

using geometry::Point2;

// An episode where the truth drifts from every plan by `offset` per horizon step in x.
void AddDrift(DeviationRecorder* rec, double offset, int steps) {
  std::vector<std::vector<Point2>> predicted;
  std::vector<Point2> realised;
  for (int t = 0; t < steps; ++t) {
    realised.push_back({double(t), 0});
    std::vector<Point2> plan;
    for (int j = 0; j <= rec->horizon_steps(); ++j) plan.push_back({double(t + j) - offset * j, 0});
    predicted.push_back(plan);
  }
  rec->AddEpisode("c", "f", predicted, realised);
}

TEST(DeviationBounds, MaxIsTheLargestScoreRoundedUp) {
  DeviationRecorder rec(3);
  AddDrift(&rec, 0.1, 10);
  AddDrift(&rec, 0.25, 10);
  const auto b = DeviationBounds::Estimate(rec, {});
  const auto* p = b.Find("c", "f");
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->episodes, 2);
  ASSERT_EQ(p->sigma_x.size(), 4u);
  EXPECT_EQ(p->sigma_x[0], std::nextafter(0.0, 1.0));
  for (int j = 1; j <= 3; ++j) {
    EXPECT_GE(p->sigma_x[j], 0.25 * j);
    EXPECT_LE(p->sigma_x[j], 0.25 * j + 1e-12);
  }
  EXPECT_EQ(p->samples_per_step[3], 2 * 7);  // t + 3 < 10
  EXPECT_EQ(p->episodes_per_step[3], 2);
}

TEST(DeviationBounds, ConformalRankAndUnboundedWithTooFewEpisodes) {
  EXPECT_EQ(ConformalRank(19, 0.1), 18);  // ceil(20 * 0.9)
  EXPECT_EQ(ConformalRank(4, 0.1), 5);    // > n: unbounded
  EXPECT_EQ(ConformalRank(9, 0.5), 5);
  DeviationRecorder rec(2);
  for (int e = 1; e <= 4; ++e) AddDrift(&rec, 0.1 * e, 5);
  BoundsOptions o;
  o.estimator = Estimator::kConformal;
  o.alpha = 0.1;
  EXPECT_FALSE(DeviationBounds::Estimate(rec, o).pairs()[0].Bounded());
  o.alpha = 0.5;  // rank ceil(5 * 0.5) = 3 of 4: the third smallest score
  const auto b = DeviationBounds::Estimate(rec, o);
  EXPECT_TRUE(b.pairs()[0].Bounded());
  EXPECT_NEAR(b.pairs()[0].sigma_x[1], 0.3, 1e-12);
  o.alpha = 1.5;
  EXPECT_THROW(DeviationBounds::Estimate(rec, o), std::invalid_argument);
}

TEST(DeviationBounds, JsonRoundTripIsExact) {
  DeviationRecorder rec(2);
  AddDrift(&rec, 0.1, 6);
  AddDrift(&rec, 1.0 / 3.0, 6);
  BoundsOptions o;
  o.estimator = Estimator::kConformal;
  o.alpha = 0.4;
  const auto b = DeviationBounds::Estimate(rec, o);
  const auto back = DeviationBounds::FromJson(b.ToJson(), "b.json");
  EXPECT_EQ(back.estimator(), Estimator::kConformal);
  EXPECT_EQ(back.alpha(), 0.4);
  ASSERT_EQ(back.pairs().size(), 1u);
  EXPECT_EQ(back.pairs()[0].sigma_x, b.pairs()[0].sigma_x);
  EXPECT_EQ(back.pairs()[0].sigma_y, b.pairs()[0].sigma_y);
  EXPECT_EQ(back.ToJson(), b.ToJson());
}

TEST(DeviationBounds, BadJsonIsAnInputError) {
  DeviationRecorder rec(1);
  AddDrift(&rec, 0.1, 4);
  const std::string good = DeviationBounds::Estimate(rec, {}).ToJson();
  EXPECT_NO_THROW(DeviationBounds::FromJson(good, "b.json"));
  const std::vector<std::string> bad{
      good.substr(0, good.size() / 2),  // truncated
      "[]",                             // not an object
      std::string(good).replace(good.find("\"max\""), 5, "\"median\""),
      std::string(good).replace(good.find("\"horizon_steps\": 1"), 18, "\"horizon_steps\": 2"),
  };
  for (const auto& text : bad) EXPECT_THROW(DeviationBounds::FromJson(text, "b.json"), InputError);
  std::string zero = good;
  const auto pos = zero.find("\"sigma_x\": [\n   \"") + 17;
  zero.insert(zero.find('"', pos), "/0");
  EXPECT_THROW(DeviationBounds::FromJson(zero, "b.json"), InputError);
}

TEST(Rational, ExactTextOfDoubles) {
  EXPECT_EQ(ExactRationalString(0.5), "1/2");
  EXPECT_EQ(ExactRationalString(-3), "-3");
  EXPECT_EQ(ExactRationalString(0.1), "3602879701896397/36028797018963968");
  mpq_class q;
  EXPECT_TRUE(ParseRational("-7/14", &q));
  EXPECT_EQ(q, mpq_class(-1, 2));
  for (const char* bad : {"", "1/0", "1.5", "a/b", "1/-2", "--1", "1/", "/2", " 1"}) {
    EXPECT_FALSE(ParseRational(bad, &q)) << bad;
  }
  EXPECT_GT(mpq_class(RoundUpToDouble(mpq_class(1, 3))), mpq_class(1, 3));  // 1/3 is no double
  EXPECT_EQ(RoundUpToDouble(mpq_class(0.1)), 0.1);
  mpz_class huge;
  mpz_ui_pow_ui(huge.get_mpz_t(), 10, 400);
  EXPECT_EQ(RoundUpToDouble(mpq_class(huge)), INFINITY);  // beyond doubles: unbounded
  EXPECT_FALSE(ParseRational(std::string(3000, '9'), &q));
  EXPECT_GE(mpq_class(RoundUpToDouble(mpq_class(-1, 3))), mpq_class(-1, 3));
}

}  // namespace
}  // namespace dtmr::reach
