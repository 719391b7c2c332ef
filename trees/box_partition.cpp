#include "trees/box_partition.hpp"

#include <algorithm>
#include <limits>
#include <numbers>

namespace dtmr::trees {

BoxPartition::BoxPartition(const DecisionTree& tree) {
  const double inf = std::numeric_limits<double>::infinity();
  const auto& nodes = tree.nodes();
  boxes_.resize(tree.num_controllers());
  for (int c = 0; c < tree.num_controllers(); ++c) {
    struct Item {
      int node;
      LeafBox box;
    };
    LeafBox root;
    root.lo = {-inf, -inf, -std::numbers::pi};
    root.hi = {inf, inf, std::numbers::pi};
    std::vector<Item> stack{{0, root}};
    while (!stack.empty()) {
      Item it = stack.back();
      stack.pop_back();
      const TreeNode& node = nodes[it.node];
      if (node.is_leaf()) {
        bool empty = false;
        for (int a = 0; a < kNumAxes; ++a) empty |= !(it.box.lo[a] < it.box.hi[a]);
        if (!empty) {
          it.box.leaf = it.node;
          it.box.label = node.label;
          boxes_[c].push_back(it.box);
        }
        continue;
      }
      if (node.feature == kControllerFeature) {
        stack.push_back({((node.left_controllers >> c) & 1u) ? node.left : node.right, it.box});
        continue;
      }
      Item right = it;
      right.node = node.right;
      right.box.lo[node.feature] = std::max(right.box.lo[node.feature], node.threshold);
      Item left = it;
      left.node = node.left;
      left.box.hi[node.feature] = std::min(left.box.hi[node.feature], node.threshold);
      stack.push_back(right);
      stack.push_back(left);
    }
  }
}

int BoxPartition::Locate(const double* x, int controller) const {
  const auto& boxes = boxes_.at(controller);
  for (std::size_t i = 0; i < boxes.size(); ++i)
    if (boxes[i].Contains(x)) return static_cast<int>(i);
  return -1;
}

}  // namespace dtmr::trees
