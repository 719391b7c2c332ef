#include "cli/campaign_report.hpp"

#include <algorithm>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/csv.hpp"
#include "common/statistics.hpp"
#include "common/svg.hpp"

namespace dtmr::cli {
namespace {

// A cell's rates and means, each with its 95% interval (nullopt: no data).
struct CellStatistics {
  long n = 0;
  Interval collided, goal, stuck, fail_safe;
  std::optional<Interval> time_to_goal, tracking_error, path_error;
  std::vector<std::optional<Interval>> laps;  // lap i over the episodes that completed it
  std::vector<long> lap_counts;
};

CellStatistics Summarise(const CampaignCell& cell) {
  CellStatistics s;
  long collided = 0, goal = 0, stuck = 0, fail_safe = 0;
  std::vector<double> times, tracking, path;
  std::vector<std::vector<double>> laps;
  for (const auto& r : cell.episodes) {
    ++s.n;
    collided += r.collided;
    goal += r.reached_goal;
    stuck += r.ended_stuck;
    fail_safe += r.fail_safe_steps > 0;
    if (r.reached_goal) times.push_back(r.time_to_goal);
    tracking.push_back(r.mean_tracking_error);
    path.push_back(r.mean_path_error);
    if (laps.size() < r.lap_path_errors.size()) laps.resize(r.lap_path_errors.size());
    for (std::size_t i = 0; i < r.lap_path_errors.size(); ++i)
      laps[i].push_back(r.lap_path_errors[i]);
  }
  const long n = std::max(1L, s.n);
  s.collided = WilsonInterval(collided, n);
  s.goal = WilsonInterval(goal, n);
  s.stuck = WilsonInterval(stuck, n);
  s.fail_safe = WilsonInterval(fail_safe, n);
  s.time_to_goal = MeanInterval(times);
  s.tracking_error = MeanInterval(tracking);
  s.path_error = MeanInterval(path);
  for (const auto& lap : laps) {
    s.laps.push_back(MeanInterval(lap));
    s.lap_counts.push_back(static_cast<long>(lap.size()));
  }
  return s;
}

std::string FormatFixed(double value, int digits) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << value;
  return os.str();
}

std::string Fmt(const std::optional<Interval>& i, int digits) {
  if (!i) return "-";
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << i->value << " [" << i->lo << ", " << i->hi
     << "]";
  return os.str();
}

// A statistic without data (no episode reached the goal) is three empty cells, never nan.
void CsvInterval(std::ostream& csv, const std::optional<Interval>& i) {
  if (!i) {
    csv << ",,,";
    return;
  }
  csv << ',' << FormatCell(i->value) << ',' << FormatCell(i->lo) << ',' << FormatCell(i->hi);
}

std::string LapMeans(const std::vector<double>& laps) {
  std::string out;
  for (const double e : laps) {
    if (!out.empty()) out += ';';
    out += FormatCell(e);
  }
  return out;
}

void AppendRuns(const CampaignCell& cell, std::ostream& runs) {
  for (const auto& r : cell.episodes) {
    runs << cell.failure << ',' << cell.policy << ',' << r.seed << ',' << r.collided << ','
         << r.reached_goal << ',' << (r.reached_goal ? FormatCell(r.time_to_goal) : "") << ','
         << FormatCell(r.min_clearance) << ',' << FormatCell(r.mean_tracking_error) << ','
         << r.fail_safe_steps << ',' << r.ended_stuck << ',' << FormatCell(r.mean_path_error) << ','
         << LapMeans(r.lap_path_errors) << '\n';
  }
}

// "| failure | policy | lap 1 | ... |" and its separator row.
void LapHeader(std::ostream& md, std::size_t laps) {
  md << "| failure | policy |";
  for (std::size_t i = 0; i < laps; ++i) md << " lap " << i + 1 << " |";
  md << "\n|---|---|";
  for (std::size_t i = 0; i < laps; ++i) md << "---|";
  md << '\n';
}

std::string LapTable(const CampaignReportInput& input, const std::vector<CellStatistics>& stats) {
  std::size_t laps = 0;
  for (const auto& s : stats) laps = std::max(laps, s.laps.size());
  std::ostringstream md;
  md << "\n## Path error per lap\n\nThe mean cross-track error of each lap [m], with its 95% "
        "interval, over the episodes that completed the lap (their number in parentheses).\n\n";
  LapHeader(md, laps);
  for (std::size_t c = 0; c < stats.size(); ++c) {
    md << "| " << input.cells[c].failure << " | " << input.cells[c].policy << " |";
    for (std::size_t i = 0; i < laps; ++i) {
      if (i < stats[c].laps.size()) {
        md << ' ' << Fmt(stats[c].laps[i], 4) << " (" << stats[c].lap_counts[i] << ") |";
      } else {
        md << " - |";
      }
    }
    md << '\n';
  }
  // The yardstick: each lap against the same lap of the nominal robot without correction.
  const auto nominal = std::find_if(input.cells.begin(), input.cells.end(), [](const auto& c) {
    return c.failure == "nominal" && c.policy == "none";
  });
  if (nominal == input.cells.end()) return md.str();
  const CellStatistics& ref = stats[nominal - input.cells.begin()];
  md << "\nEach lap's mean against the same lap of nominal / none:\n\n";
  LapHeader(md, laps);
  for (std::size_t c = 0; c < stats.size(); ++c) {
    md << "| " << input.cells[c].failure << " | " << input.cells[c].policy << " |";
    for (std::size_t i = 0; i < laps; ++i) {
      const bool both = i < stats[c].laps.size() && i < ref.laps.size() && ref.laps[i]->value > 0;
      md << ' ' << (both ? FormatFixed(stats[c].laps[i]->value / ref.laps[i]->value, 2) + "x" : "-")
         << " |";
    }
    md << '\n';
  }
  return md.str();
}

// One row per cell, the rates as markers on [0, 1] with their intervals as whiskers.
std::string Figure(const CampaignReportInput& input, const std::vector<CellStatistics>& stats) {
  const int rows = static_cast<int>(stats.size());
  SvgCanvas svg(0.0, 1.0, -0.6, rows - 0.4, 600, 26.0 * rows);
  svg.LeftMargin(190);
  svg.Title("Campaign: " + input.scenario_name + ", " + std::to_string(input.seeds) +
            " seeds per cell");
  svg.AxisLabels("rate (Wilson 95% interval)", "");
  std::vector<std::string> labels(rows);
  struct Series {
    const char* name;
    const char* colour;
    double offset;
    Interval CellStatistics::*rate;
  };
  const Series series[] = {{"collided", "#c0392b", 0.22, &CellStatistics::collided},
                           {"reached the goal", "#27ae60", 0.0, &CellStatistics::goal},
                           {"ended stuck", "#e67e22", -0.22, &CellStatistics::stuck}};
  for (const auto& s : series) {
    if (input.patrol && s.rate == &CellStatistics::goal) continue;
    SvgStyle style;
    style.stroke = s.colour;
    style.fill = s.colour;
    style.stroke_width = 2;
    svg.LegendEntry(s.name, style);
  }
  for (int c = 0; c < rows; ++c) {
    // The first cell at the top.
    const double y = rows - 1 - c;
    labels[rows - 1 - c] = input.cells[c].failure + " / " + input.cells[c].policy;
    for (const auto& s : series) {
      if (input.patrol && s.rate == &CellStatistics::goal) continue;
      const Interval& i = stats[c].*s.rate;
      SvgStyle style;
      style.stroke = s.colour;
      style.fill = s.colour;
      style.stroke_width = 2;
      svg.Polyline({{i.lo, y + s.offset}, {i.hi, y + s.offset}}, style);
      svg.Marker(i.value, y + s.offset, 4, style);
    }
  }
  svg.RowLabels(std::move(labels));
  return svg.ToString();
}

}  // namespace

void WriteCampaignReport(const std::filesystem::path& dir, const CampaignReport& report) {
  WriteFileAtomically(dir / "campaign.csv", report.csv);
  WriteFileAtomically(dir / "campaign.md", report.md);
  WriteFileAtomically(dir / "runs.csv", report.runs);
  WriteFileAtomically(dir / "campaign.svg", report.svg);
}

CampaignReport MakeCampaignReport(const CampaignReportInput& input) {
  std::vector<CellStatistics> stats;
  for (const auto& cell : input.cells) stats.push_back(Summarise(cell));
  CampaignReport report;
  std::ostringstream csv, md, runs;
  csv << "failure,policy,episodes,collision_rate,collision_lo,collision_hi,goal_rate,goal_lo,goal_"
         "hi,time_to_goal,time_lo,time_hi,tracking_error,tracking_lo,tracking_hi,fail_safe_rate,"
         "fail_safe_lo,fail_safe_hi,stuck_rate,stuck_lo,stuck_hi,path_error,path_lo,path_hi,lap_"
         "path_errors\n";
  runs << "failure,policy,seed,collided,reached_goal,time_to_goal,min_clearance,mean_tracking_"
          "error,fail_safe_steps,ended_stuck,mean_path_error,lap_path_errors\n";
  md << "# Campaign: " << input.scenario_name << "\n\n"
     << input.seeds << " seeds per failure and policy (the same seeds for every policy), failure "
     << "onset " << input.onset << " s, safety check " << input.safety_check
     << ". Rates and means with 95% intervals (Wilson for rates, normal approximation for "
        "means). Stuck: under a fail-safe for the last "
     << sim::kStuckSeconds << " s, neither at the goal nor collided.\n\n"
     << "| failure | policy | collision rate | goal-reached rate | stuck rate | time to goal [s] "
        "| mean tracking error [m] | mean path error [m] | fail-safe used |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t c = 0; c < stats.size(); ++c) {
    const CampaignCell& cell = input.cells[c];
    const CellStatistics& s = stats[c];
    csv << cell.failure << ',' << cell.policy << ',' << s.n;
    for (const auto& i : {std::optional<Interval>(s.collided), std::optional<Interval>(s.goal),
                          s.time_to_goal, s.tracking_error, std::optional<Interval>(s.fail_safe),
                          std::optional<Interval>(s.stuck), s.path_error}) {
      CsvInterval(csv, i);
    }
    std::vector<double> lap_means;
    for (const auto& lap : s.laps)
      lap_means.push_back(lap ? lap->value : std::numeric_limits<double>::quiet_NaN());
    csv << ',' << LapMeans(lap_means) << '\n';
    md << "| " << cell.failure << " | " << cell.policy << " | " << Fmt(s.collided, 2) << " | "
       << Fmt(s.goal, 2) << " | " << Fmt(s.stuck, 2) << " | " << Fmt(s.time_to_goal, 1) << " | "
       << Fmt(s.tracking_error, 3) << " | " << Fmt(s.path_error, 3) << " | " << Fmt(s.fail_safe, 2)
       << " |\n";
    AppendRuns(cell, runs);
  }
  if (input.patrol) md << LapTable(input, stats);
  report.csv = csv.str();
  report.md = md.str();
  report.runs = runs.str();
  report.svg = Figure(input, stats);
  return report;
}

}  // namespace dtmr::cli
