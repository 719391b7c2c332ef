// The kNN perturbation scheme against a brute-force evaluation of the paper's definition.
#include "trees/knn_perturbation.hpp"

#include <gtest/gtest.h>
#include <rapidcheck.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace dtmr::trees {
namespace {

constexpr double kPi = std::numbers::pi;

// The definition, evaluated by scanning all samples, in the same weighted coordinates the index
// uses (w * x, circular dtheta as the nearer of the two images), so ties are decided alike.
struct BruteForce {
  const SampleSet& s;
  Metric m;
  double Raw(const double* a, const std::array<double, 3>& b) const {
    const auto& w = m.weights;
    double best = std::numeric_limits<double>::infinity();
    const double pb2 = w[2] * b[2];
    const double period = w[2] * 2 * kPi;
    for (double img : {pb2, pb2 + (b[2] > 0 ? -period : period)}) {
      const double d0 = w[0] * a[0] - w[0] * b[0], d1 = w[1] * a[1] - w[1] * b[1],
                   d2 = w[2] * a[2] - img;
      const double d = m.kind == MetricKind::kL2
                           ? d0 * d0 + d1 * d1 + d2 * d2
                           : std::max(std::abs(d0), std::max(std::abs(d1), std::abs(d2)));
      best = std::min(best, d);
    }
    return best;
  }
  double Delta(std::size_t i, int ns) const {
    std::vector<double> d;
    for (std::size_t j = 0; j < s.size(); ++j)
      if (s.controller[j] == s.controller[i]) d.push_back(Raw(s.x[i].data(), s.x[j]));
    std::sort(d.begin(), d.end());
    return d[std::min<std::size_t>(ns, d.size()) - 1];
  }
  KnnResult Query(const double* x, int c, int ns) const {
    KnnResult r;
    double nn = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < s.size(); ++j)
      if (s.controller[j] == c && Raw(x, s.x[j]) < nn) nn = Raw(x, s.x[j]);
    double delta = 0;  // ties for the nearest sample: the largest delta
    for (std::size_t j = 0; j < s.size(); ++j)
      if (s.controller[j] == c && Raw(x, s.x[j]) == nn) delta = std::max(delta, Delta(j, ns));
    const double radius = std::max(nn, delta);
    for (std::size_t j = 0; j < s.size(); ++j)
      if (s.controller[j] == c && Raw(x, s.x[j]) <= radius) {
        r.plausible |= std::uint64_t{1} << s.label[j];
        ++r.samples_within;
      }
    r.radius = radius;
    return r;
  }
};

SampleSet RandomSamples(int n, int controllers, int labels, bool grid) {
  SampleSet s;
  for (int c = 0; c < controllers; ++c) s.controller_names.emplace_back("c") += std::to_string(c);
  for (int l = 0; l < labels; ++l) s.label_names.emplace_back("f") += std::to_string(l);
  for (int i = 0; i < n; ++i) {
    std::array<double, 3> x;
    for (int a = 0; a < 3; ++a) {
      const double u =
          grid ? *rc::gen::inRange(-4, 5) / 4.0 : *rc::gen::inRange(-100000, 100001) / 1e5;
      x[a] = a == 2 ? (u <= -1 ? kPi : u * kPi) : u * 2;
    }
    s.Add(x, *rc::gen::inRange(0, controllers), *rc::gen::inRange(0, labels));
  }
  return s;
}

RC_GTEST_PROP(KnnPerturbationProperty, MatchesTheDefinition, ()) {
  // Grid data produce many exact ties (inclusive radii matter); random data the general case.
  const bool grid = *rc::gen::arbitrary<bool>();
  const SampleSet s = RandomSamples(*rc::gen::inRange(1, 120), *rc::gen::inRange(1, 3),
                                    *rc::gen::inRange(1, 5), grid);
  KnnOptions o;
  o.neighbors = *rc::gen::inRange(1, 12);
  o.metric.kind = *rc::gen::element(MetricKind::kL2, MetricKind::kLinf);
  for (int a = 0; a < 3; ++a) o.metric.weights[a] = *rc::gen::element(0.5, 1.0, 2.0, 4.0);
  const KnnPerturbation knn(s, o);
  const BruteForce brute{s, o.metric};
  const bool l2 = o.metric.kind == MetricKind::kL2;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double d = brute.Delta(i, o.neighbors);
    RC_ASSERT(knn.deltas()[i] == (l2 ? std::sqrt(d) : d));
  }
  KnnResult r;
  for (int q = 0; q < 30; ++q) {
    const int c = s.controller[*rc::gen::inRange<std::size_t>(0, s.size())];
    std::array<double, 3> x;
    if (*rc::gen::arbitrary<bool>()) {
      x = s.x[*rc::gen::inRange<std::size_t>(0, s.size())];  // exactly on a sample
    } else {
      for (int a = 0; a < 3; ++a)
        x[a] = *rc::gen::inRange(-1000, 1001) / 1000.0 * (a == 2 ? kPi : 2.5);
      if (!(x[2] > -kPi)) x[2] = kPi;
    }
    knn.Query(x.data(), c, &r);
    const KnnResult b = brute.Query(x.data(), c, o.neighbors);
    RC_ASSERT(r.plausible != 0u);
    RC_ASSERT(r.plausible == b.plausible);
    RC_ASSERT(r.samples_within == b.samples_within);
  }
}

RC_GTEST_PROP(KnnPerturbationProperty, LabelDistancesMatchABruteForceScan, ()) {
  const SampleSet s = RandomSamples(*rc::gen::inRange(1, 120), *rc::gen::inRange(1, 3),
                                    *rc::gen::inRange(1, 5), *rc::gen::arbitrary<bool>());
  KnnOptions o;
  o.metric.kind = *rc::gen::element(MetricKind::kL2, MetricKind::kLinf);
  for (int a = 0; a < 3; ++a) o.metric.weights[a] = *rc::gen::element(0.5, 1.0, 2.0, 4.0);
  const KnnPerturbation knn(s, o);
  const BruteForce brute{s, o.metric};
  const bool l2 = o.metric.kind == MetricKind::kL2;
  std::vector<double> got(knn.num_labels());
  for (int q = 0; q < 30; ++q) {
    const int c = s.controller[*rc::gen::inRange<std::size_t>(0, s.size())];
    std::array<double, 3> x;
    for (int a = 0; a < 3; ++a)
      x[a] = *rc::gen::inRange(-1000, 1001) / 1000.0 * (a == 2 ? kPi : 2.5);
    if (!(x[2] > -kPi)) x[2] = kPi;
    knn.LabelDistances(x.data(), c, got.data());
    for (int l = 0; l < knn.num_labels(); ++l) {
      double want = std::numeric_limits<double>::infinity();
      for (std::size_t j = 0; j < s.size(); ++j)
        if (s.controller[j] == c && s.label[j] == l)
          want = std::min(want, brute.Raw(x.data(), s.x[j]));
      if (l2 && std::isfinite(want)) want = std::sqrt(want);
      RC_ASSERT(got[l] == want);
    }
  }
}

TEST(KnnPerturbationTest, DeltaCountsTheSampleItselfAndWrapsTheAngle) {
  SampleSet s;
  s.controller_names = {"a"};
  s.label_names = {"x", "y"};
  s.Add({0, 0, 3.1}, 0, 0);
  s.Add({0, 0, -3.1}, 0, 1);  // 2 pi - 6.2 = 0.0832 away across the wrap
  s.Add({0, 0, 0.0}, 0, 1);
  KnnOptions o;
  o.neighbors = 2;
  const KnnPerturbation knn(s, o);
  EXPECT_NEAR(knn.deltas()[0], 2 * kPi - 6.2, 1e-12);
  EXPECT_NEAR(knn.deltas()[2], 3.1, 1e-12);
  KnnResult r;
  const double q[3] = {0, 0, kPi};
  knn.Query(q, 0, &r);
  EXPECT_EQ(r.plausible, 0b11u);  // both samples near the wrap are within delta*
  EXPECT_EQ(r.samples_within, 2);
}

TEST(KnnPerturbationTest, InclusiveRadiusAndNoEmptySet) {
  SampleSet s;
  s.controller_names = {"a", "b"};
  s.label_names = {"x", "y"};
  s.Add({0, 0, 0}, 0, 0);
  s.Add({1, 0, 0}, 0, 1);  // exactly at delta = 1 from sample 0 (N_s = 2)
  s.Add({5, 5, 0}, 1, 1);
  KnnOptions o;
  o.neighbors = 2;
  const KnnPerturbation knn(s, o);
  EXPECT_EQ(knn.deltas()[0], 1.0);
  KnnResult r;
  const double at0[3] = {0, 0, 0};
  knn.Query(at0, 0, &r);
  EXPECT_EQ(r.plausible, 0b11u);  // the sample at exactly delta* counts
  const double far[3] = {100, 0, 0};
  knn.Query(far, 1, &r);  // controller b: one sample, far away
  EXPECT_EQ(r.plausible, 0b10u);
  EXPECT_EQ(r.delta, 0.0);
  EXPECT_GT(r.radius, 90.0);
  EXPECT_FALSE(knn.HasController(2));
  o.neighbors = 0;
  EXPECT_THROW(KnnPerturbation(s, o), std::invalid_argument);
}

}  // namespace
}  // namespace dtmr::trees
