#pragma once
// Synthetic monitor samples for benchmarks and the coverage study: four failure signatures whose
// mean deviation scales with the deployed controller, plus Gaussian noise; dtheta wrapped.
// (The toolkit's real samples come from `dtmr train`; this keeps trees/ benchmarks standalone.)
#include <array>
#include <cmath>
#include <random>

#include "trees/samples.hpp"

namespace dtmr::trees::bench {

inline SampleSet SyntheticSamples(std::size_t n, std::uint64_t seed, double noise = 0.12) {
  SampleSet s;
  s.controller_names = {"mpc_a", "mpc_b", "mpc_c"};
  s.label_names = {"gps", "left_motor", "nominal", "right_motor"};
  const std::array<std::array<double, 3>, 4> offset{
      {{-0.2, 0.4, 0.0}, {0.3, 0.1, 0.2}, {0.0, 0.0, 0.0}, {0.3, -0.1, -0.2}}};
  const std::array<double, 3> scale{1.0, 1.5, 0.7};
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, noise);
  s.x.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int c = static_cast<int>(rng() % 3), y = static_cast<int>(rng() % 4);
    std::array<double, 3> x;
    for (int a = 0; a < 3; ++a) x[a] = offset[y][a] * scale[c] + gauss(rng);
    x[2] = WrapAngle(x[2]);
    s.Add(x, c, y);
  }
  return s;
}

}  // namespace dtmr::trees::bench
