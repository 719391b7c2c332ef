#include "reach/deviation_bounds.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/input_error.hpp"
#include "common/json.hpp"
#include "common/reservoir.hpp"
#include "common/throw.hpp"
#include "reach/rational.hpp"

namespace dtmr::reach {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kUnitRoundoff = 0x1.0p-53;

// A value known to be >= the exact one up to `error`, moved up past it.
double RoundUp(double value, double error) {
  return std::nextafter(value + error, kInf);
}

// The smallest score s of the sorted `scores` with rank ceil((n + 1)(1 - alpha)), +inf if the
// rank exceeds n.
double ConformalQuantile(const std::vector<double>& sorted, double alpha) {
  const long n = static_cast<long>(sorted.size());
  if (n == 0) return kInf;
  const long rank = ConformalRank(n, alpha);
  return rank > n ? kInf : sorted[std::max<long>(rank, 1) - 1];
}

// The largest normalised deviation of a plan over its steps 0..last: max over those steps and
// both axes of dev / scale, rounded up.
double JointScore(const std::vector<std::array<double, 2>>& plan,
                  const std::vector<std::array<double, 2>>& scale,
                  std::size_t last = std::numeric_limits<std::size_t>::max()) {
  double score = 0;
  for (std::size_t j = 0; j < plan.size() && j <= last; ++j) {
    for (int a = 0; a < 2; ++a) {
      const double s = scale[j][a];
      if (!std::isfinite(s)) return kInf;  // a step no fit plan reached: unbounded
      score = std::max(score, std::nextafter(plan[j][a] / s, kInf));
    }
  }
  return score;
}

const char* AxisKey(TubeFrame frame, int axis, bool scale) {
  if (frame == TubeFrame::kAxes) {
    if (scale) return axis == 0 ? "scale_x" : "scale_y";
    return axis == 0 ? "sigma_x" : "sigma_y";
  }
  if (scale) return axis == 0 ? "scale_along" : "scale_across";
  return axis == 0 ? "sigma_along" : "sigma_across";
}

}  // namespace

const char* ToString(Estimator estimator) {
  switch (estimator) {
    case Estimator::kMax:
      return "max";
    case Estimator::kConformal:
      return "conformal";
    case Estimator::kJointConformal:
      return "joint-conformal";
  }
  return "?";
}

bool ParseEstimator(const std::string& name, Estimator* estimator) {
  for (Estimator e : {Estimator::kMax, Estimator::kConformal, Estimator::kJointConformal}) {
    if (name == ToString(e)) {
      *estimator = e;
      return true;
    }
  }
  return false;
}

const char* ToString(TubeFrame frame) {
  return frame == TubeFrame::kAxes ? "axes" : "plan-chord";
}

bool BoundsOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (estimator != Estimator::kMax && !(alpha > 0 && alpha < 1)) {
    return fail("alpha must be in (0, 1), got " + std::to_string(alpha));
  }
  if (!(scale_floor > 0 && std::isfinite(scale_floor))) {
    return fail("scale_floor must be finite and > 0, got " + std::to_string(scale_floor));
  }
  std::string reason;
  if (!plan_classes.IsValid(&reason)) return fail(reason);
  return true;
}

bool PlanClasses::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  for (std::size_t i = 0; i < edges.size(); ++i) {
    if (!(std::isfinite(edges[i]) && edges[i] > 0) || (i > 0 && !(edges[i] > edges[i - 1]))) {
      return fail("plan class edges must be finite, > 0 and strictly increasing; edge " +
                  std::to_string(i) + " is " + std::to_string(edges[i]));
    }
  }
  if (!edges.empty() && steps < 1) {
    return fail("plan class steps must be >= 1, got " + std::to_string(steps));
  }
  return true;
}

int PlanClasses::Of(const std::vector<geometry::Point2>& plan) const {
  if (edges.empty() || plan.empty()) return 0;
  // The path length over steps 0..steps, summed in step order; sqrt is correctly rounded, so the
  // value is the same on every IEEE machine (no FMA contraction on the x86-64 baseline).
  double length = 0;
  const std::size_t last = std::min(plan.size() - 1, static_cast<std::size_t>(steps));
  for (std::size_t k = 0; k < last; ++k) {
    const double dx = plan[k + 1].x - plan[k].x, dy = plan[k + 1].y - plan[k].y;
    length += std::sqrt(dx * dx + dy * dy);
  }
  return static_cast<int>(std::upper_bound(edges.begin(), edges.end(), length) - edges.begin());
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

long MinimumCalibrationSize(double alpha) {
  DTMR_THROW_UNLESS(alpha > 0 && alpha < 1, "alpha must be in (0, 1), got " << alpha);
  // rank <= n  <=>  (n + 1)(1 - alpha) <= n  <=>  n >= (1 - alpha) / alpha.
  const mpq_class a(alpha);
  mpq_class r = (1 - a) / a;
  mpz_class n;
  mpz_cdiv_q(n.get_mpz_t(), r.get_num_mpz_t(), r.get_den_mpz_t());
  return n.get_si();
}

geometry::Point2 PlanChord(const std::vector<geometry::Point2>& plan, std::size_t j) {
  DTMR_THROW_UNLESS(
      plan.size() >= 2 && j < plan.size(),
      "need a plan of >= 2 points and j < its size, got " << plan.size() << ", " << j);
  const std::size_t a = j + 1 < plan.size() ? j : j - 1;
  // The difference of two doubles is zero exactly when they are equal, so a zero chord in double
  // is a zero chord exactly.
  geometry::Point2 d{plan[a + 1].x - plan[a].x, plan[a + 1].y - plan[a].y};
  if (d.x == 0 && d.y == 0) d = {1, 0};
  return d;
}

std::array<double, 2> TubeDeviation(TubeFrame frame, const std::vector<geometry::Point2>& plan,
                                    std::size_t j, const geometry::Point2& q) {
  const double ex = q.x - plan[j].x, ey = q.y - plan[j].y;
  // A difference of doubles is within half an ulp of the exact one.
  const double err_e = kUnitRoundoff * (std::abs(ex) + std::abs(ey));
  if (frame == TubeFrame::kAxes || plan.size() < 2) {
    return {RoundUp(std::abs(ex), kUnitRoundoff * std::abs(ex)),
            RoundUp(std::abs(ey), kUnitRoundoff * std::abs(ey))};
  }
  const geometry::Point2 d = PlanChord(plan, j);
  const double norm = std::hypot(d.x, d.y);
  const double along = (d.x * ex + d.y * ey) / norm;
  const double across = (d.x * ey - d.y * ex) / norm;
  // |u.e| with u the rounded unit chord: the rounding of d (one ulp per component), of e, of the
  // dot product, the norm and the quotient together stay below 16 u |e|_1 (|u| <= 1 + 4u).
  const double err = 16 * err_e;
  return {RoundUp(std::abs(along), err), RoundUp(std::abs(across), err)};
}

DeviationRecorder::DeviationRecorder(int horizon_steps, TubeFrame frame, PlanClasses classes)
    : horizon_steps_(horizon_steps), frame_(frame), classes_(std::move(classes)) {
  DTMR_THROW_UNLESS(horizon_steps >= 1, "horizon_steps must be >= 1, got " << horizon_steps);
  std::string why;
  DTMR_THROW_UNLESS(classes_.IsValid(&why), why);
  if (!classes_.empty()) {
    class_scores_.resize(classes_.size());
    class_open_.resize(classes_.size());
  }
}

void DeviationRecorder::BeginEpisode(std::uint64_t seed) {
  DTMR_THROW_UNLESS(!in_episode_, "BeginEpisode called twice without EndEpisode");
  in_episode_ = true;
  rng_ = seed;
  open_.clear();
  for (auto& o : class_open_) o.clear();
}

void DeviationRecorder::AddPlan(const std::string& controller, const std::string& failure,
                                const std::vector<geometry::Point2>& plan,
                                const std::vector<geometry::Point2>& realised) {
  DTMR_THROW_UNLESS(in_episode_, "AddPlan outside an episode");
  const std::size_t n1 = static_cast<std::size_t>(horizon_steps_) + 1;
  DTMR_THROW_UNLESS(plan.size() <= n1,
                    "a plan has " << plan.size() << " states; the horizon allows " << n1);
  DTMR_THROW_UNLESS(realised.size() <= plan.size(), "realised (" << realised.size()
                                                                 << ") longer than the plan ("
                                                                 << plan.size() << ")");
  if (realised.empty()) return;
  std::vector<std::array<double, 2>> dev(realised.size());
  for (std::size_t j = 0; j < realised.size(); ++j) {
    const auto& p = plan[j];
    const auto& r = realised[j];
    DTMR_THROW_UNLESS(
        std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(r.x) && std::isfinite(r.y),
        "non-finite state in a plan or its realisation at horizon step " << j);
    dev[j] = TubeDeviation(frame_, plan, j, r);
  }
  const Key key{controller, failure};
  const bool full = realised.size() == plan.size();
  Record(&scores_[key], &open_[key], dev, full);
  if (!classes_.empty()) {
    const int k = classes_.Of(plan);
    Record(&class_scores_[k][key], &class_open_[k][key], dev, full);
  }
}

void DeviationRecorder::Record(Scores* s, Open* o, const std::vector<std::array<double, 2>>& dev,
                               bool full) {
  const std::size_t n1 = static_cast<std::size_t>(horizon_steps_) + 1;
  if (s->max.empty()) {
    s->max.assign(n1, {-1.0, -1.0});
    s->samples.assign(n1, 0);
  }
  if (o->episode_max.empty()) o->episode_max.assign(n1, {-1.0, -1.0});
  for (std::size_t j = 0; j < dev.size(); ++j) {
    for (int a = 0; a < 2; ++a) {
      s->max[j][a] = std::max(s->max[j][a], dev[j][a]);
      o->episode_max[j][a] = std::max(o->episode_max[j][a], dev[j][a]);
    }
    ++s->samples[j];
  }
  // The joint score is a maximum over the plan's steps, so a plan cut short by a switch would
  // score low and bias the quantile down (censoring): only plans realised over their whole
  // horizon are drawn. Whether a plan is cut short depends on the schedule, not on its
  // deviations, so the drawn plans stay exchangeable with a fresh plan followed to the end.
  if (!full) return;
  // Reservoir sampling: after k full plans each has been kept with probability 1 / k.
  ++o->full_plans;
  if (ReservoirKeeps(&rng_, static_cast<std::uint64_t>(o->full_plans))) o->drawn = dev;
}

void DeviationRecorder::EndEpisode() {
  DTMR_THROW_UNLESS(in_episode_, "EndEpisode without BeginEpisode");
  in_episode_ = false;
  EndEpisodeOf(&open_, &scores_);
  for (std::size_t k = 0; k < class_open_.size(); ++k) {
    EndEpisodeOf(&class_open_[k], &class_scores_[k]);
  }
}

void DeviationRecorder::EndEpisodeOf(std::map<Key, Open>* open, std::map<Key, Scores>* scores) {
  for (auto& [key, o] : *open) {
    Scores& s = (*scores)[key];
    s.episode_max.push_back(std::move(o.episode_max));
    s.drawn_plan.push_back(std::move(o.drawn));
    ++s.episodes;
  }
  open->clear();
}

void DeviationRecorder::AddEpisode(const std::string& controller, const std::string& failure,
                                   const std::vector<std::vector<geometry::Point2>>& predicted,
                                   const std::vector<geometry::Point2>& realised,
                                   std::uint64_t seed) {
  DTMR_THROW_UNLESS(predicted.size() == realised.size(),
                    "predicted (" << predicted.size() << ") and realised (" << realised.size()
                                  << ") logs differ in length");
  BeginEpisode(seed);
  std::vector<geometry::Point2> truth;
  for (std::size_t t = 0; t < realised.size(); ++t) {
    const auto& plan = predicted[t];
    const std::size_t steps = std::min(plan.size(), realised.size() - t);
    truth.assign(realised.begin() + t, realised.begin() + t + steps);
    AddPlan(controller, failure, plan, truth);
  }
  if (open_.empty()) {
    // An episode without a usable plan still counts as an episode of the pair.
    Scores& s = scores_[{controller, failure}];
    if (s.max.empty()) {
      s.max.assign(horizon_steps_ + 1, {-1.0, -1.0});
      s.samples.assign(horizon_steps_ + 1, 0);
    }
    open_[{controller, failure}].episode_max.assign(horizon_steps_ + 1, {-1.0, -1.0});
  }
  EndEpisode();
}

void DeviationRecorder::Merge(const DeviationRecorder& other) {
  DTMR_THROW_UNLESS(other.horizon_steps_ == horizon_steps_ && other.frame_ == frame_ &&
                        other.classes_ == classes_,
                    "recorders differ in horizon, frame or plan classes");
  DTMR_THROW_UNLESS(!in_episode_ && !other.in_episode_, "merge inside an episode");
  MergeScores(other.scores_, &scores_);
  for (std::size_t k = 0; k < class_scores_.size(); ++k) {
    MergeScores(other.class_scores_[k], &class_scores_[k]);
  }
}

void DeviationRecorder::MergeRecorded(const std::map<Key, Scores>& scores,
                                      const std::vector<std::map<Key, Scores>>& class_scores) {
  DTMR_THROW_UNLESS(!in_episode_, "merge inside an episode");
  DTMR_THROW_UNLESS(class_scores.size() == class_scores_.size(),
                    "scores of " << class_scores.size() << " plan classes; the recorder has "
                                 << class_scores_.size());
  for (const auto& [key, o] : scores) {
    DTMR_THROW_UNLESS(o.max.size() == static_cast<std::size_t>(horizon_steps_) + 1 &&
                          o.samples.size() == o.max.size(),
                      "scores of " << key.first << "/" << key.second << " have " << o.max.size()
                                   << " steps; the horizon has " << horizon_steps_ + 1);
  }
  MergeScores(scores, &scores_);
  for (std::size_t k = 0; k < class_scores_.size(); ++k)
    MergeScores(class_scores[k], &class_scores_[k]);
}

void DeviationRecorder::MergeScores(const std::map<Key, Scores>& from,
                                    std::map<Key, Scores>* into) {
  for (const auto& [key, o] : from) {
    Scores& s = (*into)[key];
    if (s.max.empty()) {
      s.max = o.max;
      s.samples = o.samples;
    } else {
      for (std::size_t j = 0; j < s.max.size(); ++j) {
        for (int a = 0; a < 2; ++a) s.max[j][a] = std::max(s.max[j][a], o.max[j][a]);
        s.samples[j] += o.samples[j];
      }
    }
    s.episode_max.insert(s.episode_max.end(), o.episode_max.begin(), o.episode_max.end());
    s.drawn_plan.insert(s.drawn_plan.end(), o.drawn_plan.begin(), o.drawn_plan.end());
    s.episodes += o.episodes;
  }
}

namespace {

// Adds the counts of a pair's recorder scores to its bounds.
void AddCounts(const DeviationRecorder::Scores& s, PairBounds* b) {
  b->episodes += s.episodes;
  b->samples_per_step.resize(s.max.size(), 0);
  b->episodes_per_step.resize(s.max.size(), 0);
  for (std::size_t j = 0; j < s.samples.size(); ++j) b->samples_per_step[j] += s.samples[j];
  for (const auto& e : s.episode_max) {
    for (std::size_t j = 0; j < e.size(); ++j) b->episodes_per_step[j] += e[j][0] >= 0;
  }
}

void EstimateMax(const DeviationRecorder::Scores* fit, const DeviationRecorder::Scores* cal,
                 PairBounds* b) {
  const std::size_t n1 = (fit ? fit : cal)->max.size();
  for (std::size_t j = 0; j < n1; ++j) {
    for (int a = 0; a < 2; ++a) {
      double m = -1;
      if (fit) m = std::max(m, fit->max[j][a]);
      if (cal) m = std::max(m, cal->max[j][a]);
      (a == 0 ? b->sigma_x : b->sigma_y).push_back(m < 0 ? kInf : m);
    }
  }
}

void EstimatePerStep(const DeviationRecorder::Scores& cal, double alpha, PairBounds* b) {
  const std::size_t n1 = cal.max.size();
  for (std::size_t j = 0; j < n1; ++j) {
    for (int a = 0; a < 2; ++a) {
      std::vector<double> scores;
      for (const auto& e : cal.episode_max) {
        if (e[j][a] >= 0) scores.push_back(e[j][a]);
      }
      std::sort(scores.begin(), scores.end());
      (a == 0 ? b->sigma_x : b->sigma_y).push_back(ConformalQuantile(scores, alpha));
    }
  }
}

// sigma = q scale, rounded up, from the scale and the sorted calibration scores.
void ApplyJointQuantile(double alpha, PairBounds* b) {
  b->quantile = ConformalQuantile(b->calibration_scores, alpha);
  b->first_period_quantile =
      b->first_period_scores.empty() ? kInf : ConformalQuantile(b->first_period_scores, alpha);
  b->sigma_x.clear();
  b->sigma_y.clear();
  for (std::size_t j = 0; j < b->scale_x.size(); ++j) {
    for (int a = 0; a < 2; ++a) {
      const double s = a == 0 ? b->scale_x[j] : b->scale_y[j];
      const double q = b->quantile;
      const double sigma =
          std::isfinite(s) && std::isfinite(q) ? std::nextafter(q * s, kInf) : kInf;
      (a == 0 ? b->sigma_x : b->sigma_y).push_back(sigma);
    }
  }
}

void EstimateJoint(const DeviationRecorder::Scores* fit, const DeviationRecorder::Scores& cal,
                   const BoundsOptions& options, PairBounds* b) {
  const std::size_t n1 = cal.max.size();
  // The scale is a running maximum over the steps of the fit plans' largest deviations (floored):
  // non-decreasing along the plan, and a step that no fit plan reached takes the last reached
  // step's scale. A pair without any fit deviation gets a uniform scale of 1 m. Any scale fixed
  // before the calibration scores are seen keeps the conformal guarantee; it only shapes the tube.
  std::vector<std::array<double, 2>> scale(n1, {1.0, 1.0});
  for (int a = 0; a < 2; ++a) {
    double running = -1;
    for (std::size_t j = 0; fit && j < n1; ++j) {
      if (fit->max[j][a] >= 0)
        running = std::max(running, std::max(fit->max[j][a], options.scale_floor));
      if (running > 0) scale[j][a] = running;
    }
    // Steps before the first reached one (none in practice: step 0 is always reached).
    for (std::size_t j = 0; j < n1 && running > 0 && fit->max[j][a] < 0; ++j) {
      scale[j][a] = running;
    }
  }
  for (std::size_t j = 0; j < n1; ++j) {
    b->scale_x.push_back(scale[j][0]);
    b->scale_y.push_back(scale[j][1]);
  }
  for (const auto& plan : cal.drawn_plan) {
    if (plan.empty()) continue;
    b->calibration_scores.push_back(JointScore(plan, scale));
    b->first_period_scores.push_back(JointScore(plan, scale, 1));
  }
  std::sort(b->calibration_scores.begin(), b->calibration_scores.end());
  std::sort(b->first_period_scores.begin(), b->first_period_scores.end());
  ApplyJointQuantile(options.alpha, b);
}

// The bounds of every pair of either recorder's scores, in key order (`plan_class` -1: over all
// plans).
std::vector<PairBounds> EstimatePairs(
    const std::map<DeviationRecorder::Key, DeviationRecorder::Scores>& fit_scores,
    const std::map<DeviationRecorder::Key, DeviationRecorder::Scores>& cal_scores, bool same,
    const BoundsOptions& options, int horizon_steps, int plan_class) {
  std::vector<PairBounds> out;
  std::map<DeviationRecorder::Key, int> keys;
  for (const auto& [key, s] : fit_scores) keys[key] = 0;
  for (const auto& [key, s] : cal_scores) keys[key] = 0;
  for (const auto& [key, unused] : keys) {
    const auto f = fit_scores.find(key);
    const auto c = cal_scores.find(key);
    const DeviationRecorder::Scores* fs = f == fit_scores.end() ? nullptr : &f->second;
    const DeviationRecorder::Scores* cs = c == cal_scores.end() ? nullptr : &c->second;
    PairBounds b;
    b.controller = key.first;
    b.failure = key.second;
    b.plan_class = plan_class;
    if (options.estimator == Estimator::kMax) {
      if (same) cs = nullptr;
      EstimateMax(fs, cs, &b);
      if (fs) AddCounts(*fs, &b);
      if (cs) AddCounts(*cs, &b);
    } else if (!cs && options.estimator == Estimator::kJointConformal) {
      // No calibration episode of the pair: no scores, so unbounded, with the fit's scale (the
      // file has the same fields for every pair).
      DeviationRecorder::Scores none;
      none.max.assign(horizon_steps + 1, {-1.0, -1.0});
      none.samples.assign(horizon_steps + 1, 0);
      EstimateJoint(fs, none, options, &b);
      AddCounts(*fs, &b);
    } else if (!cs) {
      // No calibration episode of the pair: unbounded.
      b.sigma_x.assign(horizon_steps + 1, kInf);
      b.sigma_y.assign(horizon_steps + 1, kInf);
      AddCounts(*fs, &b);
    } else if (options.estimator == Estimator::kConformal) {
      EstimatePerStep(*cs, options.alpha, &b);
      AddCounts(*cs, &b);
    } else {
      EstimateJoint(fs, *cs, options, &b);
      AddCounts(*cs, &b);
    }
    out.push_back(std::move(b));
  }
  return out;
}

}  // namespace

DeviationBounds DeviationBounds::Estimate(const DeviationRecorder& recorder,
                                          const BoundsOptions& options) {
  DTMR_THROW_UNLESS(options.estimator != Estimator::kJointConformal,
                    "the joint-conformal estimator needs separate fit and calibration episodes");
  return Estimate(recorder, recorder, options);
}

DeviationBounds DeviationBounds::Estimate(const DeviationRecorder& fit,
                                          const DeviationRecorder& calibration,
                                          const BoundsOptions& options) {
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), "invalid bounds options: " << why);
  DTMR_THROW_UNLESS(fit.horizon_steps() == calibration.horizon_steps() &&
                        fit.frame() == calibration.frame() && fit.frame() == options.frame,
                    "fit and calibration recorders and the options must share horizon and frame");
  const bool same = &fit == &calibration;
  DTMR_THROW_UNLESS(fit.plan_classes() == options.plan_classes &&
                        calibration.plan_classes() == options.plan_classes,
                    "the recorders and the options must share the plan classes");
  DeviationBounds out;
  out.options_ = options;
  out.horizon_steps_ = fit.horizon_steps();
  out.pairs_ =
      EstimatePairs(fit.scores(), calibration.scores(), same, options, out.horizon_steps_, -1);
  for (int k = 0; k < static_cast<int>(fit.class_scores().size()); ++k) {
    for (PairBounds& b : EstimatePairs(fit.class_scores()[k], calibration.class_scores()[k], same,
                                       options, out.horizon_steps_, k)) {
      out.class_pairs_.push_back(std::move(b));
    }
  }
  // Pair then class order.
  std::stable_sort(out.class_pairs_.begin(), out.class_pairs_.end(),
                   [](const PairBounds& a, const PairBounds& b) {
                     return std::tie(a.controller, a.failure) < std::tie(b.controller, b.failure);
                   });
  return out;
}

const PairBounds* DeviationBounds::Find(const std::string& controller,
                                        const std::string& failure) const {
  for (const auto& p : pairs_) {
    if (p.controller == controller && p.failure == failure) return &p;
  }
  return nullptr;
}

const PairBounds* DeviationBounds::FindForPlan(const std::string& controller,
                                               const std::string& failure,
                                               const std::vector<geometry::Point2>& plan) const {
  if (!class_pairs_.empty()) {
    const int k = options_.plan_classes.Of(plan);
    for (const auto& p : class_pairs_) {
      if (p.plan_class == k && p.controller == controller && p.failure == failure) {
        if (p.Bounded()) return &p;
        break;
      }
    }
  }
  return Find(controller, failure);
}

DeviationBounds DeviationBounds::AtLevel(double alpha) const {
  DTMR_THROW_UNLESS(
      options_.estimator == Estimator::kJointConformal,
      "only joint-conformal bounds can be re-levelled, these are " << ToString(options_.estimator));
  DTMR_THROW_UNLESS(alpha > 0 && alpha < 1, "alpha must be in (0, 1), got " << alpha);
  DeviationBounds out = *this;
  out.options_.alpha = alpha;
  for (auto* pairs : {&out.pairs_, &out.class_pairs_}) {
    for (auto& p : *pairs) {
      if (!p.scale_x.empty()) ApplyJointQuantile(alpha, &p);
    }
  }
  return out;
}

DeviationBounds DeviationBounds::FirstPeriod() const {
  DeviationBounds out = *this;
  for (auto* pairs : {&out.pairs_, &out.class_pairs_}) {
    for (auto& p : *pairs) {
      const double q = p.first_period_quantile;
      if (!std::isfinite(q) || p.first_period_scores.empty()) continue;
      for (std::size_t j = 0; j < 2 && j < p.sigma_x.size(); ++j) {
        for (int a = 0; a < 2; ++a) {
          const double s = a == 0 ? p.scale_x[j] : p.scale_y[j];
          if (std::isfinite(s)) (a == 0 ? p.sigma_x : p.sigma_y)[j] = std::nextafter(q * s, kInf);
        }
      }
    }
  }
  return out;
}

std::string DeviationBounds::ToJson() const {
  using nlohmann::json;
  json j;
  j["format"] = "dtmr-bounds";
  j["version"] = 2;
  j["estimator"] = ToString(options_.estimator);
  if (options_.estimator != Estimator::kMax) {
    j["alpha"] = ExactRationalString(options_.alpha);
    j["level"] = RationalString(1 - mpq_class(options_.alpha));
  } else {
    j["alpha"] = nullptr;
    j["level"] = nullptr;
  }
  j["frame"] = ToString(options_.frame);
  j["horizon_steps"] = horizon_steps_;
  switch (options_.estimator) {
    case Estimator::kMax:
      j["score"] = "largest deviation per horizon step and tube axis over every plan";
      break;
    case Estimator::kConformal:
      j["score"] = "per-episode largest deviation per horizon step and tube axis";
      break;
    case Estimator::kJointConformal:
      j["score"] =
          "per plan: largest deviation over its steps and both tube axes, divided by the "
          "per-step scale of the fit episodes; one plan per calibration episode";
      j["scale_floor"] = ExactRationalString(options_.scale_floor);
      break;
  }
  auto rationals = [](const std::vector<double>& v) {
    json a = json::array();
    for (double d : v) a.push_back(std::isfinite(d) ? json(ExactRationalString(d)) : json());
    return a;
  };
  auto pair_json = [&](const PairBounds& p) {
    json e;
    e["controller"] = p.controller;
    e["failure"] = p.failure;
    if (p.plan_class >= 0) e["plan_class"] = p.plan_class;
    e["episodes"] = p.episodes;
    e["episodes_per_step"] = p.episodes_per_step;
    e["samples_per_step"] = p.samples_per_step;
    e[AxisKey(options_.frame, 0, false)] = rationals(p.sigma_x);
    e[AxisKey(options_.frame, 1, false)] = rationals(p.sigma_y);
    if (options_.estimator == Estimator::kJointConformal) {
      e[AxisKey(options_.frame, 0, true)] = rationals(p.scale_x);
      e[AxisKey(options_.frame, 1, true)] = rationals(p.scale_y);
      e["calibration_scores"] = rationals(p.calibration_scores);
      e["quantile"] = std::isfinite(p.quantile) ? json(ExactRationalString(p.quantile)) : json();
      if (!p.first_period_scores.empty()) {
        e["first_period_scores"] = rationals(p.first_period_scores);
        e["first_period_quantile"] = std::isfinite(p.first_period_quantile)
                                         ? json(ExactRationalString(p.first_period_quantile))
                                         : json();
      }
    }
    return e;
  };
  json pairs = json::array();
  for (const auto& p : pairs_) pairs.push_back(pair_json(p));
  if (!options_.plan_classes.empty()) {
    j["plan_classes"] = {{"edges", rationals(options_.plan_classes.edges)},
                         {"steps", options_.plan_classes.steps},
                         {"reach",
                          "path length of the plan over steps 0..steps (doubles summed in step "
                          "order); class = number of edges <= it"}};
    json class_pairs = json::array();
    for (const auto& p : class_pairs_) class_pairs.push_back(pair_json(p));
    j["plan_class_pairs"] = std::move(class_pairs);
  }
  j["pairs"] = std::move(pairs);
  return j.dump(1) + "\n";
}

namespace {

using nlohmann::json;

struct JsonReader {
  const std::string& file;
  InputError Fail(const std::string& key, const std::string& reason) const {
    return InputError(file, 0, key, reason);
  }
  void OnlyKeys(const json& j, const std::string& where,
                std::initializer_list<const char*> known) const {
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (std::find_if(known.begin(), known.end(), [&](const char* k) { return it.key() == k; }) ==
          known.end()) {
        throw Fail(where.empty() ? it.key() : where + "." + it.key(), "unknown key");
      }
    }
  }
  // A non-negative rational, rounded up to a double; null is +inf when `allow_null`.
  double Bound(const json& v, const std::string& key, bool allow_null) const {
    mpq_class q;
    if (v.is_null() && allow_null) return kInf;
    if (v.is_string() && ParseRational(v.get<std::string>(), &q) && q >= 0) {
      return RoundUpToDouble(q);
    }
    throw Fail(key, allow_null ? "must be a non-negative rational string \"p/q\" or null"
                               : "must be a non-negative rational string \"p/q\"");
  }
  std::vector<double> Bounds(const json& e, const std::string& key, const char* name, std::size_t n,
                             bool allow_null) const {
    const std::string k = key + "." + name;
    if (!e.contains(name) || !e[name].is_array() || (n > 0 && e[name].size() != n)) {
      throw Fail(k,
                 n > 0 ? "must be an array of horizon_steps + 1 = " + std::to_string(n) + " entries"
                       : "must be an array");
    }
    std::vector<double> out;
    for (std::size_t s = 0; s < e[name].size(); ++s) {
      out.push_back(Bound(e[name][s], k + "[" + std::to_string(s) + "]", allow_null));
    }
    return out;
  }
};

}  // namespace

DeviationBounds DeviationBounds::FromJson(const std::string& text, const std::string& file) {
  const json j = ParseJsonStrict(text, file);
  const JsonReader r{file};
  if (!j.is_object()) throw r.Fail("", "expected a JSON object");
  r.OnlyKeys(j, "",
             {"format", "version", "estimator", "alpha", "level", "frame", "horizon_steps", "score",
              "scale_floor", "pairs", "plan_classes", "plan_class_pairs"});
  if (!j.contains("format") || j["format"] != "dtmr-bounds")
    throw r.Fail("format", "must be \"dtmr-bounds\"");
  if (!j.contains("version") || !j["version"].is_number_integer() ||
      (j["version"] != 1 && j["version"] != 2)) {
    throw r.Fail("version", "must be 1 or 2");
  }
  const int version = j["version"].get<int>();
  DeviationBounds out;
  if (!j.contains("estimator") || !j["estimator"].is_string() ||
      !ParseEstimator(j["estimator"].get<std::string>(), &out.options_.estimator) ||
      (version == 1 && out.options_.estimator == Estimator::kJointConformal)) {
    throw r.Fail("estimator", version == 1
                                  ? "must be \"max\" or \"conformal\""
                                  : "must be \"max\", \"conformal\" or \"joint-conformal\"");
  }
  if (out.options_.estimator != Estimator::kMax) {
    mpq_class a;
    if (!j.contains("alpha") || !j["alpha"].is_string() ||
        !ParseRational(j["alpha"].get<std::string>(), &a) || a <= 0 || a >= 1) {
      throw r.Fail("alpha", "must be a rational string in (0, 1)");
    }
    out.options_.alpha = a.get_d();
  }
  out.options_.frame = TubeFrame::kAxes;
  if (j.contains("frame")) {
    if (j["frame"] == "plan-chord" && version == 2) {
      out.options_.frame = TubeFrame::kPlanChord;
    } else if (j["frame"] != "axes") {
      throw r.Fail("frame", version == 1 ? "must be \"axes\" in version 1"
                                         : "must be \"axes\" or \"plan-chord\"");
    }
  }
  if (j.contains("scale_floor")) {
    out.options_.scale_floor = r.Bound(j["scale_floor"], "scale_floor", false);
  }
  if (!j.contains("horizon_steps") || !j["horizon_steps"].is_number_integer() ||
      j["horizon_steps"].get<long>() < 1 || j["horizon_steps"].get<long>() > 100000) {
    throw r.Fail("horizon_steps", "must be an integer in [1, 100000]");
  }
  out.horizon_steps_ = j["horizon_steps"].get<int>();
  const std::size_t n1 = static_cast<std::size_t>(out.horizon_steps_) + 1;
  const TubeFrame frame = out.options_.frame;
  const bool joint = out.options_.estimator == Estimator::kJointConformal;
  if (j.contains("plan_classes") != j.contains("plan_class_pairs")) {
    throw r.Fail(j.contains("plan_classes") ? "plan_class_pairs" : "plan_classes",
                 "plan_classes and plan_class_pairs come together");
  }
  if (j.contains("plan_classes")) {
    const json& c = j["plan_classes"];
    if (!c.is_object()) throw r.Fail("plan_classes", "must be an object");
    r.OnlyKeys(c, "plan_classes", {"edges", "steps", "reach"});
    out.options_.plan_classes.edges = r.Bounds(c, "plan_classes", "edges", 0, false);
    if (!c.contains("steps") || !c["steps"].is_number_integer() || c["steps"] < 1 ||
        c["steps"] > out.horizon_steps_)
      throw r.Fail("plan_classes.steps", "must be an integer in [1, horizon_steps]");
    out.options_.plan_classes.steps = c["steps"];
    std::string why;
    if (out.options_.plan_classes.edges.empty() || !out.options_.plan_classes.IsValid(&why))
      throw r.Fail("plan_classes.edges", why.empty() ? "must not be empty" : why);
  }
  auto parse_pair = [&](const json& e, const std::string& key, bool classed) {
    if (!e.is_object()) throw r.Fail(key, "must be an object");
    if (joint) {
      r.OnlyKeys(e, key,
                 {"controller", "failure", "episodes", "episodes_per_step", "samples_per_step",
                  AxisKey(frame, 0, false), AxisKey(frame, 1, false), AxisKey(frame, 0, true),
                  AxisKey(frame, 1, true), "calibration_scores", "quantile", "first_period_scores",
                  "first_period_quantile", "plan_class"});
    } else {
      r.OnlyKeys(e, key,
                 {"controller", "failure", "episodes", "episodes_per_step", "samples_per_step",
                  AxisKey(frame, 0, false), AxisKey(frame, 1, false), "plan_class"});
    }
    PairBounds p;
    for (const char* name : {"controller", "failure"}) {
      if (!e.contains(name) || !e[name].is_string() || e[name].get<std::string>().empty())
        throw r.Fail(key + "." + name, "must be a non-empty string");
    }
    p.controller = e["controller"];
    p.failure = e["failure"];
    if (e.contains("plan_class") != classed) {
      throw r.Fail(key + ".plan_class", classed ? "missing" : "only in plan_class_pairs");
    }
    if (classed) {
      if (!e["plan_class"].is_number_integer() || e["plan_class"] < 0 ||
          e["plan_class"] >= out.options_.plan_classes.size())
        throw r.Fail(key + ".plan_class", "must be an integer in [0, " +
                                              std::to_string(out.options_.plan_classes.size() - 1) +
                                              "]");
      p.plan_class = e["plan_class"];
    }
    for (const PairBounds& q : classed ? out.class_pairs_ : out.pairs_) {
      if (q.controller == p.controller && q.failure == p.failure && q.plan_class == p.plan_class)
        throw r.Fail(key, "pair " + p.controller + "/" + p.failure + " listed twice");
    }
    if (!e.contains("episodes") || !e["episodes"].is_number_integer() || e["episodes"] < 0)
      throw r.Fail(key + ".episodes", "must be a non-negative integer");
    p.episodes = e["episodes"];
    p.sigma_x = r.Bounds(e, key, AxisKey(frame, 0, false), n1, true);
    p.sigma_y = r.Bounds(e, key, AxisKey(frame, 1, false), n1, true);
    if (joint) {
      p.scale_x = r.Bounds(e, key, AxisKey(frame, 0, true), n1, true);
      p.scale_y = r.Bounds(e, key, AxisKey(frame, 1, true), n1, true);
      p.calibration_scores = r.Bounds(e, key, "calibration_scores", 0, true);
      if (!std::is_sorted(p.calibration_scores.begin(), p.calibration_scores.end()))
        throw r.Fail(key + ".calibration_scores", "must be sorted ascending");
      if (!e.contains("quantile")) throw r.Fail(key + ".quantile", "missing");
      p.quantile = r.Bound(e["quantile"], key + ".quantile", true);
      if (e.contains("first_period_scores") != e.contains("first_period_quantile")) {
        throw r.Fail(key + (e.contains("first_period_scores") ? ".first_period_quantile"
                                                              : ".first_period_scores"),
                     "first_period_scores and first_period_quantile come together");
      }
      if (e.contains("first_period_scores")) {
        p.first_period_scores = r.Bounds(e, key, "first_period_scores", 0, true);
        if (p.first_period_scores.empty() ||
            !std::is_sorted(p.first_period_scores.begin(), p.first_period_scores.end()))
          throw r.Fail(key + ".first_period_scores", "must be non-empty and sorted ascending");
        p.first_period_quantile =
            r.Bound(e["first_period_quantile"], key + ".first_period_quantile", true);
      }
    }
    for (const char* name : {"episodes_per_step", "samples_per_step"}) {
      if (!e.contains(name)) continue;
      const std::string k = key + "." + name;
      if (!e[name].is_array() || e[name].size() != n1)
        throw r.Fail(k, "must be an array of " + std::to_string(n1) + " integers");
      for (const json& v : e[name]) {
        if (!v.is_number_integer() || v < 0) throw r.Fail(k, "must hold non-negative integers");
        if (std::string(name) == "episodes_per_step")
          p.episodes_per_step.push_back(v.get<int>());
        else
          p.samples_per_step.push_back(v.get<long>());
      }
    }
    (classed ? out.class_pairs_ : out.pairs_).push_back(std::move(p));
  };
  if (!j.contains("pairs") || !j["pairs"].is_array()) throw r.Fail("pairs", "must be an array");
  for (std::size_t i = 0; i < j["pairs"].size(); ++i) {
    parse_pair(j["pairs"][i], "pairs[" + std::to_string(i) + "]", false);
  }
  if (j.contains("plan_class_pairs")) {
    if (!j["plan_class_pairs"].is_array()) throw r.Fail("plan_class_pairs", "must be an array");
    for (std::size_t i = 0; i < j["plan_class_pairs"].size(); ++i) {
      parse_pair(j["plan_class_pairs"][i], "plan_class_pairs[" + std::to_string(i) + "]", true);
    }
  }
  return out;
}

DeviationBounds DeviationBounds::Load(const std::string& path) {
  return FromJson(ReadFileToString(path), path);
}

}  // namespace dtmr::reach
