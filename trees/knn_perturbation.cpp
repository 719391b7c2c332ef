#include "trees/knn_perturbation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include <nanoflann.hpp>

#include "common/throw.hpp"

namespace dtmr::trees {

std::string KnnOptions::Validate() const {
  if (neighbors < 1) return "neighbors (N_s) must be >= 1, got " + std::to_string(neighbors);
  return metric.Validate();
}

std::array<double, kNumAxes> InverseStdWeights(const SampleSet& s) {
  std::array<double, kNumAxes> w{1.0, 1.0, 1.0};
  const double n = static_cast<double>(s.size());
  if (s.size() == 0) return w;
  for (int a = 0; a < kNumAxes; ++a) {
    double mean = 0, var = 0;
    for (const auto& x : s.x) mean += x[a];
    mean /= n;
    for (const auto& x : s.x) var += (x[a] - mean) * (x[a] - mean);
    const double sd = std::sqrt(var / n);
    if (sd > 0 && std::isfinite(1 / sd)) w[a] = 1 / sd;
  }
  return w;
}

namespace {

// Points in weighted coordinates (w0 dx, w1 dy, w2 dtheta), as nanoflann's dataset adaptor.
struct Cloud {
  std::vector<std::array<double, kNumAxes>> p;
  std::size_t kdtree_get_point_count() const { return p.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return p[i][d]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>,
                                                   Cloud, 3, std::uint32_t>;

double LinfScaled(const double* a, const std::array<double, kNumAxes>& b) {
  return std::max(std::abs(a[0] - b[0]), std::max(std::abs(a[1] - b[1]), std::abs(a[2] - b[2])));
}

// nanoflann result set that visits every point with squared L2 distance < search_sq and hands it
// to a callback; allocation-free.
template <class F>
struct CallbackResultSet {
  double search_sq;
  F f;
  void init() {}
  std::size_t size() const { return 0; }
  bool full() const { return true; }
  bool addPoint(double dist_sq, std::uint32_t index) {
    f(dist_sq, index);
    return true;
  }
  double worstDist() const { return search_sq; }
};
template <class F>
CallbackResultSet<F> MakeCallback(double search_sq, F f) {
  return {search_sq, std::move(f)};
}

}  // namespace

struct KnnPerturbation::Group {
  Cloud cloud;
  std::vector<int> sample;  // point -> training sample index
  std::vector<int> label;   // point -> label code
  std::unique_ptr<KdTree> index;
  // Per label code: the group's points of that label (with their images) and their index.
  std::vector<Cloud> label_cloud;
  std::vector<std::unique_ptr<KdTree>> label_index;
  // Points come in pairs (2i: the sample, 2i + 1: its image); counts a sample once, at the image
  // nearer to q on the dtheta axis (ties: the sample itself).
  bool IsNearerImage(std::uint32_t p, const double* q) const {
    const std::uint32_t twin = p ^ 1u;
    const double dp = std::abs(q[2] - cloud.p[p][2]), dt = std::abs(q[2] - cloud.p[twin][2]);
    return dp < dt || (dp == dt && (p & 1u) == 0);
  }
};

KnnPerturbation::~KnnPerturbation() = default;
KnnPerturbation::KnnPerturbation(KnnPerturbation&&) noexcept = default;
KnnPerturbation& KnnPerturbation::operator=(KnnPerturbation&&) noexcept = default;

bool KnnPerturbation::HasController(int c) const {
  return c >= 0 && c < static_cast<int>(groups_.size()) && groups_[c] != nullptr;
}

KnnPerturbation::KnnPerturbation(const SampleSet& train, const KnnOptions& options)
    : options_(options) {
  const std::string why = options.Validate();
  DTMR_THROW_UNLESS(why.empty(), why);
  DTMR_THROW_UNLESS(train.labelled() && train.size() > 0, "kNN needs labelled samples");
  num_labels_ = static_cast<int>(train.label_names.size());
  DTMR_THROW_UNLESS(num_labels_ <= kMaxLabels, "too many labels: " << num_labels_);
  const auto& w = options.metric.weights;
  const double period = w[2] * 2 * std::numbers::pi;
  groups_.resize(train.controller_names.size());
  for (std::size_t i = 0; i < train.size(); ++i) {
    auto& g = groups_[train.controller[i]];
    if (!g) g = std::make_unique<Group>();
    const auto& x = train.x[i];
    const std::array<double, kNumAxes> p{w[0] * x[0], w[1] * x[1], w[2] * x[2]};
    // The image on the other side of the wrap: Euclidean distance to the nearer image is circular.
    std::array<double, kNumAxes> image = p;
    image[2] += x[2] > 0 ? -period : period;
    for (const auto& q : {p, image}) {
      g->cloud.p.push_back(q);
      g->sample.push_back(static_cast<int>(i));
      g->label.push_back(train.label[i]);
    }
  }
  for (auto& g : groups_) {
    if (!g) continue;
    g->index = std::make_unique<KdTree>(3, g->cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    g->index->buildIndex();
    g->label_cloud.resize(num_labels_);
    g->label_index.resize(num_labels_);
    for (std::size_t p = 0; p < g->cloud.p.size(); ++p) {
      g->label_cloud[g->label[p]].p.push_back(g->cloud.p[p]);
    }
    for (int l = 0; l < num_labels_; ++l) {
      if (g->label_cloud[l].p.empty()) continue;
      g->label_index[l] = std::make_unique<KdTree>(3, g->label_cloud[l],
                                                   nanoflann::KDTreeSingleIndexAdaptorParams(10));
      g->label_index[l]->buildIndex();
    }
  }

  // delta_i: distance to the N_s-th nearest distinct sample (itself first, at 0).
  const bool linf = options.metric.kind == MetricKind::kLinf;
  deltas_raw_.assign(train.size(), 0.0);
  std::vector<std::uint32_t> idx;
  std::vector<double> dsq;
  std::vector<int> seen_stamp(train.size(), -1);
  std::vector<double> cand;
  for (std::size_t i = 0; i < train.size(); ++i) {
    const Group& g = *groups_[train.controller[i]];
    const std::size_t group_samples = g.cloud.p.size() / 2;
    const std::size_t ns = std::min<std::size_t>(options.neighbors, group_samples);
    const auto& x = train.x[i];
    const double q[3] = {w[0] * x[0], w[1] * x[1], w[2] * x[2]};
    std::size_t k = ns;
    std::size_t found = 0;
    double kth = 0, linf_bound = 0;
    for (;;) {
      k = std::min(k, g.cloud.p.size());
      idx.resize(k);
      dsq.resize(k);
      nanoflann::KNNResultSet<double, std::uint32_t> rs(k);
      rs.init(idx.data(), dsq.data());
      g.index->findNeighbors(rs, q, nanoflann::SearchParams());
      found = 0;
      linf_bound = 0;
      const int stamp = static_cast<int>(i);
      for (std::size_t j = 0; j < rs.size() && found < ns; ++j) {
        const int s = g.sample[idx[j]];
        if (seen_stamp[s] == stamp) continue;
        seen_stamp[s] = stamp;
        ++found;
        kth = dsq[j];
        linf_bound = std::max(linf_bound, LinfScaled(q, g.cloud.p[idx[j]]));
      }
      for (std::size_t j = 0; j < rs.size(); ++j) seen_stamp[g.sample[idx[j]]] = -1;
      if (found >= ns || k >= g.cloud.p.size()) break;
      k *= 2;
    }
    if (!linf) {
      deltas_raw_[i] = kth;  // squared, as nanoflann computes it
      continue;
    }
    // L-infinity: ns samples lie within linf_bound, so the ns-th L-infinity distance does too,
    // and every sample within L-infinity linf_bound is within L2 sqrt(3) linf_bound.
    cand.clear();
    const double search = std::nextafter(3 * linf_bound * linf_bound * (1 + 1e-12),
                                         std::numeric_limits<double>::infinity());
    std::vector<std::pair<int, double>> best;  // (sample, min linf)
    auto cb = MakeCallback(search, [&](double, std::uint32_t p) {
      best.emplace_back(g.sample[p], LinfScaled(q, g.cloud.p[p]));
    });
    g.index->findNeighbors(cb, q, nanoflann::SearchParams());
    std::sort(best.begin(), best.end());
    for (std::size_t j = 0; j < best.size(); ++j)
      if (j == 0 || best[j].first != best[j - 1].first) cand.push_back(best[j].second);
    DTMR_THROW_UNLESS(cand.size() >= ns, "internal: L-infinity candidates " << cand.size());
    std::nth_element(cand.begin(), cand.begin() + (ns - 1), cand.end());
    deltas_raw_[i] = cand[ns - 1];
  }
  deltas_ = deltas_raw_;
  if (!linf)
    for (double& d : deltas_) d = std::sqrt(d);
}

void KnnPerturbation::Query(const double* x, int controller, KnnResult* out) const {
  DTMR_THROW_UNLESS(HasController(controller), "no training samples for controller " << controller);
  const Group& g = *groups_[controller];
  const auto& w = options_.metric.weights;
  const double q[3] = {w[0] * x[0], w[1] * x[1], w[2] * x[2]};
  const double inf = std::numeric_limits<double>::infinity();
  const bool linf = options_.metric.kind == MetricKind::kLinf;
  std::uint32_t nn = 0;
  double nn_sq = 0;
  nanoflann::KNNResultSet<double, std::uint32_t> rs(1);
  rs.init(&nn, &nn_sq);
  g.index->findNeighbors(rs, q, nanoflann::SearchParams());
  int nearest = g.sample[nn];
  double nearest_raw = nn_sq;
  // Ties for the nearest sample (common on gridded data) take the largest delta: the rule is
  // then a function of the data, not of the kd-tree's visiting order, and errs towards larger
  // plausible sets.
  const auto consider = [&](double d, std::uint32_t p) {
    const int sample = g.sample[p];
    if (d < nearest_raw || (d == nearest_raw && deltas_raw_[sample] > deltas_raw_[nearest])) {
      nearest_raw = d;
      nearest = sample;
    }
  };
  if (!linf) {
    auto cb = MakeCallback(std::nextafter(nn_sq, inf), [&](double d, std::uint32_t p) {
      if (d <= nn_sq) consider(d, p);
    });
    g.index->findNeighbors(cb, q, nanoflann::SearchParams());
  } else {
    // The L-infinity nearest is within L2 sqrt(3) m of the query, m = L-infinity of the L2 nearest.
    const double m = LinfScaled(q, g.cloud.p[nn]);
    nearest_raw = m;
    auto cb =
        MakeCallback(std::nextafter(3 * m * m * (1 + 1e-12), inf),
                     [&](double, std::uint32_t p) { consider(LinfScaled(q, g.cloud.p[p]), p); });
    g.index->findNeighbors(cb, q, nanoflann::SearchParams());
  }
  const double delta_raw = deltas_raw_[nearest];
  const double radius_raw = std::max(delta_raw, nearest_raw);
  out->nearest_sample = nearest;
  out->plausible = 0;
  out->samples_within = 0;
  if (!linf) {
    // Inclusive: nanoflann keeps dist_sq < search, so pass the next double above radius^2.
    auto cb = MakeCallback(std::nextafter(radius_raw, inf), [&](double d, std::uint32_t p) {
      if (d <= radius_raw) {
        out->plausible |= std::uint64_t{1} << g.label[p];
        out->samples_within += g.IsNearerImage(p, q);
      }
    });
    g.index->findNeighbors(cb, q, nanoflann::SearchParams());
    out->nearest_distance = std::sqrt(nearest_raw);
    out->delta = std::sqrt(delta_raw);
    out->radius = std::sqrt(radius_raw);
  } else {
    auto cb = MakeCallback(std::nextafter(3 * radius_raw * radius_raw * (1 + 1e-12), inf),
                           [&](double, std::uint32_t p) {
                             if (LinfScaled(q, g.cloud.p[p]) <= radius_raw) {
                               out->plausible |= std::uint64_t{1} << g.label[p];
                               out->samples_within += g.IsNearerImage(p, q);
                             }
                           });
    g.index->findNeighbors(cb, q, nanoflann::SearchParams());
    out->nearest_distance = nearest_raw;
    out->delta = delta_raw;
    out->radius = radius_raw;
  }
}

void KnnPerturbation::LabelDistances(const double* x, int controller, double* distances) const {
  DTMR_THROW_UNLESS(HasController(controller), "no training samples for controller " << controller);
  const Group& g = *groups_[controller];
  const auto& w = options_.metric.weights;
  const double q[3] = {w[0] * x[0], w[1] * x[1], w[2] * x[2]};
  const double inf = std::numeric_limits<double>::infinity();
  const bool linf = options_.metric.kind == MetricKind::kLinf;
  for (int l = 0; l < num_labels_; ++l) {
    distances[l] = inf;
    if (!g.label_index[l]) continue;
    const Cloud& cloud = g.label_cloud[l];
    std::uint32_t nn = 0;
    double nn_sq = 0;
    nanoflann::KNNResultSet<double, std::uint32_t> rs(1);
    rs.init(&nn, &nn_sq);
    g.label_index[l]->findNeighbors(rs, q, nanoflann::SearchParams());
    if (!linf) {
      // The nearer image of each sample is a point too, so this is the circular distance.
      distances[l] = std::sqrt(nn_sq);
      continue;
    }
    // The L-infinity nearest lies within L2 sqrt(3) m of q, m = L-infinity of the L2 nearest.
    const double m = LinfScaled(q, cloud.p[nn]);
    double best = m;
    auto cb = MakeCallback(
        std::nextafter(3 * m * m * (1 + 1e-12), inf),
        [&](double, std::uint32_t p) { best = std::min(best, LinfScaled(q, cloud.p[p])); });
    g.label_index[l]->findNeighbors(cb, q, nanoflann::SearchParams());
    distances[l] = best;
  }
}

}  // namespace dtmr::trees
