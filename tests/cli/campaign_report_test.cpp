// The campaign report from hand-made episodes: the stuck rate, the path error per lap of a patrol
// (over the episodes that completed each lap) and each lap against nominal / none, the figure's
// rows. The end-to-end campaign is tests/cli/campaign_test.cpp.
#include "cli/campaign_report.hpp"

#include <gtest/gtest.h>

#include <iomanip>
#include <sstream>
#include <string>

#include "common/statistics.hpp"

namespace dtmr::cli {
namespace {

sim::EpisodeResult Patrol(std::vector<double> laps, bool stuck = false) {
  sim::EpisodeResult r;
  r.lap_path_errors = std::move(laps);
  r.ended_stuck = stuck;
  r.fail_safe_steps = stuck ? 50 : 0;
  double sum = 0;
  for (const double e : r.lap_path_errors) sum += e;
  r.mean_path_error = r.lap_path_errors.empty() ? 0 : sum / r.lap_path_errors.size();
  return r;
}

TEST(CampaignReportTest, APatrolReportsEachLapAgainstTheNominalRobot) {
  CampaignReportInput in;
  in.scenario_name = "ring";
  in.patrol = true;
  in.seeds = 2;
  in.safety_check = "backup";
  in.cells.push_back({"nominal", "none", {Patrol({0.01, 0.01, 0.01}), Patrol({0.03, 0.03})}});
  in.cells.push_back({"s30", "none", {Patrol({0.04, 0.08, 0.08}), Patrol({0.04, 0.08})}});
  sim::EpisodeResult braked = Patrol({0.02});  // used a fail-safe, and went on
  braked.fail_safe_steps = 7;
  in.cells.push_back({"s30", "full-knn", {Patrol({0.02, 0.02}, true), braked}});
  const CampaignReport report = MakeCampaignReport(in);
  // Lap 2 of nominal / none: both episodes (0.02); lap 3: the first only (0.01).
  const auto lap2 = MeanInterval({0.01, 0.03}), lap3 = MeanInterval({0.01});
  ASSERT_TRUE(lap2 && lap3);
  EXPECT_NE(report.md.find("| failure | policy | lap 1 | lap 2 | lap 3 |"), std::string::npos)
      << report.md;
  EXPECT_NE(report.md.find("| s30 | none | 2.00x | 4.00x | 8.00x |"), std::string::npos)
      << report.md;
  EXPECT_NE(report.md.find("| s30 | full-knn | 1.00x | 1.00x | - |"), std::string::npos)
      << report.md;
  EXPECT_NE(report.md.find("(1) |"), std::string::npos) << "lap 3 of nominal has one episode";
  // Stuck: one of the two full-knn episodes; goal is never reached on a patrol.
  const Interval stuck = WilsonInterval(1, 2);
  EXPECT_NE(report.csv.find("s30,full-knn,2,"), std::string::npos) << report.csv;
  std::ostringstream stuck_cell;
  stuck_cell << std::fixed << std::setprecision(2) << "| s30 | full-knn | 0.00 [0.00, "
             << WilsonInterval(0, 2).hi << "] | 0.00 [0.00, " << WilsonInterval(0, 2).hi
             << "] | 0.50 [" << stuck.lo << ", " << stuck.hi << "] |";
  // ... and the fail-safe was used in both.
  const Interval both = WilsonInterval(2, 2);
  std::ostringstream fail_safe_cell;
  fail_safe_cell << std::fixed << std::setprecision(2) << "| " << both.value << " [" << both.lo
                 << ", " << both.hi << "] |\n";
  EXPECT_NE(report.md.find(stuck_cell.str()), std::string::npos) << stuck_cell.str() << "\n"
                                                                 << report.md;
  const std::string md_row = report.md.substr(report.md.find(stuck_cell.str()), std::string::npos);
  EXPECT_EQ(md_row.find(fail_safe_cell.str()), md_row.find('\n') - fail_safe_cell.str().size() + 1)
      << md_row;
  EXPECT_NE(report.runs.find(",1,0.02,0.02;0.02\n"), std::string::npos) << report.runs;
  EXPECT_EQ(report.csv.find("nan"), std::string::npos);
  // The figure: a row per cell, no goal markers on a patrol.
  EXPECT_NE(report.svg.find("s30 / full-knn"), std::string::npos);
  EXPECT_EQ(report.svg.find("reached the goal"), std::string::npos);
  EXPECT_NE(report.svg.find("ended stuck"), std::string::npos);
}

TEST(CampaignReportTest, AGoalScenarioHasNoLapTable) {
  CampaignReportInput in;
  in.scenario_name = "corridor";
  in.seeds = 1;
  sim::EpisodeResult r;
  r.reached_goal = true;
  r.time_to_goal = 12.5;
  in.cells.push_back({"f1", "full-knn", {r}});
  const CampaignReport report = MakeCampaignReport(in);
  EXPECT_EQ(report.md.find("Path error per lap"), std::string::npos);
  EXPECT_NE(report.svg.find("reached the goal"), std::string::npos);
  EXPECT_NE(report.runs.find("f1,full-knn,0,0,1,12.5,"), std::string::npos) << report.runs;
}

}  // namespace
}  // namespace dtmr::cli
