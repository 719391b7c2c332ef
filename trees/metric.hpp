#pragma once
// The metric shared by the boundary-distance scheme and the kNN perturbation scheme, so that
// both are compared on equal terms: per-axis weighted L2 or L-infinity over (dx, dy, dtheta),
// with the circular distance on dtheta (an angle difference in (-pi, pi]: |a - b| or
// 2 pi - |a - b|, whichever is smaller). The controller is matched exactly (it selects the
// partition / the sample group), it is not part of the distance.
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>

#include "trees/samples.hpp"

namespace dtmr::trees {

enum class MetricKind { kL2, kLinf };

struct Metric {
  MetricKind kind = MetricKind::kL2;
  // Multiplies each axis' difference; the default of a fitted tree is 1 / (training std).
  std::array<double, kNumAxes> weights{1.0, 1.0, 1.0};

  // Whether the weights are positive and finite; if not and `why` is given, the reason.
  bool IsValid(std::string* why) const;
};

namespace internal {

// Circular distance between two angles in [-pi, pi].
inline double AngleGap(double a, double b) {
  const double d = std::abs(a - b);
  return d <= std::numbers::pi ? d : 2 * std::numbers::pi - d;
}

// Unweighted distance from p to the closed interval [lo, hi] along `axis` (circular on dtheta,
// where [lo, hi] is inside [-pi, pi]). Monotone in the interval: a sub-interval never gets a
// smaller gap, also in floating point, which makes it a valid pruning bound.
inline double AxisGap(int axis, double p, double lo, double hi) {
  if (lo <= p && p <= hi) return 0.0;
  if (axis != 2) return p < lo ? lo - p : p - hi;
  return std::min(AngleGap(p, lo), AngleGap(p, hi));
}

// The next double above a finite x (std::nextafter(x, +inf) without the library call).
inline double NextUp(double x) {
  if (x == 0) return std::numeric_limits<double>::denorm_min();
  const auto bits = std::bit_cast<std::uint64_t>(x);
  return std::bit_cast<double>(x > 0 ? bits + 1 : bits - 1);
}

// Per-axis term: squared weighted gap for L2, weighted gap for L-infinity.
inline double AxisTerm(MetricKind kind, double weight, double gap) {
  const double g = weight * gap;
  return kind == MetricKind::kL2 ? g * g : g;
}

inline double Combine(MetricKind kind, double t0, double t1, double t2) {
  return kind == MetricKind::kL2 ? t0 + t1 + t2 : std::max(t0, std::max(t1, t2));
}

// From the combined terms to the distance.
inline double Finish(MetricKind kind, double combined) {
  return kind == MetricKind::kL2 ? std::sqrt(combined) : combined;
}

}  // namespace internal

// Distance between two points (dtheta circular).
inline double PointDistance(const Metric& m, const double* a, const double* b) {
  double t[kNumAxes];
  for (int i = 0; i < kNumAxes; ++i)
    t[i] = internal::AxisTerm(m.kind, m.weights[i],
                              i == 2 ? internal::AngleGap(a[i], b[i]) : std::abs(a[i] - b[i]));
  return internal::Finish(m.kind, internal::Combine(m.kind, t[0], t[1], t[2]));
}

}  // namespace dtmr::trees
