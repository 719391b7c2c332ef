#include "reach/prefilter.hpp"

#include <algorithm>
#include <cmath>

#include "common/throw.hpp"

namespace dtmr::reach {

std::vector<PreFilterClass> PreFilterPieces(const geometry::FclObstacleSet& obstacles,
                                            const std::vector<geometry::Point2>& prediction,
                                            const std::vector<double>& sigma_x,
                                            const std::vector<double>& sigma_y, double grow,
                                            const PreFilterOptions& options) {
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), "invalid pre-filter options: " << why);
  const std::size_t n1 = prediction.size();
  DTMR_THROW_UNLESS(n1 >= 2 && sigma_x.size() == n1 && sigma_y.size() == n1,
                    "prediction and sigma lengths must match and be >= 2");
  std::vector<PreFilterClass> out;
  out.reserve(n1 - 1);
  for (std::size_t k = 0; k + 1 < n1; ++k) {
    const auto& a = prediction[k];
    const auto& b = prediction[k + 1];
    // Inscribed disc of box k (inside the piece).
    const double inner = std::min(sigma_x[k], sigma_y[k]) + grow - options.tolerance;
    if (inner > 0 && obstacles.Collides(a, inner)) {
      out.push_back(PreFilterClass::kClearlyHitting);
      continue;
    }
    // Enclosing disc: centre at the chord midpoint; every corner is within half the chord plus
    // the larger corner distance.
    const geometry::Point2 mid{0.5 * (a.x + b.x), 0.5 * (a.y + b.y)};
    const double half_chord = 0.5 * std::hypot(b.x - a.x, b.y - a.y);
    const double corner = std::max(std::hypot(sigma_x[k] + grow, sigma_y[k] + grow),
                                   std::hypot(sigma_x[k + 1] + grow, sigma_y[k + 1] + grow));
    const double outer = (half_chord + corner) * (1 + 1e-12) + options.tolerance;
    out.push_back(obstacles.Distance(mid, outer) > options.tolerance ? PreFilterClass::kClearlyFar
                                                                     : PreFilterClass::kUndecided);
  }
  return out;
}

}  // namespace dtmr::reach
