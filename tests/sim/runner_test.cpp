#include "sim/runner.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <limits>

#include "common/atomic_file.hpp"
#include "common/input_error.hpp"
#include "geometry/clearance.hpp"
#include "sim/controller_factory.hpp"
#include "sim/episode_io.hpp"
#include "sim/scenario.hpp"

namespace dtmr::sim {
namespace {

// Drives one constant input throughout (no feedback), to test the runner on its own.
class ConstantPolicy final : public Policy {
 public:
  explicit ConstantPolicy(mpc::Input u) : u_(u) {}
  std::string name() const override { return "constant"; }
  Action Act(const mpc::State&, double) override {
    Action a;
    a.input = u_;
    a.controller = "constant";
    a.plan.status = mpc::SolveStatus::kConverged;
    return a;
  }

 private:
  mpc::Input u_;
};

Scenario Corridor(const std::string& extra, int substeps, double dt) {
  return ParseScenario("dt: " + std::to_string(dt) + "\nhorizon: " + std::to_string(dt) +
                           "\nduration: 10\nsubsteps: " + std::to_string(substeps) + R"(
robot: {radius: 0.05, v_max: 1.0, omega_max: 1.0}
start: [0, 0, 0]
goal: [6, 0]
goal_tolerance: 0.2
workspace: [[-1, -2], [8, -2], [8, 2], [-1, 2]]
controllers:
  c0: {type: pure_pursuit, model: nominal}
)" + extra,
                       "corridor.yaml");
}

TEST(RunnerTest, DetectsACollisionBetweenSamples) {
  // A 4 cm wall across the corridor at x = 2.5. With dt = 1 s and one sub-step the samples are at
  // x = 0, 1, 2, 3, ...: none is near the wall, but the chord from 2 to 3 crosses it.
  const std::string wall = "obstacles:\n  - [[2.48, -2], [2.52, -2], [2.52, 2], [2.48, 2]]\n";
  const Scenario s = Corridor(wall, 1, 1.0);
  ConstantPolicy policy(mpc::Input(1.0, 0.0));
  const EpisodeResult r = RunEpisode(s, policy, {});
  ASSERT_TRUE(r.collided);
  EXPECT_NEAR(r.collision_time, 2.0, 1e-12);
  EXPECT_NEAR(r.collision_point.x, 2.0, 1e-12);
  EXPECT_LT(r.min_clearance, 0.0);
  // Every sample on its own is clear of the wall.
  for (const auto& step : r.steps) EXPECT_GT(std::abs(step.state[0] - 2.5), 0.4);
}

TEST(RunnerTest, ReachesTheGoalInAFreeCorridor) {
  const Scenario s = Corridor("", 10, 0.1);
  auto c = MakeController(s, "c0");
  FixedControllerPolicy policy(*c, s.reference);
  const EpisodeResult r = RunEpisode(s, policy, {});
  EXPECT_FALSE(r.collided);
  EXPECT_TRUE(r.reached_goal);
  EXPECT_GT(r.time_to_goal, 5.0);
  EXPECT_LT(r.mean_path_error, 0.01);
}

TEST(RunnerTest, SameSeedSameBytesOtherSeedOtherBytes) {
  const Scenario s = LoadScenario(std::string(DTMR_SOURCE_DIR) + "/scenarios/paper_sim.yaml");
  auto run = [&](std::uint64_t seed) {
    auto c = MakeController(s, s.nominal_controller);
    FixedControllerPolicy policy(*c, s.reference);
    EpisodeOptions o;
    o.failure = "f2";
    o.seed = seed;
    o.duration = 8.0;
    const auto r = RunEpisode(s, policy, o);
    return TrajectoryCsv(r) + SummaryJson(s, r).dump();
  };
  const std::string a = run(7), b = run(7), c = run(8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(RunnerTest, FailureStartsAtItsOnset) {
  const Scenario s = Corridor("failures:\n  wind: {type: wind, velocity: [0, 0.5]}\n", 10, 0.1);
  ConstantPolicy policy(mpc::Input(0.5, 0.0));
  EpisodeOptions o;
  o.failure = "wind";
  o.onset = 1.0;
  o.duration = 2.0;
  const EpisodeResult r = RunEpisode(s, policy, o);
  ASSERT_EQ(r.steps.size(), 20u);
  EXPECT_DOUBLE_EQ(r.steps[10].state[1], 0.0);         // t = 1.0: not yet pushed
  EXPECT_NEAR(r.steps[19].state[1], 0.5 * 0.9, 1e-9);  // t = 1.9: pushed for 0.9 s
}

TEST(RunnerTest, WritesTheContractFiles) {
  const Scenario s = Corridor("", 10, 0.1);
  auto c = MakeController(s, "c0");
  FixedControllerPolicy policy(*c, s.reference);
  const EpisodeResult r = RunEpisode(s, policy, {});
  const auto dir = std::filesystem::temp_directory_path() / "dtmr_runner_test";
  std::filesystem::remove_all(dir);
  WriteEpisode(dir, s, r, "test");
  const std::string csv = ReadFileToString(dir / "trajectory.csv");
  EXPECT_EQ(csv.rfind("t,x,y,theta,v,omega,controller", 0), 0u);
  const auto summary = nlohmann::json::parse(ReadFileToString(dir / "summary.json"));
  for (const char* key :
       {"collided", "reached_goal", "time_to_goal", "min_clearance", "policy", "failure", "seed"}) {
    EXPECT_TRUE(summary.contains(key)) << key;
  }
  EXPECT_EQ(summary["reached_goal"], true);
  const std::string svg = ReadFileToString(dir / "trajectory.svg");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("<polyline"), std::string::npos);
  std::filesystem::remove_all(dir);
}

// The paper's claim for the shipped scenario: the nominal robot reaches the goal; without
// correction at least one failure drives it into an obstacle or a wall.
TEST(RunnerTest, PaperSimNominalReachesGoalAndAnUncorrectedFailureCollides) {
  const Scenario s = LoadScenario(std::string(DTMR_SOURCE_DIR) + "/scenarios/paper_sim.yaml");
  int collisions = 0;
  for (const auto& failure : s.FailureNames(false)) {
    auto c = MakeController(s, s.nominal_controller);
    FixedControllerPolicy policy(*c, s.reference);
    EpisodeOptions o;
    o.failure = failure;
    o.onset = s.failure_onset;
    const EpisodeResult r = RunEpisode(s, policy, o);
    if (failure == "nominal") {
      EXPECT_TRUE(r.reached_goal);
      EXPECT_FALSE(r.collided);
      EXPECT_GT(r.min_clearance, 0.0);
    } else {
      collisions += r.collided;
    }
  }
  EXPECT_GE(collisions, 1);
}

}  // namespace
}  // namespace dtmr::sim

namespace dtmr::sim {
namespace {

TEST(PlantTest, AccelerationLimitsShapeTheAppliedInputs) {
  const Scenario s = ParseScenario(R"(
dt: 0.1
horizon: 0.1
duration: 5
robot: {radius: 0.05, v_max: 1.0, omega_max: 1.0, a_max: 0.5, alpha_max: 2.0}
start: [0, 0, 0]
goal: [6, 0]
workspace: [[-1, -2], [8, -2], [8, 2], [-1, 2]]
controllers:
  c0: {type: pure_pursuit, model: nominal}
)",
                                   "accel.yaml");
  EXPECT_DOUBLE_EQ(s.robot.a_max, 0.5);
  EXPECT_DOUBLE_EQ(s.robot.alpha_max, 2.0);
  Plant plant(s, mpc::FailureModel(), 0.0, s.start, 7);
  // From rest a full-speed request ramps at 0.05 m/s per period; a full turn at 0.2 rad/s.
  for (int k = 1; k <= 5; ++k) {
    plant.Step(mpc::Input(1.0, 1.0));
    EXPECT_NEAR(plant.applied()[0], 0.05 * k, 1e-15);
    EXPECT_NEAR(plant.applied()[1], std::min(1.0, 0.2 * k), 1e-15);
  }
  // A stop request brakes at the same rate: braking has a length.
  plant.Step(mpc::Input::Zero());
  EXPECT_NEAR(plant.applied()[0], 0.2, 1e-15);
  EXPECT_NEAR(plant.applied()[1], 0.8, 1e-15);
}

}  // namespace
}  // namespace dtmr::sim

namespace dtmr::sim {
namespace {

TEST(ProgressTrackerTest, TheReferenceWaitsWhileTheRobotIsStopped) {
  const auto ref = mpc::Reference::Path({{0, 0}, {10, 0}, {10, 10}}, 2.0);
  ProgressTracker clock(ref);
  EXPECT_EQ(clock.Update({0, 0.1}), 0.0);
  EXPECT_NEAR(clock.Update({1.0, 0.2}), 1.0, 1e-12);
  EXPECT_NEAR(clock.ReferenceTime(), 0.5, 1e-12);
  // Stopped (or pushed back a little by wind): the clock holds.
  for (int k = 0; k < 50; ++k) EXPECT_NEAR(clock.Update({0.9, 0.2}), 1.0, 1e-12);
  EXPECT_NEAR(clock.ReferenceTime(), 0.5, 1e-12);
  // Near the corner the window keeps the progress on the branch it is on: a point 1.5 m from
  // the corner on the first leg is not projected onto the second leg.
  for (double x = 1.5; x <= 8.5; x += 0.5) clock.Update({x, 0.0});
  EXPECT_NEAR(clock.progress(), 8.5, 1e-12);
  // It never jumps more than kAhead per update, then turns the corner.
  EXPECT_NEAR(clock.Update({10.2, 1.0}), 8.5 + ProgressTracker::kAhead, 1e-12);
  EXPECT_NEAR(clock.Update({10.2, 1.0}), 11.0, 1e-12);
}

TEST(ScenarioTest, StopIsAReservedControllerName) {
  try {
    ParseScenario(R"(
dt: 0.1
horizon: 0.1
duration: 5
robot: {radius: 0.05, v_max: 1.0, omega_max: 1.0}
start: [0, 0, 0]
goal: [6, 0]
workspace: [[-1, -2], [8, -2], [8, 2], [-1, 2]]
controllers:
  stop: {type: pure_pursuit, model: nominal}
)",
                  "stop.yaml");
    FAIL() << "accepted a controller named stop";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("stop.yaml:10: key 'controllers.stop'"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace dtmr::sim

namespace dtmr::sim {
namespace {

TEST(EpisodeFilesTest, PlansCsvRoundTripsEveryPlanExactly) {
  const Scenario s = ParseScenario(R"(
dt: 0.1
horizon: 0.5
duration: 3
robot: {radius: 0.05, v_max: 1.0, omega_max: 1.0, a_max: 1.0, alpha_max: 2.0}
start: [0, 0, 0]
goal: [6, 1]
workspace: [[-1, -2], [8, -2], [8, 2], [-1, 2]]
controllers:
  c0: {type: mpc, model: nominal, backend: sqp}
)",
                                   "plans.yaml");
  auto c = MakeController(s, "c0");
  FixedControllerPolicy policy(*c, s.reference);
  const EpisodeResult r = RunEpisode(s, policy, {});
  const auto dir = std::filesystem::temp_directory_path() / "dtmr_plans_test";
  std::filesystem::remove_all(dir);
  WriteEpisode(dir, s, r, "plans", {.plans = true});
  const std::string text = ReadFileToString(dir / "plans.csv");
  EXPECT_EQ(text.rfind("t,controller,k,x,y,theta\n", 0), 0u);
  const auto plans = ParsePlans(text, "plans.csv");
  ASSERT_EQ(plans.size(), r.steps.size());
  for (std::size_t i = 0; i < plans.size(); ++i) {
    EXPECT_EQ(plans[i].t, r.steps[i].t);
    EXPECT_EQ(plans[i].controller, r.steps[i].controller);
    ASSERT_EQ(plans[i].states.size(), r.steps[i].predicted.size());
    for (std::size_t k = 0; k < plans[i].states.size(); ++k) {
      EXPECT_EQ(plans[i].states[k], r.steps[i].predicted[k]);  // bit for bit
    }
  }
  // A plan with a gap in k is an error naming the line.
  std::string bad = text;
  const auto pos = bad.find(",c0,1,");
  bad.replace(pos, 6, ",c0,2,");
  try {
    ParsePlans(bad, "plans.csv");
    FAIL() << "accepted a gap in k";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("plans.csv:3: key 'k'"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dtmr::sim

namespace dtmr::sim {
namespace {

// A patrol without `laps` has no goal: it runs for the duration, and each completed lap reports
// its own mean cross-track error. The robot drives a circle of radius 1.25 about the centre of a
// unit-circle reference, so every lap's path error is 0.25 m; 20 s at 1 rad/s is 3.18 laps.
TEST(RunnerTest, APatrolReportsThePathErrorOfEachCompletedLap) {
  const Scenario s = ParseScenario(R"(
dt: 0.1
horizon: 0.1
duration: 20
robot: {radius: 0.05, v_max: 2.0, omega_max: 2.0}
start: [1.25, 0, 1.5707963267948966]
reference: {type: ellipse, center: [0, 0], semi_axes: [1, 1], period: 6.283185307179586}
workspace: [[-2, -2], [2, -2], [2, 2], [-2, 2]]
controllers:
  c0: {type: pure_pursuit, model: nominal}
)",
                                   "patrol.yaml");
  ASSERT_FALSE(s.goal.has_value());
  ConstantPolicy policy(mpc::Input(1.25, 1.0));
  const EpisodeResult r = RunEpisode(s, policy, {});
  EXPECT_FALSE(r.collided);
  EXPECT_FALSE(r.reached_goal);
  EXPECT_NEAR(r.end_time, 20.0, 1e-9);
  ASSERT_EQ(r.lap_path_errors.size(), 3u);
  for (const double e : r.lap_path_errors) EXPECT_NEAR(e, 0.25, 1e-3);
  const auto json = SummaryJson(s, r);
  ASSERT_TRUE(json.contains("lap_path_errors"));
  EXPECT_EQ(json["lap_path_errors"].size(), 3u);
}

}  // namespace
}  // namespace dtmr::sim

namespace dtmr::sim {
namespace {

// The least distance from `p` to the boundary of obstacle `name` of `s`.
double DistanceToObstacle(const Scenario& s, const std::string& name, const geometry::Point2& p) {
  for (std::size_t i = 0; i < s.obstacle_names.size(); ++i) {
    if (s.obstacle_names[i] != name) continue;
    const auto& poly = s.map.obstacles()[i];
    double d = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < poly.size(); ++j) {
      d = std::min(d, geometry::PointSegmentDistance(p, poly[j], poly[(j + 1) % poly.size()]));
    }
    return d;
  }
  ADD_FAILURE() << "no obstacle named " << name;
  return 0;
}

// The designed phenomenon of scenarios/paper_sim.yaml (its header comment): under f1 the nominal
// NMPC c0 cannot take the bend at (6,-3) at speed and runs into the ledge; c1, tuned for f1,
// slows down before the bends and reaches the goal. benchmarks/RESULTS.md has the rates over 50
// seeds; this checks a few.
TEST(RunnerTest, PaperSimF1DrivesTheNominalControllerIntoTheLedgeAndTheMatchedOneThrough) {
  const Scenario s = LoadScenario(std::string(DTMR_SOURCE_DIR) + "/scenarios/paper_sim.yaml");
  for (const std::uint64_t seed : {1u, 2u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    EpisodeOptions o;
    o.failure = "f1";
    o.onset = s.failure_onset;
    o.seed = seed;
    auto c0 = MakeController(s, "c0");
    FixedControllerPolicy nominal(*c0, s.reference);
    const EpisodeResult uncorrected = RunEpisode(s, nominal, o);
    ASSERT_TRUE(uncorrected.collided);
    // The impact is on the ledge: the footprint's centre is one radius (plus the chord
    // tolerance) from it.
    EXPECT_LT(DistanceToObstacle(s, "ledge", uncorrected.collision_point), s.robot.radius + 0.05);
    auto c1 = MakeController(s, "c1");
    FixedControllerPolicy matched(*c1, s.reference);
    const EpisodeResult corrected = RunEpisode(s, matched, o);
    EXPECT_FALSE(corrected.collided);
    EXPECT_TRUE(corrected.reached_goal);
    EXPECT_GT(corrected.min_clearance, 0.1);
  }
}

}  // namespace
}  // namespace dtmr::sim
