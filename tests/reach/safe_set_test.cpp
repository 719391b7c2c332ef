#include "reach/safe_set.hpp"

#include <gtest/gtest.h>

#include <cmath>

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
  const ExactFreeSpace free_space(map);
  const auto bounds = Bounds(
      {{"a", "f1", 0.1}, {"a", "f2", 0.2}, {"b", "f1", 0.1}, {"b", "f2", 0.8}, {"c", "f1", 0.1}});
  const std::map<std::string, FT> margins{{"f1", ChordMargin(0.1, 1, 1)},
                                          {"f2", ChordMargin(0.1, 1, 1)}};
  const std::vector<Point2> line{{0, 0}, {1, 0}, {2, 0}};
  std::vector<CandidatePlan> candidates{
      {"a", line, true}, {"b", line, true}, {"c", line, true}, {"d", line, false}};
  const auto r = SafeControllerSet(candidates, {"f1", "f2"}, bounds, margins, 0.3, free_space);
  ASSERT_EQ(r.controllers.size(), 4u);
  EXPECT_EQ(r.safe, std::vector<std::string>{"a"});
  EXPECT_EQ(r.controllers[0].verdict, Verdict::kSafe);
  EXPECT_EQ(r.controllers[1].verdict, Verdict::kUnsafe);  // 0.8 + 0.3 > 1 under f2
  EXPECT_NE(r.controllers[1].summary.find("f2"), std::string::npos);
  EXPECT_EQ(r.controllers[2].verdict, Verdict::kUnknown);  // no bounds for (c, f2)
  EXPECT_EQ(r.controllers[3].verdict, Verdict::kNumericalFailure);
  // With f1 alone plausible, b and c are safe too.
  const auto only_f1 = SafeControllerSet(candidates, {"f1"}, bounds, margins, 0.3, free_space);
  EXPECT_EQ(only_f1.safe, (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_THROW(SafeControllerSet(candidates, {"f3"}, bounds, margins, 0.3, free_space),
               std::invalid_argument);
}

}  // namespace
}  // namespace dtmr::reach
