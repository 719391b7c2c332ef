#pragma once
// A decision tree compiled into, for each controller, the list of its leaf boxes over
// (dx, dy, dtheta). Every box is a product of half-open intervals lo < x <= hi: a split sends
// x <= t left (closed upper face) and x > t right (open lower face), so the boxes of one
// controller are disjoint and cover the domain R x R x (-pi, pi] exactly, faces included.
// dtheta lives on (-pi, pi] (lo = -pi, hi = pi at the outside); boxes that are empty (an
// imported tree may have unreachable leaves) are dropped. All bounds are the tree's exact doubles.
#include <array>
#include <vector>

#include "trees/decision_tree.hpp"

namespace dtmr::trees {

struct LeafBox {
  std::array<double, kNumAxes> lo;  // open lower bounds (-inf: unbounded)
  std::array<double, kNumAxes> hi;  // closed upper bounds (+inf: unbounded)
  int leaf = -1;                    // node id in the tree
  int label = -1;

  bool Contains(const double* x) const {
    for (int a = 0; a < kNumAxes; ++a)
      if (!(lo[a] < x[a] && x[a] <= hi[a])) return false;
    return true;
  }
};

class BoxPartition {
 public:
  explicit BoxPartition(const DecisionTree& tree);

  int num_controllers() const { return static_cast<int>(boxes_.size()); }
  const std::vector<LeafBox>& Boxes(int controller) const { return boxes_.at(controller); }
  // Index of the box of `controller` holding x, -1 if none (a linear scan, for tests/tools).
  int Locate(const double* x, int controller) const;

 private:
  std::vector<std::vector<LeafBox>> boxes_;
};

}  // namespace dtmr::trees
