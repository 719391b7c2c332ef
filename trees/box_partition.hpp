#pragma once
// A decision tree compiled into, for each controller, the list of its leaf boxes over
// (dx, dy, dtheta). Every box is a product of half-open intervals lo < x <= hi: a split sends
// x <= t left (closed upper face) and x > t right (open lower face), so the boxes of one
// controller are disjoint and cover the domain R x R x (-pi, pi] exactly, faces included.
// dtheta lives on (-pi, pi] (lo = -pi, hi = pi at the outside); boxes that are empty (an
// imported tree may have unreachable leaves) are dropped. All bounds are the tree's exact doubles.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "trees/decision_tree.hpp"

namespace dtmr::trees {

// Which leaf boxes make up a label's region.
//  - The decision regions (no share): a box is in the region of its leaf's label only, the
//    label the tree predicts there.
//  - The support regions (support_share = s): a box is also in the region of every label that
//    makes up at least the share s of its leaf's training samples (unweighted counts): where the
//    label was seen in training. A label the tree cannot tell from another (a 10% steering loss
//    from nominal) has few decision regions, far from most of its own windows, so a distance to
//    them needs a large radius to cover the label; its support is where those windows are.
struct LabelRegions {
  std::optional<double> support_share;  // in (0, 1]; none: the decision regions

  bool IsValid(std::string* why) const;
  // The labels whose region holds the box of tree leaf `leaf` (bit = label code).
  std::uint64_t OfLeaf(const DecisionTree& tree, int leaf) const;
};

struct LeafBox {
  std::array<double, kNumAxes> lo;  // open lower bounds (-inf: unbounded)
  std::array<double, kNumAxes> hi;  // closed upper bounds (+inf: unbounded)
  int leaf = -1;                    // node id in the tree
  int label = -1;                   // the leaf's (predicted) label
  std::uint64_t region = 0;         // the labels whose region holds the box (LabelRegions)

  bool Contains(const double* x) const {
    for (int a = 0; a < kNumAxes; ++a)
      if (!(lo[a] < x[a] && x[a] <= hi[a])) return false;
    return true;
  }
};

class BoxPartition {
 public:
  explicit BoxPartition(const DecisionTree& tree, const LabelRegions& regions = {});

  int num_controllers() const { return static_cast<int>(boxes_.size()); }
  const std::vector<LeafBox>& Boxes(int controller) const { return boxes_.at(controller); }
  // Index of the box of `controller` holding x, -1 if none (a linear scan, for tests/tools).
  int Locate(const double* x, int controller) const;

 private:
  std::vector<std::vector<LeafBox>> boxes_;
};

}  // namespace dtmr::trees
