#include "trees/decision_tree.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "common/input_error.hpp"

namespace dtmr::trees {
namespace {

SampleSet Make(std::vector<std::string> controllers, std::vector<std::string> labels) {
  SampleSet s;
  s.controller_names = std::move(controllers);
  s.label_names = std::move(labels);
  return s;
}

// Random samples whose label depends on dx, dy and the controller.
SampleSet RandomSamples(int n, unsigned seed) {
  SampleSet s = Make({"a", "b", "c"}, {"f0", "f1", "f2"});
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1), ang(-3, 3);
  for (int i = 0; i < n; ++i) {
    const double dx = u(rng), dy = u(rng), dth = ang(rng);
    const int c = static_cast<int>(rng() % 3);
    int y = dx > 0.2 ? 1 : (dy < -0.3 ? 2 : 0);
    if (c == 2 && dx > 0.6) y = 2;
    if (rng() % 10 == 0) y = static_cast<int>(rng() % 3);  // label noise
    s.Add({dx, dy, dth}, c, y);
  }
  return s;
}

TEST(DecisionTreeTest, ThresholdIsMidpointAndLeftIsLessOrEqual) {
  SampleSet s = Make({"a"}, {"lo", "hi"});
  s.Add({0.0, 0, 0}, 0, 0);
  s.Add({1.0, 0, 0}, 0, 0);
  s.Add({2.0, 0, 0}, 0, 1);
  s.Add({3.0, 0, 0}, 0, 1);
  const DecisionTree t = DecisionTree::Fit(s);
  ASSERT_EQ(t.nodes().size(), 3u);
  EXPECT_EQ(t.nodes()[0].feature, 0);
  EXPECT_EQ(t.nodes()[0].threshold, 1.5);
  const double on[3] = {1.5, 0, 0}, above[3] = {std::nextafter(1.5, 2.0), 0, 0};
  EXPECT_EQ(t.Predict(on, 0), 0);
  EXPECT_EQ(t.Predict(above, 0), 1);
  EXPECT_EQ(t.ClassCounts(1)[0], 2);
  EXPECT_EQ(t.ClassCounts(1)[1], 0);
}

TEST(DecisionTreeTest, ControllerIsASubsetSplit) {
  // Label = whether the controller is in {a, c}; no continuous feature separates the classes.
  SampleSet s = Make({"a", "b", "c", "d"}, {"no", "yes"});
  for (int i = 0; i < 40; ++i) s.Add({0.1 * (i % 5), 0, 0}, i % 4, (i % 4 == 0 || i % 4 == 2));
  const DecisionTree t = DecisionTree::Fit(s);
  ASSERT_EQ(t.num_leaves(), 2);
  EXPECT_EQ(t.nodes()[0].feature, kControllerFeature);
  const std::uint64_t left = t.nodes()[0].left_controllers;
  EXPECT_TRUE(left == 0b0101u || left == 0b1010u) << left;
  const double x[3] = {0, 0, 0};
  EXPECT_EQ(t.ExplanationText(t.Explain(x, 0)), "controller in {a; c}");
  for (int c = 0; c < 4; ++c) EXPECT_EQ(t.Predict(x, c), (c == 0 || c == 2) ? 1 : 0);
}

TEST(DecisionTreeTest, RespectsDepthAndLeafSize) {
  const SampleSet s = RandomSamples(3000, 1);
  TreeOptions o;
  o.max_depth = 3;
  EXPECT_LE(DecisionTree::Fit(s, o).depth(), 3);
  o.max_depth = -1;
  o.min_samples_leaf = 40;
  const DecisionTree t = DecisionTree::Fit(s, o);
  for (std::size_t n = 0; n < t.nodes().size(); ++n) {
    if (!t.nodes()[n].is_leaf()) continue;
    std::int64_t total = 0;
    for (int y = 0; y < t.num_labels(); ++y) total += t.ClassCounts(static_cast<int>(n))[y];
    EXPECT_GE(total, 40);
  }
  o.min_samples_leaf = 1;
  o.min_samples_split = 3000;  // only the root may split
  EXPECT_EQ(DecisionTree::Fit(s, o).depth(), 1);
}

TEST(DecisionTreeTest, UnprunedTreeFitsDistinctPointsExactly) {
  const SampleSet s = RandomSamples(2000, 2);
  for (Criterion c : {Criterion::kGini, Criterion::kEntropy}) {
    TreeOptions o;
    o.criterion = c;
    const DecisionTree t = DecisionTree::Fit(s, o);
    for (std::size_t i = 0; i < s.size(); ++i)
      ASSERT_EQ(t.Predict(s.x[i].data(), s.controller[i]), s.label[i]) << i;
  }
}

TEST(DecisionTreeTest, DeterministicAndRoundTripsBitForBit) {
  const SampleSet s = RandomSamples(1500, 3);
  TreeOptions o;
  o.criterion = Criterion::kEntropy;
  o.max_depth = 8;
  const DecisionTree a = DecisionTree::Fit(s, o), b = DecisionTree::Fit(s, o);
  EXPECT_EQ(a.ToJson().dump(), b.ToJson().dump());
  const auto path = std::filesystem::temp_directory_path() / "dtmr_trees_roundtrip.json";
  a.Save(path);
  const DecisionTree c = DecisionTree::Load(path);
  EXPECT_EQ(a.ToJson().dump(), c.ToJson().dump());
  ASSERT_EQ(a.nodes().size(), c.nodes().size());
  for (std::size_t n = 0; n < a.nodes().size(); ++n) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a.nodes()[n].threshold),
              std::bit_cast<std::uint64_t>(c.nodes()[n].threshold));
    EXPECT_EQ(a.nodes()[n].left_controllers, c.nodes()[n].left_controllers);
  }
  EXPECT_EQ(a.metric_weights(), c.metric_weights());
  std::filesystem::remove(path);
}

TEST(DecisionTreeTest, ClassWeightsMoveTheLeafLabel) {
  SampleSet s = Make({"a"}, {"common", "rare"});
  for (int i = 0; i < 10; ++i) s.Add({0, 0, 0}, 0, i < 7 ? 0 : 1);  // inseparable: one leaf
  TreeOptions o;
  EXPECT_EQ(DecisionTree::Fit(s, o).nodes()[0].label, 0);
  o.class_weights = {1.0, 3.0};
  EXPECT_EQ(DecisionTree::Fit(s, o).nodes()[0].label, 1);
  o.class_weights = {1.0};
  EXPECT_THROW(DecisionTree::Fit(s, o), std::invalid_argument);
}

// A controller with few windows is outvoted where the others' labels differ; weighing each
// controller's samples alike (training.balance_controllers) gives it its say, and the controller
// split that serves it is then worth making.
TEST(DecisionTreeTest, ControllerWeightsGiveARareControllerItsSay) {
  SampleSet s = Make({"many", "few"}, {"nominal", "wind"});
  for (int i = 0; i < 40; ++i) s.Add({0, 0, 0}, 0, 0);  // alpha 0 under "many": nominal
  for (int i = 0; i < 4; ++i) s.Add({0, 0, 0}, 1, 1);   // alpha 0 under "few": wind
  TreeOptions o;
  o.max_depth = 1;
  o.min_samples_leaf = 5;  // the controller split would leave a leaf of 4: not allowed
  EXPECT_EQ(DecisionTree::Fit(s, o).nodes()[0].label, 0);
  o.controller_weights = {1.0, 20.0};  // "few" weighs 80 in all against 40
  const DecisionTree balanced = DecisionTree::Fit(s, o);
  EXPECT_EQ(balanced.nodes()[0].label, 1);
  EXPECT_EQ(balanced.ToJson()["training"]["controller_weights"].size(), 2u);
  o.min_samples_leaf = 1;
  const DecisionTree split = DecisionTree::Fit(s, o);
  const double zero[3] = {0, 0, 0};
  EXPECT_EQ(split.Predict(zero, 1), 1);
  EXPECT_EQ(split.Predict(zero, 0), 0);
  o.controller_weights = {1.0};
  EXPECT_THROW(DecisionTree::Fit(s, o), std::invalid_argument);
  o.controller_weights = {1.0, -2.0};
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("controller weight -2"), std::string::npos) << why;
}

TEST(DecisionTreeTest, ExplanationKeepsTheTightestBoundPerFeature) {
  SampleSet s = Make({"a"}, {"p", "q"});
  // Labels alternate along dx, so the path to the middle cell splits dx repeatedly.
  for (int i = 0; i < 8; ++i) s.Add({static_cast<double>(i), 0, 0}, 0, (i / 2) % 2);
  const DecisionTree t = DecisionTree::Fit(s);
  const double x[3] = {2.2, 0, 0};
  const Explanation e = t.Explain(x, 0);
  EXPECT_EQ(t.ExplanationText(e), "dx > 1.5 and dx <= 3.5");
  EXPECT_FALSE(e.constrains_controller);
  const double far[3] = {-10, 0, 0};
  EXPECT_EQ(t.ExplanationText(t.Explain(far, 0)), "dx <= 1.5");
}

std::string LoadError(const std::string& json_text) {
  const auto path = std::filesystem::temp_directory_path() / "dtmr_trees_bad.json";
  std::ofstream(path) << json_text;
  try {
    DecisionTree::Load(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(DecisionTreeTest, InvalidTreeFilesAreInputErrors) {
  SampleSet s = Make({"a", "b"}, {"p", "q"});
  for (int i = 0; i < 8; ++i) s.Add({static_cast<double>(i), 0, 0}, i % 2, (i / 2) % 2);
  const nlohmann::json good = DecisionTree::Fit(s).ToJson();
  EXPECT_EQ(LoadError(good.dump()), "");
  auto with = [&](auto edit) {
    nlohmann::json j = good;
    edit(j);
    return LoadError(j.dump());
  };
  EXPECT_NE(LoadError("{ \"format\": ").find("not valid JSON"), std::string::npos);
  EXPECT_NE(with([](auto& j) { j.erase("labels"); }).find("'labels': missing"), std::string::npos);
  EXPECT_NE(with([](auto& j) { j["nodes"][0]["left"] = 0; }).find("nodes[0].left"),
            std::string::npos);
  EXPECT_NE(with([](auto& j) { j["nodes"][0]["right"] = j["nodes"][0]["left"]; }).find("parents"),
            std::string::npos);
  EXPECT_NE(with([](auto& j) { j["nodes"][0]["threshold"] = "x"; }).find("nodes[0].threshold"),
            std::string::npos);
  EXPECT_NE(with([](auto& j) { j["nodes"][1]["label"] = "zz"; }).find("nodes[1].label"),
            std::string::npos);
  EXPECT_NE(with([](auto& j) { j["nodes"][0]["colour"] = 1; }).find("unknown key"),
            std::string::npos);
  EXPECT_NE(with([](auto& j) { j["metric_weights"]["dx"] = -1; }).find("metric_weights.dx"),
            std::string::npos);
  EXPECT_NE(with([](auto& j) { j["nodes"][0]["class_counts"] = {1}; }).find("class_counts"),
            std::string::npos);
}

}  // namespace
}  // namespace dtmr::trees
