#include "trees/samples.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/csv.hpp"
#include "common/exact_double.hpp"
#include "common/input_error.hpp"
#include "common/throw.hpp"

namespace dtmr::trees {

const char* FeatureName(int feature) {
  static const char* const kNames[] = {"dx", "dy", "dtheta", "controller"};
  DTMR_THROW_UNLESS(feature >= 0 && feature <= kControllerFeature, "feature " << feature);
  return kNames[feature];
}

int FeatureIndex(const std::string& name) {
  for (int f = 0; f <= kControllerFeature; ++f)
    if (name == FeatureName(f)) return f;
  return -1;
}

void SampleSet::Add(const std::array<double, kNumAxes>& point, int controller_code,
                    int label_code) {
  DTMR_THROW_UNLESS(
      controller_code >= 0 && controller_code < static_cast<int>(controller_names.size()),
      "controller code " << controller_code);
  x.push_back(point);
  controller.push_back(controller_code);
  if (label_code >= 0) {
    DTMR_THROW_UNLESS(label_code < static_cast<int>(label_names.size()),
                      "label code " << label_code);
    label.push_back(label_code);
  }
  line.push_back(0);
}

namespace {

std::vector<int> Encode(const CsvTable& table, std::size_t column,
                        const std::vector<std::string>& fixed_names, const char* what,
                        std::vector<std::string>* names) {
  std::vector<int> codes(table.rows());
  std::map<std::string, int> index;
  if (!fixed_names.empty()) {
    *names = fixed_names;
  } else {
    std::set<std::string> found;
    for (std::size_t r = 0; r < table.rows(); ++r) found.insert(table.Cell(r, column));
    names->assign(found.begin(), found.end());
  }
  for (std::size_t i = 0; i < names->size(); ++i) index[(*names)[i]] = static_cast<int>(i);
  for (std::size_t r = 0; r < table.rows(); ++r) {
    const std::string& name = table.Cell(r, column);
    if (name.empty())
      throw InputError(table.file(), table.Line(r), table.header()[column],
                       std::string("empty ") + what + " name");
    if (name.find(';') != std::string::npos)
      throw InputError(table.file(), table.Line(r), table.header()[column],
                       std::string(what) + " name '" + name +
                           "' contains ';' (the separator of label sets in outputs)");
    auto it = index.find(name);
    if (it == index.end()) {
      std::string known;
      for (const auto& n : *names) known += (known.empty() ? "" : ", ") + n;
      throw InputError(table.file(), table.Line(r), table.header()[column],
                       std::string("unknown ") + what + " '" + name + "' (known: " + known + ")");
    }
    codes[r] = it->second;
  }
  return codes;
}

}  // namespace

SampleSet ParseSamples(const std::string& text, const std::string& file,
                       const SampleReadOptions& options) {
  const CsvTable table = CsvTable::Parse(text, file);
  if (table.rows() == 0) throw InputError(file, 0, "", "no data rows after the header");
  std::size_t axis_column[kNumAxes];
  for (int a = 0; a < kNumAxes; ++a) axis_column[a] = table.Column(FeatureName(a));
  const std::size_t controller_column = table.Column("controller");
  SampleSet s;
  s.file = file;
  s.x.resize(table.rows());
  s.line.resize(table.rows());
  for (std::size_t r = 0; r < table.rows(); ++r) {
    s.line[r] = table.Line(r);
    for (int a = 0; a < kNumAxes; ++a) s.x[r][a] = table.Number(r, axis_column[a]);
    const double dtheta = s.x[r][2];
    if (!(dtheta > -std::numbers::pi && dtheta <= std::numbers::pi))
      throw InputError(file, table.Line(r), "dtheta",
                       "angle difference " + FormatDouble(dtheta) + " is not wrapped to (-pi, pi]");
  }
  s.controller =
      Encode(table, controller_column, options.controller_names, "controller", &s.controller_names);
  if (static_cast<int>(s.controller_names.size()) > kMaxControllers)
    throw InputError(file, 0, "controller",
                     "more than " + std::to_string(kMaxControllers) + " controllers");
  if (options.require_label || table.HasColumn("failure")) {
    const std::size_t label_column = table.Column("failure");
    s.label = Encode(table, label_column, options.label_names, "failure", &s.label_names);
    if (static_cast<int>(s.label_names.size()) > kMaxLabels)
      throw InputError(file, 0, "failure",
                       "more than " + std::to_string(kMaxLabels) + " failure labels");
  }
  return s;
}

SampleSet ReadSamples(const std::string& path, const SampleReadOptions& options) {
  return ParseSamples(ReadFileToString(path), path, options);
}

std::string FormatSamples(const SampleSet& samples) {
  std::ostringstream os;
  os << "dx,dy,dtheta,controller" << (samples.labelled() ? ",failure" : "") << "\n";
  for (std::size_t i = 0; i < samples.size(); ++i) {
    for (int a = 0; a < kNumAxes; ++a) os << FormatDouble(samples.x[i][a]) << ",";
    os << samples.controller_names[samples.controller[i]];
    if (samples.labelled()) os << "," << samples.label_names[samples.label[i]];
    os << "\n";
  }
  return os.str();
}

}  // namespace dtmr::trees
