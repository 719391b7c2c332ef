// Strict scenario loading: every bad-input case is an InputError naming file, line and key.
#include "sim/scenario.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "common/input_error.hpp"

namespace dtmr::sim {
namespace {

// Line numbers below refer to this text (line 1 is "dt: 0.1").
const std::string kBase = R"(dt: 0.1
horizon: 2.0
duration: 20
robot: {radius: 0.2, v_max: 1.0, omega_max: 1.0}
start: [0, 0, 0]
goal: [8, 0]
workspace: [[-1, -3], [9, -3], [9, 3], [-1, 3]]
obstacles:
  - [[3, 1], [4, 1], [4, 2], [3, 2]]
  - [[5, -2], [6, -2], [6, -1]]
failures:
  f1: {type: steering_loss, fraction: 0.3}
controllers:
  c0: {type: pure_pursuit, model: nominal}
  c1: {type: pure_pursuit, model: f1, params: {lookahead: 0.8}}
)";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return text.replace(pos, from.size(), to);
}

std::string ErrorOf(const std::string& text) {
  try {
    ParseScenario(text, "bad.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ScenarioTest, LoadsTheBaseScenario) {
  const Scenario s = ParseScenario(kBase, "ok.yaml");
  EXPECT_EQ(s.HorizonSteps(), 20);
  EXPECT_EQ(s.map.obstacles().size(), 2u);
  EXPECT_EQ(s.nominal_controller, "c0");
  ASSERT_NE(s.FindFailure("f1"), nullptr);
  EXPECT_DOUBLE_EQ(s.FindFailure("f1")->model.steering(), 0.7);
  EXPECT_EQ(s.FindController("c1")->params.at("lookahead"), 0.8);
  EXPECT_EQ(s.FailureNames(false), (std::vector<std::string>{"nominal", "f1"}));
}

TEST(ScenarioTest, UnknownTopLevelKey) {
  const auto msg = ErrorOf(kBase + "colour: red\n");
  EXPECT_EQ(msg.rfind("bad.yaml:16: key 'colour': unknown key (allowed: ", 0), 0u) << msg;
}

TEST(ScenarioTest, UnknownNestedKey) {
  const auto msg = ErrorOf(Replace(kBase, "omega_max: 1.0}", "omega_max: 1.0, mass: 3}"));
  EXPECT_EQ(
      msg,
      "bad.yaml:4: key 'robot.mass': unknown key (allowed: a_max, alpha_max, omega_max, radius, "
      "v_max)");
}

TEST(ScenarioTest, WrongTypeNumber) {
  EXPECT_EQ(ErrorOf(Replace(kBase, "dt: 0.1", "dt: fast")),
            "bad.yaml:1: key 'dt': expected a number, got 'fast'");
}

TEST(ScenarioTest, WrongTypeList) {
  EXPECT_EQ(ErrorOf(Replace(kBase, "start: [0, 0, 0]", "start: 0")),
            "bad.yaml:5: key 'start': expected a list of 3 numbers");
}

TEST(ScenarioTest, NonFiniteNumber) {
  EXPECT_EQ(ErrorOf(Replace(kBase, "duration: 20", "duration: .inf")),
            "bad.yaml:3: key 'duration': '.inf' is not a finite number");
}

TEST(ScenarioTest, NonFiniteVertex) {
  EXPECT_EQ(ErrorOf(Replace(kBase, "[[3, 1], [4, 1]", "[[3, 1], [.nan, 1]")),
            "bad.yaml:9: key 'obstacles[0][1][0]': '.nan' is not a finite number");
}

TEST(ScenarioTest, PolygonNotSimple) {
  EXPECT_EQ(ErrorOf(Replace(kBase, "[[3, 1], [4, 1], [4, 2], [3, 2]]",
                            "[[3, 1], [4, 2], [4, 1], [3, 2]]")),
            "bad.yaml:9: key 'obstacles[0]': obstacle 0 is not simple (its edges cross, touch or "
            "repeat a vertex)");
}

TEST(ScenarioTest, PolygonNotCounterClockwise) {
  EXPECT_EQ(ErrorOf(Replace(kBase, "[[-1, -3], [9, -3], [9, 3], [-1, 3]]",
                            "[[-1, -3], [-1, 3], [9, 3], [9, -3]]")),
            "bad.yaml:7: key 'workspace': workspace is not counter-clockwise (list its vertices "
            "anticlockwise)");
}

TEST(ScenarioTest, ObstacleOutsideWorkspace) {
  EXPECT_EQ(ErrorOf(Replace(kBase, "[[5, -2], [6, -2], [6, -1]]", "[[5, -2], [6, -4], [6, -1]]")),
            "bad.yaml:10: key 'obstacles[1]': obstacle 1 is outside the workspace (vertex 1 at (6, "
            "-4))");
}

TEST(ScenarioTest, StartInsideObstacle) {
  EXPECT_EQ(ErrorOf(Replace(kBase, "start: [0, 0, 0]", "start: [3.5, 1.5, 0]")),
            "bad.yaml:5: key 'start': start is inside an obstacle or outside the workspace");
}

TEST(ScenarioTest, StartWithinRobotRadiusOfObstacle) {
  EXPECT_EQ(ErrorOf(Replace(kBase, "start: [0, 0, 0]", "start: [2.9, 1.5, 0]")),
            "bad.yaml:5: key 'start': start is within the robot radius of an obstacle or wall "
            "(clearance 0.10000000000000009 m <= radius 0.2 m)");
}

TEST(ScenarioTest, UnknownFailureType) {
  EXPECT_EQ(ErrorOf(Replace(kBase, "type: steering_loss", "type: gremlins")),
            "bad.yaml:12: key 'failures.f1.type': unknown failure type 'gremlins' (known: "
            "steering_loss, speed_steering_loss, ice, wind, composite)");
}

TEST(ScenarioTest, FailureParameterOutOfRange) {
  EXPECT_EQ(ErrorOf(Replace(kBase, "fraction: 0.3", "fraction: 1.5")),
            "bad.yaml:12: key 'failures.f1.fraction': must be in [0, 0.95], got 1.5");
}

TEST(ScenarioTest, ControllerForUnknownFailure) {
  EXPECT_EQ(ErrorOf(Replace(kBase, "model: f1", "model: f9")),
            "bad.yaml:15: key 'controllers.c1.model': unknown failure 'f9'");
}

TEST(ScenarioTest, MissingRequiredKey) {
  EXPECT_EQ(ErrorOf(Replace(kBase, "horizon: 2.0\n", "")), "bad.yaml: key 'horizon': missing");
}

TEST(ScenarioTest, TrainingFocusIsAProbability) {
  const std::string base = kBase + "training: {episodes: 2, focus: 0.5}\n";
  EXPECT_EQ(ParseScenario(base, "ok.yaml").training.focus, 0.5);
  EXPECT_EQ(ParseScenario(kBase, "ok.yaml").training.focus, 0.0);
  EXPECT_EQ(ErrorOf(Replace(base, "focus: 0.5", "focus: 1.5")),
            "bad.yaml:16: key 'training.focus': must be in [0, 1], got 1.5");
}

TEST(ScenarioTest, PlanClassEdgesAreIncreasingLengths) {
  const std::string base = kBase + "training: {episodes: 2, plan_class_edges: [1.0, 2.5]}\n";
  EXPECT_EQ(ParseScenario(base, "ok.yaml").training.plan_class_edges,
            (std::vector<double>{1.0, 2.5}));
  EXPECT_TRUE(ParseScenario(kBase, "ok.yaml").training.plan_class_edges.empty());
  EXPECT_EQ(ErrorOf(Replace(base, "[1.0, 2.5]", "[2.5, 1.0]")),
            "bad.yaml:16: key 'training.plan_class_edges': expected strictly increasing reaches > "
            "0, got 1 at position 1");
  EXPECT_EQ(ErrorOf(Replace(base, "[1.0, 2.5]", "[]")),
            "bad.yaml:16: key 'training.plan_class_edges': expected a list of 1 to 8 reaches [m]");
}

TEST(ScenarioTest, HoldsNameMpcControllersOnceAndLeaveRoomForDriving) {
  const std::string base =
      Replace(kBase, "  c1: {type: pure_pursuit, model: f1, params: {lookahead: 0.8}}\n",
              "  c1: {type: pure_pursuit, model: f1, params: {lookahead: 0.8}}\n"
              "  c2: {type: mpc, model: f1, backend: sqp}\n") +
      "recovery: {holds: [c2]}\n";
  const Scenario s = ParseScenario(base, "ok.yaml");
  EXPECT_EQ(s.recovery.holds, (std::vector<std::string>{"c2"}));
  EXPECT_EQ(HoldControllerName("c2"), "hold-c2");
  EXPECT_TRUE(ParseScenario(kBase, "ok.yaml").recovery.holds.empty());
  EXPECT_EQ(ErrorOf(Replace(base, "[c2]", "[c1]")),
            "bad.yaml:17: key 'recovery.holds': 'c1' is not an MPC controller of this scenario");
  EXPECT_EQ(ErrorOf(Replace(base, "[c2]", "[c9]")),
            "bad.yaml:17: key 'recovery.holds': 'c9' is not an MPC controller of this scenario");
  EXPECT_EQ(ErrorOf(Replace(base, "[c2]", "[c2, c2]")),
            "bad.yaml:17: key 'recovery.holds': 'c2' is listed twice");
  EXPECT_EQ(ErrorOf(Replace(base, "[c2]", "c2")),
            "bad.yaml:17: key 'recovery.holds': expected a list of controller names");
  // The stop and each hold are drawn as often in training: 2 x 0.6 leaves no driving segment.
  EXPECT_EQ(ErrorOf(base + "training: {stop_probability: 0.6}\n"),
            "bad.yaml:18: key 'training.stop_probability': with 1 holds (each drawn as often as "
            "the stop) must be at most 0.5, got 0.6");
}

TEST(ScenarioTest, TheSafetyCheckIsNamed) {
  EXPECT_EQ(ParseScenario(kBase, "ok.yaml").recovery.safety_check, SafetyCheck::kHorizon);
  const std::string base = kBase + "recovery: {safety_check: backup}\n";
  EXPECT_EQ(ParseScenario(base, "ok.yaml").recovery.safety_check, SafetyCheck::kBackup);
  EXPECT_EQ(
      ParseScenario(Replace(base, "backup", "horizon-or-backup"), "ok.yaml").recovery.safety_check,
      SafetyCheck::kHorizonOrBackup);
  EXPECT_EQ(ErrorOf(Replace(base, "backup", "stop")),
            "bad.yaml:16: key 'recovery.safety_check': must be one of horizon, horizon-and-backup, "
            "backup, horizon-or-backup, got 'stop'");
}

TEST(ScenarioTest, TheDetectionConfirmationIsAWindowCount) {
  EXPECT_EQ(ParseScenario(kBase, "ok.yaml").recovery.detection_confirm, 1);
  const std::string base = kBase + "recovery: {detection_confirm: 3}\n";
  EXPECT_EQ(ParseScenario(base, "ok.yaml").recovery.detection_confirm, 3);
  EXPECT_NE(ErrorOf(Replace(base, "confirm: 3", "confirm: 0"))
                .find("bad.yaml:16: key 'recovery.detection_confirm'"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf(Replace(base, "confirm: 3", "confirm: 1.5")).find("key 'recovery.detection_confirm'"),
      std::string::npos);
}

// A name with bytes that are not UTF-8 would make every JSON file naming it unwritable (the
// JSON library throws when it writes): the scenario is rejected where it is read.
TEST(ScenarioTest, TextThatIsNotUtf8IsRejectedWithItsLineAndColumn) {
  const std::string bad = kBase + "name: \353ackal\n";  // 0xEB, a lead byte alone
  const std::string error = ErrorOf(bad);
  const int line = 1 + static_cast<int>(std::count(kBase.begin(), kBase.end(), '\n'));
  EXPECT_NE(error.find("bad.yaml:" + std::to_string(line) + ":"), std::string::npos) << error;
  EXPECT_NE(error.find("not UTF-8 text: byte 0xEB at column 7"), std::string::npos) << error;
  EXPECT_EQ(ParseScenario(kBase + "name: \xC3\xA9t\xC3\xA9\n", "ok.yaml").name,
            "\xC3\xA9t\xC3\xA9");
}

TEST(ScenarioTest, HeldSetsIsAWindowCountForBothSchemesOrEach) {
  const sim::Scenario plain = ParseScenario(kBase, "ok.yaml");
  EXPECT_EQ(plain.recovery.held_sets.knn, 1);
  EXPECT_EQ(plain.recovery.held_sets.boundary, 1);
  const std::string base = kBase + "recovery: {held_sets: 4}\n";
  const sim::Scenario both = ParseScenario(base, "ok.yaml");
  EXPECT_EQ(both.recovery.held_sets.knn, 4);
  EXPECT_EQ(both.recovery.held_sets.boundary, 4);
  const sim::Scenario each =
      ParseScenario(Replace(base, "held_sets: 4", "held_sets: {boundary: 2}"), "ok.yaml");
  EXPECT_EQ(each.recovery.held_sets.knn, 1);
  EXPECT_EQ(each.recovery.held_sets.boundary, 2);
  EXPECT_NE(
      ErrorOf(Replace(base, "sets: 4", "sets: 0")).find("bad.yaml:16: key 'recovery.held_sets'"),
      std::string::npos);
  EXPECT_NE(ErrorOf(Replace(base, "sets: 4", "sets: {boundary: 0}"))
                .find("key 'recovery.held_sets.boundary'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Replace(base, "sets: 4", "sets: {svm: 2}")).find("svm"), std::string::npos);
}

TEST(ScenarioTest, EtaStarIsANumberOrAuto) {
  EXPECT_FALSE(ParseScenario(kBase, "ok.yaml").recovery.eta_star_auto);
  const std::string base = kBase + "recovery: {eta_star: 0.05}\n";
  EXPECT_EQ(ParseScenario(base, "ok.yaml").recovery.eta_star, 0.05);
  EXPECT_FALSE(ParseScenario(base, "ok.yaml").recovery.eta_star_auto);
  EXPECT_TRUE(ParseScenario(Replace(base, "0.05", "auto"), "ok.yaml").recovery.eta_star_auto);
  EXPECT_EQ(ErrorOf(Replace(base, "0.05", "sometimes")),
            "bad.yaml:16: key 'recovery.eta_star': expected a number > 0 or 'auto', got "
            "'sometimes'");
  EXPECT_EQ(ErrorOf(Replace(base, "0.05", "-1")),
            "bad.yaml:16: key 'recovery.eta_star': must be > 0, got -1");
}

TEST(ScenarioTest, BalanceControllersIsABoolean) {
  EXPECT_FALSE(ParseScenario(kBase, "ok.yaml").training.balance_controllers);
  const std::string base = kBase + "training: {balance_controllers: true}\n";
  EXPECT_TRUE(ParseScenario(base, "ok.yaml").training.balance_controllers);
  EXPECT_NE(ErrorOf(Replace(base, "true", "often")).find("training.balance_controllers"),
            std::string::npos);
}

TEST(ScenarioTest, BoundarySupportShareIsAShareInZeroOne) {
  EXPECT_FALSE(ParseScenario(kBase, "ok.yaml").training.boundary_support_share.has_value());
  const std::string base = kBase + "training: {boundary_support_share: 0.05}\n";
  EXPECT_EQ(ParseScenario(base, "ok.yaml").training.boundary_support_share, 0.05);
  for (const char* bad : {"0", "1.5", "-0.1", "some"}) {
    EXPECT_NE(ErrorOf(Replace(base, "0.05", bad)).find("training.boundary_support_share"),
              std::string::npos)
        << bad;
  }
}

TEST(ScenarioTest, YamlSyntaxError) {
  EXPECT_EQ(ErrorOf(Replace(kBase, "goal: [8, 0]", "goal: [8, 0")).substr(0, 36),
            "bad.yaml:7: YAML syntax error: end o");
}

TEST(ScenarioTest, EmptyFile) {
  EXPECT_EQ(ErrorOf(""), "bad.yaml: empty scenario");
}

TEST(ScenarioTest, ShippedScenariosLoad) {
  for (const char* name : {"paper_sim", "jackal_lab", "jackal_ellipse"}) {
    const std::string path = std::string(DTMR_SOURCE_DIR) + "/scenarios/" + name + ".yaml";
    EXPECT_NO_THROW(LoadScenario(path)) << path;
  }
}

}  // namespace
}  // namespace dtmr::sim
