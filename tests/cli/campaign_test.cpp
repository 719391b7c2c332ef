// dtmr campaign on a tiny scenario: campaign.csv and campaign.md report the rates with Wilson
// intervals and the means with normal-approximation intervals (common/statistics.hpp) of exactly
// the episodes listed in runs.csv, and no file holds "nan". The same model checks the run and
// explain flags that need one.
#include <gtest/gtest.h>

#include <filesystem>
#include <iomanip>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "common/atomic_file.hpp"
#include "common/csv.hpp"
#include "common/exact_double.hpp"
#include "common/statistics.hpp"
#include "tests/cli/run_dtmr.hpp"

namespace dtmr {
namespace {

namespace fs = std::filesystem;
using cli_test::CommandResult;
using cli_test::Dtmr;
using cli_test::kTiny;
using cli_test::ScratchDir;

std::string Fixed(const Interval& i, int digits) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << i.value << " [" << i.lo << ", " << i.hi << "]";
  return os.str();
}

// The three cells VALUE, PREFIX_lo, PREFIX_hi of one row.
void ExpectCells(const CsvTable& t, std::size_t row, const std::string& value_column,
                 const std::string& prefix, const std::optional<Interval>& expected) {
  const std::string value = t.Cell(row, t.Column(value_column));
  const std::string lo = t.Cell(row, t.Column(prefix + "_lo"));
  const std::string hi = t.Cell(row, t.Column(prefix + "_hi"));
  if (!expected) {  // no data: empty cells, never nan
    EXPECT_EQ(value, "");
    EXPECT_EQ(lo, "");
    EXPECT_EQ(hi, "");
    return;
  }
  EXPECT_EQ(value, FormatDouble(expected->value)) << prefix;
  EXPECT_EQ(lo, FormatDouble(expected->lo)) << prefix;
  EXPECT_EQ(hi, FormatDouble(expected->hi)) << prefix;
}

TEST(CampaignTest, TablesReportTheIntervalsOfTheEpisodesInRunsCsv) {
  ScratchDir dir("campaign");
  const std::string model = dir / "model", out = dir / "campaign";
  CommandResult r = Dtmr("train --quiet --scenario " + kTiny + " --episodes 2 --out " + model);
  ASSERT_EQ(r.code, 0) << r.err;
  r = Dtmr("campaign --quiet --scenario " + kTiny + " --model " + model +
           " --seeds 4 --failures s30 wind --policies none dt-only full-knn --out " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  const CsvTable runs = CsvTable::Read((fs::path(out) / "runs.csv").string());
  const CsvTable table = CsvTable::Read((fs::path(out) / "campaign.csv").string());
  const std::string md = ReadFileToString(fs::path(out) / "campaign.md");
  ASSERT_EQ(runs.rows(), 2u * 3u * 4u);
  ASSERT_EQ(table.rows(), 2u * 3u);
  for (std::size_t row = 0; row < table.rows(); ++row) {
    const std::string failure = table.Cell(row, table.Column("failure"));
    const std::string policy = table.Cell(row, table.Column("policy"));
    long n = 0, collided = 0, reached = 0, fail_safe = 0, stuck = 0;
    std::vector<double> times, errors, path_errors;
    for (std::size_t i = 0; i < runs.rows(); ++i) {
      if (runs.Cell(i, runs.Column("failure")) != failure ||
          runs.Cell(i, runs.Column("policy")) != policy) {
        continue;
      }
      ++n;
      collided += runs.Cell(i, runs.Column("collided")) == "1";
      const bool goal = runs.Cell(i, runs.Column("reached_goal")) == "1";
      reached += goal;
      fail_safe += runs.Number(i, runs.Column("fail_safe_steps")) > 0;
      if (goal) times.push_back(runs.Number(i, runs.Column("time_to_goal")));
      errors.push_back(runs.Number(i, runs.Column("mean_tracking_error")));
      path_errors.push_back(runs.Number(i, runs.Column("mean_path_error")));
      const bool ended_stuck = runs.Cell(i, runs.Column("ended_stuck")) == "1";
      EXPECT_FALSE(ended_stuck && goal) << "an episode at the goal is not stuck";
      stuck += ended_stuck;
      EXPECT_EQ(runs.Cell(i, runs.Column("lap_path_errors")), "") << "not a patrol";
    }
    ASSERT_EQ(n, 4) << failure << " " << policy;
    EXPECT_EQ(table.Cell(row, table.Column("episodes")), "4");
    const Interval c = WilsonInterval(collided, n), g = WilsonInterval(reached, n),
                   s = WilsonInterval(fail_safe, n), k = WilsonInterval(stuck, n);
    const auto t = MeanInterval(times), e = MeanInterval(errors), p = MeanInterval(path_errors);
    ExpectCells(table, row, "collision_rate", "collision", c);
    ExpectCells(table, row, "goal_rate", "goal", g);
    ExpectCells(table, row, "time_to_goal", "time", t);
    ExpectCells(table, row, "tracking_error", "tracking", e);
    ExpectCells(table, row, "fail_safe_rate", "fail_safe", s);
    ExpectCells(table, row, "stuck_rate", "stuck", k);
    ExpectCells(table, row, "path_error", "path", p);
    const std::string md_row = "| " + failure + " | " + policy + " | " + Fixed(c, 2) + " | " +
                               Fixed(g, 2) + " | " + Fixed(k, 2) + " | " +
                               (t ? Fixed(*t, 1) : "-") + " | " + (e ? Fixed(*e, 3) : "-") + " | " +
                               (p ? Fixed(*p, 3) : "-") + " | " + Fixed(s, 2) + " |";
    EXPECT_NE(md.find(md_row), std::string::npos) << md_row << "\n" << md;
  }
  for (const char* f : {"runs.csv", "campaign.csv", "campaign.md", "campaign.svg"}) {
    EXPECT_EQ(ReadFileToString(fs::path(out) / f).find("nan"), std::string::npos) << f;
  }
  // The figure has a row per cell.
  const std::string svg = ReadFileToString(fs::path(out) / "campaign.svg");
  for (const char* cell : {"s30 / none", "s30 / full-knn", "wind / dt-only"}) {
    EXPECT_NE(svg.find(cell), std::string::npos) << cell;
  }

  // The flags that need a model, on the same model.
  r = Dtmr("run --quiet --scenario " + kTiny + " --model " + model +
           " --failure s30 --policy full --add-failure f9 --out " + dir / "run");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--add-failure': the model has no failure 'f9' (known: "), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "run"));
  r = Dtmr("explain --model " + model + " --controller c9 --obs 0,0,0");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no controller 'c9' (known: c0, c1, c2, stop)"), std::string::npos) << r.err;
  r = Dtmr("run --quiet --scenario " + kTiny + " --model " + model +
           " --failure wind --policy full-boundary --onset 1 --out " + dir / "run");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"decisions.csv", "trajectory.csv", "summary.json"}) {
    const std::string text = ReadFileToString(fs::path(dir / "run") / f);
    EXPECT_FALSE(text.empty()) << f;
    EXPECT_EQ(text.find("nan"), std::string::npos) << f;
  }
  r = Dtmr("campaign --scenario " + kTiny + " --model " + model +
           " --seeds 1 --policies none full --out " + dir / "c2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--policies: must be one of none, dt-only, full-knn, full-boundary"),
            std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace dtmr
