#pragma once
// Exact boundary distance on a tree's box partition: for an observation x and its controller,
// the distance to the nearest box of every label (0 for the label predicted at x), the nearest
// box of another label with a witness point inside it, the labels within a radius, and the labels
// within a radius of their own (the recovery loop's plausible set).
//
// A label's boxes are its region (LabelRegions): by default the decision regions, where the tree
// predicts the label; with a support share, also the leaves where the label makes up that share
// of the training samples. The per-label distances (QueryAllLabels, QueryBruteForce) and
// LabelsWithin use the query's regions; Query (the nearest other label, the labels within a
// radius, the witness) always uses the decision regions: it is about the tree's decision.
//
// What is exact: the boxes are the tree's own regions with its exact double thresholds (no
// sampling, no perturbation); the distance is the infimum over the (half-open) box, evaluated in
// double precision per axis (gap, times weight, squared, summed, sqrt): a few ulps of rounding,
// and exactly the value a brute-force scan of all leaves with the same formula returns (the pruned
// search uses bounds that are monotone in floating point). The witness is a point inside the
// nearest box (on its closed faces, or one ulp inside an open face), checked by prediction.
//
// The search walks the tree specialised to each controller (preorder, no controller splits, no
// empty subtrees): it descends to x's leaf as Predict does, then searches the far siblings of
// that path from the deepest up, depth-first and near child first (an explicit stack of pending
// regions that the descent fills: no recursion, no region to restore), skipping a subtree when
// its region's lower bound exceeds the best distance found so far for every label under it
// (equal bounds are searched: ties between boxes of a label go to the lowest box index, between
// labels to the lowest code, exactly as in the brute-force scan, so the witness is the brute
// force's too). Query() allocates nothing once the result has been sized (except for trees deeper
// than 128 levels, which take their stack from the heap).
#include <array>
#include <cstdint>
#include <vector>

#include "common/class_semantics.hpp"
#include "trees/box_partition.hpp"
#include "trees/decision_tree.hpp"
#include "trees/metric.hpp"
#include "trees/samples.hpp"

namespace dtmr::trees {

struct BoundaryResult {
  int label = -1;  // predicted label at x
  int leaf = -1;   // tree node of x
  // Per label code (QueryAllLabels and QueryBruteForce only; empty after Query): distance to the
  // nearest box of that label, 0 for the predicted label, +inf if the label has no box here.
  std::vector<double> label_distance;
  // Query only: labels within the radius (bit = label code), the predicted label always included.
  std::uint64_t within_radius = 0;
  double distance = 0;                     // to the nearest other label (+inf if none)
  int nearest_other_label = -1;            // -1 if none; ties between labels: the lowest label code
  std::array<double, kNumAxes> witness{};  // inside the nearest other label's box
  bool witness_verified = false;           // tree.Predict(witness) == nearest_other_label
  std::vector<int> nearest_box;            // internal: per label, index into Boxes(controller)
};

namespace internal {
// What one search of BoundaryDistanceQuery looks for (Query, QueryAllLabels, LabelsWithin).
enum class Sought { kNearestOther, kAllLabels, kWithin };
}  // namespace internal

class BoundaryDistanceQuery {
 public:
  // Keeps a reference to `tree`, which must outlive the query object.
  BoundaryDistanceQuery(const DecisionTree& tree, const Metric& metric,
                        const LabelRegions& regions = {});
  BoundaryDistanceQuery(DecisionTree&&, const Metric&,
                        const LabelRegions& = {}) = delete;  // a temporary tree would dangle

  // The per-control-period query: the nearest other label, its distance and witness, and the
  // labels within `radius`. Prunes a subtree unless it may hold a nearer other label or a label
  // not yet known to be within the radius. x[2] (dtheta) in (-pi, pi]; controller a valid code.
  // Labels within the radius are counted conservatively for rounding: a computed distance up to
  // radius (1 + 16 eps) counts, so no label whose exact distance is <= radius is left out.
  void Query(const double* x, int controller, double radius, BoundaryResult* out) const;

  // The distance to every label's region (slower: a label far away must still be found); 0 for
  // every label whose region holds x.
  void QueryAllLabels(const double* x, int controller, BoundaryResult* out) const;
  // The first API (callers in recovery/ use it): same as QueryAllLabels. For a plausible set per
  // control period prefer Query(x, controller, radius, out) and out->within_radius.
  void Query(const double* x, int controller, BoundaryResult* out) const {
    QueryAllLabels(x, controller, out);
  }

  // Labels whose label_distance is <= r (same conservative rule), from QueryAllLabels.
  std::uint64_t LabelsWithin(const BoundaryResult& result, double r) const;

  // Per-label radii in the search's own units, prepared once (PrepareRadii) for radii that
  // change rarely, such as a calibration's thresholds.
  struct Radii {
    // Per label: the largest combined value (squared for L2) whose distance is <= the radius,
    // so that the search compares without a sqrt; -inf if no distance is (radius < 0, NaN).
    std::array<double, kMaxLabels> limit{};
    std::uint64_t always = 0;  // radius +inf: in at any distance, even without a box
    std::uint64_t sought = 0;  // finite radius >= 0: in if a box is near enough
  };
  // `radii` holds one radius per label code (tree().num_labels()).
  void PrepareRadii(const double* radii, Radii* out) const;

  // The labels whose distance is within their own radius: bit y set exactly when
  // QueryAllLabels' label_distance[y] <= radii[y] (the same values, no slack; a label without a
  // box for the controller has distance +inf). Prunes like Query with a radius and stops once
  // every label is decided. Allocates nothing.
  std::uint64_t LabelsWithin(const double* x, int controller, const Radii& radii) const;
  // The same, preparing the radii on each call (one sqrt per label for L2).
  std::uint64_t LabelsWithin(const double* x, int controller, const double* radii) const;

  // Brute force over all boxes of the controller (for tests and benchmarks); same formula.
  void QueryBruteForce(const double* x, int controller, BoundaryResult* out) const;

  const BoxPartition& partition() const { return partition_; }
  const LabelRegions& regions() const { return regions_; }
  const Metric& metric() const { return metric_; }
  const DecisionTree& tree() const { return tree_; }

  // Copies and moves would be harmless but are never needed: declared away.
  DTMR_NO_COPY_NO_MOVE(BoundaryDistanceQuery);

 private:
  // The tree specialised to one controller, in preorder (an inner node's left child is the next
  // node), without controller splits and empty subtrees.
  struct Node {
    double threshold = 0;
    std::uint64_t labels = 0;  // labels (or regions, in a region tree) of the leaves below
    int axis = -1;             // -1: leaf
    int child = -1;            // inner: the right child; leaf: index into Boxes(controller)
  };
  struct Specialised {
    std::vector<Node> nodes;  // root: nodes[0]
  };
  // A pending region of the search: its node, per-axis bound terms and their combination, and
  // its dtheta interval (a line axis' term follows from the threshold alone).
  struct Entry {
    double terms[kNumAxes];
    double bound, lo2, hi2;
    int node;
  };
  double BoxRaw(const double* x, const LeafBox& box) const;
  template <MetricKind kKind, internal::Sought kSought>
  struct Search;  // state of one query
  // Builds the tree of controller c, its leaves labelled by their label or their region.
  void Specialise(int c, bool by_region, Specialised* out);
  // The specialised tree whose leaves carry the regions (the decision tree's without a share).
  const Specialised& RegionTree(int c) const {
    return regions_.support_share ? region_specialised_[c] : specialised_[c];
  }
  template <class S>
  int RunSearch(S* search) const;
  template <MetricKind kKind>
  void QueryNearest(const double* x, int controller, double radius, BoundaryResult* out) const;
  template <MetricKind kKind>
  std::uint64_t Within(const double* x, int controller, const Radii& radii) const;
  template <MetricKind kKind>
  void QueryAll(const double* x, int controller, BoundaryResult* out) const;
  void SetWitness(const double* x, int controller, int box, BoundaryResult* out) const;
  void Finish(const double* x, int controller, BoundaryResult* out) const;
  void FinishWith(const double* x, int controller, int leaf, int label, BoundaryResult* out) const;

  const DecisionTree& tree_;
  Metric metric_;
  LabelRegions regions_;
  BoxPartition partition_;
  std::vector<Specialised> specialised_;         // leaves: their own label
  std::vector<Specialised> region_specialised_;  // leaves: their regions (with a share only)
  int max_depth_ = 0;  // inner nodes on the longest path of the specialised trees
};

}  // namespace dtmr::trees
