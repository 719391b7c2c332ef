// The per-period queries of trees/ allocate nothing once their result is warm (issue 13: no
// allocation in the recovery period). Own executable: it replaces the global operator new.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <limits>
#include <random>
#include <vector>

#include "common/testing/allocation_counter.hpp"
#include "trees/boundary_distance.hpp"
#include "trees/knn_perturbation.hpp"

namespace dtmr::trees {
namespace {

// 3 controllers, 4 labels, 2000 noisy samples: a tree of some hundred leaves.
SampleSet Samples() {
  SampleSet s;
  s.controller_names = {"c0", "c1", "c2"};
  s.label_names = {"f0", "f1", "f2", "f3"};
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::uniform_int_distribution<int> label(0, 3), controller(0, 2);
  for (int i = 0; i < 2000; ++i) {
    const int l = label(rng), c = controller(rng);
    double t = 0.4 * l - 0.6 + noise(rng);
    t = std::max(-3.1, std::min(3.1, t));
    s.Add({0.1 * l * (c + 1) + noise(rng), 0.05 * (l - 1.5) + noise(rng), t}, c, l);
  }
  return s;
}

std::vector<std::array<double, 3>> Queries() {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0), angle(-3.1, 3.1);
  std::vector<std::array<double, 3>> q(64);
  for (auto& x : q) x = {u(rng), u(rng), angle(rng)};
  return q;
}

TEST(QueryAllocationTest, BoundaryQueriesAllocateNothingWithAWarmResult) {
  const SampleSet s = Samples();
  const DecisionTree tree = DecisionTree::Fit(s, TreeOptions{});
  ASSERT_GT(tree.num_leaves(), 50);
  for (MetricKind kind : {MetricKind::kL2, MetricKind::kLinf}) {
    Metric metric;
    metric.kind = kind;
    const BoundaryDistanceQuery query(tree, metric);
    const auto queries = Queries();
    BoundaryResult all, nearest;
    query.QueryAllLabels(queries[0].data(), 0, &all);  // sizes the result once
    query.Query(queries[0].data(), 0, 0.25, &nearest);
    const double radii[4] = {0.1, 0.3, std::numeric_limits<double>::infinity(), 0.0};
    BoundaryDistanceQuery::Radii prepared;
    query.PrepareRadii(radii, &prepared);
    const long before = test_support::HeapAllocations();
    double sum = 0;
    std::uint64_t masks = 0;
    for (int round = 0; round < 3; ++round) {
      for (std::size_t i = 0; i < queries.size(); ++i) {
        const int c = static_cast<int>(i % 3);
        query.QueryAllLabels(queries[i].data(), c, &all);
        query.Query(queries[i].data(), c, 0.25, &nearest);
        masks |= query.LabelsWithin(queries[i].data(), c, prepared);
        masks |= query.LabelsWithin(queries[i].data(), c, radii);
        sum += all.label_distance[1] + nearest.distance;
      }
    }
    EXPECT_EQ(test_support::HeapAllocations() - before, 0);
    EXPECT_GT(sum, 0.0);
    EXPECT_NE(masks, 0u);
  }
  // The counter does see allocations.
  const long before = test_support::HeapAllocations();
  const std::vector<double> probe(8);
  EXPECT_GT(test_support::HeapAllocations(), before);
}

TEST(QueryAllocationTest, KnnQueriesAllocateNothing) {
  const SampleSet s = Samples();
  const KnnPerturbation knn(s, KnnOptions{});
  const auto queries = Queries();
  KnnResult r;
  std::vector<double> distances(knn.num_labels());
  const long before = test_support::HeapAllocations();
  double sum = 0;
  for (std::size_t i = 0; i < queries.size(); ++i) {
    const int c = static_cast<int>(i % 3);
    knn.Query(queries[i].data(), c, &r);
    knn.LabelDistances(queries[i].data(), c, distances.data());
    sum += r.radius + distances[0];
  }
  EXPECT_EQ(test_support::HeapAllocations() - before, 0);
  EXPECT_GT(sum, 0.0);
}

}  // namespace
}  // namespace dtmr::trees
