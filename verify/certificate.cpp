#include "verify/certificate.hpp"

#include <sstream>

#include "common/throw.hpp"
#include "reach/rational.hpp"

namespace dtmr::verify {

using nlohmann::json;

std::string ExactString(const reach::FT& value) {
  std::ostringstream os;
  os << CGAL::exact(value);  // GMP rational: "p/q" or "p"
  return os.str();
}

namespace {

json Rational(double v) {
  return reach::ExactRationalString(v);
}

json PointJson(const geometry::Point2& p) {
  return json::array({Rational(p.x), Rational(p.y)});
}

json PolygonJson(const geometry::Polygon2& polygon) {
  json a = json::array();
  for (const auto& p : polygon) a.push_back(PointJson(p));
  return a;
}

}  // namespace

bool MapIsCheckable(const geometry::Map& map, std::string* why) {
  if (!geometry::ToExact(map.workspace()).is_convex()) {
    if (why) *why = "the workspace is not convex";
    return false;
  }
  for (std::size_t i = 0; i < map.obstacles().size(); ++i) {
    if (!geometry::ToExact(map.obstacles()[i]).is_convex()) {
      if (why) *why = "obstacle " + std::to_string(i) + " is not convex";
      return false;
    }
  }
  return true;
}

json MakeCertificate(const CertificateStatement& statement, const geometry::Map& map,
                     const std::vector<std::string>& obstacle_names,
                     const std::vector<geometry::Point2>& prediction,
                     const std::vector<double>& sigma_x, const std::vector<double>& sigma_y,
                     double robot_radius, const MotionBounds& motion,
                     const reach::SafetyResult& result) {
  std::string why;
  DTMR_THROW_UNLESS(MapIsCheckable(map, &why), "map cannot be certified: " << why);
  DTMR_THROW_UNLESS(
      result.verdict == reach::Verdict::kSafe || result.verdict == reach::Verdict::kUnsafe,
      "only safe and unsafe verdicts have certificates, got " << reach::ToString(result.verdict));
  json c;
  c["format"] = "dtmr-certificate";
  c["version"] = 1;
  c["statement"] = {{"scenario", statement.scenario},
                    {"controller", statement.controller},
                    {"failure", statement.failure},
                    {"step", statement.step},
                    {"time", Rational(statement.time)}};
  c["verdict"] = reach::ToString(result.verdict);
  c["robot_radius"] = Rational(robot_radius);
  c["chord_margin"] = {{"dt", ExactString(motion.dt)},
                       {"speed_bound", ExactString(motion.speed)},
                       {"turn_rate_bound", ExactString(motion.turn_rate)},
                       {"value", ExactString(motion.chord_margin)}};
  json pred = json::array(), sx = json::array(), sy = json::array();
  for (std::size_t k = 0; k < prediction.size(); ++k) {
    pred.push_back(PointJson(prediction[k]));
    sx.push_back(Rational(sigma_x[k]));
    sy.push_back(Rational(sigma_y[k]));
  }
  c["prediction"] = std::move(pred);
  c["sigma_x"] = std::move(sx);
  c["sigma_y"] = std::move(sy);
  c["workspace"] = PolygonJson(map.workspace());
  json obstacles = json::array();
  for (std::size_t i = 0; i < map.obstacles().size(); ++i) {
    obstacles.push_back({{"name", i < obstacle_names.size() ? obstacle_names[i] : ""},
                         {"polygon", PolygonJson(map.obstacles()[i])}});
  }
  c["obstacles"] = std::move(obstacles);
  // With convex obstacles each obstacle is its own single convex part: part index = obstacle.
  json seps = json::array();
  for (const auto& s : result.separations) {
    seps.push_back({{"piece", s.piece},
                    {"obstacle", s.part},
                    {"a", ExactString(s.a)},
                    {"b", ExactString(s.b)},
                    {"c", ExactString(s.c)}});
  }
  if (result.verdict == reach::Verdict::kSafe) {
    c["separations"] = std::move(seps);
  } else {
    const auto& w = *result.collision;
    c["collision"] = {{"piece", w.piece},
                      {"obstacle", w.part},
                      {"lambda", ExactString(w.lambda)},
                      {"point", json::array({ExactString(w.point.x()), ExactString(w.point.y())})}};
  }
  return c;
}

}  // namespace dtmr::verify
