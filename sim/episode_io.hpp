#pragma once
// Episode outputs (DESIGN.md contracts): RUN_DIR/trajectory.csv, RUN_DIR/summary.json and a
// plot of the map with the path (RUN_DIR/trajectory.svg).
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/runner.hpp"
#include "sim/scenario.hpp"

namespace dtmr::sim {

struct PlotPath {
  std::string label;
  std::string color;
  std::vector<geometry::Point2> points;
  geometry::Point2 collision{};
  bool collided = false;
  std::string dash;
};

// The map (workspace, obstacles with their names), the reference, start and goal, and each path
// (a cross where it collided). Returns the SVG text.
std::string PlotScenario(const Scenario& scenario, const std::vector<PlotPath>& paths,
                         const std::string& title);

PlotPath ToPlotPath(const EpisodeResult& result, const std::string& label,
                    const std::string& color);

nlohmann::json SummaryJson(const Scenario& scenario, const EpisodeResult& result);
std::string TrajectoryCsv(const EpisodeResult& result);

// RUN_DIR/plans.csv: `t,controller,k,x,y,theta`, every period's deployed plan x_p(0..N) (k = 0 is
// the observed state it was planned from), so that the deviation tubes can be re-checked against
// trajectory.csv and bounds.json without dtmr (README).
std::string PlansCsv(const EpisodeResult& result);
struct LoggedPlan {
  double t = 0;
  std::string controller;
  std::vector<mpc::State> states;  // k = 0..N
};
// Strict reader of plans.csv: the header, finite numbers, k = 0, 1, ... within each plan; every
// error is an InputError with the file, line and column.
std::vector<LoggedPlan> ParsePlans(const std::string& text, const std::string& file);

struct EpisodeFiles {
  bool plans = false;  // also plans.csv
};

// Writes trajectory.csv, summary.json and trajectory.svg (and plans.csv if asked) into `dir`
// (created if needed); each file is written atomically.
void WriteEpisode(const std::filesystem::path& dir, const Scenario& scenario,
                  const EpisodeResult& result, const std::string& title,
                  const EpisodeFiles& files = {});

}  // namespace dtmr::sim
