#include "reach/safe_set.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "geometry/chord_margin.hpp"

namespace dtmr::reach {
namespace {

using geometry::Point2;

DeviationBounds Bounds(const std::vector<std::tuple<std::string, std::string, double>>& pairs) {
  DeviationRecorder rec(2);
  for (const auto& [c, f, d] : pairs) {
    // One episode whose truth is offset by d in y from every plan: sigma_y = d (rounded up).
    std::vector<std::vector<Point2>> predicted;
    std::vector<Point2> realised;
    for (int t = 0; t < 5; ++t) {
      realised.push_back({double(t), d});
      predicted.push_back({{double(t), 0}, {double(t + 1), 0}, {double(t + 2), 0}});
    }
    rec.AddEpisode(c, f, predicted, realised);
  }
  return DeviationBounds::Estimate(rec, {});
}

TEST(SafeControllerSet, KeepsOnlyControllersSafeUnderEveryPlausibleFailure) {
  // A wall (obstacle) at y = 1.0 .. 2.0 above a straight prediction along y = 0.
  const auto map = geometry::Map::Create({{-5, -5}, {10, -5}, {10, 5}, {-5, 5}},
                                         {{{0, 1}, {4, 1}, {4, 2}, {0, 2}}});
  const FreeSpace free_space(map);
  const auto bounds = Bounds(
      {{"a", "f1", 0.1}, {"a", "f2", 0.2}, {"b", "f1", 0.1}, {"b", "f2", 0.8}, {"c", "f1", 0.1}});
  const Footprint square(0.3, geometry::ExactChordMargin(0.1, 1, 1), {FootprintShape::kSquare});
  const std::map<std::string, Footprint> margins{{"f1", square}, {"f2", square}};
  const std::vector<Point2> line{{0, 0}, {1, 0}, {2, 0}};
  std::vector<CandidatePlan> candidates{
      {"a", line, true}, {"b", line, true}, {"c", line, true}, {"d", line, false}};
  const auto r = SafeControllerSet(candidates, {"f1", "f2"}, bounds, margins, free_space);
  ASSERT_EQ(r.controllers.size(), 4u);
  EXPECT_EQ(r.safe, std::vector<std::string>{"a"});
  EXPECT_EQ(r.controllers[0].verdict, Verdict::kSafe);
  EXPECT_EQ(r.controllers[1].verdict, Verdict::kUnsafe);  // 0.8 + 0.3 > 1 under f2
  EXPECT_NE(r.controllers[1].summary.find("f2"), std::string::npos);
  EXPECT_EQ(r.controllers[2].verdict, Verdict::kUnknown);  // no bounds for (c, f2)
  EXPECT_EQ(r.controllers[3].verdict, Verdict::kNumericalFailure);
  // With f1 alone plausible, b and c are safe too.
  const auto only_f1 = SafeControllerSet(candidates, {"f1"}, bounds, margins, free_space);
  EXPECT_EQ(only_f1.safe, (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_THROW(SafeControllerSet(candidates, {"f3"}, bounds, margins, free_space),
               std::invalid_argument);
  // A safety horizon of one step decides only piece 0 (steps 0-1), which stays below the wall
  // even with b's sigma under f2 if the plan then turns into it.
  std::vector<CandidatePlan> turning{{"b", {{0, 0}, {0.2, 0}, {0.2, 3}}, true}};
  const Footprint small(0.05, 0, {FootprintShape::kSquare});
  const std::map<std::string, Footprint> tiny{{"f1", small}};
  EXPECT_EQ(SafeControllerSet(turning, {"f1"}, bounds, tiny, free_space).safe.size(), 0u);
  EXPECT_EQ(SafeControllerSet(turning, {"f1"}, bounds, tiny, free_space, 1).safe,
            std::vector<std::string>{"b"});
}

// A prediction per plausible failure (the stop, rolled out in each failure's model): each tube is
// centred on its own failure's prediction, the verdicts combine worst first, and the same
// prediction for every failure is the one-prediction decision.
TEST(PlanChecker, DecidesEachFailuresTubeAroundItsOwnPrediction) {
  const auto map = geometry::Map::Create({{-5, -5}, {10, -5}, {10, 5}, {-5, 5}},
                                         {{{0, 1}, {4, 1}, {4, 2}, {0, 2}}});
  const FreeSpace free_space(map);
  const auto bounds = Bounds({{"a", "f1", 0.1}, {"a", "f2", 0.1}});
  const Footprint disc(0.3, 0);
  const std::map<std::string, Footprint> fp{{"f1", disc}, {"f2", disc}};
  const std::vector<Point2> low{{0, 0}, {1, 0}, {2, 0}}, high{{0, 0.7}, {1, 0.7}, {2, 0.7}};
  const std::vector<std::string> both{"f1", "f2"};
  PlanChecker checker;
  std::string why;
  auto decide = [&](const std::vector<Point2>& under_f1, const std::vector<Point2>& under_f2) {
    const std::array<const std::vector<Point2>*, 2> p{&under_f1, &under_f2};
    return checker.Decide("a", p, true, both, bounds, fp, free_space, -1, &why);
  };
  EXPECT_EQ(decide(low, low), Verdict::kSafe);
  EXPECT_EQ(decide(low, high), Verdict::kUnsafe);  // 0.7 + 0.1 + 0.3 > 1: the wall, under f2
  EXPECT_NE(why.find("under f2"), std::string::npos) << why;
  EXPECT_EQ(decide(high, low), Verdict::kUnsafe);
  EXPECT_NE(why.find("under f1"), std::string::npos) << why;
  EXPECT_EQ(checker.Decide("a", high, true, both, bounds, fp, free_space, -1, &why),
            Verdict::kUnsafe);
  EXPECT_EQ(checker.Decide("a", low, true, both, bounds, fp, free_space, -1, &why), Verdict::kSafe);
  const std::array<const std::vector<Point2>*, 1> one{&low};
  EXPECT_THROW(checker.Decide("a", one, true, both, bounds, fp, free_space, -1, &why),
               std::invalid_argument);
}

// The same decision through the public, CGAL-free DecidePlan: an obstacle in the corner of the
// square footprint, 0.38 m diagonally from the last sample, is clear of the disc footprint
// (r + sigma = 0.31) and inside the square (whose corner is 0.31 sqrt 2 = 0.44 m away).
TEST(DecidePlan, DiscFootprintClearsTheSquaresCorner) {
  const double c = 2 + 0.38 / std::sqrt(2.0), d = 0.38 / std::sqrt(2.0);
  const auto map =
      geometry::Map::Create({{-5, -5}, {10, -5}, {10, 5}, {-5, 5}},
                            {{{c, d}, {c + 0.5, d}, {c + 0.5, d + 0.5}, {c, d + 0.5}}});
  const FreeSpace free_space(map);
  const std::vector<Point2> line{{0, 0}, {1, 0}, {2, 0}};
  const std::vector<double> s{0.01, 0.01, 0.01};
  const Footprint square(0.3, 0, {FootprintShape::kSquare}), disc(0.3, 0);
  EXPECT_EQ(DecidePlan(line, s, s, TubeFrame::kAxes, square, free_space).verdict, Verdict::kUnsafe);
  EXPECT_EQ(DecidePlan(line, s, s, TubeFrame::kAxes, disc, free_space).verdict, Verdict::kSafe);
  EXPECT_EQ(DecidePlan(line, s, s, TubeFrame::kPlanChord, disc, free_space).verdict,
            Verdict::kSafe);
  EXPECT_THROW(DecidePlan(line, {0.1}, s, TubeFrame::kAxes, disc, free_space),
               std::invalid_argument);
}

}  // namespace
}  // namespace dtmr::reach
