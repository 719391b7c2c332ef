// Box partition and exact boundary distance: unit tests and RapidCheck properties.
#include "trees/boundary_distance.hpp"

#include <gtest/gtest.h>
#include <rapidcheck.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <numbers>
#include <random>

namespace dtmr::trees {
namespace {

constexpr double kPi = std::numbers::pi;

// Coordinates on a grid so that fitted thresholds (midpoints) are grid points too, and queries
// can land exactly on them.
double GridValue(int i, int axis) {
  return axis == 2 ? i * kPi / 8 : i * 0.25;
}

struct RandomCase {
  DecisionTree tree;
  std::vector<std::array<double, 3>> queries;
  std::vector<int> query_controllers;
};

RandomCase GenerateCase() {
  const int num_controllers = *rc::gen::inRange(1, 4);
  const int num_labels = *rc::gen::inRange(2, 5);
  const int n = *rc::gen::inRange(5, 160);
  SampleSet s;
  // (std::string += avoids a GCC 12 -Wrestrict false positive on "c" + std::to_string.)
  for (int c = 0; c < num_controllers; ++c)
    s.controller_names.emplace_back("c") += std::to_string(c);
  for (int l = 0; l < num_labels; ++l) s.label_names.emplace_back("f") += std::to_string(l);
  for (int i = 0; i < n; ++i) {
    const int ix = *rc::gen::inRange(-8, 9), iy = *rc::gen::inRange(-8, 9);
    const int it = *rc::gen::inRange(-7, 9);  // (-pi, pi]
    s.Add({GridValue(ix, 0), GridValue(iy, 1), GridValue(it, 2)},
          *rc::gen::inRange(0, num_controllers), *rc::gen::inRange(0, num_labels));
  }
  // Every controller needs a sample so that fitted trees mention it (not required, but varied).
  TreeOptions o;
  o.criterion = *rc::gen::element(Criterion::kGini, Criterion::kEntropy);
  o.max_depth = *rc::gen::element(-1, 2, 4, 8);
  o.min_samples_leaf = *rc::gen::inRange(1, 4);
  RandomCase rcase{DecisionTree::Fit(s, o), {}, {}};
  for (int q = 0; q < 40; ++q) {
    std::array<double, 3> x;
    for (int a = 0; a < 3; ++a) {
      // Half-grid points hit thresholds exactly; others are arbitrary doubles.
      const bool on_grid = *rc::gen::arbitrary<bool>();
      if (on_grid) {
        x[a] = a == 2 ? *rc::gen::inRange(-15, 17) * kPi / 16 : *rc::gen::inRange(-20, 21) * 0.125;
      } else {
        const double u = *rc::gen::inRange(-1000000, 1000001) / 1e6;
        x[a] = a == 2 ? u * kPi : u * 3;
      }
      if (a == 2 && !(x[a] > -kPi)) x[a] = kPi;
    }
    rcase.queries.push_back(x);
    rcase.query_controllers.push_back(*rc::gen::inRange(0, num_controllers));
  }
  return rcase;
}

Metric RandomMetric() {
  Metric m;
  m.kind = *rc::gen::element(MetricKind::kL2, MetricKind::kLinf);
  for (int a = 0; a < 3; ++a) m.weights[a] = *rc::gen::element(0.5, 1.0, 2.0, 3.7, 10.0);
  return m;
}

// A radius for label y at x of kind k (mod 9), from y's exact distance d: d itself (a tie), one
// ulp either side, 0, +inf, -0, a negative one, NaN, and a grid value (ties with faces).
double RadiusOfKind(int k, double d) {
  const double inf = std::numeric_limits<double>::infinity();
  switch (k % 9) {
    case 0:
      return d;
    case 1:
      return std::nextafter(d, 0.0);
    case 2:
      return std::nextafter(d, inf);
    case 3:
      return 0.0;
    case 4:
      return inf;
    case 5:
      return -0.0;
    case 6:
      return -1.0;
    case 7:
      return std::numeric_limits<double>::quiet_NaN();
    default:
      return 0.125 * (k % 17);
  }
}

// {y : distance[y] <= radii[y]}, the set LabelsWithin must return bit for bit.
std::uint64_t MaskOf(const std::vector<double>& distance, const double* radii) {
  std::uint64_t m = 0;
  for (std::size_t y = 0; y < distance.size(); ++y)
    if (distance[y] <= radii[y]) m |= std::uint64_t{1} << y;
  return m;
}

// LabelsWithin (both forms) against QueryAllLabels and the brute force at x, with these radii.
std::uint64_t ExpectLabelsWithinExact(const BoundaryDistanceQuery& q, const double* x, int c,
                                      const double* radii) {
  BoundaryResult all, brute;
  q.QueryAllLabels(x, c, &all);
  q.QueryBruteForce(x, c, &brute);
  BoundaryDistanceQuery::Radii prepared;
  q.PrepareRadii(radii, &prepared);
  const std::uint64_t within = q.LabelsWithin(x, c, prepared);
  EXPECT_EQ(within, MaskOf(all.label_distance, radii));
  EXPECT_EQ(within, MaskOf(brute.label_distance, radii));
  EXPECT_EQ(q.LabelsWithin(x, c, radii), within);
  return within;
}

// Every kind of radius on every label, shifted per label so that kinds mix within one query.
void ExpectLabelsWithinExactForAllKinds(const BoundaryDistanceQuery& q, const double* x, int c) {
  BoundaryResult brute;
  q.QueryBruteForce(x, c, &brute);
  std::vector<double> radii(brute.label_distance.size());
  for (int k = 0; k < 18; ++k) {
    for (std::size_t y = 0; y < radii.size(); ++y)
      radii[y] = RadiusOfKind(k + static_cast<int>(y) * 5, brute.label_distance[y]);
    ExpectLabelsWithinExact(q, x, c, radii.data());
  }
}

RC_GTEST_PROP(BoxPartitionProperty, EqualsTheTreeEverywhereIncludingThresholds, ()) {
  const RandomCase r = GenerateCase();
  const BoxPartition p(r.tree);
  for (std::size_t q = 0; q < r.queries.size(); ++q) {
    const double* x = r.queries[q].data();
    const int c = r.query_controllers[q];
    int containing = 0;
    for (const LeafBox& b : p.Boxes(c)) containing += b.Contains(x);
    RC_ASSERT(containing == 1);  // disjoint and covering
    const int i = p.Locate(x, c);
    RC_ASSERT(p.Boxes(c)[i].leaf == r.tree.Leaf(x, c));
    RC_ASSERT(p.Boxes(c)[i].label == r.tree.Predict(x, c));
  }
}

RC_GTEST_PROP(BoundaryDistanceProperty, PrunedSearchEqualsBruteForceAndWitnessFlips, ()) {
  const RandomCase r = GenerateCase();
  const BoundaryDistanceQuery query(r.tree, RandomMetric());
  BoundaryResult fast, brute;
  for (std::size_t q = 0; q < r.queries.size(); ++q) {
    const double* x = r.queries[q].data();
    const int c = r.query_controllers[q];
    query.QueryAllLabels(x, c, &fast);
    query.QueryBruteForce(x, c, &brute);
    RC_ASSERT(fast.label == r.tree.Predict(x, c));
    RC_ASSERT(fast.label_distance[fast.label] == 0.0);
    for (int l = 0; l < r.tree.num_labels(); ++l)
      RC_ASSERT(std::bit_cast<std::uint64_t>(fast.label_distance[l]) ==
                std::bit_cast<std::uint64_t>(brute.label_distance[l]));
    RC_ASSERT(fast.nearest_other_label == brute.nearest_other_label);
    RC_ASSERT(fast.witness == brute.witness);
    if (fast.nearest_other_label >= 0) {
      RC_ASSERT(fast.witness_verified);
      RC_ASSERT(r.tree.Predict(fast.witness.data(), c) != fast.label);
      RC_ASSERT(fast.witness[2] > -kPi && fast.witness[2] <= kPi);
      // The witness is (up to one ulp inside an open face) at the reported distance.
      const double dw = PointDistance(query.metric(), x, fast.witness.data());
      RC_ASSERT(std::abs(dw - fast.distance) <= 1e-12 * (1 + fast.distance));
    }
  }
}

RC_GTEST_PROP(BoundaryDistanceProperty, NoOtherLabelCloserThanTheDistance, ()) {
  // Independent of the formula: random points closer than `distance` keep the label.
  const RandomCase r = GenerateCase();
  const Metric m = RandomMetric();
  const BoundaryDistanceQuery query(r.tree, m);
  BoundaryResult res;
  for (std::size_t q = 0; q < r.queries.size(); ++q) {
    const double* x = r.queries[q].data();
    const int c = r.query_controllers[q];
    query.QueryAllLabels(x, c, &res);
    for (int k = 0; k < 10; ++k) {
      std::array<double, 3> y;
      for (int a = 0; a < 3; ++a) {
        y[a] = x[a] + *rc::gen::inRange(-1000, 1001) / 500.0;
        if (a == 2) y[a] = WrapAngle(y[a]);
      }
      const int l = r.tree.Predict(y.data(), c);
      const double d = PointDistance(m, x, y.data());
      RC_ASSERT(res.label_distance[l] <= d * (1 + 1e-12) + 1e-15);
    }
  }
}

RC_GTEST_PROP(BoundaryDistanceProperty, FastQueryEqualsBruteForce, ()) {
  const RandomCase r = GenerateCase();
  const BoundaryDistanceQuery query(r.tree, RandomMetric());
  BoundaryResult fast, brute;
  for (std::size_t q = 0; q < r.queries.size(); ++q) {
    const double* x = r.queries[q].data();
    const int c = r.query_controllers[q];
    // Radii on the grid's scale (ties with face distances happen) and arbitrary ones.
    const double radius = *rc::gen::element(0.0, 0.125, 0.25, 0.5, 1.0, 2.0, 0.3337, 1.7);
    query.Query(x, c, radius, &fast);
    query.QueryBruteForce(x, c, &brute);
    RC_ASSERT(fast.label == brute.label);
    RC_ASSERT(std::bit_cast<std::uint64_t>(fast.distance) ==
              std::bit_cast<std::uint64_t>(brute.distance));
    RC_ASSERT(fast.nearest_other_label == brute.nearest_other_label);  // ties: lowest code
    RC_ASSERT(fast.witness == brute.witness);  // ties between boxes: the lowest index
    if (fast.nearest_other_label >= 0) RC_ASSERT(fast.witness_verified);
    const std::uint64_t inner = query.LabelsWithin(brute, radius);
    const std::uint64_t outer = query.LabelsWithin(brute, radius * (1 + 1e-12));
    RC_ASSERT((inner & ~fast.within_radius) == 0u);
    RC_ASSERT((fast.within_radius & ~outer) == 0u);
  }
}

RC_GTEST_PROP(BoundaryDistanceProperty, LabelsWithinEqualsAllLabelsAndBruteForce, ()) {
  const RandomCase r = GenerateCase();
  const BoundaryDistanceQuery query(r.tree, RandomMetric());
  BoundaryResult all, brute;
  std::vector<double> radii(r.tree.num_labels());
  BoundaryDistanceQuery::Radii prepared;
  for (std::size_t q = 0; q < r.queries.size(); ++q) {
    const double* x = r.queries[q].data();
    const int c = r.query_controllers[q];
    query.QueryAllLabels(x, c, &all);
    query.QueryBruteForce(x, c, &brute);
    for (std::size_t y = 0; y < radii.size(); ++y)
      radii[y] = RadiusOfKind(*rc::gen::inRange(0, 40), brute.label_distance[y]);
    query.PrepareRadii(radii.data(), &prepared);
    const std::uint64_t within = query.LabelsWithin(x, c, prepared);
    RC_ASSERT(within == MaskOf(all.label_distance, radii.data()));
    RC_ASSERT(within == MaskOf(brute.label_distance, radii.data()));
    RC_ASSERT(query.LabelsWithin(x, c, radii.data()) == within);
  }
}

DecisionTree ScaleAxis(const DecisionTree& t, int axis, double s) {
  std::vector<TreeNode> nodes = t.nodes();
  for (auto& n : nodes)
    if (n.feature == axis) n.threshold *= s;
  std::vector<std::int64_t> counts(t.ClassCounts(0),
                                   t.ClassCounts(0) + t.nodes().size() * t.num_labels());
  return DecisionTree::FromParts(nodes, counts, t.label_names(), t.controller_names(),
                                 t.metric_weights(), "scaled");
}

RC_GTEST_PROP(BoundaryDistanceProperty, InvariantUnderRescalingAFeatureWithItsWeight, ()) {
  const RandomCase r = GenerateCase();
  Metric m = RandomMetric();
  const int axis = *rc::gen::inRange(0, 2);  // dx or dy (dtheta's period fixes its scale)
  const double s = std::ldexp(1.0, *rc::gen::inRange(-6, 7));  // powers of two: exact
  const DecisionTree scaled = ScaleAxis(r.tree, axis, s);
  Metric ms = m;
  ms.weights[axis] /= s;
  const BoundaryDistanceQuery q1(r.tree, m), q2(scaled, ms);
  BoundaryResult a, b;
  for (std::size_t q = 0; q < r.queries.size(); ++q) {
    std::array<double, 3> x = r.queries[q], xs = x;
    xs[axis] *= s;
    q1.QueryAllLabels(x.data(), r.query_controllers[q], &a);
    q2.QueryAllLabels(xs.data(), r.query_controllers[q], &b);
    RC_ASSERT(a.label == b.label);
    RC_ASSERT(a.label_distance == b.label_distance);
  }
}

RC_GTEST_PROP(BoundaryDistanceProperty, InvariantUnderRelabellingControllers, ()) {
  const RandomCase r = GenerateCase();
  const int nc = r.tree.num_controllers();
  std::vector<int> perm(nc);
  for (int i = 0; i < nc; ++i) perm[i] = i;
  std::reverse(perm.begin(), perm.end());
  if (nc > 2) std::swap(perm[0], perm[1]);
  std::vector<std::string> names(nc);
  for (int c = 0; c < nc; ++c) names[perm[c]] = r.tree.controller_names()[c];
  std::vector<TreeNode> nodes = r.tree.nodes();
  for (auto& n : nodes) {
    if (n.feature != kControllerFeature) continue;
    std::uint64_t mask = 0;
    for (int c = 0; c < nc; ++c)
      if ((n.left_controllers >> c) & 1u) mask |= std::uint64_t{1} << perm[c];
    n.left_controllers = mask;
  }
  std::vector<std::int64_t> counts(r.tree.ClassCounts(0),
                                   r.tree.ClassCounts(0) + nodes.size() * r.tree.num_labels());
  const DecisionTree relabelled = DecisionTree::FromParts(
      nodes, counts, r.tree.label_names(), names, r.tree.metric_weights(), "relabelled");
  const Metric m = RandomMetric();
  const BoundaryDistanceQuery q1(r.tree, m), q2(relabelled, m);
  BoundaryResult a, b;
  for (std::size_t q = 0; q < r.queries.size(); ++q) {
    const int c = r.query_controllers[q];
    q1.QueryAllLabels(r.queries[q].data(), c, &a);
    q2.QueryAllLabels(r.queries[q].data(), perm[c], &b);
    RC_ASSERT(a.label == b.label);
    RC_ASSERT(a.label_distance == b.label_distance);
    RC_ASSERT(a.witness == b.witness);
  }
}

// The randomized differential test of the search against the brute-force scan over all boxes,
// on trees of 30 to ~2000 leaves (noisy clusters of 4 labels, 3 controllers), with queries on
// thresholds, on box corners, outside the data and arbitrary ones: per-label distances, the
// nearest other label, its distance and witness (ties between boxes of a label go to the lowest
// box index in both), and the labels within radii (against the brute force's distances with the
// same conservative rule).
TEST(BoundaryDistanceTest, SearchEqualsBruteForceOnRandomTrees) {
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  int compared = 0;
  for (int trial = 0; trial < 12; ++trial) {
    SampleSet s;
    s.controller_names = {"a", "b", "c"};
    s.label_names = {"f0", "f1", "f2", "f3"};
    const int n = 400 << (trial % 4);  // 400 .. 3200 samples
    const double noise = 0.1 + 0.1 * (trial % 3);
    for (int i = 0; i < n; ++i) {
      const int c = static_cast<int>(rng() % 3), y = static_cast<int>(rng() % 4);
      std::array<double, 3> x{0.3 * (y % 2) * (c + 1) + noise * gauss(rng),
                              0.3 * (y / 2) - 0.1 * c + noise * gauss(rng), noise * 3 * gauss(rng)};
      if (trial % 2) {  // grid-snapped: ties between faces and queries on thresholds
        x[0] = std::round(x[0] * 8) / 8, x[1] = std::round(x[1] * 8) / 8;
      }
      x[2] = WrapAngle(x[2]);
      s.Add(x, c, y);
    }
    TreeOptions o;
    o.min_samples_leaf = 1 + trial % 3;
    const DecisionTree tree = DecisionTree::Fit(s, o);
    Metric m;
    m.kind = trial % 3 == 2 ? MetricKind::kLinf : MetricKind::kL2;
    m.weights = {1.0 + trial % 2, 2.0, 0.5 + 0.25 * (trial % 3)};
    const BoundaryDistanceQuery q(tree, m);
    BoundaryResult fast, all, brute;
    for (int k = 0; k < 400; ++k) {
      const int c = static_cast<int>(rng() % 3);
      std::array<double, 3> x{uni(rng), uni(rng), 3.14 * uni(rng)};
      const auto& boxes = q.partition().Boxes(c);
      const LeafBox& b = boxes[rng() % boxes.size()];
      if (k % 4 == 1) {  // a corner of a box (finite coordinates only)
        for (int a = 0; a < 3; ++a) {
          const double v = (rng() % 2) ? b.hi[a] : internal::NextUp(b.lo[a]);
          if (std::isfinite(v)) x[a] = v;
        }
      } else if (k % 4 == 2) {
        x[0] *= 20, x[1] *= 20;  // far outside the data
      } else if (k % 4 == 3) {
        x[0] = std::round(x[0] * 16) / 16, x[1] = std::round(x[1] * 16) / 16;  // on thresholds
      }
      if (!(x[2] > -kPi)) x[2] = kPi;
      const double radius = (k % 5) * 0.05 * (1 + trial % 2);
      q.QueryBruteForce(x.data(), c, &brute);
      q.QueryAllLabels(x.data(), c, &all);
      q.Query(x.data(), c, radius, &fast);
      ASSERT_EQ(all.label, brute.label);
      ASSERT_EQ(fast.label, brute.label);
      ASSERT_EQ(all.leaf, brute.leaf);
      for (int l = 0; l < tree.num_labels(); ++l) {
        ASSERT_EQ(std::bit_cast<std::uint64_t>(all.label_distance[l]),
                  std::bit_cast<std::uint64_t>(brute.label_distance[l]))
            << "trial " << trial << " query " << k << " label " << l;
      }
      for (const BoundaryResult* r : {&all, &fast}) {
        ASSERT_EQ(r->nearest_other_label, brute.nearest_other_label) << trial << " " << k;
        ASSERT_EQ(std::bit_cast<std::uint64_t>(r->distance),
                  std::bit_cast<std::uint64_t>(brute.distance));
        ASSERT_EQ(r->witness, brute.witness) << trial << " " << k;
        ASSERT_EQ(r->witness_verified, brute.witness_verified);
      }
      const std::uint64_t inner = q.LabelsWithin(brute, radius);
      const std::uint64_t outer = q.LabelsWithin(brute, radius * (1 + 1e-12));
      ASSERT_EQ(inner & ~fast.within_radius, 0u) << trial << " " << k;
      ASSERT_EQ(fast.within_radius & ~outer, 0u) << trial << " " << k;
      ExpectLabelsWithinExactForAllKinds(q, x.data(), c);
      ++compared;
    }
  }
  EXPECT_EQ(compared, 12 * 400);
}

// Everything the search returns against the brute force at x: per-label distances (bit for
// bit), the nearest other label, its distance and witness, and the labels within `radius`.
void ExpectSearchEqualsBruteForce(const BoundaryDistanceQuery& q, const double* x, int c,
                                  double radius) {
  BoundaryResult fast, all, brute;
  q.QueryBruteForce(x, c, &brute);
  q.QueryAllLabels(x, c, &all);
  q.Query(x, c, radius, &fast);
  ASSERT_EQ(all.label, brute.label);
  ASSERT_EQ(fast.label, brute.label);
  ASSERT_EQ(all.leaf, brute.leaf);
  ASSERT_EQ(all.nearest_box, brute.nearest_box);
  for (std::size_t l = 0; l < brute.label_distance.size(); ++l)
    ASSERT_EQ(std::bit_cast<std::uint64_t>(all.label_distance[l]),
              std::bit_cast<std::uint64_t>(brute.label_distance[l]))
        << "label " << l;
  for (const BoundaryResult* r : {&all, &fast}) {
    ASSERT_EQ(r->nearest_other_label, brute.nearest_other_label);
    ASSERT_EQ(std::bit_cast<std::uint64_t>(r->distance),
              std::bit_cast<std::uint64_t>(brute.distance));
    ASSERT_EQ(r->witness, brute.witness);
    ASSERT_EQ(r->witness_verified, brute.witness_verified);
  }
  const std::uint64_t inner = q.LabelsWithin(brute, radius);
  const std::uint64_t outer = q.LabelsWithin(brute, radius * (1 + 1e-12));
  ASSERT_EQ(inner & ~fast.within_radius, 0u);
  ASSERT_EQ(fast.within_radius & ~outer, 0u);
  ExpectLabelsWithinExactForAllKinds(q, x, c);
}

std::vector<std::array<double, 3>> EdgeQueries(std::uint64_t seed, double span) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::vector<std::array<double, 3>> xs{{0, 0, kPi}, {0, 0, std::nextafter(-kPi, 0.0)}};
  for (int k = 0; k < 300; ++k) {
    std::array<double, 3> x{span * uni(rng), span * uni(rng), kPi * uni(rng)};
    if (k % 3 == 1) x[0] = std::round(x[0] * 10) / 10, x[2] = std::round(x[2] * 25) / 25;
    x[2] = std::min(x[2], kPi);  // in (-pi, pi]
    if (!(x[2] > -kPi)) x[2] = kPi;
    xs.push_back(x);
  }
  return xs;
}

std::vector<Metric> EdgeMetrics() {
  Metric l2, linf;
  l2.weights = {1.0, 2.0, 0.5};
  linf.kind = MetricKind::kLinf;
  linf.weights = {0.5, 1.0, 3.0};
  return {l2, linf};
}

// The support regions: on fitted trees with mixed leaves (min_samples_leaf > 1, noisy labels),
// the search's per-label distances equal the brute force over the regions, bit for bit; a label
// is at distance 0 exactly where its region holds x; LabelsWithin is exact for every kind of
// radius; and Query, which is about the decision, is that of the decision-region query.
TEST(BoundaryDistanceTest, SupportRegionsSearchEqualsBruteForce) {
  std::mt19937_64 rng(77);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  int mixed_leaves = 0, zero_other = 0;
  for (int trial = 0; trial < 6; ++trial) {
    SampleSet s;
    s.controller_names = {"a", "b"};
    s.label_names = {"f0", "f1", "f2", "f3"};
    for (int i = 0; i < 1200; ++i) {
      const int c = static_cast<int>(rng() % 2), y = static_cast<int>(rng() % 4);
      // f3 overlaps f0 (a label the tree cannot separate), the others are apart.
      const int centre = y == 3 ? 0 : y;
      s.Add({0.4 * (centre % 2) + 0.2 * gauss(rng), 0.4 * (centre / 2) + 0.2 * gauss(rng),
             WrapAngle(0.3 * gauss(rng))},
            c, y);
    }
    TreeOptions o;
    o.min_samples_leaf = 5 + 5 * (trial % 3);
    o.max_depth = 6;
    const DecisionTree tree = DecisionTree::Fit(s, o);
    Metric m;
    m.kind = trial % 2 ? MetricKind::kLinf : MetricKind::kL2;
    m.weights = {1.0, 2.0, 0.5};
    LabelRegions regions;
    regions.support_share = trial < 3 ? 0.05 : 0.3;
    const BoundaryDistanceQuery q(tree, m, regions), decision(tree, m);
    for (int c = 0; c < 2; ++c) {
      for (const LeafBox& b : q.partition().Boxes(c)) {
        EXPECT_NE(b.region & (std::uint64_t{1} << b.label), 0u);  // its own label always
        mixed_leaves += std::popcount(b.region) > 1;
      }
    }
    BoundaryResult all, brute, fast, fast_decision;
    for (int k = 0; k < 300; ++k) {
      const int c = static_cast<int>(rng() % 2);
      std::array<double, 3> x{uni(rng), uni(rng), 3.14 * uni(rng)};
      if (k % 3 == 1) x[0] *= 5, x[1] *= 5;
      q.QueryBruteForce(x.data(), c, &brute);
      q.QueryAllLabels(x.data(), c, &all);
      const LeafBox& own = q.partition().Boxes(c)[q.partition().Locate(x.data(), c)];
      for (int l = 0; l < tree.num_labels(); ++l) {
        ASSERT_EQ(std::bit_cast<std::uint64_t>(all.label_distance[l]),
                  std::bit_cast<std::uint64_t>(brute.label_distance[l]))
            << "trial " << trial << " query " << k << " label " << l;
        // 0 exactly inside the label's region (a random x is on no face)
        ASSERT_EQ(all.label_distance[l] == 0.0, ((own.region >> l) & 1u) != 0) << l;
      }
      ASSERT_EQ(all.nearest_other_label, brute.nearest_other_label);
      ASSERT_EQ(all.witness, brute.witness);
      ASSERT_TRUE(all.nearest_other_label < 0 || all.witness_verified);
      zero_other += all.nearest_other_label >= 0 && all.distance == 0.0;
      ExpectLabelsWithinExactForAllKinds(q, x.data(), c);
      q.Query(x.data(), c, 0.1, &fast);
      decision.Query(x.data(), c, 0.1, &fast_decision);
      ASSERT_EQ(fast.nearest_other_label, fast_decision.nearest_other_label);
      ASSERT_EQ(fast.within_radius, fast_decision.within_radius);
      ASSERT_EQ(fast.witness, fast_decision.witness);
      ASSERT_EQ(fast.witness_verified, fast_decision.witness_verified);
    }
  }
  EXPECT_GT(mixed_leaves, 0);  // the trees have leaves in several regions
  EXPECT_GT(zero_other, 0);    // and queries inside another label's support
}

TEST(BoundaryDistanceTest, SupportShareIsValidatedAndOneLeafRegionIsItsSupport) {
  LabelRegions bad;
  bad.support_share = 0.0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("support_share"), std::string::npos);
  bad.support_share = 1.5;
  EXPECT_FALSE(bad.IsValid(nullptr));
  // One leaf with counts 70 / 25 / 5 of labels f0, f1, f2: share 0.05 takes all three, 0.25 two,
  // 0.3 only the leaf's label.
  std::vector<TreeNode> nodes(1);
  nodes[0].label = 0;
  const DecisionTree t =
      DecisionTree::FromParts(nodes, {70, 25, 5}, {"f0", "f1", "f2"}, {"a"}, {1, 1, 1}, "one-leaf");
  LabelRegions r;
  EXPECT_EQ(r.OfLeaf(t, 0), 0b001u);
  r.support_share = 0.05;
  EXPECT_EQ(r.OfLeaf(t, 0), 0b111u);
  r.support_share = 0.25;
  EXPECT_EQ(r.OfLeaf(t, 0), 0b011u);
  r.support_share = 0.3;
  EXPECT_EQ(r.OfLeaf(t, 0), 0b001u);
  EXPECT_THROW(BoundaryDistanceQuery(t, Metric{}, bad), std::exception);
}

TEST(BoundaryDistanceTest, OneLeafTree) {
  // No split: the one box is the whole domain; no other label anywhere (also a declared label
  // without a box).
  for (int num_labels : {1, 2}) {
    std::vector<TreeNode> nodes(1);
    nodes[0].label = 0;
    std::vector<std::int64_t> counts(num_labels, 0);
    counts[0] = 3;
    std::vector<std::string> labels{"f0", "f1"};
    labels.resize(num_labels);
    const DecisionTree t =
        DecisionTree::FromParts(nodes, counts, labels, {"a"}, {1, 1, 1}, "one-leaf");
    for (const Metric& m : EdgeMetrics()) {
      const BoundaryDistanceQuery q(t, m);
      for (const auto& x : EdgeQueries(5, 3.0))
        for (double radius : {0.0, 0.5}) ExpectSearchEqualsBruteForce(q, x.data(), 0, radius);
      BoundaryResult r;
      q.Query(EdgeQueries(5, 3.0)[3].data(), 0, 0.5, &r);
      EXPECT_EQ(r.label, 0);
      EXPECT_EQ(r.nearest_other_label, -1);
      EXPECT_EQ(r.distance, std::numeric_limits<double>::infinity());
      EXPECT_EQ(r.within_radius, 1u);
    }
  }
}

TEST(BoundaryDistanceTest, SingleLabelOverManyLeaves) {
  // Splits whose leaves all carry one label (label 1 is declared but has no box): the search
  // has nothing to find and must say so, as the brute force does.
  std::vector<TreeNode> nodes(5);
  nodes[0] = {0, 0.5, 0, 1, 2, 0};
  nodes[1].label = 0;
  nodes[2] = {2, 1.0, 0, 3, 4, 0};
  nodes[3].label = 0;
  nodes[4].label = 0;
  std::vector<std::int64_t> counts(5 * 2, 0);
  for (int n = 0; n < 5; ++n) counts[n * 2] = 1;
  const DecisionTree t =
      DecisionTree::FromParts(nodes, counts, {"f0", "f1"}, {"a"}, {1, 1, 1}, "one-label");
  for (const Metric& m : EdgeMetrics()) {
    const BoundaryDistanceQuery q(t, m);
    for (const auto& x : EdgeQueries(6, 2.0))
      for (double radius : {0.0, 0.3, 2.0}) ExpectSearchEqualsBruteForce(q, x.data(), 0, radius);
  }
}

TEST(BoundaryDistanceTest, TreeDeeperThanTheInlineStack) {
  // A caterpillar of 150 splits (the search keeps 128 levels inline and takes a deeper stack
  // from the heap), cycling through the three axes, dtheta included, with four labels; and a
  // controller split on top, so that the two controllers see different trees.
  constexpr int kSplits = 150;
  std::vector<TreeNode> nodes;
  TreeNode root;
  root.feature = kControllerFeature;
  root.left_controllers = 1;  // controller a left, b right
  root.label = 0;
  nodes.push_back(root);
  auto caterpillar = [&](double offset) {
    const int first = static_cast<int>(nodes.size());
    for (int k = 0; k < kSplits; ++k) {
      TreeNode split;
      split.feature = k % 3;
      split.threshold = split.feature == 2 ? -3.0 + 0.04 * (k / 3) : offset - 8.0 + 0.1 * k;
      split.label = 0;
      nodes.push_back(split);
      TreeNode leaf;
      leaf.label = (k + (offset > 0)) % 4;
      nodes.push_back(leaf);
    }
    TreeNode last;
    last.label = 3;
    nodes.push_back(last);
    for (int k = 0; k < kSplits; ++k) {
      nodes[first + 2 * k].left = first + 2 * k + 1;
      nodes[first + 2 * k].right = first + 2 * k + 2;
    }
    return first;
  };
  nodes[0].left = caterpillar(0.0);
  nodes[0].right = caterpillar(0.5);
  std::vector<std::int64_t> counts(nodes.size() * 4, 0);
  for (std::size_t n = 0; n < nodes.size(); ++n) counts[n * 4 + nodes[n].label] = 1;
  const DecisionTree t = DecisionTree::FromParts(nodes, counts, {"f0", "f1", "f2", "f3"},
                                                 {"a", "b"}, {1, 1, 1}, "deep");
  ASSERT_GT(t.depth(), 128);
  for (const Metric& m : EdgeMetrics()) {
    const BoundaryDistanceQuery q(t, m);
    for (int c = 0; c < 2; ++c)
      for (const auto& x : EdgeQueries(7 + c, 10.0))
        for (double radius : {0.0, 0.05, 0.5}) ExpectSearchEqualsBruteForce(q, x.data(), c, radius);
  }
}

TEST(BoundaryDistanceTest, NextUpIsNextafter) {
  for (double v : {0.0, -0.0, 1.0, -1.0, 1e-310, -1e-310, -kPi, 0.1, -5e300})
    EXPECT_EQ(internal::NextUp(v), std::nextafter(v, std::numeric_limits<double>::infinity())) << v;
}

TEST(BoundaryDistanceTest, HandComputedDistancesWithAngleWrap) {
  // One split on dtheta at 0: label 0 for dtheta <= 0, label 1 above.
  SampleSet s;
  s.controller_names = {"a"};
  s.label_names = {"neg", "pos"};
  s.Add({0, 0, -1.0}, 0, 0);
  s.Add({0, 0, 1.0}, 0, 1);
  const DecisionTree t = DecisionTree::Fit(s);
  ASSERT_EQ(t.nodes()[0].threshold, 0.0);
  Metric m;
  m.weights = {1, 1, 2};
  const BoundaryDistanceQuery q(t, m);
  BoundaryResult r;
  const double near_pi[3] = {0, 0, 3.0};  // pos; the neg side is 0.14159 away across the wrap
  q.QueryAllLabels(near_pi, 0, &r);
  EXPECT_EQ(r.label, 1);
  EXPECT_NEAR(r.distance, 2 * (kPi - 3.0), 1e-15);
  EXPECT_TRUE(r.witness_verified);
  EXPECT_NEAR(r.witness[2], -kPi, 1e-15);      // just inside (-pi, 0]
  const double on_threshold[3] = {5, 5, 0.0};  // neg (0 goes left), pos at distance 0
  q.QueryAllLabels(on_threshold, 0, &r);
  EXPECT_EQ(r.label, 0);
  EXPECT_EQ(r.distance, 0.0);
  EXPECT_EQ(r.witness[2], std::nextafter(0.0, 1.0));
  EXPECT_TRUE(r.witness_verified);
  EXPECT_EQ(q.LabelsWithin(r, 0.0), 0b11u);
  const double mid[3] = {0, 0, -1.5};
  q.QueryAllLabels(mid, 0, &r);
  EXPECT_NEAR(r.distance, 3.0, 1e-15);
  EXPECT_EQ(q.LabelsWithin(r, 2.9), 0b01u);
  EXPECT_EQ(q.LabelsWithin(r, 3.0), 0b11u);
  BoundaryResult same;
  q.Query(mid, 0, &same);  // the three-argument form is QueryAllLabels
  EXPECT_EQ(same.label_distance, r.label_distance);
  q.Query(mid, 0, 2.9, &r);
  EXPECT_NEAR(r.distance, 3.0, 1e-15);
  EXPECT_EQ(r.within_radius, 0b01u);
  q.Query(mid, 0, 3.0, &r);
  EXPECT_EQ(r.within_radius, 0b11u);
  EXPECT_TRUE(r.witness_verified);
  // Own radii: neg is at 0, pos at exactly 3 (L2 of a single term: no rounding).
  const double inf = std::numeric_limits<double>::infinity();
  const double at_three[2] = {0.0, 3.0}, below_three[2] = {0.0, std::nextafter(3.0, 0.0)};
  const double none[2] = {-1.0, 2.9}, only_inf[2] = {-1.0, inf};
  EXPECT_EQ(ExpectLabelsWithinExact(q, mid, 0, at_three), 0b11u);
  EXPECT_EQ(ExpectLabelsWithinExact(q, mid, 0, below_three), 0b01u);
  EXPECT_EQ(ExpectLabelsWithinExact(q, mid, 0, none), 0b00u);
  EXPECT_EQ(ExpectLabelsWithinExact(q, mid, 0, only_inf), 0b10u);
}

TEST(BoundaryDistanceTest, PreparedL2LimitIsTheLargestSquareWithinTheRadius) {
  // PrepareRadii's limit v for radius r: sqrt(v) <= r < sqrt(nextup(v)), down to subnormal
  // squares and up to squares that overflow.
  SampleSet s;
  s.controller_names = {"a"};
  s.label_names = {"f0"};
  s.Add({0, 0, 0}, 0, 0);
  const DecisionTree t = DecisionTree::Fit(s);
  const BoundaryDistanceQuery q(t, Metric{});
  const double inf = std::numeric_limits<double>::infinity();
  std::mt19937_64 rng(3);
  std::vector<double> radii{0.0,
                            5e-324,
                            1e-170,
                            1.5e-162,
                            1e-160,
                            0.1,
                            0.5,
                            1.0 / 3,
                            2.0,
                            1e150,
                            1.4e154,
                            1e200,
                            std::numeric_limits<double>::max()};
  for (int k = 0; k < 2000; ++k) {
    std::uniform_real_distribution<double> exponent(-330, 308);
    radii.push_back(std::pow(10.0, exponent(rng)));
  }
  BoundaryDistanceQuery::Radii prepared;
  for (double r : radii) {
    q.PrepareRadii(&r, &prepared);
    const double v = prepared.limit[0];
    ASSERT_EQ(prepared.sought, 1u) << r;
    ASSERT_LE(std::sqrt(v), r) << r;
    if (v < std::numeric_limits<double>::max()) {
      ASSERT_GT(std::sqrt(std::nextafter(v, inf)), r) << r;
    }
  }
  const double special[3] = {inf, -1e-300, std::numeric_limits<double>::quiet_NaN()};
  for (double r : special) {
    q.PrepareRadii(&r, &prepared);
    EXPECT_EQ(prepared.always, r == inf ? 1u : 0u);
    EXPECT_EQ(prepared.sought, 0u);
  }
}

}  // namespace
}  // namespace dtmr::trees
