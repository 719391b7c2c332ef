#include "recovery/calibration.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <tuple>

#include <nlohmann/json.hpp>

#include "common/input_error.hpp"
#include "common/json.hpp"
#include "common/reservoir.hpp"
#include "common/throw.hpp"
#include "reach/deviation_bounds.hpp"
#include "reach/rational.hpp"

namespace dtmr::recovery {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

using ScoreTable = std::vector<std::vector<std::vector<double>>>;  // [controller][label]
// Builds the InputError of a key of calibration.json.
using ErrorAt = std::function<InputError(const std::string& key, const std::string& why)>;

nlohmann::json ScoresToJson(const ScoreTable& scores, const std::vector<std::string>& controllers,
                            const std::vector<std::string>& labels) {
  using nlohmann::json;
  json per_controller = json::object();
  for (std::size_t c = 0; c < controllers.size(); ++c) {
    json per = json::object();
    for (std::size_t l = 0; l < labels.size(); ++l) {
      json a = json::array();
      for (double v : scores[c][l]) {
        a.push_back(std::isfinite(v) ? json(reach::ExactRationalString(v)) : json());
      }
      per[labels[l]] = std::move(a);
    }
    per_controller[controllers[c]] = std::move(per);
  }
  return per_controller;
}

ScoreTable ScoresFromJson(const nlohmann::json& by_controller, const std::string& key,
                          const std::vector<std::string>& controllers,
                          const std::vector<std::string>& labels, const ErrorAt& fail) {
  using nlohmann::json;
  if (!by_controller.is_object()) {
    throw fail(key, "must be an object with one object per controller");
  }
  ScoreTable dst(controllers.size(), std::vector<std::vector<double>>(labels.size()));
  for (auto ct = by_controller.begin(); ct != by_controller.end(); ++ct) {
    const auto c = std::find(controllers.begin(), controllers.end(), ct.key());
    const std::string ckey = key + "." + ct.key();
    if (c == controllers.end()) throw fail(ckey, "not a controller of the model");
    if (!ct->is_object()) throw fail(ckey, "must be an object with one array per failure");
    for (auto it = ct->begin(); it != ct->end(); ++it) {
      const auto l = std::find(labels.begin(), labels.end(), it.key());
      const std::string lkey = ckey + "." + it.key();
      if (l == labels.end()) throw fail(lkey, "not a failure of the model");
      if (!it->is_array()) throw fail(lkey, "must be an array");
      auto& v = dst[c - controllers.begin()][l - labels.begin()];
      for (const json& e : *it) {
        mpq_class q;
        if (e.is_null()) {
          v.push_back(kInf);
        } else if (e.is_string() && reach::ParseRational(e.get<std::string>(), &q) && q >= 0) {
          v.push_back(reach::RoundUpToDouble(q));
        } else {
          throw fail(lkey, "must hold non-negative rational strings or null");
        }
      }
      if (!std::is_sorted(v.begin(), v.end())) throw fail(lkey, "must be sorted");
    }
  }
  return dst;
}

// One round of calibration.json's "loop.<scheme>" array.
PlausibleSetCalibration::LoopScores LoopRoundFromJson(const nlohmann::json& l,
                                                      const std::string& key,
                                                      const std::vector<std::string>& controllers,
                                                      const std::vector<std::string>& labels,
                                                      const ErrorAt& fail) {
  using nlohmann::json;
  if (!l.is_object()) throw fail(key, "must be an object with episodes, seed and scores");
  for (auto k = l.begin(); k != l.end(); ++k) {
    if (k.key() != "episodes" && k.key() != "seed" && k.key() != "scores") {
      throw fail(key + "." + k.key(), "unknown key");
    }
  }
  PlausibleSetCalibration::LoopScores s;
  const json& episodes = l.value("episodes", json());
  if (!episodes.is_number_integer() || episodes.get<long>() < 1 ||
      episodes.get<long>() > 100000000) {
    throw fail(key + ".episodes", "must be an integer in [1, 10^8]");
  }
  s.episodes = episodes.get<int>();
  const json& seed = l.value("seed", json());
  const std::string digits = seed.is_string() ? seed.get<std::string>() : "";
  // Digits only: from_chars of an unsigned type takes no sign, no space and nothing out of range.
  const char* end = digits.data() + digits.size();
  const auto [stop, ec] = std::from_chars(digits.data(), end, s.seed);
  if (digits.empty() || ec != std::errc() || stop != end) {
    throw fail(key + ".seed", "must be a decimal string (an unsigned 64-bit seed)");
  }
  s.scores = ScoresFromJson(l.value("scores", json()), key + ".scores", controllers, labels, fail);
  return s;
}

// calibration.json's "loop": per scheme, the rounds of `dtmr calibrate` in order.
std::vector<std::pair<Uncertainty, PlausibleSetCalibration::LoopScores>> LoopScoresFromJson(
    const nlohmann::json& loop, const std::vector<std::string>& controllers,
    const std::vector<std::string>& labels, const ErrorAt& fail) {
  if (!loop.is_object()) throw fail("loop", "must be an object with one array per scheme");
  std::vector<std::pair<Uncertainty, PlausibleSetCalibration::LoopScores>> out;
  for (auto it = loop.begin(); it != loop.end(); ++it) {
    const std::string key = "loop." + it.key();
    const std::optional<Uncertainty> scheme = ParseUncertainty(it.key());
    if (!scheme) throw fail(key, "not a scheme (knn or boundary)");
    if (!it->is_array() || it->empty()) throw fail(key, "must be a non-empty array of rounds");
    for (std::size_t r = 0; r < it->size(); ++r) {
      out.emplace_back(*scheme, LoopRoundFromJson((*it)[r], key + "." + std::to_string(r),
                                                  controllers, labels, fail));
    }
  }
  return out;
}
}  // namespace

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
  // Reused per thread: the loop calls this every period, and a fresh result allocates.
  thread_local trees::BoundaryResult r;
  boundary.QueryAllLabels(alpha, controller, &r);
  std::copy(r.label_distance.begin(), r.label_distance.end(), scores);
}

PlausibleSetCalibration PlausibleSetCalibration::Fit(const std::vector<LabelledWindow>& windows,
                                                     const std::vector<bool>& is_calibration,
                                                     int num_controllers, int num_labels,
                                                     const trees::KnnPerturbation& knn,
                                                     const trees::BoundaryDistanceQuery& boundary,
                                                     std::uint64_t seed) {
  DTMR_THROW_UNLESS(windows.size() == is_calibration.size(), "one flag per window");
  // Reservoir sampling per (episode, label) over the calibration windows, in their order.
  struct Draw {
    std::size_t window = 0;
    long seen = 0;
  };
  std::map<std::tuple<int, int, int>, Draw> draws;  // (episode, controller, label)
  std::uint64_t rng = seed;
  for (std::size_t i = 0; i < windows.size(); ++i) {
    if (!is_calibration[i] || windows[i].label < 0) continue;
    Draw& d = draws[{windows[i].episode, windows[i].evidence.controller, windows[i].label}];
    ++d.seen;
    if (ReservoirKeeps(&rng, static_cast<std::uint64_t>(d.seen))) d.window = i;
  }
  PlausibleSetCalibration out;
  out.boundary_regions_ = boundary.regions();
  for (auto& s : out.scores_) {
    s.assign(num_controllers, std::vector<std::vector<double>>(num_labels));
  }
  std::vector<double> scores(num_labels);
  for (const auto& [key, d] : draws) {
    const LabelledWindow& w = windows[d.window];
    const int c = w.evidence.controller;
    DTMR_THROW_UNLESS(c >= 0 && c < num_controllers, "controller " << c << " out of range");
    for (Uncertainty scheme : {Uncertainty::kKnn, Uncertainty::kBoundary}) {
      LabelScores(scheme, knn, boundary, w.evidence.alpha.data(), c, scores.data());
      out.scores_[static_cast<int>(scheme)][c][w.label].push_back(scores[w.label]);
    }
  }
  for (auto& s : out.scores_) {
    for (auto& per_controller : s) {
      for (auto& v : per_controller) std::sort(v.begin(), v.end());
    }
  }
  return out;
}

namespace {
// The split-conformal quantile of sorted scores at miscoverage a; nullopt with too few scores.
std::optional<double> ConformalQuantile(const std::vector<double>& sorted, double a) {
  const long n = static_cast<long>(sorted.size());
  const long rank = reach::ConformalRank(n, a);
  if (n == 0 || rank > n) return std::nullopt;
  return sorted[std::max<long>(rank, 1) - 1];
}
}  // namespace

void PlausibleSetCalibration::AddLoopRound(Uncertainty scheme, LoopScores loop) {
  const auto& schedule = scores_[static_cast<int>(scheme)];
  DTMR_THROW_UNLESS(loop.episodes >= 1, "loop episodes must be >= 1, got " << loop.episodes);
  DTMR_THROW_UNLESS(loop.scores.size() == schedule.size(),
                    "loop scores for " << loop.scores.size() << " controllers, the calibration has "
                                       << schedule.size());
  for (std::size_t c = 0; c < loop.scores.size(); ++c) {
    DTMR_THROW_UNLESS(loop.scores[c].size() == schedule[c].size(),
                      "loop scores for " << loop.scores[c].size() << " labels, the calibration has "
                                         << schedule[c].size());
    for (auto& v : loop.scores[c]) std::sort(v.begin(), v.end());
  }
  loop_[static_cast<int>(scheme)].push_back(std::move(loop));
}

std::vector<std::vector<double>> PlausibleSetCalibration::Thresholds(Uncertainty scheme,
                                                                     double a) const {
  DTMR_THROW_UNLESS(a > 0 && a < 1, "miscoverage must be in (0, 1), got " << a);
  const auto& rounds = loop_[static_cast<int>(scheme)];
  std::vector<std::vector<double>> q;
  const auto& schedule = scores_[static_cast<int>(scheme)];
  for (std::size_t c = 0; c < schedule.size(); ++c) {
    q.emplace_back();
    for (std::size_t l = 0; l < schedule[c].size(); ++l) {
      std::vector<double> pooled;
      for (const LoopScores& round : rounds) {
        const auto& v = round.scores[c][l];
        const std::size_t middle = pooled.size();
        pooled.insert(pooled.end(), v.begin(), v.end());
        std::inplace_merge(pooled.begin(), pooled.begin() + middle, pooled.end());
      }
      const std::optional<double> from_schedule = ConformalQuantile(schedule[c][l], a);
      const std::optional<double> from_loop = ConformalQuantile(pooled, a);
      q.back().push_back(from_schedule || from_loop
                             ? std::max(from_schedule.value_or(0), from_loop.value_or(0))
                             : kInf);
    }
  }
  return q;
}

long PlausibleSetCalibration::MinimumLabelCount() const {
  long n = std::numeric_limits<long>::max();
  for (int l = 0; l < num_labels(); ++l) {
    long total = 0;
    for (const auto& per_controller : scores_[0]) total += per_controller[l].size();
    n = std::min(n, total);
  }
  return num_labels() == 0 ? 0 : n;
}

int PlausibleSetCalibration::CellsBelow(long needed) const {
  int cells = 0;
  for (const auto& per_controller : scores_[0]) {
    for (const auto& v : per_controller) cells += static_cast<long>(v.size()) < needed;
  }
  return cells;
}

std::string PlausibleSetCalibration::ToJson(const std::vector<std::string>& controllers,
                                            const std::vector<std::string>& labels) const {
  using nlohmann::json;
  json j;
  j["format"] = "dtmr-calibration";
  j["version"] = 2;
  const auto& share = boundary_regions_.support_share;
  j["score"] = {{"knn", "distance to the label's nearest training sample / delta*"},
                {"boundary", share ? "exact box distance to the nearest leaf where the label makes "
                                     "up at least the support share of the training samples"
                                   : "exact box distance to the label's nearest region"}};
  if (share) j["boundary_regions"] = {{"support_share", reach::ExactRationalString(*share)}};
  j["unit"] = "one window per calibration episode, controller and label";
  json by = json::object();
  json loop = json::object();
  for (Uncertainty scheme : {Uncertainty::kKnn, Uncertainty::kBoundary}) {
    by[ToString(scheme)] = ScoresToJson(scores_[static_cast<int>(scheme)], controllers, labels);
    const auto& rounds = loop_[static_cast<int>(scheme)];
    if (rounds.empty()) continue;
    json a = json::array();
    for (const LoopScores& l : rounds) {
      a.push_back({{"episodes", l.episodes},
                   {"seed", std::to_string(l.seed)},
                   {"scores", ScoresToJson(l.scores, controllers, labels)}});
    }
    loop[ToString(scheme)] = std::move(a);
  }
  j["scores"] = std::move(by);
  if (!loop.empty()) j["loop"] = std::move(loop);
  return j.dump(1) + "\n";
}

PlausibleSetCalibration PlausibleSetCalibration::FromJson(
    const std::string& text, const std::string& file, const std::vector<std::string>& controllers,
    const std::vector<std::string>& labels) {
  using nlohmann::json;
  const json j = ParseJsonStrict(text, file);
  auto fail = [&](const std::string& key, const std::string& why) {
    return InputError(file, 0, key, why);
  };
  if (!j.is_object()) throw fail("", "expected a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.key() != "format" && it.key() != "version" && it.key() != "score" &&
        it.key() != "unit" && it.key() != "scores" && it.key() != "boundary_regions" &&
        it.key() != "loop") {
      throw fail(it.key(), "unknown key");
    }
  }
  if (j.value("format", json()) != "dtmr-calibration") {
    throw fail("format", "must be \"dtmr-calibration\"");
  }
  if (j.value("version", json()) != 2) throw fail("version", "must be 2");
  if (!j.contains("scores") || !j["scores"].is_object()) throw fail("scores", "must be an object");
  PlausibleSetCalibration out;
  if (j.contains("boundary_regions")) {
    const json& r = j["boundary_regions"];
    const std::string key = "boundary_regions.support_share";
    if (!r.is_object() || r.size() != 1 || !r.contains("support_share")) {
      throw fail("boundary_regions", "must be an object with the one key support_share");
    }
    mpq_class q;
    if (!r["support_share"].is_string() ||
        !reach::ParseRational(r["support_share"].get<std::string>(), &q) || q <= 0 || q > 1) {
      throw fail(key, "must be a rational string in (0, 1]");
    }
    out.boundary_regions_.support_share = q.get_d();
    if (mpq_class(*out.boundary_regions_.support_share) != q) {
      throw fail(key, "must be a double's exact value (as dtmr train writes it)");
    }
  }
  for (Uncertainty scheme : {Uncertainty::kKnn, Uncertainty::kBoundary}) {
    out.scores_[static_cast<int>(scheme)] =
        ScoresFromJson(j["scores"].value(ToString(scheme), json()),
                       std::string("scores.") + ToString(scheme), controllers, labels, fail);
  }
  if (j.contains("loop")) {
    for (auto& [scheme, round] : LoopScoresFromJson(j["loop"], controllers, labels, fail)) {
      out.loop_[static_cast<int>(scheme)].push_back(std::move(round));
    }
  }
  return out;
}

}  // namespace dtmr::recovery
