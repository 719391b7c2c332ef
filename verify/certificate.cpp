#include "verify/certificate.hpp"

#include <sstream>

#include "common/throw.hpp"
#include "reach/rational.hpp"

namespace dtmr::verify {

using nlohmann::json;

std::string ExactString(const reach::FT& value) {
  return reach::RationalString(reach::ToMpq(value));
}

namespace {

json Rational(double v) {
  return reach::ExactRationalString(v);
}

json Point(const reach::ExactPoint& p) {
  return json::array({ExactString(p.x()), ExactString(p.y())});
}

json Polygon(const reach::ExactPolygon& polygon) {
  json a = json::array();
  for (const auto& p : polygon.vertices()) a.push_back(Point(p));
  return a;
}

json Polygon(const geometry::Polygon2& polygon) {
  json a = json::array();
  for (const auto& p : polygon) a.push_back(json::array({Rational(p.x), Rational(p.y)}));
  return a;
}

json Rationals(const std::vector<double>& values) {
  json a = json::array();
  for (double v : values) a.push_back(Rational(v));
  return a;
}

json Tube(const reach::ReachableSet& set, const std::vector<double>& sigma_a,
          const std::vector<double>& sigma_b) {
  const std::size_t n1 = set.boxes().size();
  const std::vector<double> sa(sigma_a.begin(), sigma_a.begin() + n1);
  const std::vector<double> sb(sigma_b.begin(), sigma_b.begin() + n1);
  if (set.frame() == reach::TubeFrame::kAxes)
    return {{"frame", "axes"}, {"sigma_x", Rationals(sa)}, {"sigma_y", Rationals(sb)}};
  return {{"frame", "plan-chord"},
          {"sigma_along", Rationals(sa)},
          {"sigma_across", Rationals(sb)},
          {"scale_along", Rationals(set.scale_a())},
          {"scale_across", Rationals(set.scale_b())}};
}

// The workspace with its hull and its parts (free ones first, then the walls in the order of
// free_space.walls(), whose index the separations use), and every obstacle with its parts.
void WriteMap(const geometry::Map& map, const std::vector<std::string>& names,
              const reach::ExactFreeSpace& free_space, json* c) {
  json parts = json::array();
  for (const auto& p : free_space.free_parts())
    parts.push_back({{"polygon", Polygon(p)}, {"free", true}});
  for (const auto& w : free_space.walls())
    parts.push_back({{"polygon", Polygon(w.polygon)}, {"free", false}});
  (*c)["workspace"] = {{"polygon", Polygon(map.workspace())},
                       {"hull", Polygon(free_space.hull())},
                       {"parts", std::move(parts)}};
  json obstacles = json::array();
  for (std::size_t i = 0; i < map.obstacles().size(); ++i) {
    json own = json::array();
    for (const auto& p : free_space.parts()) {
      if (p.obstacle == static_cast<int>(i)) own.push_back(Polygon(p.polygon));
    }
    obstacles.push_back({{"name", i < names.size() ? names[i] : ""},
                         {"polygon", Polygon(map.obstacles()[i])},
                         {"parts", std::move(own)}});
  }
  (*c)["obstacles"] = std::move(obstacles);
}

}  // namespace

json MakeCertificate(const CertificateStatement& statement, const geometry::Map& map,
                     const std::vector<std::string>& obstacle_names,
                     const reach::ExactFreeSpace& free_space,
                     const std::vector<geometry::Point2>& prediction,
                     const std::vector<double>& sigma_a, const std::vector<double>& sigma_b,
                     const reach::ReachableSet& set, const reach::MotionBounds& motion,
                     const reach::SafetyResult& result) {
  DTMR_THROW_UNLESS(
      result.verdict == reach::Verdict::kSafe || result.verdict == reach::Verdict::kUnsafe,
      "only safe and unsafe verdicts have certificates, got " << reach::ToString(result.verdict));
  DTMR_THROW_UNLESS(set.boxes().size() == prediction.size(),
                    "a certificate covers the whole prediction");
  json c;
  c["format"] = "dtmr-certificate";
  c["version"] = 2;
  const auto& x = statement.state;
  c["statement"] = {
      {"scenario", statement.scenario},
      {"scenario_digest", statement.scenario_digest},
      {"controller", statement.controller},
      {"failure", statement.failure},
      {"step", statement.step},
      {"time", reach::RationalString(mpq_class(statement.step) * mpq_class(statement.dt))},
      {"state", json::array({Rational(x[0]), Rational(x[1]), Rational(x[2])})}};
  c["verdict"] = reach::ToString(result.verdict);
  const reach::Footprint& footprint = set.footprint();
  c["robot_radius"] = Rational(footprint.radius());
  c["chord_margin"] = {{"dt", reach::RationalString(motion.dt)},
                       {"speed_bound", reach::RationalString(motion.speed)},
                       {"turn_rate_bound", reach::RationalString(motion.turn_rate)},
                       {"value", reach::RationalString(motion.chord_margin)}};
  DTMR_THROW_UNLESS(motion.chord_margin == footprint.chord_margin(),
                    "the footprint was grown by another chord margin");
  json vertices = json::array();
  for (const auto& v : footprint.Vertices())
    vertices.push_back({reach::RationalString(v[0]), reach::RationalString(v[1])});
  c["footprint"] = {{"shape", footprint.Name()}, {"vertices", std::move(vertices)}};
  c["tube"] = Tube(set, sigma_a, sigma_b);
  json pred = json::array();
  for (const auto& p : prediction) pred.push_back({Rational(p.x), Rational(p.y)});
  c["prediction"] = std::move(pred);
  WriteMap(map, obstacle_names, free_space, &c);
  if (result.verdict == reach::Verdict::kSafe) {
    json seps = json::array();
    for (const auto& s : result.separations) {
      seps.push_back({{"piece", s.piece},
                      {"obstacle", s.obstacle},
                      {"part", s.part},
                      {"a", ExactString(s.a)},
                      {"b", ExactString(s.b)},
                      {"c", ExactString(s.c)}});
    }
    c["separations"] = std::move(seps);
  } else {
    const auto& w = *result.collision;
    c["collision"] = {{"piece", w.piece},
                      {"obstacle", w.obstacle},
                      {"lambda", ExactString(w.where.lambda)},
                      {"from", Point(w.where.from)},
                      {"to", Point(w.where.to)},
                      {"offset", Point(w.where.offset)}};
  }
  return c;
}

}  // namespace dtmr::verify
