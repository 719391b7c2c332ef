#include "trees/boundary_distance.hpp"

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <sstream>

#include "common/throw.hpp"

namespace dtmr::trees {

bool Metric::IsValid(std::string* why) const {
  for (int a = 0; a < kNumAxes; ++a)
    if (!(std::isfinite(weights[a]) && weights[a] > 0)) {
      std::ostringstream reason;
      reason << "weight of " << FeatureName(a) << " must be positive and finite, got "
             << weights[a];
      if (why) *why = reason.str();
      return false;
    }
  return true;
}

BoundaryDistanceQuery::BoundaryDistanceQuery(const DecisionTree& tree, const Metric& metric)
    : tree_(tree), metric_(metric), partition_(tree) {
  std::string why;
  DTMR_THROW_UNLESS(metric.IsValid(&why), why);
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

struct BoundaryDistanceQuery::Search {
  const double* x;
  std::uint64_t own_bit;
  double limit;  // raw (squared for L2) conservative radius
  double best = std::numeric_limits<double>::infinity();  // raw, nearest other label
  int best_label = -1;
  int best_box = -1;
  std::uint64_t within;
  bool Useful(std::uint64_t labels, double bound) const;
};

// Whether a region with this bound may improve the search: a nearer other label (or an equally
// near one with a lower code), or a label not yet known to be within the radius.
inline bool BoundaryDistanceQuery::Search::Useful(std::uint64_t labels, double bound) const {
  const std::uint64_t others = labels & ~own_bit;
  if (others == 0) return false;
  if (bound < best) return true;
  if (bound == best && best_label >= 0 && (others & ((std::uint64_t{1} << best_label) - 1)))
    return true;
  return (others & ~within) != 0 && bound <= limit;
}

// Depth-first, near child first; lo/hi/terms describe node n's region and are restored on return.
// The caller has checked that node n is useful. At a leaf the region is the leaf's box, so the
// bound is its distance (the same operations as BoxRaw, bit for bit).
void BoundaryDistanceQuery::VisitNearest(const Specialised& s, int n, double* lo, double* hi,
                                         double* terms, Search* q) const {
  const Node& node = s.nodes[n];
  const MetricKind kind = metric_.kind;
  if (node.axis < 0) {
    const double d = internal::Combine(kind, terms[0], terms[1], terms[2]);
    const int label = __builtin_ctzll(node.labels);
    if (d <= q->limit) q->within |= node.labels;
    if (d < q->best || (d == q->best && label < q->best_label)) {
      q->best = d;
      q->best_label = label;
      q->best_box = node.box;
    }
    return;
  }
  const int a = node.axis;
  const double t = node.threshold, p = q->x[a];
  const double old_lo = lo[a], old_hi = hi[a], old_term = terms[a], w = metric_.weights[a];
  const bool near_left = p <= t;
  for (int side = 0; side < 2; ++side) {
    const bool left = (side == 0) == near_left;
    if (left)
      hi[a] = std::min(old_hi, t), lo[a] = old_lo;
    else
      lo[a] = std::max(old_lo, t), hi[a] = old_hi;
    terms[a] = internal::AxisTerm(kind, w, internal::AxisGap(a, p, lo[a], hi[a]));
    const int child = left ? node.left : node.right;
    if (q->Useful(s.nodes[child].labels, internal::Combine(kind, terms[0], terms[1], terms[2])))
      VisitNearest(s, child, lo, hi, terms, q);
  }
  lo[a] = old_lo;
  hi[a] = old_hi;
  terms[a] = old_term;
}

void BoundaryDistanceQuery::Query(const double* x, int controller, double radius,
                                  BoundaryResult* out) const {
  DTMR_THROW_UNLESS(controller >= 0 && controller < tree_.num_controllers(),
                    "controller code " << controller);
  const double inf = std::numeric_limits<double>::infinity();
  const Specialised& s = specialised_[controller];
  // Descend to x's leaf as Predict does (same thresholds, same path as Leaf(); x stays inside the
  // region, so every term on the path is 0), setting aside each far sibling with its region and
  // bound; then search the siblings from the deepest (usually nearest) up, pruning with the
  // bounds found so far.
  struct Pending {
    int node;
    double bound;
    double lo[kNumAxes], hi[kNumAxes], terms[kNumAxes];
  };
  constexpr int kMaxPending = 256;
  Pending pending[kMaxPending];
  int top = 0;
  double lo[kNumAxes] = {-inf, -inf, -std::numbers::pi};
  double hi[kNumAxes] = {inf, inf, std::numbers::pi};
  int n = s.root;
  while (s.nodes[n].axis >= 0) {
    const Node& node = s.nodes[n];
    const int a = node.axis;
    const double t = node.threshold;
    const bool left = x[a] <= t;
    if (top < kMaxPending) {
      Pending& f = pending[top++];
      for (int i = 0; i < kNumAxes; ++i) f.lo[i] = lo[i], f.hi[i] = hi[i], f.terms[i] = 0.0;
      if (left)
        f.node = node.right, f.lo[a] = std::max(lo[a], t);
      else
        f.node = node.left, f.hi[a] = std::min(hi[a], t);
      f.terms[a] = internal::AxisTerm(metric_.kind, metric_.weights[a],
                                      internal::AxisGap(a, x[a], f.lo[a], f.hi[a]));
      f.bound = f.terms[a];  // the other terms are 0 (for L2 and L-infinity alike)
    }
    if (left)
      hi[a] = std::min(hi[a], t), n = node.left;
    else
      lo[a] = std::max(lo[a], t), n = node.right;
  }
  const LeafBox& own = partition_.Boxes(controller)[s.nodes[n].box];
  out->leaf = own.leaf;
  out->label = own.label;
  out->label_distance.clear();
  out->nearest_box.clear();
  Search q;
  q.x = x;
  q.own_bit = std::uint64_t{1} << own.label;
  const double limit = radius * (1 + 16 * std::numeric_limits<double>::epsilon());
  q.limit = metric_.kind == MetricKind::kL2
                ? limit * limit * (1 + 4 * std::numeric_limits<double>::epsilon())
                : limit;
  q.within = q.own_bit;
  if (top == kMaxPending) {
    // Deeper than the fixed stack (not for trees of sane depth): plain search from the root.
    double rlo[kNumAxes] = {-inf, -inf, -std::numbers::pi};
    double rhi[kNumAxes] = {inf, inf, std::numbers::pi};
    double terms[kNumAxes] = {0.0, 0.0, 0.0};
    if (q.Useful(s.nodes[s.root].labels, 0.0)) VisitNearest(s, s.root, rlo, rhi, terms, &q);
  } else {
    // n is x's own leaf: its label is the predicted one, nothing to record.
    while (top > 0) {
      Pending& f = pending[--top];
      if (q.Useful(s.nodes[f.node].labels, f.bound))
        VisitNearest(s, f.node, f.lo, f.hi, f.terms, &q);
    }
  }
  out->within_radius = q.within;
  out->nearest_other_label = q.best_label;
  out->distance = q.best_label < 0 ? inf : internal::Finish(metric_.kind, q.best);
  out->witness = {x[0], x[1], x[2]};
  out->witness_verified = false;
  if (q.best_label >= 0) SetWitness(x, controller, q.best_box, out);
}

void BoundaryDistanceQuery::QueryAllLabels(const double* x, int controller,
                                           BoundaryResult* out) const {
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
  out->within_radius = 0;
  if (out->nearest_other_label >= 0)
    SetWitness(x, controller, out->nearest_box[out->nearest_other_label], out);
}

void BoundaryDistanceQuery::SetWitness(const double* x, int controller, int box_index,
                                       BoundaryResult* out) const {
  const LeafBox& box = partition_.Boxes(controller)[box_index];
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
      w = to_lo ? internal::NextUp(box.lo[a]) : box.hi[a];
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
