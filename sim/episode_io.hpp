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

// Writes trajectory.csv, summary.json and trajectory.svg into `dir` (created if needed); each file
// is written atomically.
void WriteEpisode(const std::filesystem::path& dir, const Scenario& scenario,
                  const EpisodeResult& result, const std::string& title);

}  // namespace dtmr::sim
