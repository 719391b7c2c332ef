#include "sim/episode_io.hpp"

#include <cmath>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/csv.hpp"
#include "common/exact_double.hpp"
#include "common/input_error.hpp"
#include "common/svg.hpp"
#include "common/version.hpp"

namespace dtmr::sim {

std::string PlotScenario(const Scenario& scenario, const std::vector<PlotPath>& paths,
                         const std::string& title) {
  const auto& b = scenario.map.bounds();
  const double pad = 0.03 * std::max(b.xmax - b.xmin, b.ymax - b.ymin);
  SvgCanvas canvas(b.xmin - pad, b.xmax + pad, b.ymin - pad, b.ymax + pad, 1000);
  canvas.Title(title);
  auto to_pairs = [](const std::vector<geometry::Point2>& pts) {
    std::vector<std::pair<double, double>> out;
    out.reserve(pts.size());
    for (const auto& p : pts) out.emplace_back(p.x, p.y);
    return out;
  };
  canvas.Polygon(to_pairs(scenario.map.workspace()), {"#333333", "#fbfbf7", 2.0, 1.0, ""});
  for (std::size_t i = 0; i < scenario.map.obstacles().size(); ++i) {
    const auto& o = scenario.map.obstacles()[i];
    canvas.Polygon(to_pairs(o), {"#555555", "#9e9e9e", 1.0, 1.0, ""});
    if (i < scenario.obstacle_names.size()) {
      const auto box = geometry::BoundingBox(o);
      canvas.Text(0.5 * (box.xmin + box.xmax), 0.5 * (box.ymin + box.ymax),
                  scenario.obstacle_names[i], 10);
    }
  }
  SvgStyle ref{"#7a7aff", "none", 1.2, 0.9, "5,4"};
  canvas.Polyline(to_pairs(scenario.reference.points()), ref);
  canvas.LegendEntry("reference", ref);
  for (const auto& p : paths) {
    SvgStyle s{p.color, "none", 2.2, 1.0, p.dash};
    canvas.Polyline(to_pairs(p.points), s);
    canvas.LegendEntry(p.label + (p.collided ? " (collided)" : ""), s);
    if (p.collided) {
      const double d = 0.012 * (b.xmax - b.xmin);
      SvgStyle x{p.color, "none", 3.0, 1.0, ""};
      canvas.Polyline(
          {{p.collision.x - d, p.collision.y - d}, {p.collision.x + d, p.collision.y + d}}, x);
      canvas.Polyline(
          {{p.collision.x - d, p.collision.y + d}, {p.collision.x + d, p.collision.y - d}}, x);
    }
  }
  canvas.Circle(scenario.start[0], scenario.start[1], scenario.robot.radius,
                {"#1b7f1b", "#8fd18f", 1.5, 1.0, ""});
  canvas.Text(scenario.start[0],
              scenario.start[1] - scenario.robot.radius - 0.04 * (b.ymax - b.ymin), "start", 12);
  if (scenario.goal) {
    canvas.Circle(scenario.goal->x, scenario.goal->y, scenario.goal_tolerance,
                  {"#b8860b", "#ffe08a", 1.5, 1.0, ""});
    canvas.Text(scenario.goal->x,
                scenario.goal->y - scenario.goal_tolerance - 0.04 * (b.ymax - b.ymin), "goal", 12);
  }
  return canvas.ToString();
}

PlotPath ToPlotPath(const EpisodeResult& result, const std::string& label,
                    const std::string& color) {
  PlotPath p;
  p.label = label;
  p.color = color;
  for (const auto& x : result.fine_path) p.points.push_back({x[0], x[1]});
  p.collided = result.collided;
  p.collision = result.collision_point;
  return p;
}

nlohmann::json SummaryJson(const Scenario& scenario, const EpisodeResult& r) {
  nlohmann::json j;
  j["scenario"] = scenario.name;
  j["policy"] = r.policy;
  j["failure"] = r.failure;
  j["controller"] = r.controller;
  j["seed"] = r.seed;
  j["onset"] = r.onset;
  j["dtmr_version"] = Version();
  j["scenario_file"] = scenario.file;
  j["scenario_digest"] = scenario.digest;  // SHA-256 of the scenario file's bytes
  j["collided"] = r.collided;
  j["collision_time"] = r.collided ? nlohmann::json(r.collision_time) : nlohmann::json(nullptr);
  j["reached_goal"] = r.reached_goal;
  j["time_to_goal"] = r.reached_goal ? nlohmann::json(r.time_to_goal) : nlohmann::json(nullptr);
  j["min_clearance"] = r.min_clearance;
  j["mean_tracking_error"] = r.mean_tracking_error;
  j["mean_path_error"] = r.mean_path_error;
  if (!scenario.goal) j["lap_path_errors"] = r.lap_path_errors;
  j["fail_safe_steps"] = r.fail_safe_steps;
  j["ended_stuck"] = r.ended_stuck;
  j["unusable_plans"] = r.unusable_plans;
  j["steps"] = r.steps.size();
  j["end_time"] = r.end_time;
  return j;
}

std::string TrajectoryCsv(const EpisodeResult& r) {
  std::ostringstream os;
  os << "t,x,y,theta,v,omega,controller,obs_x,obs_y,obs_theta,pred_x,pred_y,pred_theta,clearance,"
        "status,fail_safe\n";
  for (const auto& s : r.steps) {
    os << FormatDouble(s.t) << ',' << FormatDouble(s.state[0]) << ',' << FormatDouble(s.state[1])
       << ',' << FormatDouble(s.state[2]) << ',' << FormatDouble(s.input[0]) << ','
       << FormatDouble(s.input[1]) << ',' << s.controller << ',' << FormatDouble(s.observed[0])
       << ',' << FormatDouble(s.observed[1]) << ',' << FormatDouble(s.observed[2]) << ',';
    if (s.predicted.size() > 1) {
      os << FormatDouble(s.predicted[1][0]) << ',' << FormatDouble(s.predicted[1][1]) << ','
         << FormatDouble(s.predicted[1][2]);
    } else {
      os << ",,";
    }
    os << ',' << FormatCell(s.clearance) << ',' << mpc::ToString(s.status) << ','
       << (s.fail_safe ? 1 : 0) << '\n';
  }
  return os.str();
}

std::string PlansCsv(const EpisodeResult& r) {
  std::ostringstream os;
  os << "t,controller,k,x,y,theta\n";
  for (const auto& s : r.steps) {
    for (std::size_t k = 0; k < s.predicted.size(); ++k) {
      const auto& x = s.predicted[k];
      os << FormatDouble(s.t) << ',' << s.controller << ',' << k << ',' << FormatDouble(x[0]) << ','
         << FormatDouble(x[1]) << ',' << FormatDouble(x[2]) << '\n';
    }
  }
  return os.str();
}

std::vector<LoggedPlan> ParsePlans(const std::string& text, const std::string& file) {
  const CsvTable table = CsvTable::Parse(text, file);
  const std::size_t ct = table.Column("t"), cc = table.Column("controller"), ck = table.Column("k"),
                    cx = table.Column("x"), cy = table.Column("y"), cth = table.Column("theta");
  std::vector<LoggedPlan> plans;
  for (std::size_t row = 0; row < table.rows(); ++row) {
    const double k = table.Number(row, ck);
    const double t = table.Number(row, ct);
    if (k == 0) {
      plans.push_back({t, table.Cell(row, cc), {}});
    } else if (plans.empty() || k != static_cast<double>(plans.back().states.size()) ||
               t != plans.back().t || table.Cell(row, cc) != plans.back().controller) {
      throw InputError(
          file, table.Line(row), "k",
          "expected k = " + std::to_string(plans.empty() ? 0 : plans.back().states.size()) +
              " of the plan at t = " +
              (plans.empty() ? std::string("?") : FormatDouble(plans.back().t)));
    }
    plans.back().states.emplace_back(table.Number(row, cx), table.Number(row, cy),
                                     table.Number(row, cth));
  }
  return plans;
}

void WriteEpisode(const std::filesystem::path& dir, const Scenario& scenario,
                  const EpisodeResult& result, const std::string& title,
                  const EpisodeFiles& files) {
  EnsureDirectory(dir);
  WriteFileAtomically(dir / "trajectory.csv", TrajectoryCsv(result));
  if (files.plans) WriteFileAtomically(dir / "plans.csv", PlansCsv(result));
  WriteFileAtomically(dir / "summary.json", SummaryJson(scenario, result).dump(2) + "\n");
  const std::string color = result.collided ? "#d62728" : "#1f77b4";
  WriteFileAtomically(
      dir / "trajectory.svg",
      PlotScenario(scenario,
                   {ToPlotPath(result, result.controller + " under " + result.failure, color)},
                   title));
}

}  // namespace dtmr::sim
