#include "recovery/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <nlohmann/json.hpp>

#include "common/input_error.hpp"
#include "common/throw.hpp"
#include "reach/deviation_bounds.hpp"
#include "reach/rational.hpp"

namespace dtmr::recovery {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

std::uint64_t SplitMix(std::uint64_t* state) {
  std::uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
}  // namespace

const char* ToString(Uncertainty scheme) {
  return scheme == Uncertainty::kKnn ? "knn" : "boundary";
}

void LabelScores(Uncertainty scheme, const trees::KnnPerturbation& knn,
                 const trees::BoundaryDistanceQuery& boundary, const double* alpha, int controller,
                 double* scores) {
  if (scheme == Uncertainty::kKnn) {
    trees::KnnResult r;
    knn.Query(alpha, controller, &r);
    knn.LabelDistances(alpha, controller, scores);
    // delta* is 0 only for N_s = 1 on a sample: then every other label is infinitely far.
    const double radius = std::max(r.radius, std::numeric_limits<double>::min());
    for (int l = 0; l < knn.num_labels(); ++l) scores[l] = scores[l] / radius;
    return;
  }
  trees::BoundaryResult r;
  boundary.QueryAllLabels(alpha, controller, &r);
  std::copy(r.label_distance.begin(), r.label_distance.end(), scores);
}

PlausibleSetCalibration PlausibleSetCalibration::Fit(const std::vector<LabelledWindow>& windows,
                                                     const std::vector<bool>& is_calibration,
                                                     int num_labels,
                                                     const trees::KnnPerturbation& knn,
                                                     const trees::BoundaryDistanceQuery& boundary,
                                                     std::uint64_t seed) {
  DTMR_THROW_UNLESS(windows.size() == is_calibration.size(), "one flag per window");
  // Reservoir sampling per (episode, label) over the calibration windows, in their order.
  struct Draw {
    std::size_t window = 0;
    long seen = 0;
  };
  std::map<std::pair<int, int>, Draw> draws;
  std::uint64_t rng = seed;
  for (std::size_t i = 0; i < windows.size(); ++i) {
    if (!is_calibration[i] || windows[i].label < 0) continue;
    Draw& d = draws[{windows[i].episode, windows[i].label}];
    ++d.seen;
    if (SplitMix(&rng) % static_cast<std::uint64_t>(d.seen) == 0) d.window = i;
  }
  PlausibleSetCalibration out;
  for (auto& s : out.scores_) s.assign(num_labels, {});
  std::vector<double> scores(num_labels);
  for (const auto& [key, d] : draws) {
    const LabelledWindow& w = windows[d.window];
    for (Uncertainty scheme : {Uncertainty::kKnn, Uncertainty::kBoundary}) {
      LabelScores(scheme, knn, boundary, w.evidence.alpha.data(), w.evidence.controller,
                  scores.data());
      out.scores_[static_cast<int>(scheme)][w.label].push_back(scores[w.label]);
    }
  }
  for (auto& s : out.scores_) {
    for (auto& v : s) std::sort(v.begin(), v.end());
  }
  return out;
}

std::vector<double> PlausibleSetCalibration::Thresholds(Uncertainty scheme, double a) const {
  DTMR_THROW_UNLESS(a > 0 && a < 1, "miscoverage must be in (0, 1), got " << a);
  std::vector<double> q;
  for (const auto& s : scores_[static_cast<int>(scheme)]) {
    const long n = static_cast<long>(s.size());
    const long rank = reach::ConformalRank(n, a);
    q.push_back(n == 0 || rank > n ? kInf : s[std::max<long>(rank, 1) - 1]);
  }
  return q;
}

long PlausibleSetCalibration::MinimumCount() const {
  long n = std::numeric_limits<long>::max();
  for (const auto& v : scores_[0]) n = std::min<long>(n, static_cast<long>(v.size()));
  return scores_[0].empty() ? 0 : n;
}

std::string PlausibleSetCalibration::ToJson(const std::vector<std::string>& labels) const {
  using nlohmann::json;
  json j;
  j["format"] = "dtmr-calibration";
  j["version"] = 1;
  j["score"] = {{"knn", "distance to the label's nearest training sample / delta*"},
                {"boundary", "exact box distance to the label's nearest region"}};
  j["unit"] = "one window per calibration episode and label";
  json by = json::object();
  for (Uncertainty scheme : {Uncertainty::kKnn, Uncertainty::kBoundary}) {
    json per = json::object();
    for (std::size_t l = 0; l < labels.size(); ++l) {
      json a = json::array();
      for (double v : scores_[static_cast<int>(scheme)][l]) {
        a.push_back(std::isfinite(v) ? json(reach::ExactRationalString(v)) : json());
      }
      per[labels[l]] = std::move(a);
    }
    by[ToString(scheme)] = std::move(per);
  }
  j["scores"] = std::move(by);
  return j.dump(1) + "\n";
}

PlausibleSetCalibration PlausibleSetCalibration::FromJson(const std::string& text,
                                                          const std::string& file,
                                                          const std::vector<std::string>& labels) {
  using nlohmann::json;
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw InputError(file, 0, "", std::string("not valid JSON: ") + e.what());
  }
  auto fail = [&](const std::string& key, const std::string& why) {
    return InputError(file, 0, key, why);
  };
  if (!j.is_object()) throw fail("", "expected a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.key() != "format" && it.key() != "version" && it.key() != "score" &&
        it.key() != "unit" && it.key() != "scores") {
      throw fail(it.key(), "unknown key");
    }
  }
  if (j.value("format", json()) != "dtmr-calibration") {
    throw fail("format", "must be \"dtmr-calibration\"");
  }
  if (j.value("version", json()) != 1) throw fail("version", "must be 1");
  if (!j.contains("scores") || !j["scores"].is_object()) throw fail("scores", "must be an object");
  PlausibleSetCalibration out;
  for (Uncertainty scheme : {Uncertainty::kKnn, Uncertainty::kBoundary}) {
    const std::string key = std::string("scores.") + ToString(scheme);
    const json& per = j["scores"].value(ToString(scheme), json());
    if (!per.is_object()) throw fail(key, "must be an object with one array per failure");
    auto& dst = out.scores_[static_cast<int>(scheme)];
    dst.assign(labels.size(), {});
    for (auto it = per.begin(); it != per.end(); ++it) {
      const auto l = std::find(labels.begin(), labels.end(), it.key());
      if (l == labels.end()) throw fail(key + "." + it.key(), "not a failure of the model");
      if (!it->is_array()) throw fail(key + "." + it.key(), "must be an array");
      auto& v = dst[l - labels.begin()];
      for (const json& e : *it) {
        mpq_class q;
        if (e.is_null()) {
          v.push_back(kInf);
        } else if (e.is_string() && reach::ParseRational(e.get<std::string>(), &q) && q >= 0) {
          v.push_back(reach::RoundUpToDouble(q));
        } else {
          throw fail(key + "." + it.key(), "must hold non-negative rational strings or null");
        }
      }
      if (!std::is_sorted(v.begin(), v.end())) throw fail(key + "." + it.key(), "must be sorted");
    }
  }
  return out;
}

}  // namespace dtmr::recovery
