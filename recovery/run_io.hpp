#pragma once
// Running the recovery loop as an episode, and its outputs: decisions.csv and the figures in the
// spirit of the paper (decisions over time; confidences over time).
#include <filesystem>
#include <string>
#include <vector>

#include "recovery/recovery_loop.hpp"
#include "sim/runner.hpp"

namespace dtmr::recovery {

// Chart of the decisions over time: one row per failure label; detections (blue), plausible
// failures (cyan) and the chosen controller (red, on the row of the failure it is tuned for).
std::string DecisionsSvg(const sim::Scenario& scenario,
                         const std::vector<DecisionRecord>& decisions,
                         const std::vector<std::string>& labels, const std::string& title);
// Confidence of each controller over time.
std::string ConfidenceSvg(const std::vector<DecisionRecord>& decisions,
                          const std::vector<std::string>& controllers, const std::string& title);

// Writes decisions.csv, decisions.svg and confidence.svg into dir.
void WriteDecisions(const std::filesystem::path& dir, const sim::Scenario& scenario,
                    const RecoveryLoop& loop, const std::vector<std::string>& labels,
                    const std::string& title);

}  // namespace dtmr::recovery
