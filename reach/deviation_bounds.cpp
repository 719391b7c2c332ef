#include "reach/deviation_bounds.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/input_error.hpp"
#include "common/json.hpp"
#include "common/throw.hpp"
#include "reach/rational.hpp"

namespace dtmr::reach {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// |a - b| rounded up: the double difference is within half an ulp of the exact one.
double DeviationUpperBound(double a, double b) {
  return std::nextafter(std::abs(a - b), kInf);
}
}  // namespace

const char* ToString(Estimator estimator) {
  return estimator == Estimator::kMax ? "max" : "conformal";
}

bool BoundsOptions::IsValid(std::string* why) const {
  if (estimator == Estimator::kConformal && !(alpha > 0 && alpha < 1)) {
    if (why) *why = "alpha must be in (0, 1), got " + std::to_string(alpha);
    return false;
  }
  return true;
}

bool PairBounds::Bounded() const {
  for (std::size_t j = 0; j < sigma_x.size(); ++j) {
    if (!std::isfinite(sigma_x[j]) || !std::isfinite(sigma_y[j])) return false;
  }
  return !sigma_x.empty();
}

long ConformalRank(long n, double alpha) {
  mpq_class level = 1 - mpq_class(alpha);
  mpq_class r = level * (n + 1);
  mpz_class rank;
  mpz_cdiv_q(rank.get_mpz_t(), r.get_num_mpz_t(), r.get_den_mpz_t());
  return rank.get_si();
}

DeviationRecorder::DeviationRecorder(int horizon_steps) : horizon_steps_(horizon_steps) {
  DTMR_THROW_UNLESS(horizon_steps >= 1, "horizon_steps must be >= 1, got " << horizon_steps);
}

void DeviationRecorder::AddEpisode(const std::string& controller, const std::string& failure,
                                   const std::vector<std::vector<geometry::Point2>>& predicted,
                                   const std::vector<geometry::Point2>& realised) {
  DTMR_THROW_UNLESS(predicted.size() == realised.size(),
                    "predicted (" << predicted.size() << ") and realised (" << realised.size()
                                  << ") logs differ in length");
  const int n = horizon_steps_;
  Scores& s = scores_[{controller, failure}];
  if (s.x.empty()) {
    s.x.resize(n + 1);
    s.y.resize(n + 1);
    s.samples.assign(n + 1, 0);
  }
  std::vector<double> mx(n + 1, -1.0), my(n + 1, -1.0);
  const std::size_t steps = realised.size();
  for (std::size_t t = 0; t < steps; ++t) {
    const auto& plan = predicted[t];
    DTMR_THROW_UNLESS(plan.size() <= static_cast<std::size_t>(n) + 1,
                      "a plan has " << plan.size() << " states; the horizon allows " << n + 1);
    for (std::size_t j = 0; j < plan.size() && t + j < steps; ++j) {
      const auto& p = plan[j];
      const auto& r = realised[t + j];
      DTMR_THROW_UNLESS(
          std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(r.x) && std::isfinite(r.y),
          "non-finite state in the log at step " << t << ", horizon step " << j);
      mx[j] = std::max(mx[j], DeviationUpperBound(r.x, p.x));
      my[j] = std::max(my[j], DeviationUpperBound(r.y, p.y));
      ++s.samples[j];
    }
  }
  for (int j = 0; j <= n; ++j) {
    if (mx[j] < 0) continue;  // this episode never reached step j
    s.x[j].push_back(mx[j]);
    s.y[j].push_back(my[j]);
  }
  ++s.episodes;
}

DeviationBounds DeviationBounds::Estimate(const DeviationRecorder& recorder,
                                          const BoundsOptions& options) {
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), "invalid bounds options: " << why);
  DeviationBounds out;
  out.options_ = options;
  out.horizon_steps_ = recorder.horizon_steps();
  auto estimate = [&](std::vector<double> scores) {
    if (scores.empty()) return kInf;
    std::sort(scores.begin(), scores.end());
    if (options.estimator == Estimator::kMax) return scores.back();
    const long n = static_cast<long>(scores.size());
    const long rank = ConformalRank(n, options.alpha);
    return rank > n ? kInf : scores[std::max<long>(rank, 1) - 1];
  };
  for (const auto& [key, s] : recorder.scores()) {
    PairBounds b;
    b.controller = key.first;
    b.failure = key.second;
    b.episodes = s.episodes;
    b.samples_per_step = s.samples;
    for (std::size_t j = 0; j < s.x.size(); ++j) {
      b.sigma_x.push_back(estimate(s.x[j]));
      b.sigma_y.push_back(estimate(s.y[j]));
      b.episodes_per_step.push_back(static_cast<int>(s.x[j].size()));
    }
    out.pairs_.push_back(std::move(b));
  }
  return out;
}

const PairBounds* DeviationBounds::Find(const std::string& controller,
                                        const std::string& failure) const {
  for (const auto& p : pairs_) {
    if (p.controller == controller && p.failure == failure) return &p;
  }
  return nullptr;
}

std::string DeviationBounds::ToJson() const {
  using nlohmann::json;
  json j;
  j["format"] = "dtmr-bounds";
  j["version"] = 1;
  j["estimator"] = ToString(options_.estimator);
  if (options_.estimator == Estimator::kConformal) {
    j["alpha"] = ExactRationalString(options_.alpha);
    j["level"] = RationalString(1 - mpq_class(options_.alpha));
  } else {
    j["alpha"] = nullptr;
    j["level"] = nullptr;
  }
  j["horizon_steps"] = horizon_steps_;
  j["score"] = "per-episode maximum over t of |x_true(t + j dt) - x_p,t(j)|, per axis";
  json pairs = json::array();
  auto sigmas = [](const std::vector<double>& v) {
    json a = json::array();
    for (double d : v) a.push_back(std::isfinite(d) ? json(ExactRationalString(d)) : json());
    return a;
  };
  for (const auto& p : pairs_) {
    json e;
    e["controller"] = p.controller;
    e["failure"] = p.failure;
    e["episodes"] = p.episodes;
    e["episodes_per_step"] = p.episodes_per_step;
    e["samples_per_step"] = p.samples_per_step;
    e["sigma_x"] = sigmas(p.sigma_x);
    e["sigma_y"] = sigmas(p.sigma_y);
    pairs.push_back(std::move(e));
  }
  j["pairs"] = std::move(pairs);
  return j.dump(1) + "\n";
}

DeviationBounds DeviationBounds::FromJson(const std::string& text, const std::string& file) {
  using nlohmann::json;
  const json j = ParseJsonStrict(text, file);
  auto fail = [&](const std::string& key, const std::string& reason) -> InputError {
    return InputError(file, 0, key, reason);
  };
  if (!j.is_object()) throw fail("", "expected a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    static const char* known[] = {"format", "version",       "estimator", "alpha",
                                  "level",  "horizon_steps", "score",     "pairs"};
    if (std::find_if(std::begin(known), std::end(known),
                     [&](const char* k) { return it.key() == k; }) == std::end(known)) {
      throw fail(it.key(), "unknown key");
    }
  }
  if (!j.contains("format") || j["format"] != "dtmr-bounds")
    throw fail("format", "must be \"dtmr-bounds\"");
  if (!j.contains("version") || j["version"] != 1) throw fail("version", "must be 1");
  DeviationBounds out;
  const json& est = j.value("estimator", json());
  if (est == "max") {
    out.options_.estimator = Estimator::kMax;
  } else if (est == "conformal") {
    out.options_.estimator = Estimator::kConformal;
    mpq_class a;
    if (!j.contains("alpha") || !j["alpha"].is_string() ||
        !ParseRational(j["alpha"].get<std::string>(), &a) || a <= 0 || a >= 1) {
      throw fail("alpha", "must be a rational string in (0, 1)");
    }
    out.options_.alpha = a.get_d();
  } else {
    throw fail("estimator", "must be \"max\" or \"conformal\"");
  }
  if (!j.contains("horizon_steps") || !j["horizon_steps"].is_number_integer() ||
      j["horizon_steps"].get<long>() < 1 || j["horizon_steps"].get<long>() > 100000) {
    throw fail("horizon_steps", "must be an integer in [1, 100000]");
  }
  out.horizon_steps_ = j["horizon_steps"].get<int>();
  const std::size_t n1 = static_cast<std::size_t>(out.horizon_steps_) + 1;
  if (!j.contains("pairs") || !j["pairs"].is_array()) throw fail("pairs", "must be an array");
  for (std::size_t i = 0; i < j["pairs"].size(); ++i) {
    const json& e = j["pairs"][i];
    const std::string key = "pairs[" + std::to_string(i) + "]";
    if (!e.is_object()) throw fail(key, "must be an object");
    PairBounds p;
    for (const char* name : {"controller", "failure"}) {
      if (!e.contains(name) || !e[name].is_string() || e[name].get<std::string>().empty())
        throw fail(key + "." + name, "must be a non-empty string");
    }
    p.controller = e["controller"];
    p.failure = e["failure"];
    if (out.Find(p.controller, p.failure))
      throw fail(key, "pair " + p.controller + "/" + p.failure + " listed twice");
    if (!e.contains("episodes") || !e["episodes"].is_number_integer() || e["episodes"] < 0)
      throw fail(key + ".episodes", "must be a non-negative integer");
    p.episodes = e["episodes"];
    for (const char* name : {"sigma_x", "sigma_y"}) {
      const std::string k = key + "." + name;
      if (!e.contains(name) || !e[name].is_array() || e[name].size() != n1)
        throw fail(k, "must be an array of horizon_steps + 1 = " + std::to_string(n1) + " entries");
      auto& dst = std::string(name) == "sigma_x" ? p.sigma_x : p.sigma_y;
      for (std::size_t s = 0; s < n1; ++s) {
        const json& v = e[name][s];
        mpq_class q;
        if (v.is_null()) {
          dst.push_back(kInf);
        } else if (v.is_string() && ParseRational(v.get<std::string>(), &q) && q >= 0) {
          dst.push_back(RoundUpToDouble(q));
        } else {
          throw fail(k + "[" + std::to_string(s) + "]",
                     "must be a non-negative rational string \"p/q\" or null");
        }
      }
    }
    for (const char* name : {"episodes_per_step", "samples_per_step"}) {
      if (!e.contains(name)) continue;
      const std::string k = key + "." + name;
      if (!e[name].is_array() || e[name].size() != n1)
        throw fail(k, "must be an array of " + std::to_string(n1) + " integers");
      for (const json& v : e[name]) {
        if (!v.is_number_integer() || v < 0) throw fail(k, "must hold non-negative integers");
        if (std::string(name) == "episodes_per_step")
          p.episodes_per_step.push_back(v.get<int>());
        else
          p.samples_per_step.push_back(v.get<long>());
      }
    }
    out.pairs_.push_back(std::move(p));
  }
  return out;
}

DeviationBounds DeviationBounds::Load(const std::string& path) {
  return FromJson(ReadFileToString(path), path);
}

}  // namespace dtmr::reach
