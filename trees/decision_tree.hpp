#pragma once
// CART classification trees over alpha = [dx, dy, dtheta, controller].
//
// The continuous features split as `x <= threshold` (left) / `x > threshold` (right), as in
// scikit-learn; thresholds are the midpoints between consecutive distinct training values
// (x_lo/2 + x_hi/2, or x_lo if the midpoint rounds up to x_hi), stored as exact doubles.
// The controller is a true categorical feature: a split sends a subset of controllers left and
// the rest right (subset splits, searched exhaustively over the controllers present at the node).
// Why subsets and not one tree per controller: a failure that shows the same deviation under
// every controller is then learnt once from all samples, and a split on the controller is made
// only where the data ask for it (at the root it reproduces the "one tree per controller" shape).
//
// Determinism and ties: no randomness. Candidate splits are scanned in the order dx, dy,
// dtheta (thresholds ascending), then controller subsets (in increasing binary order of the
// subset mask over the controllers present); a candidate replaces the best only if its weighted
// child impurity is strictly smaller, so the first of equally good splits wins. Leaf labels are the
// argmax of the weighted class counts, ties to the lowest label code (labels sorted by name).
#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "trees/samples.hpp"

namespace dtmr::trees {

enum class Criterion { kGini, kEntropy };
const char* CriterionName(Criterion c);

struct TreeOptions {
  Criterion criterion = Criterion::kGini;
  int max_depth = -1;        // < 0: unlimited (the root has depth 0)
  int min_samples_leaf = 1;  // in samples, not weights (as scikit-learn)
  int min_samples_split = 2;
  // Empty: every class weighs 1. Else one positive weight per label code.
  std::vector<double> class_weights;
  // Empty: every controller's samples weigh 1. Else one positive weight per controller code; a
  // sample weighs its class's weight times its controller's.
  std::vector<double> controller_weights;
  // Exhaustive subset search is over at most this many controllers present at a node.
  static constexpr int kMaxControllersForSubsetSearch = 16;

  // Whether the options are valid; if not and `why` is given, the reason. (That class_weights has
  // one entry per label is checked by Fit against the samples.)
  bool IsValid(std::string* why) const;
};

struct TreeNode {
  int feature = -1;                    // -1: leaf; 0..2: axis (dx, dy, dtheta); 3: controller
  double threshold = 0.0;              // axis split: x <= threshold goes left
  std::uint64_t left_controllers = 0;  // controller split: bit c set -> left
  int left = -1, right = -1;
  int label = -1;  // predicted label (weighted majority) at this node
  bool is_leaf() const { return feature < 0; }
};

// The explanation E(t): the path's split conditions with the tightest bound per feature,
// lower[a] < x[a] <= upper[a] (infinite bounds are absent), and the controller set allowed on
// the path. Fixed size, so that computing it allocates nothing.
struct Explanation {
  int leaf = -1;
  int label = -1;
  std::array<double, kNumAxes> lower{-std::numeric_limits<double>::infinity(),
                                     -std::numeric_limits<double>::infinity(),
                                     -std::numeric_limits<double>::infinity()};
  std::array<double, kNumAxes> upper{std::numeric_limits<double>::infinity(),
                                     std::numeric_limits<double>::infinity(),
                                     std::numeric_limits<double>::infinity()};
  bool constrains_controller = false;
  std::uint64_t controllers = ~std::uint64_t{0};
};

class DecisionTree {
 public:
  DecisionTree() = default;

  // Fits a tree; preconditions (options valid, labelled non-empty samples) throw.
  static DecisionTree Fit(const SampleSet& samples, const TreeOptions& options = {});

  // The leaf reached by (x[0..2], controller). No allocation.
  int Leaf(const double* x, int controller) const {
    int n = 0;
    while (nodes_[n].feature >= 0) {
      const TreeNode& node = nodes_[n];
      const bool left = node.feature == kControllerFeature
                            ? ((node.left_controllers >> controller) & 1u) != 0
                            : x[node.feature] <= node.threshold;
      n = left ? node.left : node.right;
    }
    return n;
  }
  int Predict(const double* x, int controller) const { return nodes_[Leaf(x, controller)].label; }
  Explanation Explain(const double* x, int controller) const;
  // "dx <= 0.25 and dy > -1 and controller in {a; b}" with round-trip digits; "true" at a root
  // leaf.
  std::string ExplanationText(const Explanation& e) const;

  const std::vector<TreeNode>& nodes() const { return nodes_; }
  int num_labels() const { return static_cast<int>(label_names_.size()); }
  int num_controllers() const { return static_cast<int>(controller_names_.size()); }
  const std::vector<std::string>& label_names() const { return label_names_; }
  const std::vector<std::string>& controller_names() const { return controller_names_; }
  // Unweighted training counts per class at node n (size num_labels()).
  const std::int64_t* ClassCounts(int n) const {
    return &class_counts_[static_cast<std::size_t>(n) * label_names_.size()];
  }
  // Default metric weights: 1 / (training standard deviation) per axis (1 where it is 0).
  const std::array<double, kNumAxes>& metric_weights() const { return metric_weights_; }
  void set_metric_weights(const std::array<double, kNumAxes>& w);
  int depth() const;
  int num_leaves() const;

  // tree.json (see docs/trees.md). FromJson validates everything and throws InputError with the
  // file and the key path of the first problem.
  nlohmann::json ToJson() const;
  static DecisionTree FromJson(const nlohmann::json& j, const std::string& file);
  void Save(const std::filesystem::path& path) const;
  static DecisionTree Load(const std::filesystem::path& path);

  // Builds a tree from parts (used by FromJson and tests); validates like FromJson.
  static DecisionTree FromParts(std::vector<TreeNode> nodes, std::vector<std::int64_t> counts,
                                std::vector<std::string> labels,
                                std::vector<std::string> controllers,
                                std::array<double, kNumAxes> weights, const std::string& file);

 private:
  std::vector<TreeNode> nodes_;
  std::vector<std::int64_t> class_counts_;  // node-major, num_labels per node
  std::vector<std::string> label_names_;
  std::vector<std::string> controller_names_;
  std::array<double, kNumAxes> metric_weights_{1.0, 1.0, 1.0};
  nlohmann::json training_;  // provenance: options used by Fit (informational)
};

}  // namespace dtmr::trees
