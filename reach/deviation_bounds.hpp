#pragma once
// Deviation bounds sigma[c][f][j]: for controller c deployed under failure f, how far the true
// position at time t + j dt may lie from the plan's prediction x_p,t(j), per axis of the tube
// frame and per horizon step j = 0..N.
//
// Tube frames (one definition, TubeDeviation below):
//   - kAxes: the world axes x and y (bounds.json version 1);
//   - kPlanChord: along and across the plan's chord at step j, d_j = p_{j+1} - p_j for j < N and
//     d_N = p_N - p_{N-1} (the exact differences of the plan's double positions; d_j = (1, 0) if
//     it is exactly zero). The along deviation of a true position q is d_j.(q - p_j) / |d_j|, the
//     across one d_j_perp.(q - p_j) / |d_j| with d_perp = (-d_y, d_x). A tube that follows the
//     plan is narrow where the plan turns across it, and needs no sqrt(2) at diagonal headings.
// Every recorded deviation is an upper bound of the exact value on the logged doubles: the double
// evaluation is rounded up by a bound on its own error.
//
// The unit of calibration is a plan: the deviations of one plan at its steps 0..J while its
// controller stayed deployed and the failure did not change (J <= N). Plans of one episode are
// not exchangeable (they share the episode's noise and route); episodes are. Three estimators:
//   - max: the largest deviation per step and axis over every plan (the paper's sigma);
//   - conformal (per step): per episode the largest deviation per step and axis, and the
//     ceil((n + 1)(1 - alpha))-th smallest of the n episode scores. Covers a fresh episode's
//     step j on axis a with probability >= 1 - alpha, for each (j, a) on its own, not jointly;
//   - joint-conformal: a per-step scale s(j, a) from separate fit episodes (the running maximum
//     over steps <= j of their largest deviation, floored; 1 m for a pair without fit data),
//     and from each calibration episode one plan per pair, drawn uniformly among that episode's
//     plans of the pair realised over their whole horizon (a plan cut short by a switch would
//     score low: censoring); its score is max over j <= J and both axes of dev(j, a) / s(j, a), and
//     sigma(j, a) = q s(j, a) with q the ceil((n + 1)(1 - alpha))-th smallest of the n scores. For
//     a fresh plan drawn the same way from a fresh episode exchangeable with the calibration
//     episodes, P(it leaves its tube at any step j <= J, on either axis) <= alpha (split
//     conformal; proofs/SOUNDNESS.md, docs/certificates.md).
// With too few episodes for the level (rank > n) a conformal bound is unbounded (+inf).
//
// Plan classes (optional; Mondrian conformal). How far a plan deviates depends on the plan: a
// plan from rest covers a fraction of the ground of a plan at speed, and deviates ~10x less. With
// PlanClasses set, every plan also falls in one class by its reach, the path length of its steps
// 0..steps (a function of the plan alone, known before its outcome; computed on the doubles in a
// fixed order, so training, the loop and the audit assign a plan the same class), against fixed
// edges; each estimator then also runs per (pair, class) on that class's plans only
// (its own scale, its own one drawn plan per episode, its own quantile), and the tube of a fresh
// plan is its class's when that class is bounded, else the pair's over all plans
// (DeviationBounds::FindForPlan). The joint guarantee then holds per class: a fresh plan of class
// k leaves its class tube with probability <= alpha. Certificates and dtmr-check use the pairs
// over all plans only (bounds.json keeps them under "pairs"; the class tubes are under
// "plan_class_pairs").
#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "geometry/polygon.hpp"

namespace dtmr::reach {

enum class Estimator { kMax, kConformal, kJointConformal };
const char* ToString(Estimator estimator);  // "max", "conformal", "joint-conformal"
// Parses ToString's names; false for anything else.
bool ParseEstimator(const std::string& name, Estimator* estimator);

enum class TubeFrame { kAxes, kPlanChord };
const char* ToString(TubeFrame frame);  // "axes", "plan-chord"

// The classes of plans by reach (see above). Empty edges: one class, every plan.
struct PlanClasses {
  std::vector<double> edges;  // strictly increasing, finite, > 0 [m]
  int steps = 0;              // the reach is taken over steps 0..steps (>= 1 when edges are set)
  bool empty() const { return edges.empty(); }
  int size() const { return static_cast<int>(edges.size()) + 1; }
  // The class of a plan: the number of edges <= its reach, the path length of steps 0..steps
  // (0 .. edges.size()). Not a safety quantity: it only picks which valid tube applies.
  int Of(const std::vector<geometry::Point2>& plan) const;
  bool IsValid(std::string* why) const;
  bool operator==(const PlanClasses&) const = default;
};

struct BoundsOptions {
  Estimator estimator = Estimator::kMax;
  double alpha = 0.1;  // conformal miscoverage; the level is 1 - alpha
  TubeFrame frame = TubeFrame::kAxes;
  // Joint: the floor of the per-step scale [m], so that a step without spread (j = 0 of a noise-
  // free plan) does not divide by zero.
  double scale_floor = 1e-3;
  PlanClasses plan_classes;  // empty: tubes over all plans only
  bool IsValid(std::string* why) const;
};

// The chord direction of a plan at step j (see above), in double: exact whenever the difference
// of the two doubles is a double, and zero exactly when the exact difference is zero.
geometry::Point2 PlanChord(const std::vector<geometry::Point2>& plan, std::size_t j);

// |deviation| of the true position q from plan step j on both axes of `frame`, rounded up.
std::array<double, 2> TubeDeviation(TubeFrame frame, const std::vector<geometry::Point2>& plan,
                                    std::size_t j, const geometry::Point2& q);

// The bound of one controller-failure pair. Unbounded entries are +infinity. In frame kAxes
// sigma_x / sigma_y are the x and y half-widths; in kPlanChord the along and across ones.
struct PairBounds {
  std::string controller, failure;
  int plan_class = -1;  // -1: over all plans; else the PlanClasses class it is conditioned on
  int episodes = 0;
  std::vector<double> sigma_x, sigma_y;  // j = 0..N
  std::vector<int> episodes_per_step;    // episodes with a plan that reached step j
  std::vector<long> samples_per_step;    // plan deviations seen at step j
  // Joint-conformal only: the per-step scale from the fit episodes, the calibration scores (one
  // per calibration episode, sorted) and the quantile q (sigma = q scale, rounded up).
  std::vector<double> scale_x, scale_y;
  std::vector<double> calibration_scores;
  double quantile = 0;
  // Joint-conformal only, the first period's tube (DeviationBounds::FirstPeriod): the scores of
  // the same drawn plans over steps 0..1 alone (sorted) and their quantile; empty and +inf when
  // not estimated (bounds.json without them): then the first period takes sigma.
  std::vector<double> first_period_scores;
  double first_period_quantile = std::numeric_limits<double>::infinity();
  bool Bounded() const;  // every entry finite
};

// Collects per-plan deviations from logs, episode by episode.
class DeviationRecorder {
 public:
  DeviationRecorder(int horizon_steps, TubeFrame frame = TubeFrame::kAxes,
                    PlanClasses classes = {});
  int horizon_steps() const { return horizon_steps_; }
  TubeFrame frame() const { return frame_; }
  const PlanClasses& plan_classes() const { return classes_; }

  // Plans between BeginEpisode and EndEpisode form one episode; `seed` draws the one plan per
  // pair that the joint estimator keeps (reservoir sampling, deterministic).
  void BeginEpisode(std::uint64_t seed);
  // One plan x_p(0..M) (M <= N) of `controller` under `failure`, and the true positions at its
  // steps 0..J (J <= M): the steps while the controller stayed deployed and the failure acted.
  void AddPlan(const std::string& controller, const std::string& failure,
               const std::vector<geometry::Point2>& plan,
               const std::vector<geometry::Point2>& realised);
  void EndEpisode();
  // Shorthand for an episode with one controller and one failure throughout: predicted[t] is the
  // plan made at step t (may be empty for a step without a usable plan), realised[t] the true
  // position at step t.
  void AddEpisode(const std::string& controller, const std::string& failure,
                  const std::vector<std::vector<geometry::Point2>>& predicted,
                  const std::vector<geometry::Point2>& realised, std::uint64_t seed = 0);
  // Appends the episodes of `other` (same horizon and frame), in order.
  void Merge(const DeviationRecorder& other);

  struct Scores {
    std::vector<std::array<double, 2>> max;                       // [j], -1 where never reached
    std::vector<long> samples;                                    // [j]
    std::vector<std::vector<std::array<double, 2>>> episode_max;  // [episode][j], -1: not reached
    std::vector<std::vector<std::array<double, 2>>> drawn_plan;   // [episode][j <= J]
    int episodes = 0;
  };
  using Key = std::pair<std::string, std::string>;  // (controller, failure)
  const std::map<Key, Scores>& scores() const { return scores_; }
  // Per plan class (empty without classes): [class][pair].
  const std::vector<std::map<Key, Scores>>& class_scores() const { return class_scores_; }
  // Appends another recorder's scores() and class_scores() (same horizon, frame and classes), in
  // order, as Merge does: for scores sent from another process (common/job_runner.hpp).
  void MergeRecorded(const std::map<Key, Scores>& scores,
                     const std::vector<std::map<Key, Scores>>& class_scores);

 private:
  struct Open {  // the episode being recorded, per pair
    std::vector<std::array<double, 2>> episode_max;
    std::vector<std::array<double, 2>> drawn;
    long full_plans = 0;  // plans realised over their whole horizon
  };
  void Record(Scores* s, Open* o, const std::vector<std::array<double, 2>>& dev, bool full);
  static void EndEpisodeOf(std::map<Key, Open>* open, std::map<Key, Scores>* scores);
  static void MergeScores(const std::map<Key, Scores>& from, std::map<Key, Scores>* into);
  int horizon_steps_;
  TubeFrame frame_;
  PlanClasses classes_;
  bool in_episode_ = false;
  std::uint64_t rng_ = 0;
  std::map<Key, Scores> scores_;
  std::map<Key, Open> open_;
  std::vector<std::map<Key, Scores>> class_scores_;
  std::vector<std::map<Key, Open>> class_open_;
};

class DeviationBounds {
 public:
  // max: every episode of `recorder`; conformal: its episodes are the calibration ones.
  // Joint-conformal needs separate fit and calibration episodes: throws std::invalid_argument.
  static DeviationBounds Estimate(const DeviationRecorder& recorder, const BoundsOptions& options);
  // max over fit and calibration; per-step conformal on the calibration episodes; joint: the
  // scale from `fit`, the scores from `calibration`. Both recorders must share horizon and frame.
  static DeviationBounds Estimate(const DeviationRecorder& fit,
                                  const DeviationRecorder& calibration,
                                  const BoundsOptions& options);

  Estimator estimator() const { return options_.estimator; }
  double alpha() const { return options_.alpha; }
  TubeFrame frame() const { return options_.frame; }
  int horizon_steps() const { return horizon_steps_; }
  const std::vector<PairBounds>& pairs() const { return pairs_; }
  const PlanClasses& plan_classes() const { return options_.plan_classes; }
  // The tubes per (pair, plan class), in pair then class order; empty without classes.
  const std::vector<PairBounds>& class_pairs() const { return class_pairs_; }
  // The tube over all plans; nullptr if the pair is absent.
  const PairBounds* Find(const std::string& controller, const std::string& failure) const;
  // The tube for this plan: its class's when that is bounded at every step, else Find's.
  const PairBounds* FindForPlan(const std::string& controller, const std::string& failure,
                                const std::vector<geometry::Point2>& plan) const;
  // Joint-conformal bounds at another level, from the stored calibration scores (exact same
  // scales); throws std::invalid_argument for another estimator or alpha outside (0, 1).
  DeviationBounds AtLevel(double alpha) const;
  // The tubes for a check over steps 0..1 only (the first period of a driving plan, which the
  // backup check answers for; docs/recovery.md): joint-conformal pairs with first-period scores
  // take sigma(j) = q1 scale(j) at j <= 1, q1 the conformal quantile of the drawn plans' scores
  // over steps 0..1; every other entry is sigma's. A fresh plan drawn as the calibration plans
  // were leaves this tube at step 0 or 1 with probability <= alpha; beyond step 1 these bounds
  // claim nothing of their own (they are sigma). The joint quantile is set by the whole horizon,
  // so one plan that deviates late widens every step of sigma; q1 only sees the first period.
  DeviationBounds FirstPeriod() const;

  // bounds.json (version 2): sigmas as exact "p/q" strings (null when unbounded), with the
  // estimator, the level, the frame, the sample counts and, for joint-conformal, the scales and
  // calibration scores. See docs/certificates.md.
  std::string ToJson() const;
  // Strict parse of versions 1 (axes) and 2; bad input throws InputError naming `file` and the
  // key. A rational that is not a double is rounded up to the next double, so a bound never
  // shrinks.
  static DeviationBounds FromJson(const std::string& text, const std::string& file);
  static DeviationBounds Load(const std::string& path);

 private:
  BoundsOptions options_;
  int horizon_steps_ = 0;
  std::vector<PairBounds> pairs_;
  std::vector<PairBounds> class_pairs_;
};

// The conformal rank ceil((n + 1)(1 - alpha)) (1-based), computed exactly on the double alpha.
long ConformalRank(long n, double alpha);
// The smallest number of calibration scores for which the rank is <= n at miscoverage alpha.
long MinimumCalibrationSize(double alpha);

}  // namespace dtmr::reach
