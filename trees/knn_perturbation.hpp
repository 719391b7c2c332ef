#pragma once
// The paper's kNN perturbation scheme (Sec. "Perturbation Based Uncertainty Assessment"):
// for every training sample s_i, delta_i = radius of the smallest ball around s_i holding N_s
// samples (s_i itself included, so delta_i is the distance to its (N_s - 1)-th other neighbour);
// at run time delta* = delta of the training sample nearest to the observation, and the plausible
// set = labels of all training samples within delta* (inclusive) of the observation.
//
// Metric: the same as the boundary-distance scheme (trees/metric.hpp): weighted L2 or L-infinity
// over (dx, dy, dtheta), circular on dtheta; the controller is matched exactly (only samples of
// the observation's controller count), as the tree's partition is per controller.
//
// The kd-tree is nanoflann's (L2 only, squared radii, strict "<"): the angle wrap is handled by
// indexing each sample twice (dtheta and its image shifted by 2 pi towards the other side), which
// makes the Euclidean distance to the nearer image the circular one; L-infinity queries are
// answered exactly from an L2 search of radius sqrt(3) r filtered by the L-infinity distance; and
// inclusive radii are obtained by passing the next double above the squared radius.
//
// Ties for the nearest sample take the one with the largest delta (deterministic, conservative).
// Empty sets cannot occur: the radius used is max(delta*, distance to the nearest sample), so the
// nearest sample's label is always plausible (when the observation is farther from every sample
// than that sample's own delta, the paper's rule would return nothing).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "trees/metric.hpp"
#include "trees/samples.hpp"

namespace dtmr::trees {

struct KnnOptions {
  int neighbors = 10;  // N_s >= 1; capped at the size of a controller's sample group
  Metric metric;
  std::string Validate() const;
};

struct KnnResult {
  int nearest_sample = -1;      // training sample index (same controller)
  double nearest_distance = 0;  // to it
  double delta = 0;             // delta* (its perturbation distance)
  double radius = 0;            // max(delta*, nearest_distance): the radius used
  std::uint64_t plausible = 0;  // label mask (bit = label code of the training set)
  int samples_within = 0;       // training samples within the radius
};

class KnnPerturbation {
 public:
  // `train` must be labelled; every controller code of a query must have samples.
  KnnPerturbation(const SampleSet& train, const KnnOptions& options);
  ~KnnPerturbation();
  KnnPerturbation(KnnPerturbation&&) noexcept;
  KnnPerturbation& operator=(KnnPerturbation&&) noexcept;

  // delta_i per training sample, in the training set's order.
  const std::vector<double>& deltas() const { return deltas_; }
  int num_labels() const { return num_labels_; }
  bool HasController(int controller) const;

  // No allocation. x[2] in (-pi, pi].
  void Query(const double* x, int controller, KnnResult* out) const;
  // For every label, the distance from x to the nearest training sample of that label and of
  // `controller` (+inf if it has none); `distances` holds num_labels() values. The score of the
  // calibrated kNN scheme (recovery/calibration.hpp). No allocation.
  void LabelDistances(const double* x, int controller, double* distances) const;

 private:
  struct Group;
  std::vector<std::unique_ptr<Group>> groups_;  // per controller code (null if no samples)
  std::vector<double> deltas_;
  std::vector<double> deltas_raw_;  // squared for L2 (nanoflann's own values), plain for L-inf
  KnnOptions options_;
  int num_labels_ = 0;
};

// 1 / (standard deviation) per axis over the samples (1 where it is 0): the default weights.
std::array<double, kNumAxes> InverseStdWeights(const SampleSet& samples);

}  // namespace dtmr::trees
