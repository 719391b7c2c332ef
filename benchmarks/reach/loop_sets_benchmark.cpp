// The safety decision on the recovery loop's own reachable sets (benchmarks/reach/loop_sets.json,
// recorded by reach_record_loop_sets on paper_sim: every controller's plan at 10 periods of an
// episode under f2, with the tubes of every failure, the loop's disc16 footprints and its safety
// horizon of 25 pieces). Each iteration decides one set (the sets in turn) and is timed on its
// own; median_us and p95_us are over all iterations. Run:
//   build/benchmarks/reach/reach_loop_sets_benchmark
//
// - BM_LoopSetPublicApi: reach::SafeControllerSet for one candidate and one failure, the call
//   the loop makes (per failure), through the public CGAL-free API;
// - BM_LoopSetExactPath: the same sets through ReachableSet::Build + CheckReachableSet;
// - BM_LoopCandidate: SafeControllerSet for one candidate under all the model's failures at once
//   (the loop's call with everything plausible), one candidate per iteration.
// Arg frame: 0 axes, 1 plan-chord tubes.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/atomic_file.hpp"
#include "reach/rational.hpp"
#include "reach/reachable_set.hpp"
#include "reach/safe_set.hpp"

namespace {

using namespace dtmr;

struct Data {
  geometry::Map map = geometry::Map::Create({{0, 0}, {1, 0}, {0, 1}}, {});
  std::unique_ptr<reach::FreeSpace> free_space;
  std::vector<reach::DeviationBounds> bounds;  // axes, plan-chord
  std::map<std::string, reach::Footprint> footprints;
  std::vector<std::string> failures;
  std::vector<reach::CandidatePlan> plans;
  int check_steps = 0;
};

geometry::Polygon2 Polygon(const nlohmann::json& j) {
  geometry::Polygon2 p;
  for (const auto& q : j) p.push_back({q[0].get<double>(), q[1].get<double>()});
  return p;
}

const Data& Loaded() {
  static const Data* data = [] {
    const std::string file = std::string(DTMR_SOURCE_DIR) + "/benchmarks/reach/loop_sets.json";
    const auto j = nlohmann::json::parse(ReadFileToString(file));
    auto* d = new Data;
    std::vector<geometry::Polygon2> obstacles;
    for (const auto& o : j["obstacles"]) obstacles.push_back(Polygon(o));
    d->map = geometry::Map::Create(Polygon(j["workspace"]), obstacles);
    d->free_space = std::make_unique<reach::FreeSpace>(d->map);
    for (const char* frame : {"axes", "plan-chord"})
      d->bounds.push_back(reach::DeviationBounds::FromJson(j["bounds"][frame].dump(), file));
    for (const auto& [label, f] : j["footprints"].items()) {
      mpq_class margin;
      if (!reach::ParseRational(f["chord_margin"].get<std::string>(), &margin)) std::abort();
      d->footprints.emplace(label, reach::Footprint(f["radius"].get<double>(), margin));
      d->failures.push_back(label);
    }
    for (const auto& p : j["plans"]) {
      reach::CandidatePlan c;
      c.controller = p["controller"].get<std::string>();
      for (const auto& q : p["prediction"]) c.prediction.push_back({q[0], q[1]});
      d->plans.push_back(std::move(c));
    }
    d->check_steps = j["check_steps"].get<int>();
    return d;
  }();
  return *data;
}

// The (plan, failure) pairs with bounds, in order.
std::vector<std::pair<int, int>> Sets(const Data& d, const reach::DeviationBounds& bounds) {
  std::vector<std::pair<int, int>> out;
  for (std::size_t p = 0; p < d.plans.size(); ++p) {
    for (std::size_t f = 0; f < d.failures.size(); ++f) {
      const auto* b = bounds.Find(d.plans[p].controller, d.failures[f]);
      if (b && b->Bounded() && b->sigma_x.size() == d.plans[p].prediction.size())
        out.push_back({static_cast<int>(p), static_cast<int>(f)});
    }
  }
  return out;
}

template <typename Decide>
void TimeEach(benchmark::State& state, std::size_t n, Decide decide) {
  std::vector<double> times;
  std::size_t i = 0, safe = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const bool is_safe = decide(i % n);
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.SetIterationTime(s);
    times.push_back(s);
    safe += is_safe;
    ++i;
  }
  std::sort(times.begin(), times.end());
  if (!times.empty()) {
    state.counters["median_us"] = 1e6 * times[times.size() / 2];
    state.counters["p95_us"] = 1e6 * times[std::min(times.size() - 1, times.size() * 95 / 100)];
  }
  state.counters["sets"] = static_cast<double>(n);
  state.counters["safe_fraction"] = i ? static_cast<double>(safe) / i : 0;
}

void BM_LoopSetPublicApi(benchmark::State& state) {
  const Data& d = Loaded();
  const auto& bounds = d.bounds[state.range(0)];
  const auto sets = Sets(d, bounds);
  TimeEach(state, sets.size(), [&](std::size_t i) {
    const auto [p, f] = sets[i];
    const auto r = reach::SafeControllerSet({d.plans[p]}, {d.failures[f]}, bounds, d.footprints,
                                            *d.free_space, d.check_steps);
    return r.controllers[0].verdict == reach::Verdict::kSafe;
  });
}

void BM_LoopSetExactPath(benchmark::State& state) {
  const Data& d = Loaded();
  const auto& bounds = d.bounds[state.range(0)];
  const auto sets = Sets(d, bounds);
  TimeEach(state, sets.size(), [&](std::size_t i) {
    const auto [p, f] = sets[i];
    const auto* b = bounds.Find(d.plans[p].controller, d.failures[f]);
    const auto set =
        reach::ReachableSet::Build(d.plans[p].prediction, b->sigma_x, b->sigma_y, bounds.frame(),
                                   d.footprints.at(d.failures[f]), d.check_steps);
    return reach::CheckReachableSet(set, d.free_space->exact()).verdict == reach::Verdict::kSafe;
  });
}

void BM_LoopCandidate(benchmark::State& state) {
  const Data& d = Loaded();
  const auto& bounds = d.bounds[state.range(0)];
  TimeEach(state, d.plans.size(), [&](std::size_t i) {
    const auto r = reach::SafeControllerSet({d.plans[i]}, d.failures, bounds, d.footprints,
                                            *d.free_space, d.check_steps);
    return r.controllers[0].verdict == reach::Verdict::kSafe;
  });
}

BENCHMARK(BM_LoopSetPublicApi)
    ->ArgName("frame")
    ->Arg(0)
    ->Arg(1)
    ->UseManualTime()
    ->Iterations(3000)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LoopSetExactPath)
    ->ArgName("frame")
    ->Arg(0)
    ->Arg(1)
    ->UseManualTime()
    ->Iterations(3000)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LoopCandidate)
    ->ArgName("frame")
    ->Arg(0)
    ->Arg(1)
    ->UseManualTime()
    ->Iterations(600)
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
