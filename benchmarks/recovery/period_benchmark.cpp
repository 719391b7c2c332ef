// One full control period of the recovery loop (RecoveryLoop::Act) on paper_sim with every
// trained failure made plausible (the operator's add-failure override), so that each period
// solves the MPC of every candidate and builds and decides its exact reachable polygon for every
// plausible failure. The model is trained at start-up (2 episodes per failure and split; the sets
// use miscoverage 0.5, which 2 calibration windows support). The plant step is
// excluded from the timing (manual time). The period is RecoveryLoop::ActInto into an action
// reused across periods (Act would allocate the returned plan); allocations_per_period counts the
// global operator new inside it. Also: the same period with the plausible set the
// monitor computes itself (kNN and boundary schemes), and the loop's parts on their own.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <vector>

#include "common/atomic_file.hpp"
#include "common/testing/allocation_counter.hpp"
#include "recovery/model.hpp"
#include "recovery/recovery_loop.hpp"
#include "recovery/training.hpp"
#include "sim/plant.hpp"
#include "sim/scenario.hpp"

namespace {

using namespace dtmr;

struct Fixture {
  sim::Scenario scenario;
  std::unique_ptr<recovery::Model> model;
};

Fixture& Shared() {
  static Fixture* f = [] {
    auto* f = new Fixture{
        sim::LoadScenario(std::string(DTMR_SOURCE_DIR) + "/scenarios/paper_sim.yaml"), nullptr};
    recovery::TrainingOptions o;
    o.episodes = 2;
    o.calibration_episodes = 2;
    o.tree.max_depth = 12;
    o.tree.min_samples_leaf = 5;
    auto r = recovery::Train(f->scenario, o);
    f->model = std::make_unique<recovery::Model>(
        std::move(r.tree), std::move(r.samples), std::move(r.bounds), std::move(r.plausible),
        f->scenario.recovery.neighbors, f->scenario.recovery.deviation_steps, r.median_delta);
    return f;
  }();
  return *f;
}

void Period(benchmark::State& state, recovery::RecoveryOptions options) {
  Fixture& f = Shared();
  options.plausible_alpha = 0.5;
  options.keep_decisions = false;
  const auto model_f2 = f.scenario.ModelOf("f2");
  std::unique_ptr<recovery::RecoveryLoop> loop;
  std::unique_ptr<sim::Plant> plant;
  int steps = 0;
  std::vector<double> times;
  long candidates = 0, allocations = 0, exact_pieces = 0;
  sim::Action a;  // reused: the loop writes each period's action into its storage
  options.on_decision = [&](const recovery::DecisionRecord& d) {
    candidates += static_cast<long>(d.candidates.size());
  };
  for (auto _ : state) {
    if (!loop || steps == 250) {  // a fresh episode every 25 s of simulated time
      loop = std::make_unique<recovery::RecoveryLoop>(f.scenario, *f.model, options);
      plant = std::make_unique<sim::Plant>(f.scenario, model_f2, 2.0, f.scenario.start, 7);
      steps = 0;
    }
    const mpc::State observed = plant->Observe();
    const long exact_before = loop->exact_pieces();
    const long allocations_before = test_support::HeapAllocations();
    const auto start = std::chrono::steady_clock::now();
    loop->ActInto(observed, plant->time(), &a);
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    allocations += test_support::HeapAllocations() - allocations_before;
    exact_pieces += loop->exact_pieces() - exact_before;
    state.SetIterationTime(s);
    times.push_back(s);
    plant->Step(a.input);
    loop->NotifyApplied(plant->applied());
    ++steps;
  }
  std::sort(times.begin(), times.end());
  if (!times.empty()) {
    state.counters["median_ms"] = 1e3 * times[times.size() / 2];
    state.counters["p95_ms"] = 1e3 * times[std::min(times.size() - 1, times.size() * 95 / 100)];
    state.counters["max_ms"] = 1e3 * times.back();
    state.counters["candidates_per_period"] = static_cast<double>(candidates) / times.size();
    state.counters["allocations_per_period"] = static_cast<double>(allocations) / times.size();
    // Pieces the interval filter left to the exact test: they allocate (CGAL's exact numbers).
    state.counters["exact_pieces_per_period"] = static_cast<double>(exact_pieces) / times.size();
  }
}

// The candidates' MPCs on every hardware thread (RecoveryOptions::solve_threads 0), and one
// after the other (the campaigns' setting).
void BM_PeriodFivePlausibleFailures(benchmark::State& state) {
  recovery::RecoveryOptions o;
  o.add_failures = {"f1", "f2", "f3", "f4", "f5"};
  o.solve_threads = 0;
  Period(state, o);
}
BENCHMARK(BM_PeriodFivePlausibleFailures)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1000);

void BM_PeriodFivePlausibleFailuresSerial(benchmark::State& state) {
  recovery::RecoveryOptions o;
  o.add_failures = {"f1", "f2", "f3", "f4", "f5"};
  o.solve_threads = 1;
  Period(state, o);
}
BENCHMARK(BM_PeriodFivePlausibleFailuresSerial)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1000);

void BM_PeriodKnn(benchmark::State& state) {
  Period(state, {});
}
BENCHMARK(BM_PeriodKnn)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(1000);

void BM_PeriodBoundary(benchmark::State& state) {
  recovery::RecoveryOptions o;
  o.uncertainty = recovery::Uncertainty::kBoundary;
  Period(state, o);
}
BENCHMARK(BM_PeriodBoundary)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(1000);

void BM_PeriodDtOnly(benchmark::State& state) {
  recovery::RecoveryOptions o;
  o.mode = recovery::Mode::kDtOnly;
  Period(state, o);
}
BENCHMARK(BM_PeriodDtOnly)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(1000);

}  // namespace

BENCHMARK_MAIN();
