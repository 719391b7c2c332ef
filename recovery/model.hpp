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

#include "common/class_semantics.hpp"
#include "reach/deviation_bounds.hpp"
#include "recovery/calibration.hpp"
#include "sim/scenario.hpp"
#include "trees/boundary_distance.hpp"
#include "trees/decision_tree.hpp"
#include "trees/knn_perturbation.hpp"
#include "trees/samples.hpp"

namespace dtmr::recovery {

// What the stop's tubes (pairs `stop x f`) of a model are centred on, the manifest's
// "stop_tube_centre": its braking inputs rolled out in each failure's model
// (docs/recovery.md, "The stop under each failure"). A model whose manifest says otherwise was
// calibrated against another prediction, and loading it is an error.
inline constexpr const char* kStopTubeCentre = "rolled out in each failure's model";

// Movable, not copyable. The boundary-distance query keeps a reference to the tree, so the tree
// lives on the heap at a fixed address: a move hands over the pointers and every reference stays
// valid (a moved-from Model may only be destroyed or assigned to).
class Model {
 public:
  DTMR_MOVE_ONLY(Model);
  // `scenario` may be null (e.g. `dtmr explain`): then only the files' own consistency is checked.
  static std::unique_ptr<Model> Load(const std::filesystem::path& dir,
                                     const sim::Scenario* scenario);
  // From parts already in memory (the training pipeline, tests).
  Model(trees::DecisionTree tree, trees::SampleSet samples, reach::DeviationBounds bounds,
        PlausibleSetCalibration plausible, int neighbors, int deviation_steps, double median_delta);

  const trees::DecisionTree& tree() const { return *tree_; }
  const trees::SampleSet& samples() const { return samples_; }
  const trees::KnnPerturbation& knn() const { return *knn_; }
  // The tree's decision regions (explanations, margins, the nearest other label).
  const trees::BoundaryDistanceQuery& boundary() const { return *boundary_; }
  // The regions the plausible sets' boundary scores use: the calibration's (its
  // boundary_regions), which are boundary()'s unless training named a support share.
  const trees::BoundaryDistanceQuery& set_boundary() const {
    return set_boundary_ ? *set_boundary_ : *boundary_;
  }
  const reach::DeviationBounds& bounds() const { return bounds_; }
  // bounds().FirstPeriod(): the tubes of a driving plan's first period (the backup check's).
  const reach::DeviationBounds& first_period_bounds() const { return first_period_bounds_; }
  const PlausibleSetCalibration& plausible() const { return plausible_; }
  int deviation_steps() const { return deviation_steps_; }
  // The directory it was loaded from ("" for a model built in memory), for messages.
  const std::string& directory() const { return directory_; }
  double median_delta() const { return median_delta_; }
  // manifest.json's matched_eta_star (recovery/training.hpp, MatchedEtaStar); 0 for a model
  // trained before it was written, or built in memory.
  double matched_eta_star() const { return matched_eta_star_; }
  // Codes of a controller / failure name in the tree's vocabulary (-1 if absent).
  int ControllerCode(const std::string& name) const;
  int LabelCode(const std::string& name) const;

 private:
  std::unique_ptr<const trees::DecisionTree> tree_;  // referenced by boundary_: declared first
  trees::SampleSet samples_;
  reach::DeviationBounds bounds_;
  reach::DeviationBounds first_period_bounds_;  // bounds_.FirstPeriod()
  PlausibleSetCalibration plausible_;
  std::unique_ptr<trees::KnnPerturbation> knn_;
  std::unique_ptr<trees::BoundaryDistanceQuery> boundary_;
  std::unique_ptr<trees::BoundaryDistanceQuery> set_boundary_;  // null: boundary_'s regions
  int deviation_steps_ = 10;
  double median_delta_ = 0;
  double matched_eta_star_ = 0;
  std::string directory_;
};

// The first controller of `samples.controller_names` without a sample, or -1. The kNN scheme and
// the plausible sets are per controller: a model needs samples under each.
int ControllerWithoutSamples(const trees::SampleSet& samples);

}  // namespace dtmr::recovery
