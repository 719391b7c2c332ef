#pragma once
// Certificates (docs/certificates.md): self-contained JSON, every number an exact "p/q" string.
// Includes CGAL through reach/reachable_set.hpp; include only where a certificate is written.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "geometry/map.hpp"
#include "reach/reachable_set.hpp"

namespace dtmr::verify {

// The exact value of an Epeck number as "p/q".
std::string ExactString(const reach::FT& value);

struct CertificateStatement {
  std::string scenario, controller, failure;
  int step = 0;       // control period of the reference run the prediction was made at
  double time = 0.0;  // its time [s] (informative)
};

// Bounds on the effective motion of failure f, and the chord margin dt^2 v w / 8 they give.
using MotionBounds = reach::MotionBounds;

// The certificate of a decided verdict (safe or unsafe). `result` must come from
// CheckReachableSet with collect_witnesses on. The map's polygons must be convex.
nlohmann::json MakeCertificate(const CertificateStatement& statement, const geometry::Map& map,
                               const std::vector<std::string>& obstacle_names,
                               const std::vector<geometry::Point2>& prediction,
                               const std::vector<double>& sigma_x,
                               const std::vector<double>& sigma_y, double robot_radius,
                               const MotionBounds& motion, const reach::SafetyResult& result);

// True iff the checker can take certificates for this map (workspace and every obstacle convex).
bool MapIsCheckable(const geometry::Map& map, std::string* why);

}  // namespace dtmr::verify
