#pragma once
// Samples of the monitor: alpha = [dx, dy, dtheta, controller] with an optional failure label.
// Files are CSV with header `dx,dy,dtheta,controller,failure` (extra columns are ignored; the
// failure column may be absent in query files). Controllers and labels are strings in files and
// small integers inside; codes follow the order of the names given (a tree's own vocabulary) or,
// for training data, the lexicographic order of the names found (as scikit-learn orders classes_).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "common/angle.hpp"

namespace dtmr::trees {

inline constexpr int kNumAxes = 3;            // dx, dy, dtheta: the continuous features
inline constexpr int kControllerFeature = 3;  // the categorical feature
inline constexpr int kMaxControllers = 64;    // controller sets are 64-bit masks
inline constexpr int kMaxLabels = 64;         // label sets are 64-bit masks

// Name of feature 0..3 as written in files: "dx", "dy", "dtheta", "controller".
const char* FeatureName(int feature);
// Inverse of FeatureName; -1 if unknown.
int FeatureIndex(const std::string& name);

// Wraps an angle to (-pi, pi] (the convention of dtheta): the one definition in common/angle.hpp.
using dtmr::WrapAngle;

struct SampleSet {
  std::vector<std::string> controller_names;  // code -> name
  std::vector<std::string> label_names;       // code -> name; empty if the file had no labels
  std::vector<std::array<double, kNumAxes>> x;
  std::vector<int> controller;  // code per sample
  std::vector<int> label;       // code per sample; empty if unlabelled
  std::vector<int> line;        // 1-based line in the source file, for messages
  std::string file;

  std::size_t size() const { return x.size(); }
  bool labelled() const { return !label.empty(); }
  // Appends a sample (codes must be valid); for building sets in code and tests.
  void Add(const std::array<double, kNumAxes>& point, int controller_code, int label_code);
};

struct SampleReadOptions {
  bool require_label = true;
  // If non-empty, controllers must be among these names (a tree's vocabulary) and keep these
  // codes; an unknown controller is an InputError. If empty, codes are the sorted names found.
  std::vector<std::string> controller_names;
  // Same for labels (only used when labels are read).
  std::vector<std::string> label_names;
};

// Reads and validates a samples CSV: header with dx, dy, dtheta, controller (and failure when
// required); finite numbers; dtheta inside (-pi, pi]; non-empty names; at least one row. Every
// problem is an InputError naming the file, the line and the column.
SampleSet ReadSamples(const std::string& path, const SampleReadOptions& options = {});
SampleSet ParseSamples(const std::string& text, const std::string& file,
                       const SampleReadOptions& options = {});

// Writes samples with header dx,dy,dtheta,controller[,failure] and round-trip digits.
std::string FormatSamples(const SampleSet& samples);

}  // namespace dtmr::trees
