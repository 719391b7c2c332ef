// The certificate checker. Every number is an exact GMP rational; there is no floating point.
// Reading order: reading (malformed input -> kUnreadable), exact geometry, the certificate and its
// checks (numbered as in proofs/SOUNDNESS.md), the trusted files, the run check, the command line.
#include "proofs/checker.hpp"

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <optional>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "proofs/sha256.hpp"

namespace dtmr::proofs {
namespace {

using nlohmann::json;

template <int kind>  // 0: unreadable, 1: invalid, 2: a usage error of the command line
struct Rejection : std::runtime_error {
  using std::runtime_error::runtime_error;
};
using Malformed = Rejection<0>;
using Invalid = Rejection<1>;
using UsageError = Rejection<2>;

constexpr std::size_t kMaxDigits = 2000;    // per numerator / denominator: "huge" is malformed
constexpr std::size_t kMaxItems = 100000;   // per array
constexpr std::size_t kMaxVertices = 1000;  // per polygon (the polygon tests are quadratic)
const char* kUsage = "usage: dtmr-check [--trusted FILE --bounds FILE] [--run DIR] [--] [CERT...]";

std::string At(const std::string& where, std::size_t i) {
  return where + "[" + std::to_string(i) + "]";
}

// ---- Reading ----

// Malformed unless `ok`: "<where> must be <what>".
void Expect(bool ok, const std::string& where, const std::string& what) {
  if (!ok) throw Malformed(where + " must be " + what);
}

// JSON in which no object repeats a key (nlohmann-json would keep the last one silently).
json Parse(const std::string& text, const std::string& what) {
  std::vector<std::set<std::string>> open;  // the keys read so far in each open object
  try {
    return json::parse(text, [&](int, json::parse_event_t event, json& value) {
      if (event == json::parse_event_t::object_start) open.emplace_back();
      if (event == json::parse_event_t::object_end) open.pop_back();
      if (event == json::parse_event_t::key && !open.back().insert(value.get<std::string>()).second)
        throw Malformed(what + ": the key \"" + value.get<std::string>() + "\" appears twice");
      return true;
    });
  } catch (const json::exception& e) {
    throw Malformed(what + " is not valid JSON: " + e.what());
  }
}

// An object with exactly these keys; a key written "?key" is optional, "*" allows any key.
const json& Object(const json& j, const std::set<std::string>& keys, const std::string& where) {
  Expect(j.is_object(), where, "an object");
  for (const auto& [key, value] : j.items())
    Expect(keys.count(key) || keys.count("?" + key) || keys.count("*"), where + "." + key, "known");
  for (const auto& k : keys)
    Expect(k[0] == '?' || k[0] == '*' || j.contains(k), where + "." + k, "present");
  return j;
}

// An object with these keys, the format's name and a version in [oldest, newest] (returned).
int Format(const json& j, const std::string& where, const char* format, int oldest, int newest,
           std::set<std::string> keys) {
  keys.insert({"format", "version"});
  const int v = Object(j, keys, where).value("format", "") == format ? j.value("version", 0) : 0;
  Expect(v >= oldest && v <= newest, where, "of format " + std::string(format) + " (version)");
  return v;
}

// "p/q" or "p": optional '-', decimal digits, q > 0, each part at most kMaxDigits digits.
Q Rational(const json& j, const std::string& where, bool non_negative = false) {
  const std::string s = j.is_string() ? j.get<std::string>() : "", num = s.substr(0, s.find('/'));
  const std::string den = s.find('/') == std::string::npos ? "1" : s.substr(s.find('/') + 1);
  auto digits = [](const std::string& t) {
    return !t.empty() && t.size() <= kMaxDigits && t.find_first_not_of("0123456789") == t.npos;
  };
  Expect(digits(num[0] == '-' ? num.substr(1) : num) && digits(den) && mpz_class(den, 10) != 0,
         where, "a rational string \"p/q\" (q > 0, at most 2000 digits each)");
  Q q(mpz_class(num, 10), mpz_class(den, 10));
  q.canonicalize();
  Expect(!non_negative || q >= 0, where, ">= 0");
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
  Expect(j.is_array() && j.size() >= lo && j.size() <= hi, where,
         "an array of " + std::to_string(lo) + " to " + std::to_string(hi) + " entries");
  return j;
}

// n non-negative rationals; with `bounded`, a null entry is allowed, read as 0 and clears it.
std::vector<Q> Rationals(const json& j, const std::string& where, std::size_t n,
                         bool* bounded = nullptr) {
  std::vector<Q> out;
  for (std::size_t i = 0; i < Array(j, where, n, n).size(); ++i) {
    if (bounded && j[i].is_null()) *bounded = false;
    out.push_back(bounded && j[i].is_null() ? Q(0) : Rational(j[i], At(where, i), true));
  }
  return out;
}

QPoint Point(const json& j, const std::string& where) {
  Expect(j.is_array() && j.size() == 2, where, "a pair [x, y]");
  return {Rational(j[0], where + "[0]"), Rational(j[1], where + "[1]")};
}

long Integer(const json& j, const std::string& where, long lo, long hi) {
  const bool huge = j.is_number_unsigned() && j.get<std::uint64_t>() >> 63;  // beyond a long
  Expect(j.is_number_integer() && !huge && j.get<long>() >= lo && j.get<long>() <= hi, where,
         "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return j.get<long>();
}

std::string String(const json& j, const std::string& where) {
  Expect(j.is_string(), where, "a string");
  return j.get<std::string>();
}

// ---- Exact geometry ----

const QPoint& Next(const QPolygon& p, std::size_t i) {
  return p[(i + 1) % p.size()];
}
Q Area2(const QPolygon& p) {  // twice the signed area
  Q a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) a += p[i].Perp().Dot(Next(p, i));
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
    for (std::size_t j = 0; j < p.size(); ++j)
      if (j != i && j != (i + 1) % p.size() && p[i].Turn(Next(p, i), p[j]) <= 0) return false;
  }
  return true;
}

bool SegmentsMeet(const QPoint& a, const QPoint& b, const QPoint& c, const QPoint& d) {
  const int d1 = sgn(a.Turn(b, c)), d2 = sgn(a.Turn(b, d));
  const int d3 = sgn(c.Turn(d, a)), d4 = sgn(c.Turn(d, b));
  return (d1 * d2 < 0 && d3 * d4 < 0) || (!d1 && c.Between(a, b)) || (!d2 && d.Between(a, b)) ||
         (!d3 && a.Between(c, d)) || (!d4 && b.Between(c, d));
}

// Simple (no two edges meet but neighbours at their common vertex) and counter-clockwise.
bool Simple(const QPolygon& p) {
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    const QPoint &a = p[i], &b = Next(p, i), &c = p[(i + 2) % n];
    if (a == b || (sgn(a.Turn(b, c)) == 0 && (b - a).Dot(c - b) < 0)) return false;
    for (std::size_t j = i + 2; j < n; ++j)
      if ((j + 1) % n != i && SegmentsMeet(a, b, p[j], Next(p, j))) return false;
  }
  return Area2(p) > 0;
}

// Closed containment in a simple polygon: on the boundary, or a non-zero winding number.
bool InClosed(const QPolygon& p, const QPoint& q) {
  int winding = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const QPoint &a = p[i], &b = Next(p, i);
    const int side = sgn(a.Turn(b, q));
    if (side == 0 && q.Between(a, b)) return true;
    winding += (a.y <= q.y && b.y > q.y && side > 0) - (a.y > q.y && b.y <= q.y && side < 0);
  }
  return winding != 0;
}

// Convex polygons (or a convex polygon and a segment, a 2-gon) have disjoint interiors iff an
// edge line of one has the other on or right of it.
bool InteriorsDisjoint(const QPolygon& p, const QPolygon& q, bool swapped = false) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    const QPoint n = (Next(p, i) - p[i]).Perp();  // edge i's inner normal
    if (Support(q, n) <= n.Dot(p[i])) return true;
  }
  return !swapped && InteriorsDisjoint(q, p, true);
}

// A convex polygon lies in the closed simple polygon p iff no edge of p meets its interior and
// one of its interior points (the vertex centroid) is in p.
bool ConvexInside(const QPolygon& convex, const QPolygon& p) {
  QPoint c{0, 0};
  for (const auto& v : convex) c = c + Q(1, convex.size()) * v;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!InteriorsDisjoint(convex, {p[i], Next(p, i)})) return false;
  return InClosed(p, c);
}

// Parts inside p and pairwise interior-disjoint; with `cover`, their areas sum exactly to p's, so
// that their union is p.
void VerifyPartition(const QPolygon& p, const std::vector<QPolygon>& parts, bool cover,
                     const std::string& what) {
  Q area = 0;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (!ConvexInside(parts[i], p)) throw Invalid(At(what, i) + " is not inside its polygon");
    for (std::size_t j = 0; j < i; ++j)
      if (!InteriorsDisjoint(parts[i], parts[j])) throw Invalid(At(what, i) + " overlaps another");
    area += Area2(parts[i]);
  }
  if (cover && area != Area2(p)) throw Invalid(what + ": the areas do not sum to the polygon's");
}

// 3 to kMaxVertices points, counter-clockwise: strictly convex, or else simple.
QPolygon Polygon(const json& j, const std::string& where, bool convex) {
  QPolygon p;
  for (std::size_t i = 0; i < Array(j, where, 3, kMaxVertices).size(); ++i)
    p.push_back(Point(j[i], At(where, i)));
  Expect(convex ? StrictlyConvex(p) : Simple(p), where,
         std::string(convex ? "strictly convex" : "simple") + " and counter-clockwise");
  return p;
}

// ---- The certificate ----

struct Box {  // {c + s d + t perp(d) : |s| <= a, |t| <= b}
  QPoint c, d;
  Q a, b;
};

// The chord direction of step k: p_{k+1} - p_k, the last one repeated, (1, 0) if zero.
QPoint Chord(const std::vector<QPoint>& p, std::size_t k) {
  const std::size_t i = std::min(k, p.size() - 2);
  return p[i + 1] == p[i] ? QPoint{1, 0} : p[i + 1] - p[i];
}

struct Certificate {
  Statement st;
  std::string digest;
  Q time, radius;
  QPoint state;
  std::map<std::string, Q> m;  // chord_margin: dt, speed_bound, turn_rate_bound, value
  bool plan_chord = false;
  std::vector<Q> sa, sb, ka, kb;  // sigmas and (plan-chord) box scales per step
  std::vector<QPoint> pred;
  QPolygon footprint, workspace, hull;
  std::vector<QPolygon> free_parts, walls, hull_parts, obstacles;  // hull_parts: free and walls
  std::vector<std::vector<QPolygon>> parts;                        // per obstacle
  std::vector<Box> boxes;                                          // per step
};

void ReadTubeAndMap(const json& j, Certificate* c) {
  const std::size_t n1 = c->pred.size();
  const json& t = j["tube"];
  c->plan_chord = t.is_object() && t.value("frame", "") == "plan-chord";
  if (c->plan_chord) {
    Object(t, {"frame", "sigma_along", "sigma_across", "scale_along", "scale_across"}, "tube");
    c->ka = Rationals(t["scale_along"], "tube.scale_along", n1);
    c->kb = Rationals(t["scale_across"], "tube.scale_across", n1);
  } else {
    Expect(Object(t, {"frame", "sigma_x", "sigma_y"}, "tube")["frame"] == "axes", "tube.frame",
           "\"axes\" or \"plan-chord\"");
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
    const json& part = Object(w["parts"][i], {"polygon", "free"}, pi);
    Expect(part["free"].is_boolean(), pi + ".free", "true or false");
    c->hull_parts.push_back(Polygon(part["polygon"], pi, true));
    (part["free"] ? c->free_parts : c->walls).push_back(c->hull_parts.back());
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
  Format(j, "certificate", "dtmr-certificate", 2, 2,
         {"statement", "verdict", "robot_radius", "chord_margin", "footprint", "tube", "prediction",
          "workspace", "obstacles", "?separations", "?collision"});
  const std::string w = "statement";
  const json& sj = j["statement"];
  Object(sj, {"scenario", "scenario_digest", "controller", "failure", "step", "time", "state"}, w);
  c.st.scenario = String(sj["scenario"], w + ".scenario");
  c.digest = String(sj["scenario_digest"], w + ".scenario_digest");
  c.st.controller = String(sj["controller"], w + ".controller");
  c.st.failure = String(sj["failure"], w + ".failure");
  c.st.step = Integer(sj["step"], w + ".step", 0, 1L << 40);
  c.time = Rational(sj["time"], w + ".time");
  const json& state = Array(sj["state"], w + ".state", 3, 3);
  c.state = Point(json::array({state[0], state[1]}), w + ".state");
  Rational(state[2], w + ".state[2]");
  c.st.state = state.dump();
  c.st.verdict = String(j["verdict"], "verdict");
  *statement = c.st;
  Expect((c.st.verdict == "safe" && j.contains("separations") && !j.contains("collision")) ||
             (c.st.verdict == "unsafe" && j.contains("collision") && !j.contains("separations")),
         "verdict", "safe with separations or unsafe with a collision");
  c.radius = Rational(j["robot_radius"], "robot_radius", true);
  c.m = Fields(j["chord_margin"], {"dt", "speed_bound", "turn_rate_bound", "value"}, "chord_margin",
               true);
  const json& pj = Array(j["prediction"], "prediction", 2);
  for (std::size_t k = 0; k < pj.size(); ++k) c.pred.push_back(Point(pj[k], At("prediction", k)));
  ReadTubeAndMap(j, &c);
  // 5. The boxes, rebuilt here: axes {|x - p_k| <= sigma_x, |y - p_k| <= sigma_y}, or plan-chord
  //    {p_k + s d_k + t perp(d_k) : |s| <= scale_along, |t| <= scale_across}.
  for (std::size_t k = 0; k < c.pred.size(); ++k)
    c.boxes.push_back(c.plan_chord ? Box{c.pred[k], Chord(c.pred, k), c.ka[k], c.kb[k]}
                                   : Box{c.pred[k], {1, 0}, c.sa[k], c.sb[k]});
  return c;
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
    const Q cross = a.Perp().Dot(b), g = c.radius + m.at("value");  // cross / |b - a|:
    if (cross < 0 || cross * cross < g * g * (b - a).Dot(b - a))    // the line's distance to 0
      throw Invalid("footprint edge " + std::to_string(i) + " cuts the disc of radius r + m");
  }
  for (std::size_t k = 0; k < c.ka.size(); ++k) {
    const Q dd = Chord(c.pred, k).Dot(Chord(c.pred, k));
    if (c.ka[k] * c.ka[k] * dd < c.sa[k] * c.sa[k] || c.kb[k] * c.kb[k] * dd < c.sb[k] * c.sb[k])
      throw Invalid("tube box " + std::to_string(k) + " is narrower than its sigmas");
  }
  for (std::size_t i = 0; i < c.obstacles.size(); ++i)
    VerifyPartition(c.obstacles[i], c.parts[i], true, At("obstacles", i) + ".parts");
  VerifyPartition(c.hull, c.hull_parts, true, "workspace.parts");
  VerifyPartition(c.workspace, c.free_parts, false, "workspace.parts (free)");
  if (!(c.pred[0] == c.state)) throw Invalid("prediction[0] is not the stated state");
}

// 3. With trusted inputs: the names, the digest, the time, the map, the robot and dt are the
//    trusted ones, V and W cover the failure (A2), and the plan moves no faster than the
//    controller's own model allows (A0).
void CheckTrusted(const Certificate& c, const TrustedInputs& t) {
  if (c.st.scenario != t.scenario || c.digest != t.scenario_digest ||
      !t.controllers.count(c.st.controller) || !t.failures.count(c.st.failure))
    throw Invalid("the scenario (name or digest), controller or failure is not a trusted one");
  std::vector<QPolygon> mine{c.workspace};
  mine.insert(mine.end(), c.obstacles.begin(), c.obstacles.end());
  if (mine != t.map) throw Invalid("the map (workspace or an obstacle) is not the trusted one");
  const Q v = t.robot.at("v_max"), w = t.robot.at("omega_max");
  if (c.radius != t.robot.at("radius") || c.m.at("dt") != t.dt || c.time != c.st.step * t.dt)
    throw Invalid("robot_radius or dt is not the trusted one, or statement.time not step x dt");
  const auto& f = t.failures.at(c.st.failure);
  const Q factor = std::max(Q(1), Q(abs(1 - f.at("speed_loss") * v)));
  if (c.m.at("speed_bound") < abs(f.at("traction")) * v ||
      c.m.at("turn_rate_bound") < abs(f.at("steering")) * w * factor + abs(f.at("yaw_drift")))
    throw Invalid("speed_bound or turn_rate_bound is below the failure's effective bound");
  // The plan's own model: |p_{k+1} - p_k - wind dt| <= |traction| v_max dt, with a slack of
  // 2^-10 for the solver's tolerance on the input bounds (a plausibility test, SOUNDNESS.md A0).
  // The stop's plan under f is its braking rolled out in f's model (SOUNDNESS.md, "The
  // fail-safe"), so its model there is f's.
  const auto& g = c.st.controller == "stop" ? f : t.failures.at(t.controllers.at(c.st.controller));
  const Q step = abs(g.at("traction")) * v * t.dt * (1 + Q(1, 1024));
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

Q BoxSupport(const Box& b, const QPoint& u) {
  return u.Dot(b.c) + b.a * abs(u.Dot(b.d)) + b.b * abs(u.Dot(b.d.Perp()));
}

// Piece k = hull(box k u box k+1) + footprint: its support is the larger box's plus the
// footprint's.
Q PieceSupport(const Certificate& c, std::size_t k, const QPoint& u) {
  return std::max(BoxSupport(c.boxes[k], u), BoxSupport(c.boxes[k + 1], u)) +
         Support(c.footprint, u);
}

void CheckSafe(const Certificate& c, const json& sj) {
  // 6. Every piece is in the closed convex hull of the workspace.
  for (std::size_t e = 0; e < c.hull.size(); ++e) {
    const QPoint out = (c.hull[e] - Next(c.hull, e)).Perp();  // outward normal
    for (std::size_t k = 0; k + 1 < c.boxes.size(); ++k)
      if (PieceSupport(c, k, out) > out.Dot(c.hull[e]))
        throw Invalid("piece " + std::to_string(k) + " leaves the workspace's hull");
  }
  // 7. Every witness line separates its piece from its part: strictly on one side for an
  //    obstacle part, weakly for a wall part (obstacle -1; the workspace is closed).
  std::set<std::array<long, 3>> covered;
  for (std::size_t s = 0; s < Array(sj, "separations", 0).size(); ++s) {
    const std::string si = At("separations", s);
    Object(sj[s], {"piece", "obstacle", "part", "a", "b", "c"}, si);
    const long k = Integer(sj[s]["piece"], si + ".piece", 0, long(c.boxes.size()) - 2);
    const long i = Integer(sj[s]["obstacle"], si + ".obstacle", -1, long(c.obstacles.size()) - 1);
    const auto& parts = i < 0 ? c.walls : c.parts[i];
    const long p = Integer(sj[s]["part"], si + ".part", 0, long(parts.size()) - 1);
    const QPoint n{Rational(sj[s]["a"], si + ".a"), Rational(sj[s]["b"], si + ".b")};
    const Q line = Rational(sj[s]["c"], si + ".c");
    Expect(covered.insert({k, i, p}).second, si, "a new piece-part pair");
    const int piece = sgn(Q(PieceSupport(c, k, n) - line));
    const int part = sgn(Q(-Support(parts[p], Q(-1) * n) - line));
    if (n == QPoint{0, 0} || piece > 0 || part < 0 || (i >= 0 && piece == 0 && part == 0))
      throw Invalid(si + " does not separate piece " + std::to_string(k) + " from its part");
  }
  // 8. Nothing left out: every piece-part pair without a witness is strictly apart along x or y
  //    (the piece's support along an axis below the part's minimum along it).
  const std::array<QPoint, 4> axes{{{1, 0}, {0, 1}, {-1, 0}, {0, -1}}};
  std::vector<std::array<Q, 4>> piece(c.boxes.size() - 1);
  for (std::size_t k = 0; k < piece.size(); ++k)
    for (int a = 0; a < 4; ++a) piece[k][a] = PieceSupport(c, k, axes[a]);
  for (long i = -1; i < long(c.obstacles.size()); ++i) {
    const auto& parts = i < 0 ? c.walls : c.parts[i];
    for (std::size_t p = 0; p < parts.size(); ++p) {
      std::array<Q, 4> low;  // the part's minimum along each axis
      for (int a = 0; a < 4; ++a) low[a] = -Support(parts[p], Q(-1) * axes[a]);
      for (std::size_t k = 0; k < piece.size(); ++k) {
        const bool apart = piece[k][0] < low[0] || piece[k][1] < low[1] || piece[k][2] < low[2] ||
                           piece[k][3] < low[3];
        if (!apart && !covered.count({long(k), i, long(p)}))
          throw Invalid(At("piece", k) + ": no line to obstacle " + std::to_string(i));
      }
    }
  }
}

// 9. The collision point q = (1 - lambda) u + lambda v + f, with u in box k, v in box k+1 and f in
//    the footprint, is in piece k, and in the closed obstacle (or outside the closed workspace).
void CheckUnsafe(const Certificate& c, const json& cj) {
  Object(cj, {"piece", "obstacle", "lambda", "from", "to", "offset"}, "collision");
  const long k = Integer(cj["piece"], "collision.piece", 0, long(c.boxes.size()) - 2);
  const long i = Integer(cj["obstacle"], "collision.obstacle", -1, long(c.obstacles.size()) - 1);
  const Q l = Rational(cj["lambda"], "collision.lambda");
  const QPoint u = Point(cj["from"], "collision.from"), v = Point(cj["to"], "collision.to");
  const QPoint f = Point(cj["offset"], "collision.offset"), q = (1 - l) * u + l * v + f;
  auto in_box = [](const Box& b, const QPoint& p) {
    const Q dd = b.d.Dot(b.d);
    return abs((p - b.c).Dot(b.d)) <= b.a * dd && abs((p - b.c).Dot(b.d.Perp())) <= b.b * dd;
  };
  if (l < 0 || l > 1 || !in_box(c.boxes[k], u) || !in_box(c.boxes[k + 1], v) ||
      !InClosed(c.footprint, f))
    throw Invalid("collision: lambda is not in [0, 1], or from, to or offset not in its set");
  if (i >= 0 ? !InClosed(c.obstacles[i], q) : InClosed(c.workspace, q))
    throw Invalid("the collision point is not in obstacle " + std::to_string(i));
}

// A regular file's bytes; nothing for a missing file, a directory or a device.
std::optional<std::string> ReadFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  std::string text(std::istreambuf_iterator<char>(in), {});
  return in.bad() ? std::nullopt : std::optional(text);
}

// The bytes of a trusted file or run.json (a usage error if it cannot be read).
std::string ReadRequired(const std::string& path) {
  if (auto text = ReadFile(path)) return *text;
  throw UsageError(path + ": cannot read");
}

using Counts = std::map<std::string, int>;  // "safe", "unsafe" (valid ones), "invalid", ...

// Checks one file and prints its line; returns its statement if it is valid, else an empty one.
Statement CheckFile(const std::string& file, const TrustedInputs* t, const TrustedBounds* b,
                    Counts* count) {
  CheckResult r{CheckStatus::kUnreadable, "cannot read", {}};
  if (const auto text = ReadFile(file)) r = CheckCertificate(*text, t, b);
  const int bad = static_cast<int>(r.status);  // 0 valid, 1 invalid, 2 unreadable
  ++(*count)[bad == 0 ? r.statement.verdict : bad == 1 ? "invalid" : "unreadable"];
  (bad ? std::cerr : std::cout) << file << (bad ? ": NOT VALID: " : ": valid: ")
                                << (bad ? r.reason : r.statement.ToString()) << "\n";
  return bad ? Statement{} : r.statement;
}

// 10. A whole certify run (CERT_DIR/run.json): one reference run per trusted pair with its
//     observed state at every step; every stride-th step is listed, undecided or with a valid
//     certificate certificates/<c>__<f>__step<k>.json that states this pair, step, verdict and
//     the logged state. Returns why the run is not whole ("" if it is).
std::string CheckRun(const std::string& dir, const TrustedInputs& t, const TrustedBounds& b,
                     Counts* count) {
  const std::string w = dir + "/run.json";
  const json j = Parse(ReadRequired(w), w);
  Format(j, w, "dtmr-certify-run", 1, 1,
         {"scenario", "scenario_digest", "?seed", "stride", "?dt", "?footprint", "pairs"});
  if (j["scenario"] != t.scenario || j["scenario_digest"] != t.scenario_digest)
    return "the run is of another scenario than the trusted one";
  const long stride = Integer(j["stride"], w + ".stride", 1, long(kMaxItems));
  std::set<std::pair<std::string, std::string>> seen;
  for (std::size_t i = 0; i < Array(j["pairs"], w + ".pairs", 0).size(); ++i) {
    const std::string pi = At(w + ".pairs", i);
    const json& p = Object(j["pairs"][i], {"controller", "failure", "states", "verdicts"}, pi);
    const auto key = std::make_pair(String(p["controller"], pi), String(p["failure"], pi));
    const json &states = Array(p["states"], pi, 1), &verdicts = Array(p["verdicts"], pi, 0);
    if (!b.pairs.count(key) || !seen.insert(key).second) return pi + " is no new trusted pair";
    if (verdicts.size() != (states.size() + stride - 1) / stride)
      return pi + " does not list every " + std::to_string(stride) + "th step of its run";
    for (std::size_t s = 0; s < verdicts.size(); ++s) {
      const std::string verdict = String(verdicts[s], pi), step = std::to_string(s * stride);
      ++(*count)["steps listed " + verdict];
      if (verdict == "unknown" || verdict == "numerical_failure") continue;
      const std::string file = "/certificates/" + key.first + "__" + key.second + "__step" + step;
      const Statement st = CheckFile(dir + file + ".json", &t, &b, count);
      if (st.controller != key.first || st.failure != key.second || st.verdict != verdict ||
          std::to_string(st.step) != step || st.state != states[s * stride].dump())
        return file + " does not state " + pi + "'s step " + step + ", verdict and logged state";
    }
  }
  return seen.size() == b.pairs.size() ? "" : "the run lacks some trusted pairs";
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
    if (c.st.verdict == "safe") CheckSafe(c, j["separations"]);
    if (c.st.verdict == "unsafe") CheckUnsafe(c, j["collision"]);
    result.status = CheckStatus::kValid;
  } catch (const std::exception& e) {  // never valid (kUnreadable unless Invalid), never a crash
    if (dynamic_cast<const Invalid*>(&e)) result.status = CheckStatus::kInvalid;
    result.reason = e.what();
  }
  return result;
}

// The parsers of the trusted files: any exception (Malformed or json::exception) is the error.
bool ParseTrustedInputs(const std::string& text, TrustedInputs* out, std::string* error) try {
  const json j = Parse(text, "trusted inputs");
  const std::string w = "trusted";
  Format(j, w, "dtmr-trusted-inputs", 2, 2,
         {"scenario", "scenario_digest", "bounds_digest", "robot", "dt", "workspace", "obstacles",
          "failures", "controllers"});
  out->scenario = String(j["scenario"], w + ".scenario");
  out->scenario_digest = String(j["scenario_digest"], w + ".scenario_digest");
  out->bounds_digest = String(j["bounds_digest"], w + ".bounds_digest");
  out->robot = Fields(j["robot"], {"radius", "v_max", "omega_max"}, w + ".robot", true);
  Expect((out->dt = Rational(j["dt"], w + ".dt", true)) > 0, w + ".dt", "> 0");
  out->map.push_back(Polygon(j["workspace"], w + ".workspace", false));  // [0]: the workspace
  for (std::size_t i = 0; i < Array(j["obstacles"], w + ".obstacles", 0).size(); ++i) {
    const std::string oi = At(w + ".obstacles", i);
    const json& o = Object(j["obstacles"][i], {"name", "polygon"}, oi);
    out->map.push_back(Polygon(o["polygon"], oi + ".polygon", false));
  }
  for (const auto& [name, f] : Object(j["failures"], {"*"}, w + ".failures").items())
    out->failures[name] = Fields(
        f, {"traction", "steering", "speed_loss", "yaw_drift", "wind_x", "wind_y"}, w + "." + name);
  for (const auto& [name, c] : Object(j["controllers"], {"*"}, w + ".controllers").items()) {
    const std::string ci = w + ".controllers." + name;
    out->controllers[name] = String(Object(c, {"model"}, ci)["model"], ci + ".model");
    Expect(out->failures.count(out->controllers[name]), ci + ".model", "a trusted failure");
  }
  return true;
} catch (const std::exception& e) {
  *error = e.what();
  return false;
}

bool ParseTrustedBounds(const std::string& text, TrustedBounds* out, std::string* error) try {
  const json j = Parse(text, "bounds");
  const int version = Format(j, "bounds", "dtmr-bounds", 1, 2, {"horizon_steps", "pairs", "*"});
  out->plan_chord = j.value("frame", "axes") == "plan-chord";
  Expect(out->plan_chord ? version == 2 : j.value("frame", "axes") == "axes", "bounds.frame",
         "\"axes\" or (version 2) \"plan-chord\"");
  out->digest = Sha256Hex(text);
  const long n = Integer(j["horizon_steps"], "bounds.horizon_steps", 1, long(kMaxItems) - 1);
  const char* names[2][2] = {{"sigma_x", "sigma_y"}, {"sigma_along", "sigma_across"}};
  for (std::size_t i = 0; i < Array(j["pairs"], "bounds.pairs", 0).size(); ++i) {
    const json& e = j["pairs"][i];
    const std::string pi = At("bounds.pairs", i);
    TrustedBounds::Pair p;
    for (int axis = 0; axis < 2; ++axis) {
      const std::string name = names[out->plan_chord][axis];
      Expect(!e.contains(names[!out->plan_chord][axis]), pi, "without the other frame's sigmas");
      (axis ? p.sigma_b : p.sigma_a) = Rationals(e.at(name), pi + "." + name, n + 1, &p.bounded);
    }
    const auto key = std::make_pair(String(e.at("controller"), pi + ".controller"),
                                    String(e.at("failure"), pi + ".failure"));
    Expect(out->pairs.emplace(key, std::move(p)).second, pi, "a new pair");
  }
  return true;
} catch (const std::exception& e) {
  *error = e.what();
  return false;
}

// Usage errors, unreadable trusted files and an unreadable run are exit 2 with the reason.
int CheckMain(const std::vector<std::string>& args, const std::string& trusted_text,
              const std::string& trusted_name) try {
  if (args.size() == 1 && (args[0] == "--help" || args[0] == "-h")) {
    std::cout << kUsage << "\n";
    return 0;
  }
  std::map<std::string, std::string> opt;  // the options first, each once with a non-empty value
  std::size_t a = 0;
  for (; a < args.size() && args[a].size() > 1 && args[a][0] == '-' && args[a] != "--"; a += 2) {
    if (args[a] != "--trusted" && args[a] != "--bounds" && args[a] != "--run")
      throw UsageError("unknown option " + args[a] + " (file names that start with - go after --)");
    if (a + 1 == args.size() || opt.count(args[a]) || args[a + 1].empty())
      throw UsageError(args[a] + " takes one non-empty value, given once");
    opt[args[a]] = args[a + 1];
  }
  const std::vector<std::string> files(args.begin() + a + (a < args.size() && args[a] == "--"),
                                       args.end());  // then the certificates
  const std::string &name = opt["--trusted"], &bounds_path = opt["--bounds"], &run = opt["--run"];
  if (!trusted_text.empty() && !name.empty()) throw UsageError("--trusted or --scenario, not both");
  const bool have_trusted = !name.empty() || !trusted_text.empty();
  if (files.empty() && run.empty()) throw UsageError("no certificate given");
  if (have_trusted && bounds_path.empty()) throw UsageError("trusted inputs need --bounds");
  if (!run.empty() && !have_trusted) throw UsageError("--run needs --trusted and --bounds");
  TrustedInputs trusted;
  TrustedBounds bounds;
  std::string error;
  const std::string text = name.empty() ? trusted_text : ReadRequired(name);
  const std::string shown = name.empty() ? trusted_name : name;
  if (have_trusted && !ParseTrustedInputs(text, &trusted, &error))
    throw UsageError(shown + ": " + error);
  if (have_trusted)
    std::cout << "trusted inputs " << shown << ": sha256 " << Sha256Hex(text) << "\n";
  if (!bounds_path.empty() && !ParseTrustedBounds(ReadRequired(bounds_path), &bounds, &error))
    throw UsageError(bounds_path + ": " + error);
  if (!bounds_path.empty())
    std::cout << "trusted bounds " << bounds_path << ": sha256 " << bounds.digest << "\n";
  if (have_trusted && bounds.digest != trusted.bounds_digest)
    throw UsageError(bounds_path + " is not the bounds file that the trusted inputs pin");
  Counts count;
  for (const auto& f : files)
    CheckFile(f, have_trusted ? &trusted : nullptr, bounds_path.empty() ? nullptr : &bounds,
              &count);
  const std::string why = run.empty() ? "" : CheckRun(run, trusted, bounds, &count);
  if (!run.empty()) std::cout << "run " << run << ": " << (why.empty() ? "whole" : why) << "\n";
  std::cout << "certificates:";
  for (const auto& [what, n] : count) std::cout << " " << n << " " << what << ";";
  std::cout << (have_trusted ? " against the trusted inputs and bounds\n" : " self-contained\n");
  return count.count("unreadable") ? 2 : count.count("invalid") || !why.empty() ? 1 : 0;
} catch (const std::exception& e) {  // a UsageError, or an unreadable run (Malformed, json)
  std::cerr << "dtmr-check: " << e.what() << "\n" << kUsage << "\n";
  return 2;
}

}  // namespace dtmr::proofs
