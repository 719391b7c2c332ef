// One warm-started NMPC solve at N = 50 among 10 obstacles, SQP, SQP-RTI and Ipopt in one run.
//
// A closed loop (a plant with a mild unmodelled steering loss and noise) through a corridor of 10
// blocks that alternate on the two walls and reach over the straight reference, so obstacle
// half-planes are active in most periods. Each benchmark iteration is one period: Solve()
// warm-started from the previous period's solution, exactly as in the simulator. The distribution
// over the periods (median, p99, max) is reported as counters; the process prints the ratios at the
// end.
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "mpc/mpc_controller.hpp"

namespace dtmr::mpc {
namespace {

geometry::Map CorridorMap() {
  std::vector<geometry::Polygon2> blocks;
  for (int i = 0; i < 10; ++i) {
    const double x0 = 3.0 + 3.5 * i, x1 = x0 + 1.2;
    if (i % 2 == 0) {
      blocks.push_back({{x0, 0.4}, {x1, 0.4}, {x1, 5.0}, {x0, 5.0}});
    } else {
      blocks.push_back({{x0, -5.0}, {x1, -5.0}, {x1, -0.4}, {x0, -0.4}});
    }
  }
  return geometry::Map::Create({{-2, -5}, {42, -5}, {42, 5}, {-2, 5}}, blocks);
}

struct Stats {
  double median = 0, p99 = 0, max = 0, mean_iterations = 0, cpu_median = 0, cpu_p99 = 0;
  int unusable = 0, soft = 0;
};
// CPU time of this thread: on the shared machine the wall clock also counts time descheduled.
double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

std::map<std::string, Stats>& Results() {
  static std::map<std::string, Stats> r;
  return r;
}

void BM_WarmSolve(benchmark::State& state, const char* key, MpcBackend backend, bool rti) {
  static const geometry::Map map = CorridorMap();
  static const Reference reference = Reference::Path({{0, 0}, {40, 0}}, 1.0);
  RobotLimits limits;
  limits.radius = 0.3;
  limits.v_max = 1.5;
  limits.omega_max = 1.0;
  MpcOptions o;
  o.backend = backend;
  o.sqp.rti = rti;
  MpcController controller("bench", reference, map, limits, FailureModel{}, o);
  // The plant differs from the model as in the simulator: 10% steering loss and position noise
  // (0.01 m per period), so every period has a new problem to solve.
  FailureTransform loss{FailureTransform::Type::kSteeringLoss};
  loss.fraction = 0.1;
  const FailureModel plant = FailureModel::Compose({loss});
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 0.01);
  auto advance = [&](const State& from, const Input& u) {
    State next = plant.Integrate(from, u, 0.1, 10);
    next[0] += noise(rng);
    next[1] += noise(rng);
    next[2] += 0.5 * noise(rng);
    return next;
  };
  std::vector<double> seconds, cpu;  // wall (Plan::solve_seconds) and thread CPU time
  long iterations = 0, inner = 0;
  int max_iterations = 0;
  int unusable = 0, soft = 0;
  State x = State::Zero();
  int step = 0;
  // Untimed first (cold) solve: every timed one is warm.
  Plan plan = controller.Solve(x, 0.0);
  for (auto _ : state) {
    state.PauseTiming();
    if (IsUsable(plan.status)) x = advance(x, plan.inputs.front());
    ++step;
    if (step >= 330) {  // the end of the corridor: start over, again untimed and cold
      x = State::Zero();
      step = 0;
      controller.Reset();
      plan = controller.Solve(x, 0.0);
      if (IsUsable(plan.status)) x = advance(x, plan.inputs.front());
      step = 1;
    }
    state.ResumeTiming();
    const double cpu0 = ThreadCpuSeconds();
    plan = controller.Solve(x, 0.1 * step);
    cpu.push_back(ThreadCpuSeconds() - cpu0);
    seconds.push_back(plan.solve_seconds);
    iterations += plan.iterations;
    inner += controller.last_inner_iterations();
    max_iterations = std::max(max_iterations, plan.iterations);
    if (!IsUsable(plan.status)) ++unusable;
    if (plan.status == SolveStatus::kInfeasibleSoft) ++soft;
  }
  std::sort(seconds.begin(), seconds.end());
  std::sort(cpu.begin(), cpu.end());
  Stats s;
  s.median = seconds[seconds.size() / 2];
  s.p99 = seconds[std::min(seconds.size() - 1, seconds.size() * 99 / 100)];
  s.max = seconds.back();
  s.cpu_median = cpu[cpu.size() / 2];
  s.cpu_p99 = cpu[std::min(cpu.size() - 1, cpu.size() * 99 / 100)];
  s.mean_iterations = static_cast<double>(iterations) / seconds.size();
  s.unusable = unusable;
  s.soft = soft;
  state.counters["median_ms"] = s.median * 1e3;
  state.counters["p99_ms"] = s.p99 * 1e3;
  state.counters["max_ms"] = s.max * 1e3;
  state.counters["cpu_median_ms"] = s.cpu_median * 1e3;
  state.counters["cpu_p99_ms"] = s.cpu_p99 * 1e3;
  state.counters["iterations"] = s.mean_iterations;
  state.counters["unusable"] = unusable;
  state.counters["max_iterations"] = max_iterations;
  state.counters["qp_iterations"] = static_cast<double>(inner) / seconds.size();
  state.counters["infeasible_soft"] = soft;
  Results()[key] = s;
}

BENCHMARK_CAPTURE(BM_WarmSolve, sqp, "sqp", MpcBackend::kSqp, false)
    ->Iterations(990)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WarmSolve, sqp_rti, "rti", MpcBackend::kSqp, true)
    ->Iterations(990)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_WarmSolve, ipopt, "ipopt", MpcBackend::kIpopt, false)
    ->Iterations(330)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace dtmr::mpc

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  const auto& r = dtmr::mpc::Results();
  auto find = [&](const std::string& key) -> const dtmr::mpc::Stats* {
    const auto it = r.find(key);
    return it == r.end() ? nullptr : &it->second;
  };
  const auto* sqp = find("sqp");
  const auto* rti = find("rti");
  const auto* ipopt = find("ipopt");
  auto line = [](const char* what, const dtmr::mpc::Stats& a, const dtmr::mpc::Stats& b) {
    std::printf(
        "%s: wall median %.3f ms vs %.3f ms (ratio %.1f), p99 %.3f vs %.3f; "
        "cpu median %.3f vs %.3f (ratio %.1f), p99 %.3f vs %.3f\n",
        what, a.median * 1e3, b.median * 1e3, a.median / b.median, a.p99 * 1e3, b.p99 * 1e3,
        a.cpu_median * 1e3, b.cpu_median * 1e3, a.cpu_median / b.cpu_median, a.cpu_p99 * 1e3,
        b.cpu_p99 * 1e3);
  };
  if (sqp && ipopt) line("ipopt vs sqp", *ipopt, *sqp);
  if (rti && ipopt) line("ipopt vs rti", *ipopt, *rti);
  return 0;
}
