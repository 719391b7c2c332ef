#pragma once
// A trained model (MODEL_DIR) loaded for the run-time loop: the tree, its box partition's
// boundary-distance query, the kNN perturbation scheme on the training samples, the deviation
// bounds, the plausible-set calibration and the manifest's settings. Loading checks that the
// model belongs to the scenario's controllers and failures, and names the file and key of
// whatever does not fit.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "reach/deviation_bounds.hpp"
#include "recovery/calibration.hpp"
#include "sim/scenario.hpp"
#include "trees/boundary_distance.hpp"
#include "trees/decision_tree.hpp"
#include "trees/knn_perturbation.hpp"
#include "trees/samples.hpp"

namespace dtmr::recovery {

class Model {
 public:
  // `scenario` may be null (e.g. `dtmr explain`): then only the files' own consistency is checked.
  static std::unique_ptr<Model> Load(const std::filesystem::path& dir,
                                     const sim::Scenario* scenario);
  // From parts already in memory (the training pipeline, tests).
  Model(trees::DecisionTree tree, trees::SampleSet samples, reach::DeviationBounds bounds,
        PlausibleSetCalibration plausible, int neighbors, int deviation_steps, double median_delta);
  // The queries hold references to the model's own tree and samples: not copyable or movable
  // (hold it by pointer).
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

  const trees::DecisionTree& tree() const { return tree_; }
  const trees::SampleSet& samples() const { return samples_; }
  const trees::KnnPerturbation& knn() const { return *knn_; }
  const trees::BoundaryDistanceQuery& boundary() const { return *boundary_; }
  const reach::DeviationBounds& bounds() const { return bounds_; }
  const PlausibleSetCalibration& plausible() const { return plausible_; }
  int deviation_steps() const { return deviation_steps_; }
  // The directory it was loaded from ("" for a model built in memory), for messages.
  const std::string& directory() const { return directory_; }
  double median_delta() const { return median_delta_; }
  // Codes of a controller / failure name in the tree's vocabulary (-1 if absent).
  int ControllerCode(const std::string& name) const;
  int LabelCode(const std::string& name) const;

 private:
  trees::DecisionTree tree_;
  trees::SampleSet samples_;
  reach::DeviationBounds bounds_;
  PlausibleSetCalibration plausible_;
  std::unique_ptr<trees::KnnPerturbation> knn_;
  std::unique_ptr<trees::BoundaryDistanceQuery> boundary_;
  int deviation_steps_ = 10;
  double median_delta_ = 0;
  std::string directory_;
};

}  // namespace dtmr::recovery
