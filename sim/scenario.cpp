#include "sim/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "common/atomic_file.hpp"
#include "common/exact_double.hpp"
#include "common/input_error.hpp"
#include "common/utf8.hpp"
#include "geometry/clearance.hpp"
#include "proofs/sha256.hpp"

namespace dtmr::sim {
namespace {

// Strict access to a YAML document; every error names file, line and the dotted key path.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const YAML::Node& node, const std::string& key,
                         const std::string& reason) const {
    const int line = node.IsDefined() ? node.Mark().line + 1 : 0;
    throw InputError(file_, line, key, reason);
  }

  void ExpectMap(const YAML::Node& node, const std::string& key,
                 const std::set<std::string>& allowed) const {
    if (!node.IsMap()) Fail(node, key, "expected a mapping");
    for (const auto& entry : node) {
      const std::string name = entry.first.as<std::string>();
      if (!allowed.count(name)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        Fail(entry.first, Join(key, name), "unknown key (allowed: " + list + ")");
      }
    }
  }

  static std::string Join(const std::string& a, const std::string& b) {
    return a.empty() ? b : a + "." + b;
  }

  double Number(const YAML::Node& node, const std::string& key) const {
    if (!node.IsDefined()) Fail(node, key, "missing");
    if (!node.IsScalar()) Fail(node, key, "expected a number");
    const std::string text = node.Scalar();
    double value = 0;
    if (!ParseFiniteDouble(text, &value)) {
      static const std::set<std::string> non_finite{".inf", "-.inf", "+.inf",    ".nan",     ".NaN",
                                                    ".Inf", "-.Inf", ".INF",     "inf",      "-inf",
                                                    "nan",  "NaN",   "Infinity", "-Infinity"};
      if (non_finite.count(text)) Fail(node, key, "'" + text + "' is not a finite number");
      double parsed = 0;
      if (std::sscanf(text.c_str(), "%lf", &parsed) == 1 && !std::isfinite(parsed)) {
        Fail(node, key, "'" + text + "' is not a finite number");
      }
      Fail(node, key, "expected a number, got '" + text + "'");
    }
    return value;
  }

  double Positive(const YAML::Node& node, const std::string& key) const {
    const double v = Number(node, key);
    if (!(v > 0)) Fail(node, key, "must be > 0, got " + FormatDouble(v));
    return v;
  }

  double NonNegative(const YAML::Node& node, const std::string& key) const {
    const double v = Number(node, key);
    if (!(v >= 0)) Fail(node, key, "must be >= 0, got " + FormatDouble(v));
    return v;
  }

  double InRange(const YAML::Node& node, const std::string& key, double lo, double hi) const {
    const double v = Number(node, key);
    if (!(v >= lo && v <= hi)) {
      Fail(node, key,
           "must be in [" + FormatDouble(lo) + ", " + FormatDouble(hi) + "], got " +
               FormatDouble(v));
    }
    return v;
  }

  int Integer(const YAML::Node& node, const std::string& key, int lo, int hi) const {
    const double v = Number(node, key);
    if (v != std::floor(v) || v < lo || v > hi) {
      Fail(node, key,
           "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
               FormatDouble(v));
    }
    return static_cast<int>(v);
  }

  std::string String(const YAML::Node& node, const std::string& key) const {
    if (!node.IsDefined()) Fail(node, key, "missing");
    if (!node.IsScalar()) Fail(node, key, "expected a string");
    return node.Scalar();
  }

  bool Bool(const YAML::Node& node, const std::string& key) const {
    const std::string s = String(node, key);
    if (s == "true") return true;
    if (s == "false") return false;
    Fail(node, key, "expected true or false, got '" + s + "'");
  }

  std::vector<double> Vector(const YAML::Node& node, const std::string& key,
                             std::size_t size) const {
    if (!node.IsDefined()) Fail(node, key, "missing");
    if (!node.IsSequence() || node.size() != size) {
      Fail(node, key, "expected a list of " + std::to_string(size) + " numbers");
    }
    std::vector<double> out;
    for (std::size_t i = 0; i < size; ++i) {
      out.push_back(Number(node[i], key + "[" + std::to_string(i) + "]"));
    }
    return out;
  }

  geometry::Point2 Point(const YAML::Node& node, const std::string& key) const {
    const auto v = Vector(node, key, 2);
    return {v[0], v[1]};
  }

  geometry::Polygon2 Polygon(const YAML::Node& node, const std::string& key) const {
    if (!node.IsDefined()) Fail(node, key, "missing");
    if (!node.IsSequence()) Fail(node, key, "expected a list of [x, y] vertices");
    geometry::Polygon2 poly;
    for (std::size_t i = 0; i < node.size(); ++i) {
      poly.push_back(Point(node[i], key + "[" + std::to_string(i) + "]"));
    }
    if (poly.size() < 3) Fail(node, key, "a polygon needs at least 3 vertices");
    return poly;
  }

  const std::string& file() const { return file_; }

  // yaml-cpp keeps the last of two equal keys without a word: walk every mapping of the document
  // (through sequences, to `depth` levels) and refuse a key seen twice in one mapping, and a key
  // that is not a plain scalar. Aliases are walked where they are used; `budget` bounds the walk
  // so that nested aliases cannot make it exponential.
  void RejectDuplicateKeys(const YAML::Node& node, const std::string& key, int depth,
                           long* budget) const {
    if (--*budget < 0) Fail(node, key, "document too large (more than a million nodes)");
    if (depth > 64) Fail(node, key, "nested more than 64 levels deep");
    if (node.IsSequence()) {
      for (std::size_t i = 0; i < node.size(); ++i) {
        RejectDuplicateKeys(node[i], key + "[" + std::to_string(i) + "]", depth + 1, budget);
      }
    } else if (node.IsMap()) {
      std::map<std::string, int> seen;  // key -> line
      for (const auto& entry : node) {
        if (!entry.first.IsScalar()) Fail(entry.first, key, "a key must be a plain name");
        const std::string name = entry.first.Scalar();
        const int line = entry.first.Mark().line + 1;
        const auto [it, inserted] = seen.emplace(name, line);
        if (!inserted) {
          Fail(entry.first, Join(key, name),
               "duplicate key (first given on line " + std::to_string(it->second) + ")");
        }
        RejectDuplicateKeys(entry.second, Join(key, name), depth + 1, budget);
      }
    }
  }

 private:
  std::string file_;
};

// `extra` are keys the caller handles (e.g. `train` on a top-level failure).
mpc::FailureTransform ParseTransform(const Reader& r, const YAML::Node& node,
                                     const std::string& key,
                                     const std::set<std::string>& extra = {}) {
  const auto allowed = [&](std::set<std::string> keys) {
    keys.insert(extra.begin(), extra.end());
    return keys;
  };
  if (!node.IsMap()) r.Fail(node, key, "expected a mapping with a 'type'");
  const std::string type = r.String(node["type"], key + ".type");
  mpc::FailureTransform t;
  if (type == "steering_loss") {
    r.ExpectMap(node, key, allowed({"type", "fraction"}));
    t.type = mpc::FailureTransform::Type::kSteeringLoss;
    t.fraction = r.InRange(node["fraction"], key + ".fraction", 0.0, 0.95);
  } else if (type == "speed_steering_loss") {
    r.ExpectMap(node, key, allowed({"type", "gain"}));
    t.type = mpc::FailureTransform::Type::kSpeedSteeringLoss;
    t.gain = r.NonNegative(node["gain"], key + ".gain");
  } else if (type == "ice") {
    r.ExpectMap(node, key, allowed({"type", "spin_rate", "traction"}));
    t.type = mpc::FailureTransform::Type::kIce;
    t.spin_rate = r.Number(node["spin_rate"], key + ".spin_rate");
    t.traction = node["traction"] ? r.InRange(node["traction"], key + ".traction", 0.05, 1.0) : 1.0;
  } else if (type == "wind") {
    r.ExpectMap(node, key, allowed({"type", "velocity"}));
    t.type = mpc::FailureTransform::Type::kWind;
    const auto w = r.Vector(node["velocity"], key + ".velocity", 2);
    t.wind_x = w[0];
    t.wind_y = w[1];
  } else {
    r.Fail(node["type"], key + ".type",
           "unknown failure type '" + type +
               "' (known: steering_loss, speed_steering_loss, ice, wind, composite)");
  }
  return t;
}

FailureSpec ParseFailure(const Reader& r, const std::string& name, const YAML::Node& node,
                         const std::string& key, double v_max) {
  FailureSpec f;
  f.name = name;
  f.line = node.Mark().line + 1;
  if (!node.IsMap()) r.Fail(node, key, "expected a mapping with a 'type'");
  if (node["train"]) f.train = r.Bool(node["train"], key + ".train");
  const std::string type = r.String(node["type"], key + ".type");
  if (type == "composite") {
    r.ExpectMap(node, key, {"type", "parts", "train"});
    const YAML::Node parts = node["parts"];
    if (!parts.IsSequence() || parts.size() == 0) {
      r.Fail(parts, key + ".parts", "expected a non-empty list of failure transforms");
    }
    for (std::size_t i = 0; i < parts.size(); ++i) {
      f.transforms.push_back(
          ParseTransform(r, parts[i], key + ".parts[" + std::to_string(i) + "]"));
    }
  } else {
    f.transforms.push_back(ParseTransform(r, node, key, {"train"}));
  }
  for (const auto& t : f.transforms) {
    if (t.type == mpc::FailureTransform::Type::kSpeedSteeringLoss && t.gain * v_max >= 1.0) {
      r.Fail(node, key, "speed steering-loss gain * v_max must be < 1 (steering would reverse)");
    }
  }
  try {
    f.model = mpc::FailureModel::Compose(f.transforms);
  } catch (const std::invalid_argument& e) {
    r.Fail(node, key, e.what());
  }
  return f;
}

ControllerSpec ParseController(const Reader& r, const std::string& name, const YAML::Node& node,
                               const std::string& key) {
  ControllerSpec c;
  c.name = name;
  c.line = node.Mark().line + 1;
  r.ExpectMap(node, key, {"type", "model", "backend", "params"});
  const std::string type = r.String(node["type"], key + ".type");
  const auto parsed_type = ParseControllerType(type);
  if (!parsed_type) {
    r.Fail(node["type"], key + ".type",
           "unknown controller type '" + type + "' (known: mpc, pure_pursuit)");
  }
  c.type = *parsed_type;
  c.model = r.String(node["model"], key + ".model");
  if (node["backend"]) {
    const std::string backend = r.String(node["backend"], key + ".backend");
    if (c.type != ControllerType::kMpc)
      r.Fail(node["backend"], key + ".backend", "only an mpc has a back end");
    const auto parsed_backend = mpc::ParseMpcBackend(backend);
    if (!parsed_backend) {
      r.Fail(node["backend"], key + ".backend",
             "unknown back end '" + backend + "' (known: sqp, ipopt)");
    }
    c.backend = *parsed_backend;
  } else if (c.type == ControllerType::kMpc) {
    r.Fail(node, key + ".backend", "missing (sqp or ipopt)");
  }
  if (node["params"]) {
    const YAML::Node p = node["params"];
    if (!p.IsMap()) r.Fail(p, key + ".params", "expected a mapping of numbers");
    for (const auto& e : p) {
      const std::string pname = e.first.as<std::string>();
      c.params[pname] = r.Number(e.second, key + ".params." + pname);
      c.param_lines[pname] = e.first.Mark().line + 1;
    }
  }
  return c;
}

}  // namespace

const char* ToString(ControllerType type) {
  return type == ControllerType::kPurePursuit ? "pure_pursuit" : "mpc";
}

std::optional<ControllerType> ParseControllerType(std::string_view name) {
  for (ControllerType t : {ControllerType::kPurePursuit, ControllerType::kMpc}) {
    if (name == ToString(t)) return t;
  }
  return std::nullopt;
}

int Scenario::HorizonSteps() const {
  return static_cast<int>(std::lround(horizon / dt));
}

int Scenario::SafetyHorizonSteps() const {
  return recovery.safety_horizon > 0
             ? std::max(1, static_cast<int>(std::lround(recovery.safety_horizon / dt)))
             : HorizonSteps();
}

const FailureSpec* Scenario::FindFailure(const std::string& name) const {
  for (const auto& f : failures) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

std::string HoldControllerName(const std::string& controller) {
  return "hold-" + controller;
}

const ControllerSpec* Scenario::FindHeldController(const std::string& library_name) const {
  for (const auto& h : recovery.holds) {
    if (library_name == HoldControllerName(h)) return FindController(h);
  }
  return nullptr;
}

const ControllerSpec* Scenario::FindController(const std::string& name) const {
  for (const auto& c : controllers) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

mpc::FailureModel Scenario::ModelOf(const std::string& failure) const {
  if (failure == "nominal") return mpc::FailureModel();
  const FailureSpec* f = FindFailure(failure);
  if (!f) {
    std::string known = "nominal";
    for (const auto& g : failures) known += ", " + g.name;
    throw InputError(file, 0, "failures",
                     "unknown failure '" + failure + "' (known: " + known + ")");
  }
  return f->model;
}

std::vector<std::string> Scenario::FailureNames(bool training_only) const {
  std::vector<std::string> names{"nominal"};
  for (const auto& f : failures) {
    if (!training_only || f.train) names.push_back(f.name);
  }
  return names;
}

Scenario ParseScenario(const std::string& yaml_text, const std::string& file) {
  Reader r(file);
  // YAML is Unicode text; yaml-cpp passes other bytes through, and a name holding them would
  // make every JSON file that names it (certificates, trusted inputs, reports) unwritable.
  if (const std::size_t bad = FirstInvalidUtf8(yaml_text); bad != std::string::npos) {
    const std::size_t newline = bad == 0 ? std::string::npos : yaml_text.rfind('\n', bad - 1);
    const std::size_t column = newline == std::string::npos ? bad + 1 : bad - newline;
    const int line =
        1 + static_cast<int>(std::count(yaml_text.begin(), yaml_text.begin() + bad, '\n'));
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02X", static_cast<unsigned char>(yaml_text[bad]));
    throw InputError(
        file, line, "",
        "not UTF-8 text: byte " + std::string(hex) + " at column " + std::to_string(column));
  }
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw InputError(file, e.mark.line + 1, "", "YAML syntax error: " + e.msg);
  }
  if (!root.IsDefined() || root.IsNull()) throw InputError(file, 0, "", "empty scenario");
  long budget = 1000000;
  r.RejectDuplicateKeys(root, "", 0, &budget);
  r.ExpectMap(root, "",
              {"name",
               "description",
               "dt",
               "horizon",
               "duration",
               "substeps",
               "robot",
               "start",
               "goal",
               "goal_tolerance",
               "waypoints",
               "reference_speed",
               "reference",
               "workspace",
               "obstacles",
               "failures",
               "failure_onset",
               "controllers",
               "nominal_controller",
               "noise",
               "recovery",
               "training"});
  Scenario s;
  s.file = file;
  s.digest = proofs::Sha256Hex(yaml_text);
  s.name = root["name"] ? r.String(root["name"], "name") : file;
  if (root["description"]) s.description = r.String(root["description"], "description");
  s.dt = r.Positive(root["dt"], "dt");
  s.horizon = r.Positive(root["horizon"], "horizon");
  if (s.horizon < s.dt) r.Fail(root["horizon"], "horizon", "must be at least one dt");
  const double steps = s.horizon / s.dt;
  if (std::abs(steps - std::round(steps)) > 1e-9 * steps) {
    r.Fail(root["horizon"], "horizon", "must be a whole number of dt steps");
  }
  if (steps > Scenario::kMaxHorizonSteps) {
    r.Fail(root["horizon"], "horizon",
           "horizon / dt must be at most " + std::to_string(Scenario::kMaxHorizonSteps) +
               " steps, got " + FormatDouble(steps));
  }
  s.duration = r.Positive(root["duration"], "duration");
  if (root["substeps"])
    s.substeps = r.Integer(root["substeps"], "substeps", 1, Scenario::kMaxSubsteps);
  const auto check_episode_length = [&](const YAML::Node& node, const std::string& key,
                                        double duration) {
    const double periods = std::floor(duration / s.dt + 1e-9);
    if (periods < 1) r.Fail(node, key, "must be at least one dt");
    if (periods > Scenario::kMaxEpisodeSteps) {
      r.Fail(node, key,
             key + " / dt must be at most " + std::to_string(Scenario::kMaxEpisodeSteps) +
                 " control periods, got " + FormatDouble(periods));
    }
    if (periods * s.substeps > static_cast<double>(Scenario::kMaxEpisodeSubsteps)) {
      r.Fail(node, key,
             key + " / dt * substeps must be at most " +
                 std::to_string(Scenario::kMaxEpisodeSubsteps) + " plant sub-steps, got " +
                 FormatDouble(periods * s.substeps));
    }
  };
  check_episode_length(root["duration"], "duration", s.duration);

  const YAML::Node robot = root["robot"];
  if (!robot) r.Fail(root, "robot", "missing");
  r.ExpectMap(robot, "robot", {"radius", "v_max", "omega_max", "a_max", "alpha_max"});
  s.robot.radius = r.Positive(robot["radius"], "robot.radius");
  s.robot.v_max = r.Positive(robot["v_max"], "robot.v_max");
  s.robot.omega_max = r.Positive(robot["omega_max"], "robot.omega_max");
  if (robot["a_max"]) s.robot.a_max = r.Positive(robot["a_max"], "robot.a_max");
  if (robot["alpha_max"]) s.robot.alpha_max = r.Positive(robot["alpha_max"], "robot.alpha_max");

  const auto start = r.Vector(root["start"], "start", 3);
  s.start = mpc::State(start[0], start[1], start[2]);

  // Map.
  const geometry::Polygon2 workspace = r.Polygon(root["workspace"], "workspace");
  std::vector<geometry::Polygon2> obstacles;
  std::vector<YAML::Node> obstacle_nodes;
  if (root["obstacles"]) {
    const YAML::Node obs = root["obstacles"];
    if (!obs.IsSequence()) r.Fail(obs, "obstacles", "expected a list of polygons");
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const std::string key = "obstacles[" + std::to_string(i) + "]";
      if (obs[i].IsMap()) {
        r.ExpectMap(obs[i], key, {"name", "purpose", "polygon"});
        obstacles.push_back(r.Polygon(obs[i]["polygon"], key + ".polygon"));
        s.obstacle_names.push_back(obs[i]["name"] ? r.String(obs[i]["name"], key + ".name")
                                                  : "obstacle " + std::to_string(i));
        if (obs[i]["purpose"]) r.String(obs[i]["purpose"], key + ".purpose");
      } else {
        obstacles.push_back(r.Polygon(obs[i], key));
        s.obstacle_names.push_back("obstacle " + std::to_string(i));
      }
      obstacle_nodes.push_back(obs[i]);
    }
  }
  try {
    s.map = geometry::Map::Create(workspace, obstacles);
  } catch (const geometry::MapError& e) {
    const int i = e.obstacle_index();
    if (i < 0) r.Fail(root["workspace"], "workspace", e.what());
    r.Fail(obstacle_nodes[i], "obstacles[" + std::to_string(i) + "]", e.what());
  }
  {
    const geometry::ClearanceField field(s.map);
    const double c = field.Signed({s.start[0], s.start[1]});
    if (c <= s.robot.radius) {
      r.Fail(root["start"], "start",
             c < 0 ? "start is inside an obstacle or outside the workspace"
                   : "start is within the robot radius of an obstacle or wall (clearance " +
                         FormatDouble(c) + " m <= radius " + FormatDouble(s.robot.radius) + " m)");
    }
  }

  // Task: goal (+ waypoints) or a reference.
  if (root["goal"] && root["reference"]) {
    r.Fail(root["reference"], "reference", "give either 'goal' or 'reference', not both");
  }
  if (root["goal"]) {
    s.goal = r.Point(root["goal"], "goal");
    if (root["goal_tolerance"])
      s.goal_tolerance = r.Positive(root["goal_tolerance"], "goal_tolerance");
    const double speed = root["reference_speed"]
                             ? r.Positive(root["reference_speed"], "reference_speed")
                             : 0.8 * s.robot.v_max;
    std::vector<geometry::Point2> pts{{s.start[0], s.start[1]}};
    if (root["waypoints"]) {
      const YAML::Node w = root["waypoints"];
      if (!w.IsSequence()) r.Fail(w, "waypoints", "expected a list of [x, y]");
      for (std::size_t i = 0; i < w.size(); ++i) {
        pts.push_back(r.Point(w[i], "waypoints[" + std::to_string(i) + "]"));
      }
    }
    pts.push_back(*s.goal);
    for (std::size_t i = 1; i < pts.size(); ++i) {
      if (pts[i] == pts[i - 1])
        r.Fail(root["waypoints"], "waypoints", "consecutive points coincide");
    }
    s.reference = mpc::Reference::Path(pts, speed);
  } else if (root["reference"]) {
    const YAML::Node ref = root["reference"];
    r.ExpectMap(ref, "reference", {"type", "center", "semi_axes", "rotation", "period", "laps"});
    const std::string type = r.String(ref["type"], "reference.type");
    if (type != "ellipse")
      r.Fail(ref["type"], "reference.type",
             "unknown reference type '" + type + "' (known: ellipse)");
    const auto c = r.Point(ref["center"], "reference.center");
    const auto ax = r.Vector(ref["semi_axes"], "reference.semi_axes", 2);
    if (!(ax[0] > 0 && ax[1] > 0)) r.Fail(ref["semi_axes"], "reference.semi_axes", "must be > 0");
    const double rotation = ref["rotation"] ? r.Number(ref["rotation"], "reference.rotation") : 0.0;
    const double period = r.Positive(ref["period"], "reference.period");
    // Without `laps` the patrol has no goal: it lasts the scenario's duration.
    s.laps = ref["laps"] ? r.Positive(ref["laps"], "reference.laps") : 0.0;
    // The patrol starts at the ellipse point nearest to the start.
    const double phase =
        std::atan2((s.start[1] - c.y) / ax[1], (s.start[0] - c.x) / ax[0]) - rotation;
    s.reference = mpc::Reference::Ellipse(c, ax[0], ax[1], rotation, period, phase);
    if (root["goal_tolerance"] || root["waypoints"] || root["reference_speed"]) {
      r.Fail(root, "reference",
             "goal_tolerance, waypoints and reference_speed belong to a goal task");
    }
  } else {
    r.Fail(root, "goal", "missing: give 'goal' (with optional 'waypoints') or 'reference'");
  }

  // Failures.
  if (root["failures"]) {
    const YAML::Node fs = root["failures"];
    if (!fs.IsMap()) r.Fail(fs, "failures", "expected a mapping name -> {type, ...}");
    for (const auto& e : fs) {
      const std::string name = e.first.as<std::string>();
      if (name == "nominal")
        r.Fail(e.first, "failures.nominal", "'nominal' is implicit; do not list it");
      s.failures.push_back(ParseFailure(r, name, e.second, "failures." + name, s.robot.v_max));
    }
  }
  if (root["failure_onset"])
    s.failure_onset = r.NonNegative(root["failure_onset"], "failure_onset");

  // Controllers.
  if (!root["controllers"]) r.Fail(root, "controllers", "missing");
  {
    const YAML::Node cs = root["controllers"];
    if (!cs.IsMap() || cs.size() == 0) r.Fail(cs, "controllers", "expected a non-empty mapping");
    for (const auto& e : cs) {
      const std::string name = e.first.as<std::string>();
      if (name == "stop") {
        r.Fail(e.first, "controllers.stop",
               "'stop' is the built-in fail-safe controller; choose another name");
      }
      ControllerSpec c = ParseController(r, name, e.second, "controllers." + name);
      if (c.model != "nominal" && !s.FindFailure(c.model)) {
        r.Fail(e.second["model"], "controllers." + name + ".model",
               "unknown failure '" + c.model + "'");
      }
      s.controllers.push_back(std::move(c));
    }
  }
  if (root["nominal_controller"]) {
    s.nominal_controller = r.String(root["nominal_controller"], "nominal_controller");
    if (!s.FindController(s.nominal_controller)) {
      r.Fail(root["nominal_controller"], "nominal_controller",
             "unknown controller '" + s.nominal_controller + "'");
    }
  } else {
    for (const auto& c : s.controllers) {
      if (c.model == "nominal") {
        s.nominal_controller = c.name;
        break;
      }
    }
    if (s.nominal_controller.empty()) {
      r.Fail(root["controllers"], "nominal_controller",
             "no controller has model 'nominal'; name one with 'nominal_controller'");
    }
  }

  if (root["noise"]) {
    const YAML::Node n = root["noise"];
    r.ExpectMap(n, "noise", {"process_xy", "process_theta", "measurement_xy", "measurement_theta"});
    if (n["process_xy"]) s.noise.process_xy = r.NonNegative(n["process_xy"], "noise.process_xy");
    if (n["process_theta"])
      s.noise.process_theta = r.NonNegative(n["process_theta"], "noise.process_theta");
    if (n["measurement_xy"])
      s.noise.measurement_xy = r.NonNegative(n["measurement_xy"], "noise.measurement_xy");
    if (n["measurement_theta"])
      s.noise.measurement_theta = r.NonNegative(n["measurement_theta"], "noise.measurement_theta");
  }
  if (root["recovery"]) {
    const YAML::Node n = root["recovery"];
    r.ExpectMap(
        n, "recovery",
        {"gamma", "eta_star", "p_meet_given_good", "p_meet_given_bad", "neighbors",
         "deviation_steps", "boundary_radius", "safety_horizon", "false_alarm", "plausible_alpha",
         "dwell", "holds", "safety_check", "detection_confirm", "held_sets"});
    if (n["safety_check"]) {
      const std::string name = r.String(n["safety_check"], "recovery.safety_check");
      const auto check = ParseSafetyCheck(name);
      if (!check) {
        r.Fail(n["safety_check"], "recovery.safety_check",
               "must be one of " + SafetyCheckNames() + ", got '" + name + "'");
      }
      s.recovery.safety_check = *check;
    }
    if (n["holds"]) {
      const YAML::Node h = n["holds"];
      if (!h.IsSequence()) r.Fail(h, "recovery.holds", "expected a list of controller names");
      for (const auto& e : h) {
        const std::string name = r.String(e, "recovery.holds");
        const ControllerSpec* c = s.FindController(name);
        if (!c || c->type != ControllerType::kMpc) {
          r.Fail(e, "recovery.holds", "'" + name + "' is not an MPC controller of this scenario");
        }
        if (std::find(s.recovery.holds.begin(), s.recovery.holds.end(), name) !=
            s.recovery.holds.end()) {
          r.Fail(e, "recovery.holds", "'" + name + "' is listed twice");
        }
        if (s.FindController(HoldControllerName(name))) {
          r.Fail(e, "recovery.holds",
                 "a controller is already named '" + HoldControllerName(name) + "'");
        }
        s.recovery.holds.push_back(name);
      }
    }
    if (n["false_alarm"]) {
      s.recovery.false_alarm = r.InRange(n["false_alarm"], "recovery.false_alarm", 0.0, 1.0);
    }
    if (n["plausible_alpha"]) {
      s.recovery.plausible_alpha =
          r.InRange(n["plausible_alpha"], "recovery.plausible_alpha", 1e-6, 0.999999);
    }
    if (n["dwell"]) s.recovery.dwell = r.NonNegative(n["dwell"], "recovery.dwell");
    if (n["detection_confirm"]) {
      s.recovery.detection_confirm =
          r.Integer(n["detection_confirm"], "recovery.detection_confirm", 1, 1000);
    }
    if (const YAML::Node h = n["held_sets"]) {
      if (h.IsMap()) {
        r.ExpectMap(h, "recovery.held_sets", {"knn", "boundary"});
        if (h["knn"]) {
          s.recovery.held_sets.knn = r.Integer(h["knn"], "recovery.held_sets.knn", 1, 1000);
        }
        if (h["boundary"]) {
          s.recovery.held_sets.boundary =
              r.Integer(h["boundary"], "recovery.held_sets.boundary", 1, 1000);
        }
      } else {
        const int both = r.Integer(h, "recovery.held_sets", 1, 1000);
        s.recovery.held_sets = {both, both};
      }
    }
    if (n["gamma"]) s.recovery.gamma = r.InRange(n["gamma"], "recovery.gamma", 0.0, 1.0);
    if (n["eta_star"]) {
      double unused = 0;
      if (n["eta_star"].IsScalar() && n["eta_star"].Scalar() == "auto") {
        s.recovery.eta_star_auto = true;
      } else if (n["eta_star"].IsScalar() && !ParseFiniteDouble(n["eta_star"].Scalar(), &unused)) {
        r.Fail(n["eta_star"], "recovery.eta_star",
               "expected a number > 0 or 'auto', got '" + n["eta_star"].Scalar() + "'");
      } else {
        s.recovery.eta_star = r.Positive(n["eta_star"], "recovery.eta_star");
      }
    }
    if (n["p_meet_given_good"])
      s.recovery.p_meet_given_good =
          r.InRange(n["p_meet_given_good"], "recovery.p_meet_given_good", 0.001, 0.999);
    if (n["p_meet_given_bad"])
      s.recovery.p_meet_given_bad =
          r.InRange(n["p_meet_given_bad"], "recovery.p_meet_given_bad", 0.001, 0.999);
    if (n["neighbors"])
      s.recovery.neighbors = r.Integer(n["neighbors"], "recovery.neighbors", 1, 100000);
    if (n["deviation_steps"]) {
      s.recovery.deviation_steps =
          r.Integer(n["deviation_steps"], "recovery.deviation_steps", 1, 1000);
    }
    if (n["boundary_radius"]) {
      s.recovery.boundary_radius = r.NonNegative(n["boundary_radius"], "recovery.boundary_radius");
    }
    if (n["safety_horizon"]) {
      s.recovery.safety_horizon = r.NonNegative(n["safety_horizon"], "recovery.safety_horizon");
      if (s.recovery.safety_horizon > s.horizon) {
        r.Fail(n["safety_horizon"], "recovery.safety_horizon", "must not exceed the horizon");
      }
    }
    if (!(s.recovery.p_meet_given_good > s.recovery.p_meet_given_bad)) {
      r.Fail(n, "recovery.p_meet_given_good", "must exceed p_meet_given_bad");
    }
  }
  // Segment lengths default to ranges that outlast the horizon (sim/scenario.hpp).
  s.training.dwell = {2.0, s.horizon + 2.0};
  s.training.stop_dwell = {1.0, s.horizon + 1.0};
  if (root["training"]) {
    const YAML::Node n = root["training"];
    r.ExpectMap(n, "training",
                {"episodes", "calibration_episodes", "start_jitter_xy", "start_jitter_theta",
                 "duration", "dwell", "stop_probability", "stop_dwell", "onset", "focus",
                 "plan_class_edges", "balance_controllers", "boundary_support_share"});
    auto& t = s.training;
    if (n["episodes"]) t.episodes = r.Integer(n["episodes"], "training.episodes", 1, 1000000);
    if (n["calibration_episodes"]) {
      t.calibration_episodes =
          r.Integer(n["calibration_episodes"], "training.calibration_episodes", 1, 1000000);
    }
    if (n["start_jitter_xy"])
      t.start_jitter_xy = r.NonNegative(n["start_jitter_xy"], "training.start_jitter_xy");
    if (n["start_jitter_theta"])
      t.start_jitter_theta = r.NonNegative(n["start_jitter_theta"], "training.start_jitter_theta");
    if (n["duration"]) {
      t.duration = r.Positive(n["duration"], "training.duration");
      check_episode_length(n["duration"], "training.duration", t.duration);
    }
    auto range = [&](const char* key, std::array<double, 2>* out, bool positive) {
      if (!n[key]) return;
      const std::string k = std::string("training.") + key;
      const auto v = r.Vector(n[key], k, 2);
      if (!(v[0] <= v[1]) || v[0] < 0 || (positive && v[0] <= 0)) {
        r.Fail(n[key], k,
               std::string("expected [min, max] with ") + (positive ? "0 < " : "0 <= ") +
                   "min <= max, got [" + FormatDouble(v[0]) + ", " + FormatDouble(v[1]) + "]");
      }
      *out = {v[0], v[1]};
    };
    range("dwell", &t.dwell, true);
    range("stop_dwell", &t.stop_dwell, true);
    range("onset", &t.onset, false);
    if (n["stop_probability"]) {
      t.stop_probability = r.InRange(n["stop_probability"], "training.stop_probability", 0.0, 1.0);
    }
    // Each hold is drawn as often as the stop (recovery/training_episode.cpp).
    const double fail_safe = t.stop_probability * (1.0 + s.recovery.holds.size());
    if (!s.recovery.holds.empty() && fail_safe > 1.0) {
      r.Fail(n["stop_probability"] ? n["stop_probability"] : n, "training.stop_probability",
             "with " + std::to_string(s.recovery.holds.size()) +
                 " holds (each drawn as often as the stop) must be at most " +
                 FormatDouble(1.0 / (1.0 + s.recovery.holds.size())) + ", got " +
                 FormatDouble(t.stop_probability));
    }
    if (n["focus"]) t.focus = r.InRange(n["focus"], "training.focus", 0.0, 1.0);
    if (n["balance_controllers"]) {
      t.balance_controllers = r.Bool(n["balance_controllers"], "training.balance_controllers");
    }
    if (n["boundary_support_share"]) {
      const YAML::Node v = n["boundary_support_share"];
      t.boundary_support_share = r.Number(v, "training.boundary_support_share");
      if (!(*t.boundary_support_share > 0 && *t.boundary_support_share <= 1)) {
        r.Fail(v, "training.boundary_support_share",
               "must be in (0, 1], got " + FormatDouble(*t.boundary_support_share));
      }
    }
    if (n["plan_class_edges"]) {
      const YAML::Node e = n["plan_class_edges"];
      if (!e.IsSequence() || e.size() < 1 || e.size() > 8) {
        r.Fail(e, "training.plan_class_edges", "expected a list of 1 to 8 reaches [m]");
      }
      t.plan_class_edges = r.Vector(e, "training.plan_class_edges", e.size());
      for (std::size_t i = 0; i < t.plan_class_edges.size(); ++i) {
        const double v = t.plan_class_edges[i];
        if (!(v > 0) || (i > 0 && !(v > t.plan_class_edges[i - 1]))) {
          r.Fail(e, "training.plan_class_edges",
                 "expected strictly increasing reaches > 0, got " + FormatDouble(v) +
                     " at position " + std::to_string(i));
        }
      }
    }
  }
  return s;
}

Scenario LoadScenario(const std::string& path) {
  return ParseScenario(ReadFileToString(path), path);
}

}  // namespace dtmr::sim
