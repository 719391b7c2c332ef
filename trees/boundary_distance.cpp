#include "trees/boundary_distance.hpp"

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <sstream>

#include "common/throw.hpp"

namespace dtmr::trees {

std::string Metric::Validate() const {
  std::ostringstream why;
  for (int a = 0; a < kNumAxes; ++a)
    if (!(std::isfinite(weights[a]) && weights[a] > 0)) {
      why << "weight of " << FeatureName(a) << " must be positive and finite, got " << weights[a];
      break;
    }
  return why.str();
}

BoundaryDistanceQuery::BoundaryDistanceQuery(const DecisionTree& tree, const Metric& metric)
    : tree_(tree), metric_(metric), partition_(tree) {
  const std::string why = metric.Validate();
  DTMR_THROW_UNLESS(why.empty(), why);
  DTMR_THROW_UNLESS(tree.num_labels() <= kMaxLabels, "too many labels");
  const auto& nodes = tree.nodes();
  specialised_.resize(tree.num_controllers());
  for (int c = 0; c < tree.num_controllers(); ++c) {
    const auto& boxes = partition_.Boxes(c);
    std::vector<int> box_of_leaf(nodes.size(), -1);
    for (std::size_t b = 0; b < boxes.size(); ++b) box_of_leaf[boxes[b].leaf] = static_cast<int>(b);
    Specialised& s = specialised_[c];
    // Returns the index of the specialised node for tree node n, -1 if its region is empty.
    std::function<int(int)> build = [&](int n) -> int {
      const TreeNode& t = nodes[n];
      if (t.is_leaf()) {
        if (box_of_leaf[n] < 0) return -1;
        Node leaf;
        leaf.box = box_of_leaf[n];
        leaf.labels = std::uint64_t{1} << t.label;
        s.nodes.push_back(leaf);
        return static_cast<int>(s.nodes.size()) - 1;
      }
      if (t.feature == kControllerFeature)
        return build(((t.left_controllers >> c) & 1u) ? t.left : t.right);
      const int l = build(t.left);
      const int r = build(t.right);
      if (l < 0) return r;
      if (r < 0) return l;
      Node inner;
      inner.axis = t.feature;
      inner.threshold = t.threshold;
      inner.left = l;
      inner.right = r;
      inner.labels = s.nodes[l].labels | s.nodes[r].labels;
      s.nodes.push_back(inner);
      return static_cast<int>(s.nodes.size()) - 1;
    };
    s.root = build(0);
    DTMR_THROW_UNLESS(s.root >= 0, "controller " << c << " has no non-empty leaf");
  }
}

double BoundaryDistanceQuery::BoxRaw(const double* x, const LeafBox& box) const {
  double t[kNumAxes];
  for (int a = 0; a < kNumAxes; ++a)
    t[a] = internal::AxisTerm(metric_.kind, metric_.weights[a],
                              internal::AxisGap(a, x[a], box.lo[a], box.hi[a]));
  return internal::Combine(metric_.kind, t[0], t[1], t[2]);
}

void BoundaryDistanceQuery::Visit(const Specialised& s, const std::vector<LeafBox>& boxes, int n,
                                  const double* x, std::array<double, kNumAxes> lo,
                                  std::array<double, kNumAxes> hi,
                                  std::array<double, kNumAxes> terms, BoundaryResult* out) const {
  const Node& node = s.nodes[n];
  double* best = out->label_distance.data();
  if (node.axis < 0) {
    const LeafBox& box = boxes[node.box];
    const double d = BoxRaw(x, box);
    if (d < best[box.label]) {
      best[box.label] = d;
      out->nearest_box[box.label] = node.box;
    }
    return;
  }
  const double bound = internal::Combine(metric_.kind, terms[0], terms[1], terms[2]);
  bool useful = false;
  for (std::uint64_t m = node.labels; m != 0; m &= m - 1)
    if (bound < best[__builtin_ctzll(m)]) {
      useful = true;
      break;
    }
  if (!useful) return;
  const int a = node.axis;
  const double t = node.threshold;
  std::array<double, kNumAxes> left_hi = hi, right_lo = lo;
  left_hi[a] = std::min(hi[a], t);
  right_lo[a] = std::max(lo[a], t);
  std::array<double, kNumAxes> left_terms = terms, right_terms = terms;
  left_terms[a] = internal::AxisTerm(metric_.kind, metric_.weights[a],
                                     internal::AxisGap(a, x[a], lo[a], left_hi[a]));
  right_terms[a] = internal::AxisTerm(metric_.kind, metric_.weights[a],
                                      internal::AxisGap(a, x[a], right_lo[a], hi[a]));
  if (x[a] <= t) {
    Visit(s, boxes, node.left, x, lo, left_hi, left_terms, out);
    Visit(s, boxes, node.right, x, right_lo, hi, right_terms, out);
  } else {
    Visit(s, boxes, node.right, x, right_lo, hi, right_terms, out);
    Visit(s, boxes, node.left, x, lo, left_hi, left_terms, out);
  }
}

void BoundaryDistanceQuery::Query(const double* x, int controller, BoundaryResult* out) const {
  DTMR_THROW_UNLESS(controller >= 0 && controller < tree_.num_controllers(),
                    "controller code " << controller);
  const double inf = std::numeric_limits<double>::infinity();
  out->label_distance.assign(tree_.num_labels(), inf);
  out->nearest_box.assign(tree_.num_labels(), -1);
  const Specialised& s = specialised_[controller];
  const std::array<double, kNumAxes> lo{-inf, -inf, -std::numbers::pi};
  const std::array<double, kNumAxes> hi{inf, inf, std::numbers::pi};
  Visit(s, partition_.Boxes(controller), s.root, x, lo, hi, {0.0, 0.0, 0.0}, out);
  Finish(x, controller, out);
}

void BoundaryDistanceQuery::QueryBruteForce(const double* x, int controller,
                                            BoundaryResult* out) const {
  const double inf = std::numeric_limits<double>::infinity();
  out->label_distance.assign(tree_.num_labels(), inf);
  out->nearest_box.assign(tree_.num_labels(), -1);
  const auto& boxes = partition_.Boxes(controller);
  for (std::size_t b = 0; b < boxes.size(); ++b) {
    const double d = BoxRaw(x, boxes[b]);
    if (d < out->label_distance[boxes[b].label]) {
      out->label_distance[boxes[b].label] = d;
      out->nearest_box[boxes[b].label] = static_cast<int>(b);
    }
  }
  Finish(x, controller, out);
}

void BoundaryDistanceQuery::Finish(const double* x, int controller, BoundaryResult* out) const {
  const double inf = std::numeric_limits<double>::infinity();
  out->leaf = tree_.Leaf(x, controller);
  out->label = tree_.nodes()[out->leaf].label;
  out->distance = inf;
  out->nearest_other_label = -1;
  out->witness_verified = false;
  for (int l = 0; l < tree_.num_labels(); ++l) {
    double& d = out->label_distance[l];
    d = internal::Finish(metric_.kind, d);
    if (l != out->label && d < out->distance) {
      out->distance = d;
      out->nearest_other_label = l;
    }
  }
  out->witness = {x[0], x[1], x[2]};
  if (out->nearest_other_label < 0) return;
  const LeafBox& box = partition_.Boxes(controller)[out->nearest_box[out->nearest_other_label]];
  for (int a = 0; a < kNumAxes; ++a) {
    const double p = x[a];
    double w;
    if (box.lo[a] < p && p <= box.hi[a]) {
      w = p;
    } else {
      bool to_lo;
      if (a != 2)
        to_lo = p <= box.lo[a];
      else
        to_lo = internal::AngleGap(p, box.lo[a]) <= internal::AngleGap(p, box.hi[a]);
      // The lower face is open: step one ulp inside (the interval is non-empty, lo < hi).
      w = to_lo ? std::nextafter(box.lo[a], inf) : box.hi[a];
    }
    out->witness[a] = w;
  }
  out->witness_verified =
      tree_.Predict(out->witness.data(), controller) == out->nearest_other_label;
}

std::uint64_t BoundaryDistanceQuery::LabelsWithin(const BoundaryResult& result, double r) const {
  const double limit = r * (1 + 16 * std::numeric_limits<double>::epsilon());
  std::uint64_t mask = std::uint64_t{1} << result.label;
  for (int l = 0; l < tree_.num_labels(); ++l)
    if (result.label_distance[l] <= limit) mask |= std::uint64_t{1} << l;
  return mask;
}

}  // namespace dtmr::trees
