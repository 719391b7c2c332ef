#include "trees/boundary_distance.hpp"

#include <algorithm>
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

BoundaryDistanceQuery::BoundaryDistanceQuery(const DecisionTree& tree, const Metric& metric,
                                             const LabelRegions& regions)
    : tree_(tree), metric_(metric), regions_(regions), partition_(tree, regions) {
  std::string why;
  DTMR_THROW_UNLESS(metric.IsValid(&why), why);
  DTMR_THROW_UNLESS(tree.num_labels() <= kMaxLabels, "too many labels");
  specialised_.resize(tree.num_controllers());
  for (int c = 0; c < tree.num_controllers(); ++c) Specialise(c, false, &specialised_[c]);
  if (regions.support_share) {
    region_specialised_.resize(tree.num_controllers());
    for (int c = 0; c < tree.num_controllers(); ++c) Specialise(c, true, &region_specialised_[c]);
  }
}

void BoundaryDistanceQuery::Specialise(int c, bool by_region, Specialised* out) {
  const auto& nodes = tree_.nodes();
  const auto& boxes = partition_.Boxes(c);
  std::vector<int> box_of_leaf(nodes.size(), -1);
  for (std::size_t b = 0; b < boxes.size(); ++b) box_of_leaf[boxes[b].leaf] = static_cast<int>(b);
  // Whether tree node n has a non-empty region for controller c, and its labels (the leaves'
  // own labels, or the labels whose regions they are in).
  std::vector<std::uint64_t> labels(nodes.size(), 0);
  std::function<std::uint64_t(int)> collect = [&](int n) -> std::uint64_t {
    const TreeNode& t = nodes[n];
    std::uint64_t m = 0;
    if (t.is_leaf()) {
      const int b = box_of_leaf[n];
      m = b < 0 ? 0 : by_region ? boxes[b].region : std::uint64_t{1} << t.label;
    } else if (t.feature == kControllerFeature) {
      m = collect(((t.left_controllers >> c) & 1u) ? t.left : t.right);
    } else {
      m = collect(t.left) | collect(t.right);
    }
    return labels[n] = m;
  };
  collect(0);
  // Preorder, empty subtrees and controller splits removed: the left child of an inner node
  // is the next node.
  Specialised& s = *out;
  std::function<void(int, int)> emit = [&](int n, int depth) {
    const TreeNode& t = nodes[n];
    if (t.is_leaf()) {
      max_depth_ = std::max(max_depth_, depth);
      Node leaf;
      leaf.child = box_of_leaf[n];
      leaf.labels = labels[n];
      s.nodes.push_back(leaf);
      return;
    }
    if (t.feature == kControllerFeature)
      return emit(((t.left_controllers >> c) & 1u) ? t.left : t.right, depth);
    if (labels[t.left] == 0) return emit(t.right, depth);
    if (labels[t.right] == 0) return emit(t.left, depth);
    const int self = static_cast<int>(s.nodes.size());
    Node inner;
    inner.axis = t.feature;
    inner.threshold = t.threshold;
    inner.labels = labels[n];
    s.nodes.push_back(inner);
    emit(t.left, depth + 1);
    s.nodes[self].child = static_cast<int>(s.nodes.size());
    emit(t.right, depth + 1);
  };
  DTMR_THROW_UNLESS(labels[0] != 0, "controller " << c << " has no non-empty leaf");
  emit(0, 0);
}

double BoundaryDistanceQuery::BoxRaw(const double* x, const LeafBox& box) const {
  double t[kNumAxes];
  for (int a = 0; a < kNumAxes; ++a)
    t[a] = internal::AxisTerm(metric_.kind, metric_.weights[a],
                              internal::AxisGap(a, x[a], box.lo[a], box.hi[a]));
  return internal::Combine(metric_.kind, t[0], t[1], t[2]);
}

namespace {

// The per-axis term and its combination for a metric fixed at compile time (the same operations
// as internal::AxisTerm and internal::Combine, so the values are bit for bit the brute force's).
template <MetricKind kKind>
inline double Term(double weight, double gap) {
  const double g = weight * gap;
  return kKind == MetricKind::kL2 ? g * g : g;
}
template <MetricKind kKind>
inline double Combine(const double* t) {
  return kKind == MetricKind::kL2 ? t[0] + t[1] + t[2] : std::max(t[0], std::max(t[1], t[2]));
}

// Labels with a code <= `label` (all labels for 63).
inline std::uint64_t UpTo(int label) {
  return label >= 63 ? ~std::uint64_t{0} : (std::uint64_t{2} << label) - 1;
}

}  // namespace

// One search: the query point, the pending regions (an explicit stack) and what is sought:
//  - kNearestOther (Query): the nearest box of another label (ties: lowest label code, then
//    lowest box index) and the labels within `limit`;
//  - kAllLabels (QueryAllLabels): per label the nearest box (ties: lowest box index);
//  - kWithin (LabelsWithin): the labels with a box whose combined value is <= their own limit.
// The result does not depend on the visiting order (ties are decided by codes and indices, and
// equal bounds are searched), only the amount of pruning does.
template <MetricKind kKind, internal::Sought kSought>
struct BoundaryDistanceQuery::Search {
  static constexpr bool kAllLabels = kSought == internal::Sought::kAllLabels;
  static constexpr bool kWithin = kSought == internal::Sought::kWithin;
  const Node* nodes;
  const double* x;
  const double* w;
  std::uint64_t own_bit = 0;
  // kNearestOther
  double limit = 0, best = std::numeric_limits<double>::infinity();
  int best_label = -1, best_box = -1;
  std::uint64_t within = 0;
  // kAllLabels (the result's arrays)
  double* label_best = nullptr;
  int* label_box = nullptr;
  // kWithin: per-label limits, and the labels still undecided (sought, not yet found within)
  const double* label_limit = nullptr;
  std::uint64_t pending = 0;

  // Whether nothing left can change the result (kWithin: every label decided).
  bool Done() const {
    if constexpr (kWithin) return pending == 0;
    return false;
  }

  // Whether a region with this bound and labels may change the result. Equal bounds count, as
  // an equal distance may still win a tie.
  bool Useful(std::uint64_t labels, double bound) const {
    const std::uint64_t others = labels & ~own_bit;
    if (others == 0) return false;
    if constexpr (kWithin) {
      // A box's value is >= its region's bound: a region whose bound exceeds the limit of every
      // undecided label under it cannot add a label.
      for (std::uint64_t m = labels & pending; m != 0; m &= m - 1)
        if (bound <= label_limit[__builtin_ctzll(m)]) return true;
      return false;
    } else if constexpr (kAllLabels) {
      for (std::uint64_t m = others; m != 0; m &= m - 1)
        if (bound <= label_best[__builtin_ctzll(m)]) return true;
      return false;
    } else {
      if (bound < best) return true;
      if (bound == best && best_label >= 0 && (others & UpTo(best_label))) return true;
      return (others & ~within) != 0 && bound <= limit;
    }
  }

  // At a leaf the region is the leaf's box, so the bound is its distance (BoxRaw's operations,
  // bit for bit).
  // A leaf of the decision regions has one label, of the support regions possibly several.
  void Leaf(const Node& node, double d) {
    const int label = __builtin_ctzll(node.labels), box = node.child;
    if constexpr (kWithin) {
      for (std::uint64_t m = node.labels & pending; m != 0; m &= m - 1) {
        const std::uint64_t bit = m & (~m + 1);
        if (d <= label_limit[__builtin_ctzll(m)]) within |= bit, pending &= ~bit;
      }
    } else if constexpr (kAllLabels) {
      for (std::uint64_t m = node.labels; m != 0; m &= m - 1) {
        const int l = __builtin_ctzll(m);
        if (d < label_best[l] || (d == label_best[l] && box < label_box[l]))
          label_best[l] = d, label_box[l] = box;
      }
    } else {
      if (d <= limit) within |= node.labels;
      if (d < best ||
          (d == best && (label < best_label || (label == best_label && box < best_box)))) {
        best = d, best_label = label, best_box = box;
      }
    }
  }

  // Descends to x's leaf as Predict does (same thresholds, same path; x stays inside the region,
  // so every term on the path is 0), pushing each far sibling with its region's terms; then
  // searches depth-first from the top of the stack (the deepest sibling, usually the nearest),
  // near child first. `stack` holds max_depth + 1 entries. Returns x's box.
  int Run(Entry* stack) {
    int top = 0;
    double lo2 = -std::numbers::pi, hi2 = std::numbers::pi;  // the path's dtheta interval
    int n = 0;
    while (nodes[n].axis >= 0) {
      const Node& node = nodes[n];
      const int a = node.axis;
      const double t = node.threshold, p = x[a];
      const bool left = p <= t;
      Entry& e = stack[top++];
      e.node = left ? node.child : n + 1;
      e.terms[0] = e.terms[1] = e.terms[2] = 0.0;
      // The sibling's interval is [t, hi] or [lo, t]; on a line axis its gap is |p - t|
      // (AxisGap's value bit for bit: t - p is -(p - t) exactly), on dtheta AxisGap's.
      if (a == 2) {
        e.lo2 = left ? t : lo2;
        e.hi2 = left ? hi2 : t;
        e.terms[2] = Term<kKind>(w[2], internal::AxisGap(2, p, e.lo2, e.hi2));
        (left ? hi2 : lo2) = t;
      } else {
        e.lo2 = lo2, e.hi2 = hi2;
        e.terms[a] = Term<kKind>(w[a], std::abs(p - t));
      }
      e.bound = e.terms[a];  // the other terms are 0
      n = left ? n + 1 : node.child;
    }
    own_bit = nodes[n].labels;
    if constexpr (kWithin) {
      // x's own box: value 0 for its labels (QueryAllLabels' distance 0).
      for (std::uint64_t m = own_bit; m != 0; m &= m - 1)
        if (0.0 <= label_limit[__builtin_ctzll(m)]) within |= m & (~m + 1);
      pending &= ~own_bit;
    }
    while (top > 0 && !Done()) {
      Entry e = stack[--top];
      if (!Useful(nodes[e.node].labels, e.bound)) continue;
      for (int m = e.node;;) {
        const Node& node = nodes[m];
        if (node.axis < 0) {
          Leaf(node, e.bound);
          break;
        }
        // An inner node's split lies strictly inside its region (an empty side was removed),
        // so the children's intervals are [lo, t] and [t, hi]. On a line axis the near child
        // keeps the node's gap and the far one's gap is |p - t|: AxisGap's values, bit for bit.
        const int a = node.axis;
        const double t = node.threshold, p = x[a];
        const bool near_left = p <= t;
        const int near = near_left ? m + 1 : node.child;
        Entry& f = stack[top++];
        f = e;
        f.node = near_left ? node.child : m + 1;
        if (a == 2) {
          (near_left ? f.lo2 : f.hi2) = t;
          (near_left ? e.hi2 : e.lo2) = t;
          f.terms[2] = Term<kKind>(w[2], internal::AxisGap(2, p, f.lo2, f.hi2));
          e.terms[2] = Term<kKind>(w[2], internal::AxisGap(2, p, e.lo2, e.hi2));
          e.bound = Combine<kKind>(e.terms);
        } else {
          f.terms[a] = Term<kKind>(w[a], std::abs(p - t));
        }
        f.bound = Combine<kKind>(f.terms);
        if (!Useful(nodes[near].labels, e.bound)) break;
        m = near;
      }
    }
    return nodes[n].child;
  }
};

template <class S>
int BoundaryDistanceQuery::RunSearch(S* search) const {
  // The stack holds at most one entry per level; trees deeper than the inline stack (not of
  // sane depth) take one from the heap.
  constexpr int kInlineDepth = 128;
  Entry inline_stack[kInlineDepth + 1];
  std::vector<Entry> deep;
  if (max_depth_ > kInlineDepth) deep.resize(max_depth_ + 1);
  return search->Run(max_depth_ > kInlineDepth ? deep.data() : inline_stack);
}

void BoundaryDistanceQuery::Query(const double* x, int controller, double radius,
                                  BoundaryResult* out) const {
  DTMR_THROW_UNLESS(controller >= 0 && controller < tree_.num_controllers(),
                    "controller code " << controller);
  if (metric_.kind == MetricKind::kL2)
    QueryNearest<MetricKind::kL2>(x, controller, radius, out);
  else
    QueryNearest<MetricKind::kLinf>(x, controller, radius, out);
}

template <MetricKind kKind>
void BoundaryDistanceQuery::QueryNearest(const double* x, int controller, double radius,
                                         BoundaryResult* out) const {
  const double inf = std::numeric_limits<double>::infinity();
  Search<kKind, internal::Sought::kNearestOther> q;
  q.nodes = specialised_[controller].nodes.data();
  q.x = x;
  q.w = metric_.weights.data();
  const double limit = radius * (1 + 16 * std::numeric_limits<double>::epsilon());
  q.limit = kKind == MetricKind::kL2
                ? limit * limit * (1 + 4 * std::numeric_limits<double>::epsilon())
                : limit;
  const int own = RunSearch(&q);
  const LeafBox& box = partition_.Boxes(controller)[own];
  out->leaf = box.leaf;
  out->label = box.label;
  out->label_distance.clear();
  out->nearest_box.clear();
  out->within_radius = q.within | q.own_bit;
  out->nearest_other_label = q.best_label;
  out->distance = q.best_label < 0 ? inf : internal::Finish(kKind, q.best);
  out->witness = {x[0], x[1], x[2]};
  out->witness_verified = false;
  if (q.best_label >= 0) SetWitness(x, controller, q.best_box, out);
}

void BoundaryDistanceQuery::QueryAllLabels(const double* x, int controller,
                                           BoundaryResult* out) const {
  DTMR_THROW_UNLESS(controller >= 0 && controller < tree_.num_controllers(),
                    "controller code " << controller);
  if (metric_.kind == MetricKind::kL2)
    QueryAll<MetricKind::kL2>(x, controller, out);
  else
    QueryAll<MetricKind::kLinf>(x, controller, out);
}

template <MetricKind kKind>
void BoundaryDistanceQuery::QueryAll(const double* x, int controller, BoundaryResult* out) const {
  const double inf = std::numeric_limits<double>::infinity();
  out->label_distance.assign(tree_.num_labels(), inf);
  out->nearest_box.assign(tree_.num_labels(), -1);
  Search<kKind, internal::Sought::kAllLabels> q;
  q.nodes = RegionTree(controller).nodes.data();
  q.x = x;
  q.w = metric_.weights.data();
  q.label_best = out->label_distance.data();
  q.label_box = out->nearest_box.data();
  const int own = RunSearch(&q);
  const LeafBox& box = partition_.Boxes(controller)[own];
  for (std::uint64_t m = box.region; m != 0; m &= m - 1) {
    out->label_distance[__builtin_ctzll(m)] = 0.0;
    out->nearest_box[__builtin_ctzll(m)] = own;
  }
  FinishWith(x, controller, box.leaf, box.label, out);
}

void BoundaryDistanceQuery::QueryBruteForce(const double* x, int controller,
                                            BoundaryResult* out) const {
  const double inf = std::numeric_limits<double>::infinity();
  out->label_distance.assign(tree_.num_labels(), inf);
  out->nearest_box.assign(tree_.num_labels(), -1);
  const auto& boxes = partition_.Boxes(controller);
  for (std::size_t b = 0; b < boxes.size(); ++b) {
    const double d = BoxRaw(x, boxes[b]);
    for (std::uint64_t m = boxes[b].region; m != 0; m &= m - 1) {
      const int l = __builtin_ctzll(m);
      if (d < out->label_distance[l]) {
        out->label_distance[l] = d;
        out->nearest_box[l] = static_cast<int>(b);
      }
    }
  }
  Finish(x, controller, out);
}

void BoundaryDistanceQuery::Finish(const double* x, int controller, BoundaryResult* out) const {
  const int leaf = tree_.Leaf(x, controller);
  FinishWith(x, controller, leaf, tree_.nodes()[leaf].label, out);
}

void BoundaryDistanceQuery::FinishWith(const double* x, int controller, int leaf, int label,
                                       BoundaryResult* out) const {
  const double inf = std::numeric_limits<double>::infinity();
  out->leaf = leaf;
  out->label = label;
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
  // Inside its box the tree predicts the box's label (the partition is the tree's), and the box
  // belongs to the regions of the labels in box.region (its own label's always); Predict only
  // where the witness left the box (not seen, but checked), which speaks for the decision
  // regions only.
  const std::uint64_t bit = std::uint64_t{1} << out->nearest_other_label;
  out->witness_verified =
      box.Contains(out->witness.data())
          ? (box.region & bit) != 0
          : !regions_.support_share &&
                tree_.Predict(out->witness.data(), controller) == out->nearest_other_label;
}

std::uint64_t BoundaryDistanceQuery::LabelsWithin(const BoundaryResult& result, double r) const {
  const double limit = r * (1 + 16 * std::numeric_limits<double>::epsilon());
  std::uint64_t mask = std::uint64_t{1} << result.label;
  for (int l = 0; l < tree_.num_labels(); ++l)
    if (result.label_distance[l] <= limit) mask |= std::uint64_t{1} << l;
  return mask;
}

void BoundaryDistanceQuery::PrepareRadii(const double* radii, Radii* out) const {
  const double inf = std::numeric_limits<double>::infinity();
  const double max = std::numeric_limits<double>::max();
  out->always = out->sought = 0;
  out->limit.fill(-inf);
  for (int l = 0; l < tree_.num_labels(); ++l) {
    const double r = radii[l];
    const std::uint64_t bit = std::uint64_t{1} << l;
    if (r == inf) {
      out->always |= bit, out->limit[l] = inf;
      continue;
    }
    if (!(r >= 0)) continue;  // negative or NaN: no distance is <= r
    out->sought |= bit;
    if (metric_.kind == MetricKind::kLinf) {
      out->limit[l] = r;  // the distance is the combined value
      continue;
    }
    // The largest v with sqrt(v) <= r: sqrt is correctly rounded, hence monotone, so
    // sqrt(d) <= r exactly when d <= v. r * r is within an ulp or two of it (subnormal squares
    // a few more steps); the steps make it exact.
    double v = std::min(r * r, max);
    while (v > 0 && std::sqrt(v) > r) v = std::nextafter(v, 0.0);
    while (v < max && std::sqrt(std::nextafter(v, inf)) <= r) v = std::nextafter(v, inf);
    out->limit[l] = v;
  }
}

std::uint64_t BoundaryDistanceQuery::LabelsWithin(const double* x, int controller,
                                                  const Radii& radii) const {
  DTMR_THROW_UNLESS(controller >= 0 && controller < tree_.num_controllers(),
                    "controller code " << controller);
  return metric_.kind == MetricKind::kL2 ? Within<MetricKind::kL2>(x, controller, radii)
                                         : Within<MetricKind::kLinf>(x, controller, radii);
}

std::uint64_t BoundaryDistanceQuery::LabelsWithin(const double* x, int controller,
                                                  const double* radii) const {
  Radii prepared;
  PrepareRadii(radii, &prepared);
  return LabelsWithin(x, controller, prepared);
}

template <MetricKind kKind>
std::uint64_t BoundaryDistanceQuery::Within(const double* x, int controller,
                                            const Radii& radii) const {
  Search<kKind, internal::Sought::kWithin> q;
  q.nodes = RegionTree(controller).nodes.data();
  q.x = x;
  q.w = metric_.weights.data();
  q.label_limit = radii.limit.data();
  // A label without a box for this controller is out (distance +inf, radius finite): not
  // pending, so that the search can stop once the others are decided.
  q.pending = radii.sought & RegionTree(controller).nodes[0].labels;
  RunSearch(&q);
  return q.within | radii.always;
}

}  // namespace dtmr::trees
