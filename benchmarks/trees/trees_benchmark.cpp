// trees/ micro-benchmarks: fit time (same CSV data as scikit-learn when DTMR_TREES_BENCH_DATA is
// set, see compare_with_sklearn.py), predict, boundary-distance query (pruned vs brute force)
// and the kNN-scheme query on the same tree and data.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <vector>

#include "benchmarks/trees/synthetic_data.hpp"
#include "trees/boundary_distance.hpp"
#include "trees/decision_tree.hpp"
#include "trees/knn_perturbation.hpp"

namespace dtmr::trees {
namespace {

const SampleSet& FitData(std::size_t n) {
  static std::map<std::size_t, SampleSet> cache;
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  const char* dir = std::getenv("DTMR_TREES_BENCH_DATA");
  const std::filesystem::path file =
      dir ? std::filesystem::path(dir) / ("fit_" + std::to_string(n) + ".csv") : "";
  SampleSet s = dir && std::filesystem::exists(file) ? ReadSamples(file.string())
                                                     : bench::SyntheticSamples(n, 7);
  return cache.emplace(n, std::move(s)).first->second;
}

void BM_Fit(benchmark::State& state) {
  const SampleSet& s = FitData(static_cast<std::size_t>(state.range(0)));
  int leaves = 0;
  for (auto _ : state) {
    DecisionTree t = DecisionTree::Fit(s);  // unpruned, gini: scikit-learn's defaults
    leaves = t.num_leaves();
    benchmark::DoNotOptimize(t);
  }
  state.counters["leaves"] = leaves;
}
BENCHMARK(BM_Fit)
    ->Arg(10000)
    ->Arg(100000)
    ->Arg(1000000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Repetitions(3)
    ->ReportAggregatesOnly(false);

// The query workload: a tree of <= 1024 leaves on 20k training samples; held-out queries.
struct Workload {
  SampleSet train, queries;
  DecisionTree tree;
  std::unique_ptr<BoundaryDistanceQuery> l2, linf;
  std::unique_ptr<BoundaryDistanceQuery> support;  // L2, support regions at share 0.05
  std::unique_ptr<KnnPerturbation> knn_l2, knn_linf;
};

// Workload 0: max depth 10 (515 leaves); workload 1: unlimited depth, min_samples_leaf 6
// (about 1000 leaves, the size the targets are stated for).
std::unique_ptr<Workload> MakeWorkload(int which) {
  auto w = std::make_unique<Workload>();
  w->train = bench::SyntheticSamples(20000, 11);
  w->queries = bench::SyntheticSamples(4096, 12);
  TreeOptions o;
  if (which == 0)
    o.max_depth = 10;
  else
    o.min_samples_leaf = 6;
  w->tree = DecisionTree::Fit(w->train, o);
  {
    Metric m;
    m.weights = w->tree.metric_weights();
    w->l2 = std::make_unique<BoundaryDistanceQuery>(w->tree, m);
    LabelRegions regions;
    regions.support_share = 0.05;
    w->support = std::make_unique<BoundaryDistanceQuery>(w->tree, m, regions);
    KnnOptions k;
    k.neighbors = 10;
    k.metric = m;
    w->knn_l2 = std::make_unique<KnnPerturbation>(w->train, k);
    m.kind = MetricKind::kLinf;
    k.metric = m;
    w->linf = std::make_unique<BoundaryDistanceQuery>(w->tree, m);
    w->knn_linf = std::make_unique<KnnPerturbation>(w->train, k);
  }
  return w;
}

const Workload& GetWorkload(int which = 0) {
  static const std::unique_ptr<Workload> small = MakeWorkload(0);
  static const std::unique_ptr<Workload> large = MakeWorkload(1);
  return which == 0 ? *small : *large;
}

// Times every call separately so that the median and the 99th percentile can be reported
// (includes ~20 ns of steady_clock overhead per call).
template <class F>
void Percentiles(benchmark::State& state, F&& call, int which = 0) {
  const Workload& w = GetWorkload(which);
  std::vector<double> ns;
  ns.reserve(1 << 20);
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t q = i++ & 4095;
    const auto t0 = std::chrono::steady_clock::now();
    call(w, q);
    const auto t1 = std::chrono::steady_clock::now();
    ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
  }
  std::sort(ns.begin(), ns.end());
  state.counters["p50_ns"] = ns[ns.size() / 2];
  state.counters["p99_ns"] = ns[ns.size() * 99 / 100];
  state.counters["leaves"] = w.tree.num_leaves();
  double boxes = 0;
  for (int c = 0; c < w.tree.num_controllers(); ++c)
    boxes += static_cast<double>(w.l2->partition().Boxes(c).size());
  state.counters["boxes_per_controller"] = boxes / w.tree.num_controllers();
}

void BM_Predict(benchmark::State& state) {
  const Workload& w = GetWorkload();
  std::size_t i = 0;
  int sum = 0;
  for (auto _ : state) {
    const std::size_t q = i++ & 4095;
    sum += w.tree.Predict(w.queries.x[q].data(), w.queries.controller[q]);
  }
  benchmark::DoNotOptimize(sum);
  state.counters["leaves"] = w.tree.num_leaves();
}
BENCHMARK(BM_Predict);

void BM_Explain(benchmark::State& state) {
  const Workload& w = GetWorkload();
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t q = i++ & 4095;
    benchmark::DoNotOptimize(w.tree.Explain(w.queries.x[q].data(), w.queries.controller[q]));
  }
}
BENCHMARK(BM_Explain);

// Args: metric (0 l2, 1 linf), radius in hundredths of a training standard deviation.
void BM_BoundaryQuery(benchmark::State& state) {
  const bool linf = state.range(0) == 1;
  const double radius = static_cast<double>(state.range(1)) / 100.0;
  BoundaryResult r;
  Percentiles(state, [&](const Workload& w, std::size_t q) {
    (linf ? *w.linf : *w.l2).Query(w.queries.x[q].data(), w.queries.controller[q], radius, &r);
    benchmark::DoNotOptimize(r.distance);
  });
  state.SetLabel(linf ? "linf" : "l2");
}
BENCHMARK(BM_BoundaryQuery)->ArgsProduct({{0, 1}, {0, 25, 50}});

// The same on the ~1000-leaf tree, with the brute-force scan for the ratio. Args: radius/100.
void BM_BoundaryQueryLargeTree(benchmark::State& state) {
  const double radius = static_cast<double>(state.range(0)) / 100.0;
  BoundaryResult r;
  Percentiles(
      state,
      [&](const Workload& w, std::size_t q) {
        w.l2->Query(w.queries.x[q].data(), w.queries.controller[q], radius, &r);
        benchmark::DoNotOptimize(r.distance);
      },
      1);
}
BENCHMARK(BM_BoundaryQueryLargeTree)->Arg(0)->Arg(50);

void BM_BoundaryBruteForceLargeTree(benchmark::State& state) {
  BoundaryResult r;
  Percentiles(
      state,
      [&](const Workload& w, std::size_t q) {
        w.l2->QueryBruteForce(w.queries.x[q].data(), w.queries.controller[q], &r);
        benchmark::DoNotOptimize(r.distance);
      },
      1);
}
BENCHMARK(BM_BoundaryBruteForceLargeTree);

void BM_KnnQueryLargeTree(benchmark::State& state) {
  KnnResult r;
  Percentiles(
      state,
      [&](const Workload& w, std::size_t q) {
        w.knn_l2->Query(w.queries.x[q].data(), w.queries.controller[q], &r);
        benchmark::DoNotOptimize(r.plausible);
      },
      1);
}
BENCHMARK(BM_KnnQueryLargeTree);

void BM_BoundaryAllLabels(benchmark::State& state) {
  const bool linf = state.range(0) == 1;
  BoundaryResult r;
  Percentiles(state, [&](const Workload& w, std::size_t q) {
    (linf ? *w.linf : *w.l2).QueryAllLabels(w.queries.x[q].data(), w.queries.controller[q], &r);
    benchmark::DoNotOptimize(r.distance);
  });
  state.SetLabel(linf ? "linf" : "l2");
}
BENCHMARK(BM_BoundaryAllLabels)->Arg(0)->Arg(1);

// The three-argument Query (distance to every label), which the run-time loop calls every
// period, on the ~1000-leaf tree.
void BM_BoundaryAllLabelsLargeTree(benchmark::State& state) {
  BoundaryResult r;
  Percentiles(
      state,
      [&](const Workload& w, std::size_t q) {
        w.l2->Query(w.queries.x[q].data(), w.queries.controller[q], &r);
        benchmark::DoNotOptimize(r.distance);
      },
      1);
}
BENCHMARK(BM_BoundaryAllLabelsLargeTree);

// Per-controller radii from 4096 further samples of the workload's distribution. Calibrated
// (`median` false): the recovery loop's thresholds, a split conformal calibration at miscoverage
// 0.05 (the scenarios' default): per (controller, label) the ceil((n + 1)(1 - a))-th smallest
// distance of a sample to its own label (+inf if n is too small), times (1 + 16 eps) as the loop
// applies it. Median (`median` true, larger radii, less pruning): per (controller, label) the
// median distance of all the controller's samples to the label.
std::vector<BoundaryDistanceQuery::Radii> SampleRadii(const Workload& w, bool median,
                                                      const BoundaryDistanceQuery& query) {
  const SampleSet cal = bench::SyntheticSamples(4096, 13);
  const int num_controllers = w.tree.num_controllers(), num_labels = w.tree.num_labels();
  std::vector<std::vector<std::vector<double>>> scores(
      num_controllers, std::vector<std::vector<double>>(num_labels));
  BoundaryResult r;
  for (std::size_t i = 0; i < cal.size(); ++i) {
    const int c = cal.controller[i], y = cal.label[i];
    query.QueryAllLabels(cal.x[i].data(), c, &r);
    for (int l = 0; l < num_labels; ++l)
      if (median || l == y) scores[c][l].push_back(r.label_distance[l]);
  }
  std::vector<BoundaryDistanceQuery::Radii> radii(num_controllers);
  std::vector<double> q(num_labels);
  for (int c = 0; c < num_controllers; ++c) {
    for (int l = 0; l < num_labels; ++l) {
      auto& s = scores[c][l];
      std::sort(s.begin(), s.end());
      const auto n = static_cast<long>(s.size());
      const long rank = median ? (n + 1) / 2 : ((n + 1) * 19 + 19) / 20;  // ceil((n + 1) 0.95)
      const double t = n == 0 || rank > n ? std::numeric_limits<double>::infinity()
                                          : s[std::max<long>(rank, 1) - 1];
      q[l] = median ? t : t * (1 + 16 * std::numeric_limits<double>::epsilon());
    }
    query.PrepareRadii(q.data(), &radii[c]);
  }
  return radii;
}

// The loop's plausible-set query on the same tree and queries as BM_BoundaryAllLabelsLargeTree:
// the labels within their own radius (the same set as comparing the all-labels distances with
// the radii). Arg: 0 calibrated radii, 1 median radii (SampleRadii), 2 calibrated radii on the
// support regions (share 0.05: leaves in several labels' regions).
void BM_BoundaryLabelsWithinLargeTree(benchmark::State& state) {
  const Workload& large = GetWorkload(1);
  const bool support = state.range(0) == 2;
  const BoundaryDistanceQuery& query = support ? *large.support : *large.l2;
  const std::vector<BoundaryDistanceQuery::Radii> radii =
      SampleRadii(large, state.range(0) == 1, query);
  double finite = 0, pairs = 0;
  for (const auto& r : radii)
    for (int l = 0; l < large.tree.num_labels(); ++l, ++pairs)
      finite += static_cast<double>((r.sought >> l) & 1u);
  double members = 0;
  Percentiles(
      state,
      [&](const Workload& w, std::size_t q) {
        const std::uint64_t mask = (support ? *w.support : *w.l2)
                                       .LabelsWithin(w.queries.x[q].data(), w.queries.controller[q],
                                                     radii[w.queries.controller[q]]);
        benchmark::DoNotOptimize(mask);
        members += std::popcount(mask);
      },
      1);
  state.counters["finite_radii"] = finite / pairs;
  state.counters["mean_set_size"] = members / static_cast<double>(state.iterations());
  state.SetLabel(support               ? "calibrated radii, support regions"
                 : state.range(0) == 1 ? "median radii"
                                       : "calibrated radii");
}
BENCHMARK(BM_BoundaryLabelsWithinLargeTree)->Arg(0)->Arg(1)->Arg(2);

void BM_BoundaryBruteForce(benchmark::State& state) {
  const bool linf = state.range(0) == 1;
  BoundaryResult r;
  Percentiles(state, [&](const Workload& w, std::size_t q) {
    (linf ? *w.linf : *w.l2).QueryBruteForce(w.queries.x[q].data(), w.queries.controller[q], &r);
    benchmark::DoNotOptimize(r.distance);
  });
  state.SetLabel(linf ? "linf" : "l2");
}
BENCHMARK(BM_BoundaryBruteForce)->Arg(0)->Arg(1);

void BM_KnnQuery(benchmark::State& state) {
  const bool linf = state.range(0) == 1;
  KnnResult r;
  Percentiles(state, [&](const Workload& w, std::size_t q) {
    (linf ? *w.knn_linf : *w.knn_l2).Query(w.queries.x[q].data(), w.queries.controller[q], &r);
    benchmark::DoNotOptimize(r.plausible);
  });
  state.SetLabel(linf ? "linf" : "l2");
}
BENCHMARK(BM_KnnQuery)->Arg(0)->Arg(1);

}  // namespace
}  // namespace dtmr::trees

BENCHMARK_MAIN();
