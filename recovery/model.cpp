#include "recovery/model.hpp"

#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/input_error.hpp"
#include "common/json.hpp"
#include "sim/controller_factory.hpp"

namespace dtmr::recovery {

Model::Model(trees::DecisionTree tree, trees::SampleSet samples, reach::DeviationBounds bounds,
             PlausibleSetCalibration plausible, int neighbors, int deviation_steps,
             double median_delta)
    : tree_(std::make_unique<const trees::DecisionTree>(std::move(tree))),
      samples_(std::move(samples)),
      bounds_(std::move(bounds)),
      first_period_bounds_(bounds_.FirstPeriod()),
      plausible_(std::move(plausible)),
      deviation_steps_(deviation_steps),
      median_delta_(median_delta) {
  trees::KnnOptions knn;
  knn.neighbors = neighbors;
  knn.metric.weights = tree_->metric_weights();
  knn_ = std::make_unique<trees::KnnPerturbation>(samples_, knn);
  trees::Metric metric;
  metric.weights = tree_->metric_weights();
  boundary_ = std::make_unique<trees::BoundaryDistanceQuery>(*tree_, metric);
  if (plausible_.boundary_regions().support_share) {
    set_boundary_ = std::make_unique<trees::BoundaryDistanceQuery>(*tree_, metric,
                                                                   plausible_.boundary_regions());
  }
}

int Model::ControllerCode(const std::string& name) const {
  const auto& n = tree_->controller_names();
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (n[i] == name) return static_cast<int>(i);
  }
  return -1;
}

int Model::LabelCode(const std::string& name) const {
  const auto& n = tree_->label_names();
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (n[i] == name) return static_cast<int>(i);
  }
  return -1;
}

int ControllerWithoutSamples(const trees::SampleSet& samples) {
  std::vector<char> seen(samples.controller_names.size(), 0);
  for (std::size_t i = 0; i < samples.size(); ++i) seen[samples.controller[i]] = 1;
  for (std::size_t c = 0; c < seen.size(); ++c) {
    if (!seen[c]) return static_cast<int>(c);
  }
  return -1;
}

std::unique_ptr<Model> Model::Load(const std::filesystem::path& dir,
                                   const sim::Scenario* scenario) {
  if (!std::filesystem::is_directory(dir)) {
    throw InputError(dir.string(), 0, "", "model directory not found");
  }
  const auto manifest_path = (dir / "manifest.json").string();
  const nlohmann::json m = ReadJsonFile(manifest_path);
  if (!m.is_object()) throw InputError(manifest_path, 0, "", "expected a JSON object");
  // The same ranges as the scenario keys recovery.neighbors and recovery.deviation_steps.
  auto get_int = [&](const char* key, int lo, int hi) {
    if (!m.contains(key) || !m[key].is_number_integer()) {
      throw InputError(manifest_path, 0, key, "missing or not an integer");
    }
    // A non-negative literal parses as unsigned: compare without narrowing.
    const bool in_range =
        m[key].is_number_unsigned()
            ? m[key].get<std::uint64_t>() <= static_cast<std::uint64_t>(hi) &&
                  m[key].get<std::uint64_t>() >= static_cast<std::uint64_t>(lo)
            : m[key].get<std::int64_t>() >= lo && m[key].get<std::int64_t>() <= hi;
    if (!in_range) {
      throw InputError(manifest_path, 0, key,
                       "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                           "], got " + m[key].dump());
    }
    return m[key].get<int>();
  };
  if (!m.contains("median_delta") || !m["median_delta"].is_number() ||
      !(m["median_delta"].get<double>() >= 0)) {
    throw InputError(manifest_path, 0, "median_delta", "missing or not a number >= 0");
  }
  if (m.contains("matched_eta_star") &&
      (!m["matched_eta_star"].is_number() || !(m["matched_eta_star"].get<double>() >= 0))) {
    throw InputError(manifest_path, 0, "matched_eta_star", "not a number >= 0");
  }
  const double matched_eta_star = m.value("matched_eta_star", 0.0);
  const int neighbors = get_int("neighbors", 1, 100000);
  const int lag = get_int("deviation_steps", 1, 1000);
  trees::DecisionTree tree = trees::DecisionTree::Load(dir / "tree.json");
  trees::SampleReadOptions read;
  read.controller_names = tree.controller_names();
  read.label_names = tree.label_names();
  trees::SampleSet samples = trees::ReadSamples((dir / "samples.csv").string(), read);
  if (const int c = ControllerWithoutSamples(samples); c >= 0) {
    throw InputError((dir / "samples.csv").string(), 0, "controller",
                     "no sample for controller '" + tree.controller_names()[c] + "' of the tree");
  }
  reach::DeviationBounds bounds = reach::DeviationBounds::Load((dir / "bounds.json").string());
  const auto calibration_path = dir / "calibration.json";
  if (!std::filesystem::exists(calibration_path)) {
    throw InputError(calibration_path.string(), 0, "",
                     "the model has no calibration data (train it again with this version of "
                     "dtmr: `dtmr train` writes calibration.json)");
  }
  PlausibleSetCalibration plausible = PlausibleSetCalibration::FromJson(
      ReadFileToString(calibration_path), calibration_path.string(), tree.controller_names(),
      tree.label_names());
  if (!m.contains("stop_tube_centre") || m["stop_tube_centre"] != kStopTubeCentre) {
    throw InputError(manifest_path, 0, "stop_tube_centre",
                     std::string("must be \"") + kStopTubeCentre +
                         "\": the stop's tubes of this model are centred on another prediction "
                         "(a model of dtmr before 2026-12-25 centres them on its nominal plan); "
                         "train it again");
  }
  auto make = [&] {
    auto model = std::make_unique<Model>(std::move(tree), std::move(samples), std::move(bounds),
                                         std::move(plausible), neighbors, lag,
                                         m["median_delta"].get<double>());
    model->directory_ = dir.string();
    model->matched_eta_star_ = matched_eta_star;
    return model;
  };
  if (!scenario) return make();
  for (const auto& c : sim::LibraryControllerNames(*scenario)) {
    bool found = false;
    for (const auto& n : tree.controller_names()) found = found || n == c;
    if (!found) {
      throw InputError(
          (dir / "tree.json").string(), 0, "controller_names",
          "the model was not trained with controller '" + c + "' of scenario " + scenario->file);
    }
  }
  if (lag != scenario->recovery.deviation_steps) {
    throw InputError(manifest_path, 0, "deviation_steps",
                     "the model's evidence window is " + std::to_string(lag) +
                         " periods, the scenario's recovery.deviation_steps " +
                         std::to_string(scenario->recovery.deviation_steps));
  }
  if (bounds.horizon_steps() != scenario->HorizonSteps()) {
    throw InputError((dir / "bounds.json").string(), 0, "horizon_steps",
                     "bounds have " + std::to_string(bounds.horizon_steps()) +
                         " steps but the scenario's horizon has " +
                         std::to_string(scenario->HorizonSteps()));
  }
  return make();
}

}  // namespace dtmr::recovery
