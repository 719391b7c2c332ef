#include "recovery/run_io.hpp"

#include <algorithm>

#include "common/atomic_file.hpp"
#include "common/svg.hpp"

namespace dtmr::recovery {
namespace {

const std::vector<std::string> kColors{"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                       "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};

int RowOf(const std::vector<std::string>& rows, const std::string& name) {
  const auto it = std::find(rows.begin(), rows.end(), name);
  return it == rows.end() ? -1 : static_cast<int>(it - rows.begin());
}

}  // namespace

std::string DecisionsSvg(const sim::Scenario& scenario,
                         const std::vector<DecisionRecord>& decisions,
                         const std::vector<std::string>& labels, const std::string& title) {
  std::vector<std::string> rows = labels;
  rows.push_back("stop");
  const double t_end = decisions.empty() ? 1.0 : std::max(1.0, decisions.back().t);
  SvgCanvas canvas(0, t_end, -0.7, rows.size() - 0.3, 900, 40.0 * rows.size());
  canvas.Title(title);
  canvas.AxisLabels("t [s]", "");
  canvas.RowLabels(rows);
  const SvgStyle plausible{"#17becf", "#17becf", 1, 0.5, ""};
  const SvgStyle detection{"#1f4fb4", "#1f4fb4", 1, 1, ""};
  const SvgStyle chosen{"#d62728", "none", 1.5, 1, ""};
  for (const auto& d : decisions) {
    for (const auto& p : d.plausible) {
      const int r = RowOf(rows, p);
      if (r >= 0) canvas.Marker(d.t, r + 0.18, 3.2, plausible);
    }
    if (!d.detection.empty()) {
      const int r = RowOf(rows, d.detection);
      if (r >= 0) canvas.Marker(d.t, r, 2.2, detection);
    }
    int r = -1;
    if (d.stopped) {
      r = static_cast<int>(rows.size()) - 1;
    } else if (const auto* spec = scenario.FindController(d.chosen)) {
      r = RowOf(rows, spec->model);
    }
    if (r >= 0) canvas.Marker(d.t, r - 0.18, 2.6, chosen);
  }
  canvas.LegendEntry("detection P(t)", detection);
  canvas.LegendEntry("plausible set", plausible);
  canvas.LegendEntry("chosen controller (row of its failure)", chosen);
  return canvas.ToString();
}

std::string ConfidenceSvg(const std::vector<DecisionRecord>& decisions,
                          const std::vector<std::string>& controllers, const std::string& title) {
  const double t_end = decisions.empty() ? 1.0 : std::max(1.0, decisions.back().t);
  SvgCanvas canvas(0, t_end, 0, 1, 900, 300);
  canvas.Title(title);
  canvas.AxisLabels("t [s]", "confidence Pr(c)");
  for (std::size_t c = 0; c < controllers.size(); ++c) {
    std::vector<std::pair<double, double>> line;
    for (const auto& d : decisions) {
      if (c < d.confidences.size()) line.emplace_back(d.t, d.confidences[c]);
    }
    const SvgStyle s{kColors[c % kColors.size()], "none", 2, 1, ""};
    canvas.Polyline(line, s);
    canvas.LegendEntry(controllers[c], s);
  }
  return canvas.ToString();
}

void WriteDecisions(const std::filesystem::path& dir, const sim::Scenario& scenario,
                    const RecoveryLoop& loop, const std::vector<std::string>& labels,
                    const std::string& title) {
  EnsureDirectory(dir);
  WriteFileAtomically(dir / "decisions.csv",
                      DecisionsCsv(loop.decisions(), loop.confidence_names()));
  WriteFileAtomically(dir / "decisions.svg",
                      DecisionsSvg(scenario, loop.decisions(), labels, title + ": decisions"));
  WriteFileAtomically(
      dir / "confidence.svg",
      ConfidenceSvg(loop.decisions(), loop.confidence_names(), title + ": controller confidence"));
}

}  // namespace dtmr::recovery
