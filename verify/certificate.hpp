#pragma once
// Certificates (docs/certificates.md, format version 2): self-contained JSON, every number an
// exact "p/q" string. Internal to verify/: it includes CGAL through reach/reachable_set.hpp.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "geometry/map.hpp"
#include "mpc/unicycle.hpp"
#include "reach/reachable_set.hpp"

namespace dtmr::verify {

// The exact value of an Epeck number as "p/q".
std::string ExactString(const reach::FT& value);

// What a certificate is about: the prediction that `controller` made at `step` of its reference
// run under `failure`, from the observed state `state`.
struct CertificateStatement {
  std::string scenario, scenario_digest, controller, failure;
  int step = 0;
  double dt = 0.1;  // the statement's time is step x dt, exactly
  mpc::State state = mpc::State::Zero();
};

// The certificate of a decided verdict (safe or unsafe). `result` must come from
// CheckReachableSet(set, free_space) with collect_witnesses on; `sigma_a`/`sigma_b` are the
// bounds the set was built with (in its frame).
nlohmann::json MakeCertificate(const CertificateStatement& statement, const geometry::Map& map,
                               const std::vector<std::string>& obstacle_names,
                               const reach::ExactFreeSpace& free_space,
                               const std::vector<geometry::Point2>& prediction,
                               const std::vector<double>& sigma_a,
                               const std::vector<double>& sigma_b, const reach::ReachableSet& set,
                               const reach::MotionBounds& motion,
                               const reach::SafetyResult& result);

}  // namespace dtmr::verify
