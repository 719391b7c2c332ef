// The plausible-set calibration on synthetic windows with a known law: two overlapping Gaussian
// blobs per controller. Split conformal, label-conditional: for a fresh window whose true label is
// y, P(y in the set) >= 1 - a, over the draw of the calibration windows and the fresh one. The
// repetitions are independent (each calibrates on fresh windows and tests one fresh window per
// label), so the number covered is Binomial(R, p) with p >= 1 - a, and the test's tolerance is
// the binomial quantile of probability 1e-6 that it computes.
#include "recovery/calibration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include <nlohmann/json.hpp>

#include "common/input_error.hpp"

namespace dtmr::recovery {
namespace {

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

class Blobs {
 public:
  explicit Blobs(std::uint64_t seed) : rng_(seed) {}
  std::array<double, 3> Draw(int label) {
    std::normal_distribution<double> n(0, 1);
    return {label * 1.5 + n(rng_), 0.5 * n(rng_), 0.2 * n(rng_)};
  }
  LabelledWindow Window(int label, int episode) {
    LabelledWindow w;
    w.evidence.clean = true;
    w.evidence.controller = episode % 2;
    w.evidence.alpha = Draw(label);
    w.label = label;
    w.episode = episode;
    return w;
  }
  std::mt19937_64 rng_;
};

// 2000 fit samples of the blobs, labels and controllers alternating, and a depth-6 tree on them.
trees::SampleSet BlobFitSamples(Blobs* blobs) {
  trees::SampleSet fit;
  fit.controller_names = {"a", "b"};
  fit.label_names = {"nominal", "f"};
  for (int i = 0; i < 2000; ++i) fit.Add(blobs->Draw(i % 2), (i / 2) % 2, i % 2);
  return fit;
}
trees::DecisionTree BlobTree(const trees::SampleSet& fit) {
  trees::TreeOptions t;
  t.max_depth = 6;
  t.min_samples_leaf = 10;
  return trees::DecisionTree::Fit(fit, t);
}

TEST(PlausibleSetCalibration, CoversEachLabelAtTheStatedLevel) {
  Blobs blobs(17);
  const trees::SampleSet fit = BlobFitSamples(&blobs);
  const auto tree = BlobTree(fit);
  trees::KnnOptions k;
  k.neighbors = 10;
  k.metric.weights = tree.metric_weights();
  const trees::KnnPerturbation knn(fit, k);
  trees::Metric m;
  m.weights = tree.metric_weights();
  const trees::BoundaryDistanceQuery boundary(tree, m);

  const double a = 0.1;
  // Episodes alternate between the two controllers: 19 per (controller, label), rank 18 of 19.
  const int n = 38, repetitions = 600;
  std::array<int, 2> covered{};
  long total_size = 0;
  for (Uncertainty scheme : {Uncertainty::kKnn, Uncertainty::kBoundary}) {
    for (int r = 0; r < repetitions; ++r) {
      std::vector<LabelledWindow> windows;
      for (int e = 0; e < n; ++e) {
        for (int label = 0; label < 2; ++label) {
          // Three windows per episode and label: one is drawn.
          for (int j = 0; j < 3; ++j) windows.push_back(blobs.Window(label, e));
        }
      }
      const auto cal = PlausibleSetCalibration::Fit(
          windows, std::vector<bool>(windows.size(), true), 2, 2, knn, boundary, 1000 + r);
      ASSERT_EQ(cal.MinimumLabelCount(), n);
      const auto q = cal.Thresholds(scheme, a);
      for (int label = 0; label < 2; ++label) {
        const LabelledWindow w = blobs.Window(label, r);
        const int c = w.evidence.controller;
        double scores[2];
        LabelScores(scheme, knn, boundary, w.evidence.alpha.data(), c, scores);
        covered[static_cast<int>(scheme)] += scores[label] <= q[c][label];
        total_size += (scores[0] <= q[c][0]) + (scores[1] <= q[c][1]);
      }
    }
  }
  const int lower = BinomialLowerQuantile(2 * repetitions, 1 - a, 1e-6);
  EXPECT_GE(covered[0], lower) << "kNN coverage " << covered[0] / (2.0 * repetitions);
  EXPECT_GE(covered[1], lower) << "boundary coverage " << covered[1] / (2.0 * repetitions);
  // The sets are not trivially everything: the blobs are 1.5 sd apart.
  EXPECT_LT(total_size, 2 * 2 * repetitions * 2 * 0.95);
}

// The boundary scores on the support regions (trees::LabelRegions) keep the stated coverage, the
// calibration records the share, and calibration.json carries it exactly (a bad share is refused
// with its key).
TEST(PlausibleSetCalibration, SupportRegionsCoverAndTheShareRoundTrips) {
  Blobs blobs(29);
  const trees::SampleSet fit = BlobFitSamples(&blobs);
  const auto tree = BlobTree(fit);
  const trees::KnnPerturbation knn(fit, {});
  trees::Metric m;
  m.weights = tree.metric_weights();
  trees::LabelRegions regions;
  regions.support_share = 0.05;
  const trees::BoundaryDistanceQuery support(tree, m, regions);
  const double a = 0.1;
  const int n = 38, repetitions = 400;
  int covered = 0;
  PlausibleSetCalibration last;
  for (int r = 0; r < repetitions; ++r) {
    std::vector<LabelledWindow> windows;
    for (int e = 0; e < n; ++e) {
      for (int label = 0; label < 2; ++label) windows.push_back(blobs.Window(label, e));
    }
    last = PlausibleSetCalibration::Fit(windows, std::vector<bool>(windows.size(), true), 2, 2, knn,
                                        support, 500 + r);
    const auto q = last.Thresholds(Uncertainty::kBoundary, a);
    for (int label = 0; label < 2; ++label) {
      const LabelledWindow w = blobs.Window(label, r);
      double scores[2];
      LabelScores(Uncertainty::kBoundary, knn, support, w.evidence.alpha.data(),
                  w.evidence.controller, scores);
      covered += scores[label] <= q[w.evidence.controller][label];
    }
  }
  EXPECT_GE(covered, BinomialLowerQuantile(2 * repetitions, 1 - a, 1e-6))
      << "support-region coverage " << covered / (2.0 * repetitions);
  ASSERT_TRUE(last.boundary_regions().support_share.has_value());
  EXPECT_EQ(*last.boundary_regions().support_share, 0.05);
  const std::vector<std::string> controllers{"a", "b"}, labels{"nominal", "f"};
  const std::string text = last.ToJson(controllers, labels);
  EXPECT_NE(text.find("\"support_share\": \"3602879701896397/72057594037927936\""),
            std::string::npos);
  const auto back = PlausibleSetCalibration::FromJson(text, "c.json", controllers, labels);
  EXPECT_EQ(back.boundary_regions().support_share, regions.support_share);
  EXPECT_EQ(back.ToJson(controllers, labels), text);
  for (const char* bad : {"\"0\"", "\"3/2\"", "0.05", "\"1/3\""}) {
    std::string broken = text;
    const std::string from = "\"3602879701896397/72057594037927936\"";
    broken.replace(broken.find(from), from.size(), bad);
    try {
      PlausibleSetCalibration::FromJson(broken, "c.json", controllers, labels);
      ADD_FAILURE() << bad << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("boundary_regions.support_share"), std::string::npos)
          << e.what();
    }
  }
}

// Two controllers, two labels; calibration episode e (of 9) has controller e % 2 and label e % 2:
// label 0 only under controller 0 (5 windows), label 1 only under controller 1 (4).
PlausibleSetCalibration TwoCellCalibration() {
  Blobs blobs(3);
  trees::SampleSet fit;
  fit.controller_names = {"a", "b"};
  fit.label_names = {"nominal", "f"};
  for (int i = 0; i < 400; ++i) fit.Add(blobs.Draw(i % 2), (i / 2) % 2, i % 2);
  const auto tree = trees::DecisionTree::Fit(fit, {});
  const trees::KnnPerturbation knn(fit, {});
  const trees::BoundaryDistanceQuery boundary(tree, {});
  std::vector<LabelledWindow> windows;
  for (int e = 0; e < 9; ++e) windows.push_back(blobs.Window(e % 2, e));
  return PlausibleSetCalibration::Fit(windows, std::vector<bool>(windows.size(), true), 2, 2, knn,
                                      boundary, 1);
}

TEST(PlausibleSetCalibration, ThresholdsNeedEnoughScoresAndJsonRoundTrips) {
  const auto cal = TwoCellCalibration();
  EXPECT_EQ(cal.MinimumLabelCount(), 4);
  EXPECT_EQ(cal.CellsBelow(1), 2);  // (0, 1) and (1, 0) have none
  // With 4 scores, a = 0.1 needs 9: unbounded, the label is always plausible.
  EXPECT_TRUE(std::isinf(cal.Thresholds(Uncertainty::kKnn, 0.1)[1][1]));
  EXPECT_TRUE(std::isfinite(cal.Thresholds(Uncertainty::kKnn, 0.25)[1][1]));
  EXPECT_TRUE(std::isinf(cal.Thresholds(Uncertainty::kKnn, 0.25)[0][1]));  // no scores
  EXPECT_THROW(cal.Thresholds(Uncertainty::kKnn, 1.0), std::invalid_argument);
  const std::vector<std::string> controllers{"a", "b"}, labels{"nominal", "f"};
  const std::string text = cal.ToJson(controllers, labels);
  const auto back = PlausibleSetCalibration::FromJson(text, "c.json", controllers, labels);
  EXPECT_EQ(back.ToJson(controllers, labels), text);
  EXPECT_THROW(PlausibleSetCalibration::FromJson(text, "c.json", controllers, {"nominal", "g"}),
               InputError);
  EXPECT_THROW(PlausibleSetCalibration::FromJson(text, "c.json", {"a", "z"}, labels), InputError);
  EXPECT_THROW(PlausibleSetCalibration::FromJson("{}", "c.json", controllers, labels), InputError);
}

// Loop rounds (dtmr calibrate): a cell's threshold is the larger of the schedule's quantile and
// that of all rounds' scores pooled; a source with too few scores for the level is left out; +inf
// only when neither has enough.
TEST(PlausibleSetCalibration, LoopRoundsArePooledAndTheLargerQuantileIsTaken) {
  auto cal = TwoCellCalibration();
  const double a = 0.25;  // 3 scores suffice
  const auto before = cal.Thresholds(Uncertainty::kKnn, a);
  const auto boundary_before = cal.Thresholds(Uncertainty::kBoundary, a);
  ASSERT_TRUE(std::isfinite(before[0][0]));
  ASSERT_TRUE(std::isinf(before[0][1]));  // no schedule scores
  // Two rounds, pooled.
  PlausibleSetCalibration::LoopScores loop;
  loop.episodes = 7;
  loop.seed = 42;
  loop.scores.assign(2, std::vector<std::vector<double>>(2));
  loop.scores[0][0] = {100, 1, 3, 2};  // unsorted on purpose; the 4th smallest of 4 at a = 0.25
  loop.scores[0][1] = {0.5, 0.25, 0.5};
  loop.scores[1][1] = {1e9};  // too few: the schedule's quantile stays
  cal.AddLoopRound(Uncertainty::kKnn, loop);
  PlausibleSetCalibration::LoopScores second = loop;
  second.seed = 43;
  second.scores[0][0] = {0, 0, 0};  // pooled {0, 0, 0, 1, 2, 3, 100}: the 6th of 7 at a = 0.25
  second.scores[0][1] = {0.75, 0.75, 0.75};  // pooled: the 6th of 6
  second.scores[1][1] = {1e9};               // pooled: 2, still too few
  cal.AddLoopRound(Uncertainty::kKnn, second);
  const auto after = cal.Thresholds(Uncertainty::kKnn, a);
  EXPECT_EQ(after[0][0], std::max(before[0][0], 3.0));
  EXPECT_EQ(after[0][1], 0.75);  // the rounds' alone
  EXPECT_EQ(after[1][1], before[1][1]);
  EXPECT_TRUE(std::isinf(after[1][0]));  // neither source
  // The other scheme is untouched.
  EXPECT_EQ(cal.Thresholds(Uncertainty::kBoundary, a), boundary_before);
  EXPECT_TRUE(cal.loop_rounds(Uncertainty::kBoundary).empty());
  ASSERT_EQ(cal.loop_rounds(Uncertainty::kKnn).size(), 2u);
  EXPECT_EQ(cal.loop_rounds(Uncertainty::kKnn)[0].scores[0][0],
            (std::vector<double>{1, 2, 3, 100}));

  const std::vector<std::string> controllers{"a", "b"}, labels{"nominal", "f"};
  const std::string text = cal.ToJson(controllers, labels);
  const auto back = PlausibleSetCalibration::FromJson(text, "c.json", controllers, labels);
  EXPECT_EQ(back.ToJson(controllers, labels), text);
  EXPECT_EQ(back.Thresholds(Uncertainty::kKnn, a), after);
  EXPECT_EQ(back.loop_rounds(Uncertainty::kKnn)[1].seed, 43u);
  // Strict: each bad loop entry is refused, naming its key.
  const nlohmann::json good = nlohmann::json::parse(text);
  const std::vector<std::pair<std::function<void(nlohmann::json&)>, std::string>> bad{
      {[](nlohmann::json& j) { j["loop"]["svm"] = j["loop"]["knn"]; }, "loop.svm"},
      {[](nlohmann::json& j) { j["loop"]["knn"][1]["episodes"] = 0; }, "loop.knn.1.episodes"},
      {[](nlohmann::json& j) { j["loop"]["knn"][0]["seed"] = "4x"; }, "loop.knn.0.seed"},
      {[](nlohmann::json& j) { j["loop"]["knn"][0]["seed"] = "-4"; }, "loop.knn.0.seed"},
      {[](nlohmann::json& j) { j["loop"]["knn"][0]["seed"] = "18446744073709551616"; },
       "loop.knn.0.seed"},  // 2^64
      {[](nlohmann::json& j) { j["loop"]["knn"][0]["seed"] = " 4"; }, "loop.knn.0.seed"},
      {[](nlohmann::json& j) { j["loop"]["knn"][0]["seed"] = 4; }, "loop.knn.0.seed"},
      {[](nlohmann::json& j) { j["loop"]["knn"][0]["extra"] = 1; }, "loop.knn.0.extra"},
      {[](nlohmann::json& j) {
         j["loop"]["knn"][0]["scores"]["a"]["f"] = {"1", "0"};
       },
       "loop.knn.0.scores.a.f"},
      {[](nlohmann::json& j) { j["loop"]["knn"] = nlohmann::json::array(); }, "loop.knn"},
      {[](nlohmann::json& j) { j["loop"] = 3; }, "loop"},
  };
  for (const auto& [edit, key] : bad) {
    nlohmann::json j = good;
    edit(j);
    try {
      PlausibleSetCalibration::FromJson(j.dump(), "c.json", controllers, labels);
      ADD_FAILURE() << key << ": accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
  PlausibleSetCalibration::LoopScores wrong;
  wrong.episodes = 1;
  wrong.scores.assign(3, std::vector<std::vector<double>>(2));
  EXPECT_THROW(cal.AddLoopRound(Uncertainty::kKnn, wrong), std::invalid_argument);
  wrong.scores.assign(2, std::vector<std::vector<double>>(2));
  wrong.episodes = 0;
  EXPECT_THROW(cal.AddLoopRound(Uncertainty::kKnn, wrong), std::invalid_argument);
}

}  // namespace
}  // namespace dtmr::recovery
