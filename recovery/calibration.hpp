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
//     partition for controller c (0 inside it; trees/boundary_distance.hpp).
// The metric is the tree's (weights 1 / training std per axis, circular on dtheta) for both.
//
// Calibration: from each calibration episode (never used for fitting) and each label, one clean
// window of that label drawn uniformly among the episode's windows of that label; for label y the
// n_y scores of y at its own windows give the threshold q_y = the ceil((n_y + 1)(1 - a))-th
// smallest. The plausible set at x is {y : score_y(x) <= q_y} (plus the detection). For a window
// drawn the same way from a fresh episode exchangeable with the calibration ones and whose true
// failure is y, P(y in the set) >= 1 - a, for every y on its own (Mondrian conformal). Windows of
// one episode are dependent, hence one per episode and label. A label with too few calibration
// episodes for the level (n_y < (1 - a) / a) gets q_y = +inf: it is always plausible.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "recovery/training_episode.hpp"
#include "trees/boundary_distance.hpp"
#include "trees/decision_tree.hpp"
#include "trees/knn_perturbation.hpp"

namespace dtmr::recovery {

enum class Uncertainty { kKnn, kBoundary };
const char* ToString(Uncertainty scheme);  // "knn", "boundary"

// The scores of every label at one window; `scores` holds one value per label.
void LabelScores(Uncertainty scheme, const trees::KnnPerturbation& knn,
                 const trees::BoundaryDistanceQuery& boundary, const double* alpha, int controller,
                 double* scores);

class PlausibleSetCalibration {
 public:
  PlausibleSetCalibration() = default;
  // Scores the calibration windows: per calibration episode and label one window, drawn with
  // `seed` (reservoir sampling over the episode's windows in time order).
  static PlausibleSetCalibration Fit(const std::vector<LabelledWindow>& windows,
                                     const std::vector<bool>& is_calibration, int num_labels,
                                     const trees::KnnPerturbation& knn,
                                     const trees::BoundaryDistanceQuery& boundary,
                                     std::uint64_t seed);

  int num_labels() const { return static_cast<int>(scores_[0].size()); }
  // The sorted calibration scores of label y at its own windows.
  const std::vector<double>& scores(Uncertainty scheme, int label) const {
    return scores_[static_cast<int>(scheme)][label];
  }
  // q_y at miscoverage a (+inf with too few scores for the level).
  std::vector<double> Thresholds(Uncertainty scheme, double a) const;
  // The fewest calibration windows of any label, and whether every label has enough for `a`.
  long MinimumCount() const;

  // calibration.json. Strict parse; bad input throws InputError naming `file` and the key.
  std::string ToJson(const std::vector<std::string>& labels) const;
  static PlausibleSetCalibration FromJson(const std::string& text, const std::string& file,
                                          const std::vector<std::string>& labels);

 private:
  // [scheme][label] -> sorted scores.
  std::array<std::vector<std::vector<double>>, 2> scores_;
};

}  // namespace dtmr::recovery
