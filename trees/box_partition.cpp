#include "trees/box_partition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "common/throw.hpp"

namespace dtmr::trees {

bool LabelRegions::IsValid(std::string* why) const {
  if (!support_share || (*support_share > 0 && *support_share <= 1)) return true;
  if (why) {
    std::ostringstream os;
    os << "support_share must be in (0, 1], got " << *support_share;
    *why = os.str();
  }
  return false;
}

std::uint64_t LabelRegions::OfLeaf(const DecisionTree& tree, int leaf) const {
  const std::uint64_t own = std::uint64_t{1} << tree.nodes()[leaf].label;
  if (!support_share) return own;
  const std::int64_t* counts = tree.ClassCounts(leaf);
  std::int64_t total = 0;
  for (int l = 0; l < tree.num_labels(); ++l) total += counts[l];
  std::uint64_t mask = own;
  // count >= share * total, in doubles: the counts are exact below 2^53, the product is
  // rounded once (a leaf on the edge of the share may go either way; the share is a design
  // choice, not a safety quantity, and the calibration covers whatever regions result).
  for (int l = 0; l < tree.num_labels(); ++l) {
    if (counts[l] > 0 && static_cast<double>(counts[l]) >= *support_share * total)
      mask |= std::uint64_t{1} << l;
  }
  return mask;
}

BoxPartition::BoxPartition(const DecisionTree& tree, const LabelRegions& regions) {
  std::string why;
  DTMR_THROW_UNLESS(regions.IsValid(&why), why);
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
          it.box.region = regions.OfLeaf(tree, it.node);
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
