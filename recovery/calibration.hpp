#pragma once
// Plausible sets with stated coverage: label-conditional split conformal on the score of the true
// failure, for both uncertainty schemes.
//
// Scores of a label y at an evidence window x of controller c (lower is more plausible):
//   - kNN (the paper's perturbation scheme, calibrated): d_y(x) / delta*(x), with d_y the
//     distance to the nearest training sample of label y and controller c, and delta*(x) the
//     perturbation distance of the training sample nearest to x (trees/knn_perturbation.hpp).
//     The paper's set is {y : d_y <= delta*}, i.e. a threshold of 1 on this score;
//   - boundary (exact): the box distance from x to the nearest region of label y in the tree's
//     partition for controller c (0 inside it; trees/boundary_distance.hpp). The regions are the
//     boundary query's (trees::LabelRegions): the decision regions, or with
//     `training.boundary_support_share` the support regions, recorded in calibration.json.
// The metric is the tree's (weights 1 / training std per axis, circular on dtheta) for both.
//
// Calibration, per controller and label (Mondrian conformal): from each calibration episode
// (never used for fitting), for each controller c and label y, one clean window of c whose true
// failure is y, drawn uniformly among the episode's such windows; the n_cy scores of y at those
// windows give the threshold q_cy = the ceil((n_cy + 1)(1 - a))-th smallest. The plausible set at
// a window x of controller c is {y : score_y(x) <= q_cy} (plus the detection). For a window drawn
// the same way from a fresh episode exchangeable with the calibration ones, with controller c and
// true failure y, P(y in the set) >= 1 - a, for every (c, y) on its own. Conditioning on the
// controller keeps the guarantee when the run-time loop deploys the controllers in other
// proportions than the calibration episodes did. Windows of one episode are dependent, hence one
// per episode and cell. A cell with too few calibration episodes for the level
// (n_cy < (1 - a) / a) gets q_cy = +inf: y is always plausible under c.
//
// The loop's own windows (`dtmr calibrate`, recovery/loop_calibration.hpp). The calibration
// episodes are driven by training's random schedule, and the run-time loop deploys a controller
// in other states than the schedule does (c3 kept on jackal_lab's nominal robot at speed, after
// a false alarm): the windows of one cell (c, y) then differ, and the guarantee above, which is
// for windows exchangeable with the schedule's, says nothing about the loop's. A model may also
// hold scores measured the same way (one window per episode and cell) on episodes driven by the
// loop itself, per scheme (the loop of that scheme's full policy), in rounds. A cell's threshold is
// then the larger of two quantiles, the schedule's and that of the loop scores of all rounds
// pooled: the set covers y at >= 1 - a both for windows exchangeable with the schedule's and for
// windows drawn like the rounds' (one episode drawn uniformly among all rounds' episodes, one
// window of the cell in it). A source with too few scores for the level is left out (+inf if
// neither has enough). Why rounds: the loop that ran a round decided with the thresholds in force
// before it, and the new ones move the loop's windows again (a raised threshold changes which
// controllers are safe, and the loop visits cells the round barely saw); each round runs with the
// thresholds of the schedule and the earlier rounds, so as the thresholds settle the pooled
// windows approach those of the deployed loop. Pooling rather than a maximum over rounds: each
// round's quantile of ~20-400 scores is noisy, and a maximum over rounds only ever grows with
// their number (on jackal_lab three rounds made the kNN sets 3.78 of 4 labels wide). Neither is
// exact for the final loop; `dtmr audit` on fresh seeds measures what remains.
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "recovery/policy.hpp"
#include "recovery/training_episode.hpp"
#include "trees/boundary_distance.hpp"
#include "trees/decision_tree.hpp"
#include "trees/knn_perturbation.hpp"

namespace dtmr::recovery {

// A plausible set's membership rule, for the loop and the audit alike: a label's computed score up
// to q (1 + 16 eps) counts as within its threshold q, so that rounding never drops a label.
inline double ThresholdRadius(double q) {
  return q * (1 + 16 * std::numeric_limits<double>::epsilon());
}
inline bool WithinThreshold(double score, double q) {
  return score <= ThresholdRadius(q);
}

// The scores of every label at one window; `scores` holds one value per label.
void LabelScores(Uncertainty scheme, const trees::KnnPerturbation& knn,
                 const trees::BoundaryDistanceQuery& boundary, const double* alpha, int controller,
                 double* scores);

class PlausibleSetCalibration {
 public:
  PlausibleSetCalibration() = default;
  // Scores the calibration windows: per calibration episode, controller and label one window,
  // drawn with `seed` (reservoir sampling over the episode's windows in time order).
  static PlausibleSetCalibration Fit(const std::vector<LabelledWindow>& windows,
                                     const std::vector<bool>& is_calibration, int num_controllers,
                                     int num_labels, const trees::KnnPerturbation& knn,
                                     const trees::BoundaryDistanceQuery& boundary,
                                     std::uint64_t seed);

  int num_controllers() const { return static_cast<int>(scores_[0].size()); }
  int num_labels() const { return scores_[0].empty() ? 0 : static_cast<int>(scores_[0][0].size()); }
  // The sorted calibration scores of label y at windows of controller c whose failure is y.
  const std::vector<double>& scores(Uncertainty scheme, int controller, int label) const {
    return scores_[static_cast<int>(scheme)][controller][label];
  }
  // The label regions the boundary scores were computed on (the boundary query's at Fit).
  const trees::LabelRegions& boundary_regions() const { return boundary_regions_; }

  // One round of scores of the loop's own windows ([controller][label], each sorted; `dtmr
  // calibrate`), with the episodes and base seed they came from.
  struct LoopScores {
    int episodes = 0;
    std::uint64_t seed = 0;
    std::vector<std::vector<std::vector<double>>> scores;
  };
  // Appends a round for `scheme` (episodes >= 1, the calibration's shape; sorts the scores).
  void AddLoopRound(Uncertainty scheme, LoopScores round);
  const std::vector<LoopScores>& loop_rounds(Uncertainty scheme) const {
    return loop_[static_cast<int>(scheme)];
  }

  // q_cy at miscoverage a, [controller][label]: the larger of the schedule's quantile and that
  // of all loop rounds' scores pooled (a source with too few scores for the level is left out;
  // +inf when neither has enough).
  std::vector<std::vector<double>> Thresholds(Uncertainty scheme, double a) const;
  // The calibration windows of the rarest label (over all controllers), and the number of
  // (controller, label) cells with fewer than `needed` windows.
  long MinimumLabelCount() const;
  int CellsBelow(long needed) const;

  // calibration.json. Strict parse; bad input throws InputError naming `file` and the key.
  std::string ToJson(const std::vector<std::string>& controllers,
                     const std::vector<std::string>& labels) const;
  static PlausibleSetCalibration FromJson(const std::string& text, const std::string& file,
                                          const std::vector<std::string>& controllers,
                                          const std::vector<std::string>& labels);

 private:
  // [scheme][controller][label] -> sorted scores.
  std::array<std::vector<std::vector<std::vector<double>>>, 2> scores_;
  std::array<std::vector<LoopScores>, 2> loop_;  // [scheme][round]
  trees::LabelRegions boundary_regions_;
};

}  // namespace dtmr::recovery
