#pragma once
// The report of `dtmr campaign`: from the episodes of every (failure, policy) cell, the rate
// tables (campaign.csv, campaign.md), the episode rows (runs.csv) and the summary figure
// (campaign.svg: collision, goal and stuck rates with their Wilson intervals). MakeCampaignReport
// formats only; WriteCampaignReport writes its four files.
#include <filesystem>
#include <string>
#include <vector>

#include "sim/runner.hpp"

namespace dtmr::cli {

struct CampaignCell {
  std::string failure, policy;
  std::vector<sim::EpisodeResult> episodes;  // in seed order (the same seeds in every cell)
};

struct CampaignReportInput {
  std::string scenario_name;
  bool patrol = false;  // no goal: path error per lap is reported
  int seeds = 0;
  double onset = 0;
  std::string safety_check;
  std::vector<CampaignCell> cells;  // failures in order, policies within a failure
};

struct CampaignReport {
  std::string csv, md, runs, svg;
};

CampaignReport MakeCampaignReport(const CampaignReportInput& input);

// DIR/{campaign.csv, campaign.md, runs.csv, campaign.svg}, each atomically; DIR must exist.
void WriteCampaignReport(const std::filesystem::path& dir, const CampaignReport& report);

}  // namespace dtmr::cli
