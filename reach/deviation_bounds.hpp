#pragma once
// Deviation bounds sigma[c][f][j]: for controller c deployed under failure f, how far the true
// position at time t + j dt may lie from the plan's prediction x_p,t(j), per axis (x, y) and per
// horizon step j = 0..N.
//
// The exchangeable unit is the episode: one score per episode, step and axis, the largest
// deviation over the episode's times t. Two estimators turn the scores into a bound:
//   - max: the largest score (the paper's sigma);
//   - conformal: the ceil((n + 1)(1 - alpha))-th smallest of the n scores (split-conformal). For a
//     fresh episode drawn like the calibration ones, the probability that its score is <= the
//     bound is >= 1 - alpha. With too few episodes (rank > n) the bound is unbounded (+inf).
// Deviations are computed in double precision and rounded up by one ulp, so each score is >= the
// exact |x_true - x_p| of the logged doubles.
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "geometry/polygon.hpp"

namespace dtmr::reach {

enum class Estimator { kMax, kConformal };
const char* ToString(Estimator estimator);

struct BoundsOptions {
  Estimator estimator = Estimator::kMax;
  double alpha = 0.1;  // conformal miscoverage; the level is 1 - alpha
  bool IsValid(std::string* why) const;
};

// The bound of one controller-failure pair. Unbounded entries are +infinity.
struct PairBounds {
  std::string controller, failure;
  int episodes = 0;
  std::vector<double> sigma_x, sigma_y;  // j = 0..N
  std::vector<int> episodes_per_step;    // episodes that reached t + j dt at least once
  std::vector<long> samples_per_step;    // (t, j) deviations seen at step j
  bool Bounded() const;                  // every entry finite
};

// Collects per-episode scores from logs.
class DeviationRecorder {
 public:
  explicit DeviationRecorder(int horizon_steps);
  int horizon_steps() const { return horizon_steps_; }
  // One episode: predicted[t] is the plan made at step t (x_p,t(0..M) positions, M <= N, may be
  // empty for a step without a usable plan); realised[t] is the true position at step t.
  void AddEpisode(const std::string& controller, const std::string& failure,
                  const std::vector<std::vector<geometry::Point2>>& predicted,
                  const std::vector<geometry::Point2>& realised);

  struct Scores {
    std::vector<std::vector<double>> x, y;  // [j][episode]; only episodes that reached step j
    std::vector<long> samples;              // [j]
    int episodes = 0;
  };
  const std::map<std::pair<std::string, std::string>, Scores>& scores() const { return scores_; }

 private:
  int horizon_steps_;
  std::map<std::pair<std::string, std::string>, Scores> scores_;
};

class DeviationBounds {
 public:
  static DeviationBounds Estimate(const DeviationRecorder& recorder, const BoundsOptions& options);

  Estimator estimator() const { return options_.estimator; }
  double alpha() const { return options_.alpha; }
  int horizon_steps() const { return horizon_steps_; }
  const std::vector<PairBounds>& pairs() const { return pairs_; }
  // nullptr if the pair is absent.
  const PairBounds* Find(const std::string& controller, const std::string& failure) const;

  // bounds.json: sigmas as exact "p/q" strings (null when unbounded), with the estimator, the
  // level and the sample counts. See docs/certificates.md.
  std::string ToJson() const;
  // Strict parse; bad input throws InputError naming `file` and the key. A rational that is not
  // a double is rounded up to the next double, so the bound never shrinks.
  static DeviationBounds FromJson(const std::string& text, const std::string& file);
  static DeviationBounds Load(const std::string& path);

 private:
  BoundsOptions options_;
  int horizon_steps_ = 0;
  std::vector<PairBounds> pairs_;
};

// The conformal rank ceil((n + 1)(1 - alpha)) (1-based), computed exactly on the double alpha.
long ConformalRank(long n, double alpha);

}  // namespace dtmr::reach
