#pragma once
// Exact boundary distance on a tree's box partition: for an observation x and its controller,
// the distance to the nearest box of every label (0 for the label predicted at x), the nearest
// box of another label with a witness point inside it, and the labels within a radius.
//
// What is exact: the boxes are the tree's own regions with its exact double thresholds (no
// sampling, no perturbation); the distance is the infimum over the (half-open) box, evaluated in
// double precision per axis (gap, times weight, squared, summed, sqrt): a few ulps of rounding,
// and exactly the value a brute-force scan of all leaves with the same formula returns (the pruned
// search uses bounds that are monotone in floating point). The witness is a point inside the
// nearest box (on its closed faces, or one ulp inside an open face), checked by prediction.
//
// The search is a pruned depth-first walk of the tree specialised to each controller: a subtree
// is skipped when its region's lower bound is no better than the best distance found so far for
// every label that occurs under it. Query() allocates nothing once the result has been sized.
#include <array>
#include <cstdint>
#include <vector>

#include "trees/box_partition.hpp"
#include "trees/decision_tree.hpp"
#include "trees/metric.hpp"

namespace dtmr::trees {

struct BoundaryResult {
  int label = -1;                          // predicted label at x
  int leaf = -1;                           // tree node of x
  std::vector<double> label_distance;      // per label code; +inf if the label has no box here
  double distance = 0;                     // to the nearest other label (+inf if none)
  int nearest_other_label = -1;            // -1 if none
  std::array<double, kNumAxes> witness{};  // inside the nearest other label's box
  bool witness_verified = false;           // tree.Predict(witness) == nearest_other_label
  std::vector<int> nearest_box;            // internal: per label, index into Boxes(controller)
};

class BoundaryDistanceQuery {
 public:
  // Keeps a reference to `tree`, which must outlive the query object.
  BoundaryDistanceQuery(const DecisionTree& tree, const Metric& metric);

  // x[2] (dtheta) must be in (-pi, pi]; controller a valid code.
  void Query(const double* x, int controller, BoundaryResult* out) const;

  // Labels whose distance is <= r, as a bit mask (bit = label code). Conservative for rounding:
  // a computed distance up to r (1 + 16 eps) counts, so that no label whose exact distance is
  // <= r is left out; the predicted label is always in.
  std::uint64_t LabelsWithin(const BoundaryResult& result, double r) const;

  // Brute force over all boxes of the controller (for tests and benchmarks); same formula.
  void QueryBruteForce(const double* x, int controller, BoundaryResult* out) const;

  const BoxPartition& partition() const { return partition_; }
  const Metric& metric() const { return metric_; }
  const DecisionTree& tree() const { return tree_; }

 private:
  struct Node {
    int axis = -1;  // -1: leaf
    double threshold = 0;
    int left = -1, right = -1;
    int box = -1;  // leaf: index into partition_.Boxes(controller)
    std::uint64_t labels = 0;
  };
  struct Specialised {
    std::vector<Node> nodes;
    int root = -1;
  };
  double BoxRaw(const double* x, const LeafBox& box) const;
  void Visit(const Specialised& s, const std::vector<LeafBox>& boxes, int n, const double* x,
             std::array<double, kNumAxes> lo, std::array<double, kNumAxes> hi,
             std::array<double, kNumAxes> terms, BoundaryResult* out) const;
  void Finish(const double* x, int controller, BoundaryResult* out) const;

  const DecisionTree& tree_;
  Metric metric_;
  BoxPartition partition_;
  std::vector<Specialised> specialised_;
};

}  // namespace dtmr::trees
