#include "reach/deviation_bounds.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include <nlohmann/json.hpp>

#include "common/input_error.hpp"
#include "reach/rational.hpp"

#include <random>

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

// The joint-conformal estimator on synthetic plans whose deviations follow a known law: each
// repetition fits the scale on its own fit episodes, calibrates on n fresh episodes and tests one
// more fresh plan. Repetitions are independent, so the number of covered test plans is
// Binomial(R, p) with p >= 1 - alpha exactly (split conformal); the test's tolerance is the
// binomial quantile of probability 1e-6 at p = 1 - alpha, computed here.
class SyntheticPlans {
 public:
  explicit SyntheticPlans(std::uint64_t seed) : rng_(seed) {}
  // An episode of `plans` plans of N = 6 steps; deviations grow with the step, heavier in y.
  void Episode(DeviationRecorder* rec, int plans) {
    rec->BeginEpisode(rng_());
    for (int p = 0; p < plans; ++p) rec->AddPlan("c", "f", Line(), Truth());
    rec->EndEpisode();
  }
  // An episode whose plans are realised over steps 0..last only (cut short by a switch).
  void ShortEpisode(DeviationRecorder* rec, int last) {
    rec->BeginEpisode(rng_());
    auto truth = Truth();
    truth.resize(last + 1);
    rec->AddPlan("c", "f", Line(), truth);
    rec->EndEpisode();
  }
  // One fresh plan's largest normalised deviation against sigma.
  bool Covered(const PairBounds& b) { return CoveredOver(b, 6); }
  // The same over steps 0..last only.
  bool CoveredOver(const PairBounds& b, std::size_t last) {
    const auto plan = Line(), truth = Truth();
    for (std::size_t j = 0; j < truth.size() && j <= last; ++j) {
      const auto d = TubeDeviation(TubeFrame::kAxes, plan, j, truth[j]);
      if (d[0] > b.sigma_x[j] || d[1] > b.sigma_y[j]) return false;
    }
    return true;
  }

 private:
  std::vector<geometry::Point2> Line() const {
    std::vector<geometry::Point2> plan;
    for (int j = 0; j <= 6; ++j) plan.push_back({0.5 * j, 0});
    return plan;
  }
  std::vector<geometry::Point2> Truth() {
    std::normal_distribution<double> n(0, 1);
    std::vector<geometry::Point2> truth;
    double dx = 0, dy = 0;
    for (int j = 0; j <= 6; ++j) {
      truth.push_back({0.5 * j + dx, dy});
      dx += 0.01 * n(rng_);
      dy += 0.03 * n(rng_);
    }
    return truth;
  }
  std::mt19937_64 rng_;
};

// Smallest k with P(Binomial(r, p) < k) <= tail, i.e. the count below which a fair run falls
// with probability at most `tail`.
int BinomialLowerQuantile(int r, double p, double tail) {
  double cdf = 0;
  for (int k = 0; k <= r; ++k) {
    const double log_pmf = std::lgamma(r + 1.0) - std::lgamma(k + 1.0) - std::lgamma(r - k + 1.0) +
                           k * std::log(p) + (r - k) * std::log1p(-p);
    if (cdf + std::exp(log_pmf) > tail) return k;
    cdf += std::exp(log_pmf);
  }
  return r;
}

TEST(DeviationBounds, JointConformalCoversWholePlansAtTheStatedLevel) {
  const double alpha = 0.1;
  const int repetitions = 1500, n = 19;  // rank ceil(20 * 0.9) = 18 of 19
  SyntheticPlans gen(42);
  int covered = 0, covered_per_step = 0;
  BoundsOptions joint;
  joint.estimator = Estimator::kJointConformal;
  joint.alpha = alpha;
  BoundsOptions per_step = joint;
  per_step.estimator = Estimator::kConformal;
  for (int r = 0; r < repetitions; ++r) {
    DeviationRecorder fit(6), cal(6);
    for (int e = 0; e < 5; ++e) gen.Episode(&fit, 3);
    for (int e = 0; e < n; ++e) gen.Episode(&cal, 1 + e % 3);
    const auto b = DeviationBounds::Estimate(fit, cal, joint);
    ASSERT_TRUE(b.pairs()[0].Bounded());
    covered += gen.Covered(b.pairs()[0]);
    covered_per_step += gen.Covered(DeviationBounds::Estimate(cal, per_step).pairs()[0]);
  }
  const int lower = BinomialLowerQuantile(repetitions, 1 - alpha, 1e-6);
  EXPECT_GE(covered, lower) << "joint coverage " << double(covered) / repetitions;
  // Per-step bounds hold each step on its own, not all 14 (step, axis) pairs at once.
  EXPECT_LT(covered_per_step, lower)
      << "per-step coverage " << double(covered_per_step) / repetitions;
}

TEST(DeviationBounds, JointConformalNeedsEnoughCalibrationEpisodes) {
  EXPECT_EQ(MinimumCalibrationSize(0.05), 19);
  EXPECT_EQ(MinimumCalibrationSize(0.1), 9);
  EXPECT_EQ(ConformalRank(19, 0.05), 19);
  EXPECT_EQ(ConformalRank(18, 0.05), 19);  // > n: unbounded
  SyntheticPlans gen(3);
  DeviationRecorder fit(6), cal(6);
  for (int e = 0; e < 5; ++e) gen.Episode(&fit, 2);
  for (int e = 0; e < 18; ++e) gen.Episode(&cal, 2);
  BoundsOptions o;
  o.estimator = Estimator::kJointConformal;
  o.alpha = 0.05;
  EXPECT_FALSE(DeviationBounds::Estimate(fit, cal, o).pairs()[0].Bounded());
  gen.Episode(&cal, 2);
  EXPECT_TRUE(DeviationBounds::Estimate(fit, cal, o).pairs()[0].Bounded());
  EXPECT_THROW(DeviationBounds::Estimate(cal, o), std::invalid_argument);
}

// Fit plans cut short (a step no fit plan reached) or no fit plan at all leave the joint scale
// defined (running maximum, then 1 m), so enough calibration episodes bound the pair and the
// coverage still holds: the scale only shapes the tube.
TEST(DeviationBounds, JointConformalScaleCoversStepsTheFitNeverReached) {
  const double alpha = 0.1;
  const int repetitions = 600, n = 19;
  SyntheticPlans gen(11);
  BoundsOptions o;
  o.estimator = Estimator::kJointConformal;
  o.alpha = alpha;
  int covered_short = 0, covered_none = 0;
  for (int r = 0; r < repetitions; ++r) {
    DeviationRecorder fit(6), cal(6), no_fit(6);
    for (int e = 0; e < 5; ++e) gen.ShortEpisode(&fit, 3);  // steps 0..3 only
    for (int e = 0; e < n; ++e) gen.Episode(&cal, 2);
    const auto b = DeviationBounds::Estimate(fit, cal, o);
    ASSERT_TRUE(b.pairs()[0].Bounded());
    for (int j = 4; j <= 6; ++j) EXPECT_EQ(b.pairs()[0].scale_y[j], b.pairs()[0].scale_y[3]);
    covered_short += gen.Covered(b.pairs()[0]);
    const auto u = DeviationBounds::Estimate(no_fit, cal, o);
    ASSERT_TRUE(u.pairs()[0].Bounded());
    EXPECT_EQ(u.pairs()[0].scale_x[6], 1.0);
    covered_none += gen.Covered(u.pairs()[0]);
  }
  const int lower = BinomialLowerQuantile(repetitions, 1 - alpha, 1e-6);
  EXPECT_GE(covered_short, lower) << double(covered_short) / repetitions;
  EXPECT_GE(covered_none, lower) << double(covered_none) / repetitions;
}

// A pair seen only in the fit episodes is unbounded and still a well-formed pair of bounds.json.
TEST(DeviationBounds, JointConformalPairWithoutCalibrationRoundTrips) {
  SyntheticPlans gen(4);
  DeviationRecorder fit(6), cal(6);
  for (int e = 0; e < 5; ++e) gen.Episode(&fit, 2);
  BoundsOptions o;
  o.estimator = Estimator::kJointConformal;
  const auto b = DeviationBounds::Estimate(fit, cal, o);
  ASSERT_EQ(b.pairs().size(), 1u);
  EXPECT_FALSE(b.pairs()[0].Bounded());
  EXPECT_EQ(b.pairs()[0].scale_x.size(), 7u);
  const std::string text = b.ToJson();
  EXPECT_EQ(DeviationBounds::FromJson(text, "b.json").ToJson(), text);
}

TEST(DeviationBounds, JointConformalJsonRoundTripAndReLevel) {
  SyntheticPlans gen(5);
  DeviationRecorder fit(6, TubeFrame::kPlanChord), cal(6, TubeFrame::kPlanChord);
  for (int e = 0; e < 5; ++e) gen.Episode(&fit, 2);
  for (int e = 0; e < 40; ++e) gen.Episode(&cal, 2);
  BoundsOptions o;
  o.estimator = Estimator::kJointConformal;
  o.frame = TubeFrame::kPlanChord;
  o.alpha = 0.1;
  const auto b = DeviationBounds::Estimate(fit, cal, o);
  const std::string text = b.ToJson();
  EXPECT_NE(text.find("\"sigma_across\""), std::string::npos);
  EXPECT_NE(text.find("\"calibration_scores\""), std::string::npos);
  const auto back = DeviationBounds::FromJson(text, "b.json");
  EXPECT_EQ(back.frame(), TubeFrame::kPlanChord);
  EXPECT_EQ(back.estimator(), Estimator::kJointConformal);
  EXPECT_EQ(back.ToJson(), text);
  // The stored scores give the same bounds at another level as a fresh estimate there.
  o.alpha = 0.2;
  const auto direct = DeviationBounds::Estimate(fit, cal, o);
  const auto relevel = back.AtLevel(0.2);
  EXPECT_EQ(relevel.pairs()[0].sigma_x, direct.pairs()[0].sigma_x);
  EXPECT_EQ(relevel.pairs()[0].sigma_y, direct.pairs()[0].sigma_y);
  EXPECT_LT(relevel.pairs()[0].quantile, b.pairs()[0].quantile);
  EXPECT_THROW(back.AtLevel(1.0), std::invalid_argument);
}

// The first period's tube (the backup check's): the quantile of the drawn plans' scores over
// steps 0..1 alone covers a fresh plan's steps 0 and 1 at the level, is never wider than sigma
// there, and one plan that deviates late in its horizon widens sigma at step 1 but not it.
TEST(DeviationBounds, FirstPeriodTubeCoversStepsZeroAndOneAtTheLevel) {
  const double alpha = 0.1;
  const int repetitions = 1500, n = 19;
  SyntheticPlans gen(23);
  BoundsOptions o;
  o.estimator = Estimator::kJointConformal;
  o.alpha = alpha;
  int covered = 0;
  for (int r = 0; r < repetitions; ++r) {
    DeviationRecorder fit(6), cal(6);
    for (int e = 0; e < 5; ++e) gen.Episode(&fit, 3);
    for (int e = 0; e < n; ++e) gen.Episode(&cal, 2);
    const auto b = DeviationBounds::Estimate(fit, cal, o);
    const auto first = b.FirstPeriod();
    const PairBounds& p = b.pairs()[0];
    const PairBounds& q = first.pairs()[0];
    ASSERT_EQ(q.first_period_scores.size(), p.calibration_scores.size());
    for (std::size_t j = 0; j < p.sigma_x.size(); ++j) {
      EXPECT_LE(q.sigma_x[j], p.sigma_x[j]);
      EXPECT_LE(q.sigma_y[j], p.sigma_y[j]);
      if (j > 1) {
        EXPECT_EQ(q.sigma_y[j], p.sigma_y[j]);
      }
    }
    covered += gen.CoveredOver(q, 1);
  }
  const int lower = BinomialLowerQuantile(repetitions, 1 - alpha, 1e-6);
  EXPECT_GE(covered, lower) << "first-period coverage " << double(covered) / repetitions;

  // 19 plans that follow the plan to within 1 cm, and one that is 1 m off at its last step: at
  // alpha 0.05 the rank is 20 of 20, so the outlier sets the joint quantile.
  DeviationRecorder fit(6), cal(6);
  auto episode = [](DeviationRecorder* rec, double late) {
    std::vector<Point2> plan, truth;
    for (int j = 0; j <= 6; ++j) {
      plan.push_back({0.5 * j, 0});
      truth.push_back({0.5 * j, j == 6 ? late : 0.01});
    }
    rec->BeginEpisode(1);
    rec->AddPlan("c", "f", plan, truth);
    rec->EndEpisode();
  };
  for (int e = 0; e < 5; ++e) episode(&fit, 0.01);
  for (int e = 0; e < 19; ++e) episode(&cal, 0.01);
  episode(&cal, 1.0);
  o.alpha = 0.05;
  const auto b = DeviationBounds::Estimate(fit, cal, o);
  const auto first = b.FirstPeriod();
  EXPECT_GT(b.pairs()[0].sigma_y[1], 0.5);
  EXPECT_LT(first.pairs()[0].sigma_y[1], 0.011);
  EXPECT_GE(first.pairs()[0].sigma_y[1], 0.01);
  // Stored and read back, and re-levelled, the first period is estimated alike; bounds without
  // its scores keep sigma there.
  const std::string text = b.ToJson();
  const auto back = DeviationBounds::FromJson(text, "b.json");
  EXPECT_EQ(back.ToJson(), text);
  EXPECT_EQ(back.FirstPeriod().pairs()[0].sigma_y, first.pairs()[0].sigma_y);
  EXPECT_EQ(back.AtLevel(0.05).FirstPeriod().pairs()[0].sigma_y, first.pairs()[0].sigma_y);
  nlohmann::json j = nlohmann::json::parse(text);
  j["pairs"][0].erase("first_period_scores");
  EXPECT_THROW(DeviationBounds::FromJson(j.dump(), "b.json"), InputError);
  j["pairs"][0].erase("first_period_quantile");
  const auto old = DeviationBounds::FromJson(j.dump(), "b.json");
  EXPECT_EQ(old.FirstPeriod().pairs()[0].sigma_y, b.pairs()[0].sigma_y);
}

// TubeDeviation rounds up: checked against the exact value with rationals (squared, so no sqrt),
// on random plans and truths at scales from 1e-12 to 1e3 m.
TEST(DeviationBounds, PlanChordDeviationIsAnUpperBoundOfTheExactOne) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1), e(-12, 3);
  int tight = 0;
  for (int i = 0; i < 20000; ++i) {
    const double sp = std::pow(10, e(rng)), sd = std::pow(10, e(rng));
    const std::vector<geometry::Point2> plan{{u(rng) * 100, u(rng) * 100},
                                             {u(rng) * 100, u(rng) * 100}};
    std::vector<geometry::Point2> p2 = plan;
    p2[1] = {plan[0].x + sp * u(rng), plan[0].y + sp * u(rng)};
    const geometry::Point2 q{p2[0].x + sd * u(rng), p2[0].y + sd * u(rng)};
    const auto dev = TubeDeviation(TubeFrame::kPlanChord, p2, 0, q);
    const mpq_class dx = mpq_class(p2[1].x) - mpq_class(p2[0].x),
                    dy = mpq_class(p2[1].y) - mpq_class(p2[0].y);
    const mpq_class ex = mpq_class(q.x) - mpq_class(p2[0].x),
                    ey = mpq_class(q.y) - mpq_class(p2[0].y);
    const mpq_class dd = dx * dx + dy * dy;
    ASSERT_GT(dd, 0);
    const mpq_class along = dx * ex + dy * ey, across = dx * ey - dy * ex;
    // dev^2 |d|^2 >= (d.e)^2  <=>  dev >= |d.e| / |d|.
    ASSERT_GE(mpq_class(dev[0]) * mpq_class(dev[0]) * dd, along * along) << i;
    ASSERT_GE(mpq_class(dev[1]) * mpq_class(dev[1]) * dd, across * across) << i;
    // And it is tight: within a relative 1e-12 of the exact value (squared: 2e-12).
    const mpq_class slack = mpq_class(1e-12) * (ex * ex + ey * ey) * dd;
    tight += mpq_class(dev[1]) * mpq_class(dev[1]) * dd <= across * across + slack;
  }
  EXPECT_EQ(tight, 20000);
  // A zero chord falls back to the axes; the last step uses the previous chord.
  const std::vector<geometry::Point2> still{{1, 1}, {1, 1}};
  EXPECT_EQ(PlanChord(still, 0).x, 1.0);
  EXPECT_EQ(PlanChord(still, 0).y, 0.0);
  const std::vector<geometry::Point2> diag{{0, 0}, {1, 1}, {2, 2}};
  const auto d = TubeDeviation(TubeFrame::kPlanChord, diag, 2, {2 - 0.1, 2 + 0.1});
  EXPECT_NEAR(d[0], 0.0, 1e-15);
  EXPECT_NEAR(d[1], 0.1 * std::sqrt(2.0), 1e-15);
}

TEST(DeviationBounds, ReservoirDrawsEachFullPlanOfAnEpisodeAlike) {
  // Three full plans per episode whose only deviation is their index: the drawn plan's deviation
  // says which one was kept.
  std::array<int, 3> kept{};
  const int episodes = 3000;
  DeviationRecorder rec(1);
  for (int e = 0; e < episodes; ++e) {
    rec.BeginEpisode(1000 + e);
    for (int p = 0; p < 3; ++p) {
      rec.AddPlan("c", "f", {{0, 0}, {1, 0}}, {{0, double(p)}, {1, double(p)}});
      // A plan cut short (by a switch) would score low: it is never drawn.
      rec.AddPlan("c", "f", {{0, 0}, {1, 0}}, {{0, 7.0}});
    }
    rec.EndEpisode();
  }
  for (const auto& plan : rec.scores().begin()->second.drawn_plan) {
    ASSERT_EQ(plan.size(), 2u);
    ++kept[static_cast<int>(std::lround(plan[0][1]))];
  }
  // Each count is Binomial(3000, 1/3): mean 1000, sd 25.8; 6 sd either side.
  for (int k : kept) {
    EXPECT_GT(k, 1000 - 155);
    EXPECT_LT(k, 1000 + 155);
  }
}

// --- Plan classes (Mondrian tubes by a plan's reach) ---

TEST(PlanClasses, ClassIsTheNumberOfEdgesAtOrBelowTheReach) {
  PlanClasses c;
  c.edges = {1.0, 2.0};
  c.steps = 2;
  EXPECT_TRUE(c.IsValid(nullptr));
  EXPECT_EQ(c.size(), 3);
  // Path length over steps 0..2 only: the far step 3 does not count.
  EXPECT_EQ(c.Of({{0, 0}, {0.5, 0}, {0.5, 0.25}, {9, 9}}), 0);  // 0.75
  EXPECT_EQ(c.Of({{0, 0}, {0.5, 0}, {1.0, 0}}), 1);             // exactly at an edge: upper class
  EXPECT_EQ(c.Of({{0, 0}, {0.6, 0.8}, {0, 0}}), 2);             // there and back: 2, not 0
  EXPECT_EQ(c.Of({{1, 1}, {1, -0.5}}), 1);                      // 1.5
  EXPECT_EQ(c.Of({{0, 0}}), 0);
  std::string why;
  c.edges = {2.0, 1.0};
  EXPECT_FALSE(c.IsValid(&why));
  EXPECT_NE(why.find("strictly increasing"), std::string::npos);
  c.edges = {1.0};
  c.steps = 0;
  EXPECT_FALSE(c.IsValid(&why));
}

// Slow plans (0.4 m over 4 steps) deviate by 0.01 m per step, fast ones by 0.2 m; one
// episode holds both.
void AddSlowAndFast(DeviationRecorder* rec, std::mt19937_64* rng, bool with_slow) {
  std::uniform_real_distribution<double> u(0.5, 1.0);
  rec->BeginEpisode((*rng)());
  for (int kind = with_slow ? 0 : 1; kind < 2; ++kind) {
    const double speed = kind == 0 ? 0.1 : 1.0, drift = (kind == 0 ? 0.01 : 0.2) * u(*rng);
    std::vector<Point2> plan, truth;
    for (int j = 0; j <= rec->horizon_steps(); ++j) {
      plan.push_back({speed * j, 0});
      truth.push_back({speed * j, drift * j});
    }
    rec->AddPlan("c", "f", plan, truth);
  }
  rec->EndEpisode();
}

// Joint-conformal options with plan classes at `edges` over `steps` steps.
BoundsOptions JointWithClasses(std::vector<double> edges, int steps, double alpha = 0.1) {
  BoundsOptions o;
  o.estimator = Estimator::kJointConformal;
  o.alpha = alpha;
  o.plan_classes.edges = std::move(edges);
  o.plan_classes.steps = steps;
  return o;
}

TEST(PlanClasses, EachClassHasItsOwnTubeAndAClassWithoutDataFallsBack) {
  const BoundsOptions o = JointWithClasses({1.0, 3.0}, 4);
  const PlanClasses& classes = o.plan_classes;
  std::mt19937_64 rng(5);
  DeviationRecorder fit(6, TubeFrame::kAxes, classes), cal(6, TubeFrame::kAxes, classes);
  for (int e = 0; e < 20; ++e) AddSlowAndFast(&fit, &rng, true);
  for (int e = 0; e < 30; ++e) AddSlowAndFast(&cal, &rng, e % 2 == 0);  // 15 slow: too few
  const auto b = DeviationBounds::Estimate(fit, cal, o);
  ASSERT_EQ(b.class_pairs().size(), 2u);  // classes 0 and 2 were seen
  const PairBounds* all = b.Find("c", "f");
  ASSERT_TRUE(all && all->Bounded());
  const std::vector<Point2> slow{{0, 0},   {0.1, 0}, {0.2, 0}, {0.3, 0},
                                 {0.4, 0}, {0.5, 0}, {0.6, 0}};
  const std::vector<Point2> fast{{0, 0}, {1, 0}, {2, 0}, {3, 0}, {4, 0}, {5, 0}, {6, 0}};
  // Class 0 has 15 calibration episodes: enough at 0.1 (9 needed), not at 0.05 (19 needed).
  EXPECT_EQ(b.FindForPlan("c", "f", fast)->plan_class, 2);
  const PairBounds* slow_tube = b.FindForPlan("c", "f", slow);
  ASSERT_EQ(slow_tube->plan_class, 0);
  EXPECT_LT(slow_tube->sigma_y[6], all->sigma_y[6] / 5);  // the slow tube is far narrower
  const auto strict = b.AtLevel(0.05);
  EXPECT_EQ(strict.FindForPlan("c", "f", slow), strict.Find("c", "f"));  // 15 < 19: fallback
  EXPECT_EQ(strict.FindForPlan("c", "f", fast)->plan_class, 2);          // 30 >= 19
  // A class never seen (path length in [1, 3) over 4 steps) has no tube of its own.
  const std::vector<Point2> mid{{0, 0}, {0.5, 0}, {1, 0}, {1.5, 0}, {2, 0}, {2.5, 0}, {3, 0}};
  EXPECT_EQ(b.FindForPlan("c", "f", mid), all);
  // Round trip, exactly; dtmr-check's pairs are the ones over all plans.
  const auto back = DeviationBounds::FromJson(b.ToJson(), "b.json");
  EXPECT_EQ(back.ToJson(), b.ToJson());
  EXPECT_EQ(back.plan_classes(), classes);
  ASSERT_EQ(back.class_pairs().size(), 2u);
  EXPECT_EQ(back.FindForPlan("c", "f", slow)->sigma_y, slow_tube->sigma_y);
}

TEST(PlanClasses, ClassedBoundsJsonIsStrict) {
  const BoundsOptions o = JointWithClasses({1.0}, 3);
  const PlanClasses& classes = o.plan_classes;
  std::mt19937_64 rng(9);
  DeviationRecorder fit(4, TubeFrame::kAxes, classes), cal(4, TubeFrame::kAxes, classes);
  for (int e = 0; e < 10; ++e) AddSlowAndFast(&fit, &rng, true);
  for (int e = 0; e < 10; ++e) AddSlowAndFast(&cal, &rng, true);
  const nlohmann::json good =
      nlohmann::json::parse(DeviationBounds::Estimate(fit, cal, o).ToJson());
  auto rejects = [&](nlohmann::json j, const std::string& key) {
    try {
      DeviationBounds::FromJson(j.dump(), "b.json");
      ADD_FAILURE() << "accepted a bad " << key;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  auto j = good;
  j.erase("plan_class_pairs");
  rejects(j, "plan_class_pairs");
  j = good;
  j["pairs"][0]["plan_class"] = 0;
  rejects(j, "pairs[0].plan_class");
  j = good;
  j["plan_class_pairs"][0]["plan_class"] = 7;
  rejects(j, "plan_class_pairs[0].plan_class");
  j = good;
  j["plan_class_pairs"][1] = j["plan_class_pairs"][0];
  rejects(j, "plan_class_pairs[1]");
  j = good;
  j["plan_classes"]["edges"] = nlohmann::json::array();
  rejects(j, "plan_classes.edges");
  j = good;
  j["plan_classes"]["steps"] = 5;
  rejects(j, "plan_classes.steps");
  // Recorders with other classes do not merge.
  DeviationRecorder plain(4);
  EXPECT_THROW(plain.Merge(fit), std::exception);
}

// The per-class guarantee: over many repetitions, a fresh slow plan leaves its class tube at
// most alpha of the time although the class's plans deviate far less than the pair's.
TEST(PlanClasses, ClassTubesCoverAFreshPlanOfTheirClassAtTheLevel) {
  const BoundsOptions o = JointWithClasses({1.0}, 4);
  const PlanClasses& classes = o.plan_classes;
  std::mt19937_64 rng(77);
  const int repetitions = 1500;
  int covered = 0;
  for (int r = 0; r < repetitions; ++r) {
    DeviationRecorder fit(6, TubeFrame::kAxes, classes), cal(6, TubeFrame::kAxes, classes);
    for (int e = 0; e < 5; ++e) AddSlowAndFast(&fit, &rng, true);
    for (int e = 0; e < 9; ++e) AddSlowAndFast(&cal, &rng, true);
    const auto b = DeviationBounds::Estimate(fit, cal, o);
    DeviationRecorder fresh(6, TubeFrame::kAxes, classes);
    AddSlowAndFast(&fresh, &rng, true);
    const auto& drawn = fresh.class_scores()[0].begin()->second.drawn_plan[0];
    std::vector<Point2> slow;
    for (int j = 0; j <= 6; ++j) slow.push_back({0.1 * j, 0});
    const PairBounds* t = b.FindForPlan("c", "f", slow);
    ASSERT_EQ(t->plan_class, 0);
    bool inside = true;
    for (std::size_t j = 0; j < drawn.size(); ++j) {
      inside = inside && drawn[j][0] <= t->sigma_x[j] && drawn[j][1] <= t->sigma_y[j];
    }
    covered += inside;
  }
  EXPECT_GE(covered, BinomialLowerQuantile(repetitions, 0.9, 1e-6))
      << "class coverage " << double(covered) / repetitions;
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
