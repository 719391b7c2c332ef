// The certificate checker. Every number is an exact GMP rational; there is no floating point.
// Reading order: reading (malformed input -> kUnreadable), exact geometry, the certificate and its
// checks (numbered as in proofs/SOUNDNESS.md), the trusted files, the run check, the command line.
#include "proofs/checker.hpp"

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <set>
#include <stdexcept>
#include <tuple>

#include <nlohmann/json.hpp>

#include "proofs/sha256.hpp"

namespace dtmr::proofs {
namespace {

using nlohmann::json;

template <int kind>  // 0: unreadable, 1: invalid
struct Rejection : std::runtime_error {
  using std::runtime_error::runtime_error;
};
using Malformed = Rejection<0>;
using Invalid = Rejection<1>;

constexpr std::size_t kMaxDigits = 2000;    // per numerator / denominator: "huge" is malformed
constexpr std::size_t kMaxItems = 100000;   // per array
constexpr std::size_t kMaxVertices = 1000;  // per polygon (the polygon tests are quadratic)
const char* kUsage = "usage: dtmr-check [--trusted FILE --bounds FILE] [--run DIR] [--] [CERT...]";

std::string At(const std::string& where, std::size_t i) {
  return where + "[" + std::to_string(i) + "]";
}

// ---- Reading ----

// JSON in which no object repeats a key (nlohmann-json would keep the last one silently).
json Parse(const std::string& text, const std::string& what) {
  std::vector<std::set<std::string>> open;  // the keys read so far in each open object
  const json::parser_callback_t unique = [&](int, json::parse_event_t event, json& value) {
    if (event == json::parse_event_t::object_start) open.emplace_back();
    if (event == json::parse_event_t::object_end) open.pop_back();
    if (event == json::parse_event_t::key && !open.back().insert(value.get<std::string>()).second)
      throw Malformed(what + ": the key \"" + value.get<std::string>() + "\" appears twice");
    return true;
  };
  try {
    return json::parse(text, unique);
  } catch (const json::exception& e) {
    throw Malformed(what + " is not valid JSON: " + e.what());
  }
}

// An object with exactly these keys; a key written "?key" is optional, "*" allows any key.
const json& Object(const json& j, const std::set<std::string>& keys, const std::string& where) {
  if (!j.is_object()) throw Malformed(where + " must be an object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!keys.count(it.key()) && !keys.count("?" + it.key()) && !keys.count("*"))
      throw Malformed(where + "." + it.key() + " is not a known key");
  }
  for (const auto& k : keys) {
    if (k[0] != '?' && k[0] != '*' && !j.contains(k))
      throw Malformed(where + "." + k + " is missing");
  }
  return j;
}

void Format(const json& j, const char* format, int version, const std::string& where) {
  if (!j.is_object() || j.value("format", "") != format || j.value("version", 0) != version)
    throw Malformed(where + ": format must be " + format + ", version " + std::to_string(version));
}

// "p/q" or "p": optional '-', decimal digits, q > 0, each part at most kMaxDigits digits.
Q Rational(const json& j, const std::string& where, bool non_negative = false) {
  const std::string s = j.is_string() ? j.get<std::string>() : "", num = s.substr(0, s.find('/'));
  const std::string den = s.find('/') == std::string::npos ? "1" : s.substr(s.find('/') + 1);
  auto digits = [](const std::string& t, std::size_t start) {
    return t.size() > start && t.size() - start <= kMaxDigits &&
           std::all_of(t.begin() + start, t.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  if (!digits(num, num[0] == '-') || !digits(den, 0) || mpz_class(den, 10) == 0)
    throw Malformed(where + " is not a rational string \"p/q\" (q > 0, at most 2000 digits)");
  Q q(mpz_class(num, 10), mpz_class(den, 10));
  q.canonicalize();
  if (non_negative && q < 0) throw Malformed(where + " must be >= 0");
  return q;
}

// An object of exactly these rational fields, by name.
std::map<std::string, Q> Fields(const json& j, const std::set<std::string>& keys,
                                const std::string& where, bool non_negative = false) {
  std::map<std::string, Q> out;
  for (const auto& k : keys) out[k] = Rational(Object(j, keys, where)[k], k, non_negative);
  return out;
}

const json& Array(const json& j, const std::string& where, std::size_t lo,
                  std::size_t hi = kMaxItems) {
  if (!j.is_array() || j.size() < lo || j.size() > hi)
    throw Malformed(where + " must be an array of " + std::to_string(lo) + " to " +
                    std::to_string(hi) + " entries");
  return j;
}

std::vector<Q> Rationals(const json& j, const std::string& where, std::size_t n) {
  std::vector<Q> out;
  for (std::size_t i = 0; i < Array(j, where, n, n).size(); ++i)
    out.push_back(Rational(j[i], At(where, i), true));
  return out;
}

QPoint Point(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 2) throw Malformed(where + " must be a pair [x, y]");
  return {Rational(j[0], where + "[0]"), Rational(j[1], where + "[1]")};
}

long Integer(const json& j, const std::string& where, long lo, long hi) {
  if (!j.is_number_integer() ||
      (j.is_number_unsigned() && j.get<unsigned long>() > static_cast<unsigned long>(hi)) ||
      j.get<long>() < lo || j.get<long>() > hi)
    throw Malformed(where + " must be an integer in [" + std::to_string(lo) + ", " +
                    std::to_string(hi) + "]");
  return j.get<long>();
}

std::string String(const json& j, const std::string& where) {
  if (!j.is_string()) throw Malformed(where + " must be a string");
  return j.get<std::string>();
}

// ---- Exact geometry ----

// (b - a) x (c - a): > 0 iff c is strictly left of the directed line a -> b.
Q Cross(const QPoint& a, const QPoint& b, const QPoint& c) {
  return (b - a).Perp().Dot(c - a);
}
const QPoint& Next(const QPolygon& p, std::size_t i) {
  return p[(i + 1) % p.size()];
}
Q Abs(const Q& q) {
  return q < 0 ? Q(-q) : q;
}
Q Area2(const QPolygon& p) {  // twice the signed area
  Q a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) a += Cross({0, 0}, p[i], Next(p, i));
  return a;
}
Q Support(const QPolygon& p, const QPoint& u) {  // max over p of u . x
  Q best = u.Dot(p[0]);
  for (const auto& v : p) best = std::max(best, u.Dot(v));
  return best;
}

// Strictly convex and counter-clockwise: every vertex strictly left of every edge line it is not
// on. This excludes collinear vertices, clockwise order and every self-intersection.
bool StrictlyConvex(const QPolygon& p) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = 0; j < p.size(); ++j) {
      if (j != i && j != (i + 1) % p.size() && Cross(p[i], Next(p, i), p[j]) <= 0) return false;
    }
  }
  return true;
}

// q on the closed segment ab, given that the three points are collinear.
bool Within(const QPoint& a, const QPoint& b, const QPoint& q) {
  return (a - q).Dot(b - q) <= 0;
}

bool SegmentsMeet(const QPoint& a, const QPoint& b, const QPoint& c, const QPoint& d) {
  const int d1 = sgn(Cross(a, b, c)), d2 = sgn(Cross(a, b, d));
  const int d3 = sgn(Cross(c, d, a)), d4 = sgn(Cross(c, d, b));
  return (d1 * d2 < 0 && d3 * d4 < 0) || (!d1 && Within(a, b, c)) || (!d2 && Within(a, b, d)) ||
         (!d3 && Within(c, d, a)) || (!d4 && Within(c, d, b));
}

// Simple (no two edges meet but neighbours at their common vertex) and counter-clockwise.
bool Simple(const QPolygon& p) {
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    const QPoint &a = p[i], &b = Next(p, i), &c = p[(i + 2) % n];
    if (a == b || (sgn(Cross(a, b, c)) == 0 && (b - a).Dot(c - b) < 0)) return false;
    for (std::size_t j = i + 2; j < n; ++j) {
      if ((j + 1) % n != i && SegmentsMeet(a, b, p[j], Next(p, j))) return false;
    }
  }
  return Area2(p) > 0;
}

// Closed containment in a simple polygon: on the boundary, or a non-zero winding number.
bool InClosed(const QPolygon& p, const QPoint& q) {
  int winding = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const QPoint &a = p[i], &b = Next(p, i);
    const int side = sgn(Cross(a, b, q));
    if (side == 0 && Within(a, b, q)) return true;
    winding += (a.y <= q.y && b.y > q.y && side > 0) - (a.y > q.y && b.y <= q.y && side < 0);
  }
  return winding != 0;
}

// The segment ab meets the interior of the convex polygon c unless a line weakly separates them:
// an edge line of c with a and b on or right of it, or the line ab with c on one closed side.
bool MeetsInterior(const QPoint& a, const QPoint& b, const QPolygon& c) {
  int left = 0, right = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (Cross(c[i], Next(c, i), a) <= 0 && Cross(c[i], Next(c, i), b) <= 0) return false;
    left += sgn(Cross(a, b, c[i])) > 0;
    right += sgn(Cross(a, b, c[i])) < 0;
  }
  return left > 0 && right > 0;
}

// Convex polygons have disjoint interiors iff an edge line of one has the other on or right of it.
bool InteriorsDisjoint(const QPolygon& p, const QPolygon& q) {
  for (int swap = 0; swap < 2; ++swap) {
    const QPolygon &a = swap ? q : p, &b = swap ? p : q;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (std::all_of(b.begin(), b.end(), [&](auto& v) { return Cross(a[i], Next(a, i), v) <= 0; }))
        return true;
    }
  }
  return false;
}

// A convex polygon lies in the closed simple polygon p iff no edge of p meets its interior and
// one of its interior points (the vertex centroid) is in p.
bool ConvexInside(const QPolygon& convex, const QPolygon& p) {
  QPoint c{0, 0};
  for (const auto& v : convex) c = c + Q(1, convex.size()) * v;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (MeetsInterior(p[i], Next(p, i), convex)) return false;
  }
  return InClosed(p, c);
}

// Parts inside p and pairwise interior-disjoint; with `cover`, their areas sum exactly to p's, so
// that their union is p.
void VerifyPartition(const QPolygon& p, const std::vector<QPolygon>& parts, bool cover,
                     const std::string& what) {
  Q area = 0;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (!ConvexInside(parts[i], p)) throw Invalid(At(what, i) + " is not inside its polygon");
    for (std::size_t j = 0; j < i; ++j) {
      if (!InteriorsDisjoint(parts[i], parts[j])) throw Invalid(At(what, i) + " overlaps another");
    }
    area += Area2(parts[i]);
  }
  if (cover && area != Area2(p)) throw Invalid(what + ": the areas do not sum to the polygon's");
}

// 3 to kMaxVertices points, counter-clockwise: strictly convex, or else simple.
QPolygon Polygon(const json& j, const std::string& where, bool convex) {
  QPolygon p;
  for (std::size_t i = 0; i < Array(j, where, 3, kMaxVertices).size(); ++i)
    p.push_back(Point(j[i], At(where, i)));
  if (convex ? !StrictlyConvex(p) : !Simple(p))
    throw Malformed(where + " is not a " + (convex ? "strictly convex" : "simple") +
                    " counter-clockwise polygon");
  return p;
}

// ---- The certificate ----

struct Box {  // {c + s d + t perp(d) : |s| <= a, |t| <= b}
  QPoint c, d;
  Q a, b;
};

struct Certificate {
  Statement st;
  std::string digest;
  QPoint state;
  std::map<std::string, Q> m;  // chord_margin: dt, speed_bound, turn_rate_bound, value
  Q radius;
  bool plan_chord = false;
  std::vector<Q> sa, sb, ka, kb;  // sigmas and (plan-chord) box scales per step
  std::vector<QPoint> pred;
  QPolygon footprint, workspace, hull;
  std::vector<QPolygon> free_parts, walls, obstacles;
  std::vector<std::vector<QPolygon>> parts;  // per obstacle
};

void ReadStatement(const json& j, Certificate* c) {
  const std::string w = "statement";
  Object(j, {"scenario", "scenario_digest", "controller", "failure", "step", "time", "state"}, w);
  c->st.scenario = String(j["scenario"], w);
  c->digest = String(j["scenario_digest"], w);
  c->st.controller = String(j["controller"], w);
  c->st.failure = String(j["failure"], w);
  c->st.step = Integer(j["step"], w + ".step", 0, 1L << 40);
  c->st.time = Rational(j["time"], w + ".time").get_str();
  const json& s = Array(j["state"], w + ".state", 3, 3);
  c->state = Point(json::array({s[0], s[1]}), w + ".state");
  Rational(s[2], w + ".state[2]");
  c->st.state = s.dump();
}

void ReadTubeAndMap(const json& j, Certificate* c) {
  const std::size_t n1 = c->pred.size();
  const json& t = j["tube"];
  c->plan_chord = t.is_object() && t.value("frame", "") == "plan-chord";
  if (c->plan_chord) {
    Object(t, {"frame", "sigma_along", "sigma_across", "scale_along", "scale_across"}, "tube");
    c->ka = Rationals(t["scale_along"], "tube.scale_along", n1);
    c->kb = Rationals(t["scale_across"], "tube.scale_across", n1);
  } else if (Object(t, {"frame", "sigma_x", "sigma_y"}, "tube")["frame"] != "axes") {
    throw Malformed("tube.frame must be \"axes\" or \"plan-chord\"");
  }
  c->sa = Rationals(t[c->plan_chord ? "sigma_along" : "sigma_x"], "tube.sigma", n1);
  c->sb = Rationals(t[c->plan_chord ? "sigma_across" : "sigma_y"], "tube.sigma", n1);
  const json& f = Object(j["footprint"], {"shape", "vertices"}, "footprint");
  String(f["shape"], "footprint.shape");
  c->footprint = Polygon(f["vertices"], "footprint.vertices", true);
  const json& w = Object(j["workspace"], {"polygon", "hull", "parts"}, "workspace");
  c->workspace = Polygon(w["polygon"], "workspace.polygon", false);
  c->hull = Polygon(w["hull"], "workspace.hull", true);
  for (std::size_t i = 0; i < Array(w["parts"], "workspace.parts", 1).size(); ++i) {
    const std::string pi = At("workspace.parts", i);
    if (!Object(w["parts"][i], {"polygon", "free"}, pi)["free"].is_boolean())
      throw Malformed(pi + ".free must be true or false");
    (w["parts"][i]["free"] ? c->free_parts : c->walls)
        .push_back(Polygon(w["parts"][i]["polygon"], pi, true));
  }
  const json& oj = Array(j["obstacles"], "obstacles", 0);
  for (std::size_t i = 0; i < oj.size(); ++i) {
    const std::string oi = At("obstacles", i);
    String(Object(oj[i], {"name", "polygon", "parts"}, oi)["name"], oi + ".name");
    c->obstacles.push_back(Polygon(oj[i]["polygon"], oi + ".polygon", false));
    c->parts.emplace_back();
    for (std::size_t p = 0; p < Array(oj[i]["parts"], oi + ".parts", 1).size(); ++p)
      c->parts.back().push_back(Polygon(oj[i]["parts"][p], At(oi + ".parts", p), true));
  }
}

// 1. Reading: every key known and none repeated, every number an exact rational, every polygon
//    as its role requires. The statement is filled in as far as it could be read.
Certificate ReadCertificate(const json& j, Statement* statement) {
  Certificate c;
  Object(j,
         {"format", "version", "statement", "verdict", "robot_radius", "chord_margin", "footprint",
          "tube", "prediction", "workspace", "obstacles", "?separations", "?collision"},
         "certificate");
  Format(j, "dtmr-certificate", 2, "certificate");
  ReadStatement(j["statement"], &c);
  c.st.verdict = String(j["verdict"], "verdict");
  *statement = c.st;
  if (!(c.st.verdict == "safe" && j.contains("separations") && !j.contains("collision")) &&
      !(c.st.verdict == "unsafe" && j.contains("collision") && !j.contains("separations")))
    throw Malformed("verdict: a safe certificate has separations, an unsafe one a collision");
  c.radius = Rational(j["robot_radius"], "robot_radius", true);
  c.m = Fields(j["chord_margin"], {"dt", "speed_bound", "turn_rate_bound", "value"}, "chord_margin",
               true);
  const json& pj = Array(j["prediction"], "prediction", 2);
  for (std::size_t k = 0; k < pj.size(); ++k) c.pred.push_back(Point(pj[k], At("prediction", k)));
  ReadTubeAndMap(j, &c);
  return c;
}

// The chord direction of step k: p_{k+1} - p_k, the last one repeated, (1, 0) if zero.
QPoint Chord(const std::vector<QPoint>& p, std::size_t k) {
  const std::size_t i = std::min(k, p.size() - 2);
  return p[i + 1] == p[i] ? QPoint{1, 0} : p[i + 1] - p[i];
}

// 2. The certificate's own statement is well founded: the margin is dt^2 V W / 8, the footprint
//    contains the disc of radius r + m, the plan-chord boxes contain the sigma boxes, every
//    partition is one, and the plan starts at the stated state.
void CheckOwnStatement(const Certificate& c) {
  const auto& m = c.m;
  if (m.at("value") != m.at("dt") * m.at("dt") * m.at("speed_bound") * m.at("turn_rate_bound") / 8)
    throw Invalid("chord_margin.value is not dt^2 v w / 8");
  for (std::size_t i = 0; i < c.footprint.size(); ++i) {
    const QPoint &a = c.footprint[i], &b = Next(c.footprint, i);
    const Q cross = Cross({0, 0}, a, b), g = c.radius + m.at("value");  // cross / |b - a|:
    if (cross < 0 || cross * cross < g * g * (b - a).Dot(b - a))        // the line's distance to 0
      throw Invalid("footprint edge " + std::to_string(i) + " cuts the disc of radius r + m");
  }
  for (std::size_t k = 0; k < c.ka.size(); ++k) {
    const Q dd = Chord(c.pred, k).Dot(Chord(c.pred, k));
    if (c.ka[k] * c.ka[k] * dd < c.sa[k] * c.sa[k] || c.kb[k] * c.kb[k] * dd < c.sb[k] * c.sb[k])
      throw Invalid("tube box " + std::to_string(k) + " is narrower than its sigmas");
  }
  for (std::size_t i = 0; i < c.obstacles.size(); ++i)
    VerifyPartition(c.obstacles[i], c.parts[i], true, At("obstacles", i) + ".parts");
  std::vector<QPolygon> all = c.free_parts;
  all.insert(all.end(), c.walls.begin(), c.walls.end());
  VerifyPartition(c.hull, all, true, "workspace.parts");
  VerifyPartition(c.workspace, c.free_parts, false, "workspace.parts (free)");
  if (!(c.pred[0] == c.state)) throw Invalid("prediction[0] is not the stated state");
}

// 3. With trusted inputs: the names, the digest, the time, the map, the robot and dt are the
//    trusted ones, V and W cover the failure (A2), and the plan moves no faster than the
//    controller's own model allows (A0).
void CheckTrusted(const Certificate& c, const TrustedInputs& t) {
  if (c.st.scenario != t.scenario || c.digest != t.scenario_digest)
    throw Invalid("the scenario (name or digest) is not the trusted one");
  if (!t.controllers.count(c.st.controller) || !t.failures.count(c.st.failure))
    throw Invalid("the controller or the failure is not in the trusted inputs");
  if (Q(c.st.time) != c.st.step * t.dt) throw Invalid("statement.time is not step x dt");
  std::vector<QPolygon> mine{c.workspace};
  mine.insert(mine.end(), c.obstacles.begin(), c.obstacles.end());
  if (mine != t.map) throw Invalid("the map (workspace or an obstacle) is not the trusted one");
  const Q v = t.robot.at("v_max"), w = t.robot.at("omega_max");
  if (c.radius != t.robot.at("radius") || c.m.at("dt") != t.dt)
    throw Invalid("robot_radius or dt is not the trusted one");
  const auto& f = t.failures.at(c.st.failure);
  const Q factor = std::max(Q(1), Abs(1 - f.at("speed_loss") * v));
  if (c.m.at("speed_bound") < Abs(f.at("traction")) * v ||
      c.m.at("turn_rate_bound") < Abs(f.at("steering")) * w * factor + Abs(f.at("yaw_drift")))
    throw Invalid("speed_bound or turn_rate_bound is below the failure's effective bound");
  // The plan's own model: |p_{k+1} - p_k - wind dt| <= |traction| v_max dt, with a slack of
  // 2^-10 for the solver's tolerance on the input bounds (a plausibility test, SOUNDNESS.md A0).
  const auto& g = t.failures.at(t.controllers.at(c.st.controller));
  const Q step = Abs(g.at("traction")) * v * t.dt * (1 + Q(1, 1024));
  for (std::size_t k = 0; k + 1 < c.pred.size(); ++k) {
    const QPoint e = c.pred[k + 1] - c.pred[k] - t.dt * QPoint{g.at("wind_x"), g.at("wind_y")};
    if (e.Dot(e) > step * step)
      throw Invalid("the plan moves faster than its controller can at step " + std::to_string(k));
  }
}

// 4. With trusted bounds: the frame and every sigma are exactly the pair's.
void CheckBounds(const Certificate& c, const TrustedBounds& b) {
  auto p = b.pairs.find({c.st.controller, c.st.failure});
  if (p == b.pairs.end() || !p->second.bounded)
    throw Invalid("the trusted bounds have no (bounded) sigmas for this pair");
  if (c.plan_chord != b.plan_chord || p->second.sigma_a != c.sa || p->second.sigma_b != c.sb)
    throw Invalid("the tube frame or the sigmas differ from the trusted bounds");
}

// 5. The boxes, rebuilt here: axes {|x - p_k| <= sigma_x, |y - p_k| <= sigma_y}, or plan-chord
//    {p_k + s d_k + t perp(d_k) : |s| <= scale_along, |t| <= scale_across}.
std::vector<Box> Boxes(const Certificate& c) {
  std::vector<Box> boxes;
  for (std::size_t k = 0; k < c.pred.size(); ++k)
    boxes.push_back(c.plan_chord ? Box{c.pred[k], Chord(c.pred, k), c.ka[k], c.kb[k]}
                                 : Box{c.pred[k], {1, 0}, c.sa[k], c.sb[k]});
  return boxes;
}

Q BoxSupport(const Box& b, const QPoint& u) {
  return u.Dot(b.c) + b.a * Abs(u.Dot(b.d)) + b.b * Abs(u.Dot(b.d.Perp()));
}

// Piece k = hull(box k u box k+1) + footprint: its support is the larger box's plus the
// footprint's.
Q PieceSupport(const Certificate& c, const std::vector<Box>& boxes, std::size_t k,
               const QPoint& u) {
  return std::max(BoxSupport(boxes[k], u), BoxSupport(boxes[k + 1], u)) + Support(c.footprint, u);
}

// The bounding box [xmin, ymin, xmax, ymax] of a convex set from its support function.
std::array<Q, 4> Bounds(const std::function<Q(const QPoint&)>& support) {
  return {-support({-1, 0}), -support({0, -1}), support({1, 0}), support({0, 1})};
}

void CheckSafe(const Certificate& c, const std::vector<Box>& boxes, const json& sj) {
  // 6. Every piece is in the closed convex hull of the workspace: both its boxes, grown by the
  //    footprint, are.
  for (std::size_t e = 0; e < c.hull.size(); ++e) {
    const QPoint out = (c.hull[e] - Next(c.hull, e)).Perp();  // outward normal
    const Q limit = out.Dot(c.hull[e]) - Support(c.footprint, out);
    for (std::size_t k = 0; k < boxes.size(); ++k) {
      if (BoxSupport(boxes[k], out) > limit)
        throw Invalid("box " + std::to_string(k) + " (with the footprint) leaves the workspace");
    }
  }
  // 7. Every witness line separates its piece from its part: strictly on one side for an
  //    obstacle part, weakly for a wall part (obstacle -1; the workspace is closed).
  std::set<std::tuple<long, long, long>> covered;
  for (std::size_t s = 0; s < Array(sj, "separations", 0).size(); ++s) {
    const std::string si = At("separations", s);
    Object(sj[s], {"piece", "obstacle", "part", "a", "b", "c"}, si);
    const long k = Integer(sj[s]["piece"], si + ".piece", 0, long(boxes.size()) - 2);
    const long i = Integer(sj[s]["obstacle"], si + ".obstacle", -1, long(c.obstacles.size()) - 1);
    const auto& parts = i < 0 ? c.walls : c.parts[i];
    const long p = Integer(sj[s]["part"], si + ".part", 0, long(parts.size()) - 1);
    const QPoint n{Rational(sj[s]["a"], si + ".a"), Rational(sj[s]["b"], si + ".b")};
    const Q line = Rational(sj[s]["c"], si + ".c");
    if (!covered.insert({k, i, p}).second) throw Malformed(si + " repeats a piece-part pair");
    const int piece = sgn(Q(PieceSupport(c, boxes, k, n) - line));
    const int part = sgn(Q(-Support(parts[p], Q(-1) * n) - line));
    if (n == QPoint{0, 0} || piece > 0 || part < 0 || (i >= 0 && piece == 0 && part == 0))
      throw Invalid(si + " does not separate piece " + std::to_string(k) + " from its part");
  }
  // 8. Nothing left out: every piece-part pair without a witness has disjoint bounding boxes
  //    (the piece's: the union of its boxes' grown by the footprint's).
  const auto f = Bounds([&](const QPoint& u) { return Support(c.footprint, u); });
  std::vector<std::array<Q, 4>> b;
  for (const Box& box : boxes) {
    const auto own = Bounds([&](const QPoint& u) { return BoxSupport(box, u); });
    b.push_back({own[0] + f[0], own[1] + f[1], own[2] + f[2], own[3] + f[3]});
  }
  for (long i = -1; i < long(c.obstacles.size()); ++i) {
    const auto& parts = i < 0 ? c.walls : c.parts[i];
    for (std::size_t p = 0; p < parts.size(); ++p) {
      const auto o = Bounds([&](const QPoint& u) { return Support(parts[p], u); });
      for (std::size_t k = 0; k + 1 < boxes.size(); ++k) {
        const bool apart =
            std::max(b[k][2], b[k + 1][2]) < o[0] || o[2] < std::min(b[k][0], b[k + 1][0]) ||
            std::max(b[k][3], b[k + 1][3]) < o[1] || o[3] < std::min(b[k][1], b[k + 1][1]);
        if (!apart && !covered.count({long(k), i, long(p)}))
          throw Invalid("piece " + std::to_string(k) + " and a part of obstacle " +
                        std::to_string(i) + " have meeting bounding boxes and no line");
      }
    }
  }
}

// 9. The collision point q = (1 - lambda) u + lambda v + f, with u in box k, v in box k+1 and f in
//    the footprint, is in piece k, and in the closed obstacle (or outside the closed workspace).
void CheckUnsafe(const Certificate& c, const std::vector<Box>& boxes, const json& cj) {
  Object(cj, {"piece", "obstacle", "lambda", "from", "to", "offset"}, "collision");
  const long k = Integer(cj["piece"], "collision.piece", 0, long(boxes.size()) - 2);
  const long i = Integer(cj["obstacle"], "collision.obstacle", -1, long(c.obstacles.size()) - 1);
  const Q l = Rational(cj["lambda"], "collision.lambda");
  const QPoint u = Point(cj["from"], "collision.from"), v = Point(cj["to"], "collision.to");
  const QPoint f = Point(cj["offset"], "collision.offset"), q = (1 - l) * u + l * v + f;
  auto in_box = [](const Box& b, const QPoint& p) {
    const Q dd = b.d.Dot(b.d);
    return Abs((p - b.c).Dot(b.d)) <= b.a * dd && Abs((p - b.c).Dot(b.d.Perp())) <= b.b * dd;
  };
  if (l < 0 || l > 1 || !in_box(boxes[k], u) || !in_box(boxes[k + 1], v) ||
      !InClosed(c.footprint, f))
    throw Invalid("collision: lambda is not in [0, 1], or from, to or offset not in its set");
  if (i >= 0 ? !InClosed(c.obstacles[i], q) : InClosed(c.workspace, q))
    throw Invalid("the collision point is not in obstacle " + std::to_string(i));
}

bool Guard(std::string* error, const std::function<void()>& body) {
  try {
    body();
    return true;
  } catch (const std::exception& e) {  // Malformed or json::exception
    *error = e.what();
    return false;
  }
}

}  // namespace

CheckResult CheckCertificate(const std::string& text, const TrustedInputs* trusted,
                             const TrustedBounds* bounds) {
  CheckResult result;
  try {
    const json j = Parse(text, "certificate");
    const Certificate c = ReadCertificate(j, &result.statement);
    CheckOwnStatement(c);
    if (trusted) CheckTrusted(c, *trusted);
    if (bounds) CheckBounds(c, *bounds);
    const std::vector<Box> boxes = Boxes(c);
    if (c.st.verdict == "safe") CheckSafe(c, boxes, j["separations"]);
    if (c.st.verdict == "unsafe") CheckUnsafe(c, boxes, j["collision"]);
    result.status = CheckStatus::kValid;
  } catch (const std::exception& e) {  // never valid; reported, never a crash
    result.status =
        dynamic_cast<const Invalid*>(&e) ? CheckStatus::kInvalid : CheckStatus::kUnreadable;
    result.reason = e.what();
  }
  return result;
}

bool ParseTrustedInputs(const std::string& text, TrustedInputs* out, std::string* error) {
  return Guard(error, [&] {
    const json j = Parse(text, "trusted inputs");
    const std::string w = "trusted";
    Format(j, "dtmr-trusted-inputs", 2, w);
    Object(j,
           {"format", "version", "scenario", "scenario_digest", "bounds_digest", "robot", "dt",
            "workspace", "obstacles", "failures", "controllers"},
           w);
    out->scenario = String(j["scenario"], w + ".scenario");
    out->scenario_digest = String(j["scenario_digest"], w + ".scenario_digest");
    out->bounds_digest = String(j["bounds_digest"], w + ".bounds_digest");
    out->robot = Fields(j["robot"], {"radius", "v_max", "omega_max"}, w + ".robot", true);
    if ((out->dt = Rational(j["dt"], w + ".dt", true)) == 0) throw Malformed(w + ".dt must be > 0");
    out->map.push_back(Polygon(j["workspace"], w + ".workspace", false));  // [0]: the workspace
    for (std::size_t i = 0; i < Array(j["obstacles"], w + ".obstacles", 0).size(); ++i) {
      const std::string oi = At(w + ".obstacles", i);
      const json& o = Object(j["obstacles"][i], {"name", "polygon"}, oi);
      out->map.push_back(Polygon(o["polygon"], oi + ".polygon", false));
    }
    for (const auto& [name, f] : Object(j["failures"], {"*"}, w + ".failures").items()) {
      out->failures[name] =
          Fields(f, {"traction", "steering", "speed_loss", "yaw_drift", "wind_x", "wind_y"},
                 w + "." + name);
    }
    for (const auto& [name, c] : Object(j["controllers"], {"*"}, w + ".controllers").items()) {
      const std::string ci = w + ".controllers." + name;
      out->controllers[name] = String(Object(c, {"model"}, ci)["model"], ci + ".model");
      if (!out->failures.count(out->controllers[name]))
        throw Malformed(ci + ".model is not a trusted failure");
    }
  });
}

bool ParseTrustedBounds(const std::string& text, TrustedBounds* out, std::string* error) {
  return Guard(error, [&] {
    const json j = Parse(text, "bounds");
    if (!j.is_object() || j.value("format", "") != "dtmr-bounds" ||
        (j.value("version", 0) != 1 && j.value("version", 0) != 2))
      throw Malformed("bounds: format must be dtmr-bounds, version 1 or 2");
    const std::string frame = j.value("frame", "axes");
    if (frame != "axes" && (frame != "plan-chord" || j["version"] != 2))
      throw Malformed("bounds.frame must be \"axes\" or (version 2) \"plan-chord\"");
    out->plan_chord = frame == "plan-chord";
    out->digest = Sha256Hex(text);
    const long n = Integer(j.at("horizon_steps"), "bounds.horizon_steps", 1, long(kMaxItems) - 1);
    const char* names[2][2] = {{"sigma_x", "sigma_y"}, {"sigma_along", "sigma_across"}};
    for (std::size_t i = 0; i < Array(j.at("pairs"), "bounds.pairs", 0).size(); ++i) {
      const json& e = j["pairs"][i];
      const std::string pi = At("bounds.pairs", i);
      TrustedBounds::Pair p;
      for (int axis = 0; axis < 2; ++axis) {
        const std::string name = names[out->plan_chord][axis];
        if (e.contains(names[!out->plan_chord][axis]))
          throw Malformed(pi + " has the sigmas of the other frame");
        const json& a = Array(e.at(name), pi + "." + name, n + 1, n + 1);
        for (std::size_t k = 0; k < a.size(); ++k) {
          p.bounded = p.bounded && !a[k].is_null();
          (axis ? p.sigma_b : p.sigma_a)
              .push_back(a[k].is_null() ? Q(0) : Rational(a[k], At(pi + "." + name, k), true));
        }
      }
      const auto key = std::make_pair(String(e.at("controller"), pi + ".controller"),
                                      String(e.at("failure"), pi + ".failure"));
      if (!out->pairs.emplace(key, std::move(p)).second) throw Malformed(pi + " repeats a pair");
    }
  });
}

namespace {

// A regular file's bytes; false for a missing file, a directory or a device.
bool ReadFile(const std::string& path, std::string* text) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return false;
  std::ifstream in(path, std::ios::binary);
  *text = std::string(std::istreambuf_iterator<char>(in), {});
  return !in.bad();
}

struct Tally {
  std::map<std::string, int> count;  // "safe", "unsafe" (valid ones), "invalid", "unreadable"
  int code = 0;
  Statement Check(const std::string& file, const TrustedInputs* t, const TrustedBounds* b) {
    std::string text;
    CheckResult r{CheckStatus::kUnreadable, "cannot read", {}};
    if (ReadFile(file, &text)) r = CheckCertificate(text, t, b);
    const int bad = static_cast<int>(r.status);  // 0 valid, 1 invalid, 2 unreadable
    ++count[bad == 0 ? r.statement.verdict : bad == 1 ? "invalid" : "unreadable"];
    code = std::max(code, bad);
    (bad ? std::cerr : std::cout) << file
                                  << (bad ? ": NOT VALID: " + r.reason
                                          : ": valid: " + r.statement.ToString())
                                  << "\n";
    return bad ? Statement{} : r.statement;
  }
};

// 10. A whole certify run (CERT_DIR/run.json): one reference run per trusted pair with its
//     observed state at every step; every stride-th step is listed, undecided or with a valid
//     certificate certificates/<c>__<f>__step<k>.json that states this pair, step, verdict and
//     the logged state. Returns why the run is not whole ("" if it is).
std::string CheckRun(const std::string& dir, const TrustedInputs& t, const TrustedBounds& b,
                     Tally* tally) {
  std::string text;
  if (!ReadFile(dir + "/run.json", &text)) throw Malformed(dir + "/run.json: cannot read");
  const json j = Parse(text, dir + "/run.json");
  Format(j, "dtmr-certify-run", 1, "run");
  Object(j,
         {"format", "version", "scenario", "scenario_digest", "?seed", "stride", "?dt",
          "?footprint", "pairs"},
         "run");
  if (j["scenario"] != t.scenario || j["scenario_digest"] != t.scenario_digest)
    return "the run is of another scenario than the trusted one";
  const long stride = Integer(j["stride"], "run.stride", 1, long(kMaxItems));
  std::set<std::pair<std::string, std::string>> seen;
  for (std::size_t i = 0; i < Array(j["pairs"], "run.pairs", 0).size(); ++i) {
    const std::string pi = At("run.pairs", i);
    const json& p = Object(j["pairs"][i], {"controller", "failure", "states", "verdicts"}, pi);
    const auto key = std::make_pair(String(p["controller"], pi), String(p["failure"], pi));
    const json &states = Array(p["states"], pi, 1), &verdicts = Array(p["verdicts"], pi, 0);
    if (!b.pairs.count(key) || !seen.insert(key).second) return pi + " is no new trusted pair";
    if (verdicts.size() != (states.size() + stride - 1) / stride)
      return pi + " does not list every " + std::to_string(stride) + "th step of its run";
    for (std::size_t s = 0; s < verdicts.size(); ++s) {
      const std::string verdict = String(verdicts[s], pi), step = std::to_string(s * stride);
      ++tally->count["steps listed " + verdict];
      if (verdict == "unknown" || verdict == "numerical_failure") continue;
      const std::string file = "/certificates/" + key.first + "__" + key.second + "__step" + step;
      const Statement st = tally->Check(dir + file + ".json", &t, &b);
      if (st.controller != key.first || st.failure != key.second || st.verdict != verdict ||
          std::to_string(st.step) != step || st.state != states[s * stride].dump())
        return file + " does not state " + pi + "'s step " + step + ", verdict and logged state";
    }
  }
  return seen.size() == b.pairs.size() ? "" : "the run lacks some trusted pairs";
}

int Usage(const std::string& why) {
  std::cerr << "dtmr-check: " << why << "\n" << kUsage << "\n";
  return 2;
}

}  // namespace

int CheckMain(const std::vector<std::string>& args, const std::string& trusted_text,
              const std::string& trusted_name) {
  if (args.size() == 1 && (args[0] == "--help" || args[0] == "-h")) {
    std::cout << kUsage << "\n";
    return 0;
  }
  std::vector<std::string> files;
  std::map<std::string, std::string> option{{"--trusted", ""}, {"--bounds", ""}, {"--run", ""}};
  for (std::size_t a = 0, options = 1; a < args.size(); ++a) {
    if (options && args[a] == "--") {
      options = 0;
    } else if (options && option.count(args[a])) {
      if (a + 1 >= args.size() || !option[args[a]].empty())
        return Usage(args[a] + " takes one value, given once");
      const std::string key = args[a];
      option[key] = args[++a];
    } else if (options && args[a].size() > 1 && args[a][0] == '-') {
      return Usage("unknown option " + args[a] + " (file names that start with - go after --)");
    } else {
      files.push_back(args[a]);
    }
  }
  const std::string &run = option["--run"], &bounds_path = option["--bounds"];
  std::string text = trusted_text, name = option["--trusted"], error;
  if (!text.empty() && !name.empty()) return Usage("give --trusted or --scenario, not both");
  const bool have_trusted = !name.empty() || !text.empty();
  if (files.empty() && run.empty()) return Usage("no certificate given");
  if (have_trusted && bounds_path.empty()) return Usage("trusted inputs need --bounds");
  if (!run.empty() && !have_trusted) return Usage("--run needs --trusted and --bounds");
  TrustedInputs trusted;
  TrustedBounds bounds;
  if (have_trusted && name.empty()) name = trusted_name;
  if (have_trusted &&
      ((text.empty() && !ReadFile(name, &text)) || !ParseTrustedInputs(text, &trusted, &error)))
    return Usage(name + ": " + (error.empty() ? "cannot read" : error));
  if (have_trusted)
    std::cout << "trusted inputs " << name << ": sha256 " << Sha256Hex(text) << "\n";
  if (!bounds_path.empty() &&
      (!ReadFile(bounds_path, &text) || !ParseTrustedBounds(text, &bounds, &error)))
    return Usage(bounds_path + ": " + (error.empty() ? "cannot read" : error));
  if (!bounds_path.empty())
    std::cout << "trusted bounds " << bounds_path << ": sha256 " << bounds.digest << "\n";
  if (have_trusted && bounds.digest != trusted.bounds_digest)
    return Usage(bounds_path + " is not the bounds file that the trusted inputs pin");
  Tally tally;
  for (const auto& f : files)
    tally.Check(f, have_trusted ? &trusted : nullptr, bounds_path.empty() ? nullptr : &bounds);
  try {
    const std::string why = run.empty() ? "" : CheckRun(run, trusted, bounds, &tally);
    if (!run.empty()) std::cout << "run " << run << ": " << (why.empty() ? "whole" : why) << "\n";
    tally.code = std::max(tally.code, why.empty() ? 0 : 1);
  } catch (const std::exception& e) {  // Malformed or json::exception
    tally.code = Usage("run " + run + ": unreadable: " + e.what());
  }
  std::cout << "certificates:";
  for (const auto& [what, n] : tally.count) std::cout << " " << n << " " << what << ";";
  std::cout << (have_trusted ? " against the trusted inputs and bounds\n" : " self-contained\n");
  return tally.code;
}

}  // namespace dtmr::proofs
