#pragma once
// Run-time-like episodes for training and calibration: the failure starts at a random onset and
// the robot is driven by a random schedule of the library's controllers and stops (segment
// lengths and the share of stops from the scenario's `training:`), so that the evidence windows
// and plans the model learns from look like those of the run-time loop: switches, stops, onsets,
// robots that a wrong controller took off the path. From each episode:
//   - the clean evidence windows (recovery/evidence.hpp) with the failure that acted over the
//     whole window as label (a window that spans the onset has none);
//   - every plan with the true positions at its steps while its controller stayed deployed and
//     its failure acted (the unit of the deviation bounds, reach/deviation_bounds.hpp).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "reach/deviation_bounds.hpp"
#include "recovery/controller_bank.hpp"
#include "recovery/evidence.hpp"
#include "sim/runner.hpp"
#include "sim/scenario.hpp"

namespace dtmr::recovery {

// A plan may be deployed only if its solver converged (an unconverged plan is undecided: its
// predictions are not the controller's answer). kInfeasibleSoft converged, with the obstacle
// padding violated; reachability decides whether it is safe.
bool IsDeployable(mpc::SolveStatus status);

struct LabelledWindow {
  Evidence evidence;
  int label = -1;  // the failure (index into the labels) over the whole window; -1: spans onset
  int episode = 0;
  double t = 0;
};

struct TrainingEpisode {
  std::string failure;  // "nominal" or a trained failure
  double onset = 0;     // +inf for nominal
  bool collided = false;
  int steps = 0;
  std::vector<LabelledWindow> windows;  // clean windows only
};

struct TrainingEpisodeOptions {
  std::string failure = "nominal";
  int failure_label = 0;  // index of `failure` among the labels
  int episode = 0;        // index within its split (for the windows)
  // Index among the episodes of its failure label in its split: picks the focus controller
  // (sim::TrainingSpec::focus), so that every label's episodes take every controller in turn.
  int label_episode = 0;
  std::uint64_t seed = 1;
  // Whether the options are valid (failure non-empty, indices >= 0); else the reason in `why`.
  bool IsValid(std::string* why) const;
};

// Every plan of an episode with the true positions at its steps 0..J while its controller stayed
// deployed and the failure it was made under still acted (the unit of the deviation tubes):
// visit(controller, failure, plan positions, true positions). A plan made before the onset is a
// nominal plan, and its realisation stops at the last position reached under nominal dynamics.
// The stop's plans are visited rolled out in the model of the failure they were made under
// (sim::StopPlanUnder): its tube under a failure is centred on where it brakes under that
// failure (docs/recovery.md, "The stop under each failure").
void ForEachRealisedPlan(const sim::Scenario& scenario, const sim::EpisodeResult& episode,
                         const std::string& failure, double onset,
                         const std::function<void(const std::string&, const std::string&,
                                                  const std::vector<geometry::Point2>&,
                                                  const std::vector<geometry::Point2>&)>& visit);

// The run-time conditions of an episode from its seed: the start jittered by training's
// start_jitter_*, the onset drawn uniformly in training.onset (+inf for "nominal"), the duration.
// `policy_seed` receives a further seed for the episode's own randomness (the schedule).
sim::EpisodeOptions RunTimeEpisodeOptions(const sim::Scenario& scenario, const std::string& failure,
                                          std::uint64_t seed, std::uint64_t* policy_seed = nullptr);

// Runs one episode and feeds its plans to `recorder` (as one recorder episode).
TrainingEpisode RunTrainingEpisode(const sim::Scenario& scenario, ControllerBank& bank,
                                   const TrainingEpisodeOptions& options,
                                   reach::DeviationRecorder* recorder);

}  // namespace dtmr::recovery
