// One warm-started NMPC solve at N = 50 among 10 obstacles: SQP, SQP-RTI and Ipopt.
//
// A closed loop (a plant with a mild unmodelled steering loss and noise) through a corridor of 10
// blocks that alternate on the two walls and reach over the straight reference, so obstacle
// half-planes are active in most periods. Each benchmark iteration is one period: Solve()
// warm-started from the previous period's solution, exactly as in the simulator.
//
// BM_WarmSolve/<back end>: each back end in its own closed loop; the distribution over the
// periods (median, p99, max; wall and thread CPU time) is reported as counters.
// BM_SameProblems: the three back ends in lockstep on one closed loop (driven by the SQP's plan):
// every period all three solve from the same observed state, time and applied input, each
// warm-started from its own previous solution. Reported: the CPU-time medians and their ratios,
// and the solutions compared with Ipopt's on the periods where both converged (relative
// objective difference |f - f_ipopt| / |f_ipopt| and the largest input difference over the
// horizon, median and max), and how far the problems' half-planes differ (they are chosen from
// each controller's own warm start). Summaries go to stderr, so that --benchmark_format=json
// writes pure JSON; a counter without data is left out (JSON has no NaN).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <map>
#include <memory>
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

const geometry::Map& Corridor() {
  static const geometry::Map map = CorridorMap();
  return map;
}
const Reference& Straight() {
  static const Reference reference = Reference::Path({{0, 0}, {40, 0}}, 1.0);
  return reference;
}

std::unique_ptr<MpcController> MakeController(MpcBackend backend, bool rti) {
  RobotLimits limits;
  limits.radius = 0.3;
  limits.v_max = 1.5;
  limits.omega_max = 1.0;
  MpcOptions o;
  o.backend = backend;
  o.sqp.rti = rti;
  return std::make_unique<MpcController>("bench", Straight(), Corridor(), limits, FailureModel{},
                                         o);
}

// The plant differs from the model as in the simulator: 10% steering loss and position noise
// (0.01 m per period), so every period has a new problem to solve.
class NoisyPlant {
 public:
  NoisyPlant() : model_(Model()), rng_(42), noise_(0.0, 0.01) {}
  State Advance(const State& from, const Input& u) {
    State next = model_.Integrate(from, u, 0.1, 10);
    next[0] += noise_(rng_);
    next[1] += noise_(rng_);
    next[2] += 0.5 * noise_(rng_);
    return next;
  }

 private:
  static FailureModel Model() {
    FailureTransform loss{FailureTransform::Type::kSteeringLoss};
    loss.fraction = 0.1;
    return FailureModel::Compose({loss});
  }
  FailureModel model_;
  std::mt19937 rng_;
  std::normal_distribution<double> noise_;
};

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void BM_WarmSolve(benchmark::State& state, const char* key, MpcBackend backend, bool rti) {
  auto made = MakeController(backend, rti);
  MpcController& controller = *made;
  NoisyPlant plant;
  auto advance = [&](const State& from, const Input& u) { return plant.Advance(from, u); };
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

// A solution against Ipopt's on the same period.
struct Comparison {
  std::vector<double> objective, input;  // per compared period
  void Add(const Plan& a, const Plan& ipopt) {
    objective.push_back(std::abs(a.cost - ipopt.cost) / std::abs(ipopt.cost));
    double d = 0.0;
    for (std::size_t k = 0; k < a.inputs.size(); ++k) {
      d = std::max(d, (a.inputs[k] - ipopt.inputs[k]).cwiseAbs().maxCoeff());
    }
    input.push_back(d);
  }
  void Report(benchmark::State& state, const std::string& name) const {
    state.counters[name + "_compared"] = static_cast<double>(objective.size());
    if (objective.empty()) return;  // no NaN: the counters are left out
    state.counters[name + "_obj_rel_diff_median"] = Median(objective);
    state.counters[name + "_obj_rel_diff_max"] =
        *std::max_element(objective.begin(), objective.end());
    state.counters[name + "_input_diff_median"] = Median(input);
    state.counters[name + "_input_diff_max"] = *std::max_element(input.begin(), input.end());
  }
};

// The largest difference between two controllers' half-planes (normals and offsets), each
// stage's rows matched as a set (near-equal distances may order the pieces differently).
double HalfPlaneDifference(const TrackingProblem& a, const TrackingProblem& b) {
  double d = 0.0;
  for (int k = 1; k <= a.horizon_steps(); ++k) {
    for (int j = 0; j < a.obstacle_rows(); ++j) {
      const HalfPlane& p = a.half_plane(k, j);
      double nearest = std::numeric_limits<double>::infinity();
      for (int i = 0; i < b.obstacle_rows(); ++i) {
        const HalfPlane& q = b.half_plane(k, i);
        nearest = std::min(nearest, std::max({std::abs(p.nx - q.nx), std::abs(p.ny - q.ny),
                                              std::abs(p.lb - q.lb)}));
      }
      d = std::max(d, nearest);
    }
  }
  return d;
}

void BM_SameProblems(benchmark::State& state) {
  enum { kSqp, kRti, kIpopt };
  std::unique_ptr<MpcController> c[3] = {MakeController(MpcBackend::kSqp, false),
                                         MakeController(MpcBackend::kSqp, true),
                                         MakeController(MpcBackend::kIpopt, false)};
  NoisyPlant plant;
  std::vector<double> cpu[3];
  Comparison sqp, rti, rti_usable;
  double halfplanes = 0.0;
  int rti_converged = 0, unusable = 0, different_halfplanes = 0;
  State x = State::Zero();
  int step = 0;
  Plan plan[3];
  auto restart = [&] {  // untimed, cold
    x = State::Zero();
    step = 0;
    for (auto& m : c) {
      m->Reset();
      m->NotifyApplied(Input::Zero());
    }
    for (int b = 0; b < 3; ++b) plan[b] = c[b]->Solve(x, 0.0);
  };
  restart();
  for (auto _ : state) {
    state.PauseTiming();
    if (step >= 329) restart();  // the end of the corridor
    // The SQP's plan drives the plant (the RTI's if the SQP's is unusable).
    const Plan& driver = IsUsable(plan[kSqp].status) ? plan[kSqp] : plan[kRti];
    const Input u = IsUsable(driver.status) ? driver.inputs.front() : Input::Zero();
    x = plant.Advance(x, u);
    for (auto& m : c) m->NotifyApplied(u);
    ++step;
    state.ResumeTiming();
    for (int b = 0; b < 3; ++b) {
      const double cpu0 = ThreadCpuSeconds();
      plan[b] = c[b]->Solve(x, 0.1 * step);
      cpu[b].push_back(ThreadCpuSeconds() - cpu0);
      if (!IsUsable(plan[b].status)) ++unusable;
    }
    const bool ipopt_ok = plan[kIpopt].status == SolveStatus::kConverged;
    if (ipopt_ok && plan[kSqp].status == SolveStatus::kConverged) sqp.Add(plan[kSqp], plan[kIpopt]);
    if (plan[kRti].status == SolveStatus::kConverged) ++rti_converged;
    if (ipopt_ok && plan[kRti].status == SolveStatus::kConverged) rti.Add(plan[kRti], plan[kIpopt]);
    if (ipopt_ok && IsUsable(plan[kRti].status)) rti_usable.Add(plan[kRti], plan[kIpopt]);
    const double hd = HalfPlaneDifference(c[kSqp]->problem(), c[kIpopt]->problem());
    halfplanes = std::max(halfplanes, hd);
    if (hd > 1e-6) ++different_halfplanes;
  }
  const double m_sqp = Median(cpu[kSqp]), m_rti = Median(cpu[kRti]), m_ipopt = Median(cpu[kIpopt]);
  state.counters["sqp_cpu_median_ms"] = 1e3 * m_sqp;
  state.counters["rti_cpu_median_ms"] = 1e3 * m_rti;
  state.counters["ipopt_cpu_median_ms"] = 1e3 * m_ipopt;
  state.counters["ipopt_over_sqp"] = m_ipopt / m_sqp;
  state.counters["ipopt_over_rti"] = m_ipopt / m_rti;
  state.counters["periods"] = static_cast<double>(cpu[kSqp].size());
  state.counters["rti_converged"] = rti_converged;
  state.counters["unusable"] = unusable;
  state.counters["sqp_ipopt_halfplane_diff_max"] = halfplanes;
  state.counters["sqp_ipopt_halfplanes_differ"] = different_halfplanes;  // periods, by > 1e-6
  sqp.Report(state, "sqp");
  rti.Report(state, "rti");
  rti_usable.Report(state, "rti_usable");
  std::fprintf(stderr,
               "same problems, %zu periods: CPU medians SQP %.3f ms, RTI %.3f ms, Ipopt %.3f ms; "
               "Ipopt/SQP %.1f, Ipopt/RTI %.1f\n",
               cpu[kSqp].size(), 1e3 * m_sqp, 1e3 * m_rti, 1e3 * m_ipopt, m_ipopt / m_sqp,
               m_ipopt / m_rti);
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
BENCHMARK(BM_SameProblems)->Iterations(658)->Unit(benchmark::kMillisecond);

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
    std::fprintf(stderr,
                 "%s: wall median %.3f ms vs %.3f ms (ratio %.1f), p99 %.3f vs %.3f; "
                 "cpu median %.3f vs %.3f (ratio %.1f), p99 %.3f vs %.3f\n",
                 what, a.median * 1e3, b.median * 1e3, a.median / b.median, a.p99 * 1e3,
                 b.p99 * 1e3, a.cpu_median * 1e3, b.cpu_median * 1e3, a.cpu_median / b.cpu_median,
                 a.cpu_p99 * 1e3, b.cpu_p99 * 1e3);
  };
  if (sqp && ipopt) line("ipopt vs sqp", *ipopt, *sqp);
  if (rti && ipopt) line("ipopt vs rti", *ipopt, *rti);
  return 0;
}
