// The certificate checker. Every number is an exact GMP rational; there is no floating point.
// Reading order: the parsers (malformed input -> kUnreadable), then CheckCertificate, whose steps
// are numbered as in proofs/SOUNDNESS.md.
#include "proofs/checker.hpp"

#include <algorithm>
#include <array>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace dtmr::proofs {
namespace {

using nlohmann::json;

struct Malformed : std::runtime_error {
  using std::runtime_error::runtime_error;
};
struct Invalid : std::runtime_error {
  using std::runtime_error::runtime_error;
};

constexpr std::size_t kMaxDigits = 2000;  // per numerator / denominator: "huge" is malformed
constexpr std::size_t kMaxItems = 100000;

const json& Field(const json& j, const std::string& key, const std::string& where) {
  if (!j.is_object()) throw Malformed(where + " must be an object");
  auto it = j.find(key);
  if (it == j.end()) throw Malformed(where + "." + key + " is missing");
  return *it;
}

void OnlyKeys(const json& j, const std::set<std::string>& keys, const std::string& where) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!keys.count(it.key())) throw Malformed(where + "." + it.key() + " is not a known key");
  }
}

// "p/q" or "p": optional '-', decimal digits, q > 0, each part at most kMaxDigits digits.
Q Rational(const json& j, const std::string& where) {
  if (!j.is_string()) throw Malformed(where + " must be a rational string \"p/q\"");
  const std::string s = j.get<std::string>();
  const std::size_t slash = s.find('/');
  const std::string num = s.substr(0, slash);
  const std::string den = slash == std::string::npos ? "1" : s.substr(slash + 1);
  auto digits = [](const std::string& t, bool sign) {
    const std::size_t start = sign && !t.empty() && t[0] == '-' ? 1 : 0;
    if (t.size() <= start || t.size() - start > kMaxDigits) return false;
    return std::all_of(t.begin() + start, t.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  if (!digits(num, true) || !digits(den, false))
    throw Malformed(where + " is not a rational \"p/q\" (or has more than 2000 digits): \"" +
                    s.substr(0, 40) + "\"");
  mpz_class n(num, 10), d(den, 10);
  if (d == 0) throw Malformed(where + " has a zero denominator");
  Q q(n, d);
  q.canonicalize();
  return q;
}

Q NonNegative(const json& j, const std::string& where) {
  Q q = Rational(j, where);
  if (q < 0) throw Malformed(where + " must be >= 0");
  return q;
}

const json& Array(const json& j, const std::string& where, std::size_t min_size) {
  if (!j.is_array() || j.size() < min_size || j.size() > kMaxItems)
    throw Malformed(where + " must be an array of at least " + std::to_string(min_size) +
                    " entries");
  return j;
}

QPoint Point(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 2) throw Malformed(where + " must be a pair [x, y]");
  return {Rational(j[0], where + "[0]"), Rational(j[1], where + "[1]")};
}

long Integer(const json& j, const std::string& where, long lo, long hi) {
  if (!j.is_number_integer()) throw Malformed(where + " must be an integer");
  if (j.is_number_unsigned() && j.get<unsigned long>() > static_cast<unsigned long>(hi))
    throw Malformed(where + " is too large");
  const long v = j.get<long>();
  if (v < lo || v > hi)
    throw Malformed(where + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

std::string String(const json& j, const std::string& where) {
  if (!j.is_string()) throw Malformed(where + " must be a string");
  return j.get<std::string>();
}

// Orientation of (b - a) x (c - a): > 0 left turn.
Q Cross(const QPoint& a, const QPoint& b, const QPoint& c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

// A strictly convex counter-clockwise polygon: every turn is a strict left turn and the fan from
// vertex 0 is strictly counter-clockwise. Together these exclude self-intersection and windings
// around twice; a non-convex or self-intersecting polygon is malformed for this format.
std::vector<QPoint> ConvexPolygon(const json& j, const std::string& where) {
  Array(j, where, 3);
  std::vector<QPoint> p;
  for (std::size_t i = 0; i < j.size(); ++i)
    p.push_back(Point(j[i], where + "[" + std::to_string(i) + "]"));
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (sgn(Cross(p[i], p[(i + 1) % n], p[(i + 2) % n])) <= 0)
      throw Malformed(where + " is not a strictly convex counter-clockwise polygon (at vertex " +
                      std::to_string((i + 1) % n) + ")");
  }
  for (std::size_t i = 1; i + 1 < n; ++i) {
    if (sgn(Cross(p[0], p[i], p[i + 1])) <= 0)
      throw Malformed(where + " is self-intersecting (it winds around more than once)");
  }
  return p;
}

// Closed containment in a convex counter-clockwise polygon: on or left of every edge.
bool InsideClosed(const std::vector<QPoint>& poly, const QPoint& q) {
  for (std::size_t i = 0; i < poly.size(); ++i) {
    if (sgn(Cross(poly[i], poly[(i + 1) % poly.size()], q)) < 0) return false;
  }
  return true;
}

json Parse(const std::string& text, const std::string& what) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    throw Malformed(what + " is not valid JSON: " + e.what());
  }
}

bool SameRationals(const std::vector<QPoint>& a, const std::vector<QPoint>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].x != b[i].x || a[i].y != b[i].y) return false;
  }
  return true;
}

struct Box {
  QPoint c;
  Q hx, hy;
};

}  // namespace

bool ParseTrustedInputs(const std::string& text, TrustedInputs* out, std::string* error) {
  try {
    const json j = Parse(text, "trusted inputs");
    const std::string w = "trusted";
    OnlyKeys(j,
             {"format", "version", "scenario", "robot_radius", "v_max", "omega_max", "dt",
              "workspace", "obstacles", "failures"},
             w);
    if (Field(j, "format", w) != "dtmr-trusted-inputs" || Field(j, "version", w) != 1)
      throw Malformed("trusted inputs: format must be dtmr-trusted-inputs, version 1");
    out->robot_radius = NonNegative(Field(j, "robot_radius", w), w + ".robot_radius");
    out->v_max = NonNegative(Field(j, "v_max", w), w + ".v_max");
    out->omega_max = NonNegative(Field(j, "omega_max", w), w + ".omega_max");
    out->dt = NonNegative(Field(j, "dt", w), w + ".dt");
    out->workspace = ConvexPolygon(Field(j, "workspace", w), w + ".workspace");
    const json& obs = Array(Field(j, "obstacles", w), w + ".obstacles", 0);
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const std::string oi = w + ".obstacles[" + std::to_string(i) + "]";
      out->obstacles.push_back(ConvexPolygon(Field(obs[i], "polygon", oi), oi + ".polygon"));
    }
    const json& fs = Field(j, "failures", w);
    if (!fs.is_object()) throw Malformed(w + ".failures must be an object");
    for (auto it = fs.begin(); it != fs.end(); ++it) {
      const std::string fi = w + ".failures." + it.key();
      TrustedInputs::Failure f;
      f.traction = Rational(Field(*it, "traction", fi), fi + ".traction");
      f.steering = Rational(Field(*it, "steering", fi), fi + ".steering");
      f.speed_loss = Rational(Field(*it, "speed_loss", fi), fi + ".speed_loss");
      f.yaw_drift = Rational(Field(*it, "yaw_drift", fi), fi + ".yaw_drift");
      out->failures[it.key()] = f;
    }
    return true;
  } catch (const Malformed& e) {
    *error = e.what();
    return false;
  } catch (const json::exception& e) {
    *error = std::string("malformed: ") + e.what();
    return false;
  }
}

bool ParseTrustedBounds(const std::string& text, TrustedBounds* out, std::string* error) {
  try {
    const json j = Parse(text, "bounds");
    const json& version = Field(j, "version", "bounds");
    if (Field(j, "format", "bounds") != "dtmr-bounds" || (version != 1 && version != 2))
      throw Malformed("bounds: format must be dtmr-bounds, version 1 or 2");
    // Version 2 may use tubes along the plan ("plan-chord"); this checker decides axis boxes.
    if (j.contains("frame") && j["frame"] != "axes")
      throw Malformed("bounds: only tube frame \"axes\" is supported by this checker");
    const long n = Integer(Field(j, "horizon_steps", "bounds"), "bounds.horizon_steps", 1,
                           static_cast<long>(kMaxItems));
    const json& pairs = Array(Field(j, "pairs", "bounds"), "bounds.pairs", 0);
    for (std::size_t i = 0; i < pairs.size(); ++i) {
      const std::string pi = "bounds.pairs[" + std::to_string(i) + "]";
      TrustedBounds::Pair p;
      for (const char* axis : {"sigma_x", "sigma_y"}) {
        const json& a = Array(Field(pairs[i], axis, pi), pi + "." + axis, n + 1);
        if (a.size() != static_cast<std::size_t>(n) + 1)
          throw Malformed(pi + "." + axis + " must have horizon_steps + 1 entries");
        auto& dst = std::string(axis) == "sigma_x" ? p.sigma_x : p.sigma_y;
        for (std::size_t k = 0; k < a.size(); ++k) {
          if (a[k].is_null()) {
            p.bounded = false;
            dst.push_back(Q(0));
          } else {
            dst.push_back(NonNegative(a[k], pi + "." + axis + "[" + std::to_string(k) + "]"));
          }
        }
      }
      const auto key = std::make_pair(String(Field(pairs[i], "controller", pi), pi + ".controller"),
                                      String(Field(pairs[i], "failure", pi), pi + ".failure"));
      if (!out->pairs.emplace(key, std::move(p)).second)
        throw Malformed(pi + " repeats the pair " + key.first + "/" + key.second);
    }
    return true;
  } catch (const Malformed& e) {
    *error = e.what();
    return false;
  } catch (const json::exception& e) {
    *error = std::string("malformed: ") + e.what();
    return false;
  }
}

CheckResult CheckCertificate(const std::string& text, const TrustedInputs* trusted,
                             const TrustedBounds* bounds) {
  CheckResult result;
  try {
    // 1. Read: every key known, every number an exact rational, every polygon strictly convex.
    const json j = Parse(text, "certificate");
    const std::string w = "certificate";
    OnlyKeys(
        j,
        {"format", "version", "statement", "verdict", "robot_radius", "chord_margin", "prediction",
         "sigma_x", "sigma_y", "workspace", "obstacles", "separations", "collision"},
        w);
    if (Field(j, "format", w) != "dtmr-certificate" || Field(j, "version", w) != 1)
      throw Malformed("format must be dtmr-certificate, version 1");
    const json& st = Field(j, "statement", w);
    OnlyKeys(st, {"scenario", "controller", "failure", "step", "time"}, "statement");
    const std::string controller = String(Field(st, "controller", "statement"), "controller");
    const std::string failure = String(Field(st, "failure", "statement"), "failure");
    String(Field(st, "scenario", "statement"), "statement.scenario");
    Integer(Field(st, "step", "statement"), "statement.step", 0, 1L << 40);
    Rational(Field(st, "time", "statement"), "statement.time");
    const std::string verdict = String(Field(j, "verdict", w), "verdict");
    if (verdict != "safe" && verdict != "unsafe")
      throw Malformed("verdict must be \"safe\" or \"unsafe\"");
    result.verdict = verdict;
    if (verdict == "safe" && (!j.contains("separations") || j.contains("collision")))
      throw Malformed("a safe certificate has separations and no collision");
    if (verdict == "unsafe" && (!j.contains("collision") || j.contains("separations")))
      throw Malformed("an unsafe certificate has a collision and no separations");

    const Q radius = NonNegative(Field(j, "robot_radius", w), "robot_radius");
    const json& cm = Field(j, "chord_margin", w);
    OnlyKeys(cm, {"dt", "speed_bound", "turn_rate_bound", "value"}, "chord_margin");
    const Q dt = NonNegative(Field(cm, "dt", "chord_margin"), "chord_margin.dt");
    const Q vb = NonNegative(Field(cm, "speed_bound", "chord_margin"), "chord_margin.speed_bound");
    const Q wb =
        NonNegative(Field(cm, "turn_rate_bound", "chord_margin"), "chord_margin.turn_rate_bound");
    const Q margin = NonNegative(Field(cm, "value", "chord_margin"), "chord_margin.value");

    const json& pj = Array(Field(j, "prediction", w), "prediction", 2);
    const std::size_t n1 = pj.size();
    std::vector<QPoint> pred;
    std::vector<Q> sx, sy;
    for (std::size_t k = 0; k < n1; ++k)
      pred.push_back(Point(pj[k], "prediction[" + std::to_string(k) + "]"));
    for (const char* axis : {"sigma_x", "sigma_y"}) {
      const json& a = Array(Field(j, axis, w), axis, n1);
      if (a.size() != n1)
        throw Malformed(std::string(axis) + " must have one entry per prediction");
      for (std::size_t k = 0; k < n1; ++k)
        (axis[6] == 'x' ? sx : sy)
            .push_back(NonNegative(a[k], std::string(axis) + "[" + std::to_string(k) + "]"));
    }
    const std::vector<QPoint> workspace = ConvexPolygon(Field(j, "workspace", w), "workspace");
    const json& oj = Array(Field(j, "obstacles", w), "obstacles", 0);
    std::vector<std::vector<QPoint>> obstacles;
    for (std::size_t i = 0; i < oj.size(); ++i) {
      const std::string oi = "obstacles[" + std::to_string(i) + "]";
      OnlyKeys(oj[i], {"name", "polygon"}, oi);
      String(Field(oj[i], "name", oi), oi + ".name");
      obstacles.push_back(ConvexPolygon(Field(oj[i], "polygon", oi), oi + ".polygon"));
    }

    // 2. The chord margin is exactly dt^2 v w / 8 for the stated motion bounds.
    if (margin != dt * dt * vb * wb / 8) throw Invalid("chord_margin.value is not dt^2 v w / 8");

    // 3. With trusted inputs: the map, the robot and dt are exactly the trusted ones, and the
    //    motion bounds cover the failure's effective model.
    if (trusted) {
      if (!SameRationals(workspace, trusted->workspace))
        throw Invalid("the workspace differs from the trusted one");
      if (obstacles.size() != trusted->obstacles.size())
        throw Invalid("the certificate has " + std::to_string(obstacles.size()) +
                      " obstacles, the trusted map " + std::to_string(trusted->obstacles.size()));
      for (std::size_t i = 0; i < obstacles.size(); ++i) {
        if (!SameRationals(obstacles[i], trusted->obstacles[i]))
          throw Invalid("obstacle " + std::to_string(i) + " differs from the trusted one");
      }
      if (radius != trusted->robot_radius)
        throw Invalid("robot_radius differs from the trusted one");
      if (dt != trusted->dt) throw Invalid("chord_margin.dt differs from the trusted dt");
      auto f = trusted->failures.find(failure);
      if (f == trusted->failures.end())
        throw Invalid("failure \"" + failure + "\" is not in the trusted inputs");
      const auto& m = f->second;
      const Q factor = std::max(Q(1), Q(abs(1 - m.speed_loss * trusted->v_max)));
      if (vb < abs(m.traction) * trusted->v_max)
        throw Invalid("speed_bound is below traction * v_max");
      if (wb < abs(m.steering) * trusted->omega_max * factor + abs(m.yaw_drift))
        throw Invalid("turn_rate_bound is below the failure's largest effective turn rate");
    }
    // 4. With trusted bounds: the sigmas are exactly the pair's.
    if (bounds) {
      auto b = bounds->pairs.find({controller, failure});
      if (b == bounds->pairs.end())
        throw Invalid("no trusted bounds for " + controller + "/" + failure);
      if (!b->second.bounded) throw Invalid("the trusted bounds of this pair are unbounded");
      if (b->second.sigma_x.size() != n1)
        throw Invalid("the trusted bounds have another horizon length");
      for (std::size_t k = 0; k < n1; ++k) {
        if (sx[k] != b->second.sigma_x[k] || sy[k] != b->second.sigma_y[k])
          throw Invalid("sigma at step " + std::to_string(k) + " differs from the trusted bounds");
      }
    }

    // 5. Rebuild the boxes: centre x_p(k), half-widths sigma(k) + radius + margin.
    const Q grow = radius + margin;
    std::vector<Box> boxes;
    for (std::size_t k = 0; k < n1; ++k) boxes.push_back({pred[k], sx[k] + grow, sy[k] + grow});
    // Corners in the order SW, SE, NE, NW, computed once.
    std::vector<std::array<QPoint, 4>> box_corners(n1);
    for (std::size_t k = 0; k < n1; ++k) {
      const Box& b = boxes[k];
      const Q x0 = b.c.x - b.hx, x1 = b.c.x + b.hx, y0 = b.c.y - b.hy, y1 = b.c.y + b.hy;
      box_corners[k] = {QPoint{x0, y0}, QPoint{x1, y0}, QPoint{x1, y1}, QPoint{x0, y1}};
    }
    auto corners = [&](std::size_t k) -> const std::array<QPoint, 4>& { return box_corners[k]; };

    if (verdict == "safe") {
      // 6. Every box corner is in the closed convex workspace, hence every piece (the hull of
      //    two boxes) is. Shortcut: the bounding box of all corners inside the workspace (it is
      //    convex) implies every corner is; otherwise every corner is tested.
      Q xmin = box_corners[0][0].x, xmax = box_corners[0][2].x;
      Q ymin = box_corners[0][0].y, ymax = box_corners[0][2].y;
      for (const auto& c : box_corners) {
        if (c[0].x < xmin) xmin = c[0].x;
        if (c[2].x > xmax) xmax = c[2].x;
        if (c[0].y < ymin) ymin = c[0].y;
        if (c[2].y > ymax) ymax = c[2].y;
      }
      const bool all_inside =
          InsideClosed(workspace, {xmin, ymin}) && InsideClosed(workspace, {xmax, ymin}) &&
          InsideClosed(workspace, {xmax, ymax}) && InsideClosed(workspace, {xmin, ymax});
      for (std::size_t k = 0; k < n1 && !all_inside; ++k) {
        for (const auto& c : corners(k)) {
          if (!InsideClosed(workspace, c))
            throw Invalid("box " + std::to_string(k) + " leaves the workspace");
        }
      }
      // 7. Every witness line separates its piece from its obstacle.
      const json& sj = Array(Field(j, "separations", w), "separations", 0);
      std::set<std::pair<long, long>> covered;
      for (std::size_t s = 0; s < sj.size(); ++s) {
        const std::string si = "separations[" + std::to_string(s) + "]";
        OnlyKeys(sj[s], {"piece", "obstacle", "a", "b", "c"}, si);
        const long k =
            Integer(Field(sj[s], "piece", si), si + ".piece", 0, static_cast<long>(n1) - 2);
        const long i = Integer(Field(sj[s], "obstacle", si), si + ".obstacle", 0,
                               static_cast<long>(obstacles.size()) - 1);
        const Q a = Rational(Field(sj[s], "a", si), si + ".a");
        const Q b = Rational(Field(sj[s], "b", si), si + ".b");
        const Q c = Rational(Field(sj[s], "c", si), si + ".c");
        if (!covered.insert({k, i}).second) throw Malformed(si + " repeats a piece-obstacle pair");
        bool piece_strict = true, obstacle_strict = true;
        for (std::size_t box : {std::size_t(k), std::size_t(k) + 1}) {
          for (const auto& v : corners(box)) {
            const int side = sgn(Q(a * v.x + b * v.y - c));
            if (side > 0)
              throw Invalid(si + ": a corner of piece " + std::to_string(k) + " is above the line");
            piece_strict = piece_strict && side < 0;
          }
        }
        for (const auto& v : obstacles[i]) {
          const int side = sgn(Q(a * v.x + b * v.y - c));
          if (side < 0)
            throw Invalid(si + ": a vertex of obstacle " + std::to_string(i) +
                          " is below the line");
          obstacle_strict = obstacle_strict && side > 0;
        }
        if (!piece_strict && !obstacle_strict)
          throw Invalid(si + ": the line touches both the piece and the obstacle");
      }
      // 8. Nothing left out: every piece-obstacle pair without a witness has disjoint bounding
      //    boxes, recomputed here.
      struct Bounds {
        const Q *xmin, *ymin, *xmax, *ymax;
      };
      auto lesser = [](const Q& a, const Q& b) { return a < b ? &a : &b; };
      auto greater = [](const Q& a, const Q& b) { return a > b ? &a : &b; };
      std::vector<Bounds> obstacle_bounds;
      for (const auto& o : obstacles) {
        Bounds b{&o[0].x, &o[0].y, &o[0].x, &o[0].y};
        for (const auto& v : o) {
          b = {lesser(*b.xmin, v.x), lesser(*b.ymin, v.y), greater(*b.xmax, v.x),
               greater(*b.ymax, v.y)};
        }
        obstacle_bounds.push_back(b);
      }
      for (std::size_t k = 0; k + 1 < n1; ++k) {
        const auto& c0 = box_corners[k];
        const auto& c1 = box_corners[k + 1];  // [0] is SW, [2] is NE
        const Bounds p{lesser(c0[0].x, c1[0].x), lesser(c0[0].y, c1[0].y),
                       greater(c0[2].x, c1[2].x), greater(c0[2].y, c1[2].y)};
        for (std::size_t i = 0; i < obstacles.size(); ++i) {
          const Bounds& o = obstacle_bounds[i];
          if (*p.xmax < *o.xmin || *o.xmax < *p.xmin || *p.ymax < *o.ymin || *o.ymax < *p.ymin)
            continue;
          if (!covered.count({static_cast<long>(k), static_cast<long>(i)}))
            throw Invalid("piece " + std::to_string(k) + " and obstacle " + std::to_string(i) +
                          " have meeting bounding boxes and no separating line");
        }
      }
    } else {
      // 9. The collision point lies in piece k, i.e. in the box (1 - lambda) B_k + lambda B_k+1,
      //    and in the closed obstacle (or strictly outside the workspace).
      const json& cj = Field(j, "collision", w);
      OnlyKeys(cj, {"piece", "obstacle", "lambda", "point"}, "collision");
      const long k =
          Integer(Field(cj, "piece", "collision"), "collision.piece", 0, static_cast<long>(n1) - 2);
      const long i = Integer(Field(cj, "obstacle", "collision"), "collision.obstacle", -1,
                             static_cast<long>(obstacles.size()) - 1);
      const Q lambda = Rational(Field(cj, "lambda", "collision"), "collision.lambda");
      const QPoint q = Point(Field(cj, "point", "collision"), "collision.point");
      if (lambda < 0 || lambda > 1) throw Invalid("collision.lambda is outside [0, 1]");
      const Box& b0 = boxes[k];
      const Box& b1 = boxes[k + 1];
      const Q cx = (1 - lambda) * b0.c.x + lambda * b1.c.x,
              cy = (1 - lambda) * b0.c.y + lambda * b1.c.y;
      const Q hx = (1 - lambda) * b0.hx + lambda * b1.hx,
              hy = (1 - lambda) * b0.hy + lambda * b1.hy;
      if (abs(q.x - cx) > hx || abs(q.y - cy) > hy)
        throw Invalid("collision.point is not in piece " + std::to_string(k));
      if (i >= 0 && !InsideClosed(obstacles[i], q))
        throw Invalid("collision.point is not in obstacle " + std::to_string(i));
      if (i < 0 && InsideClosed(workspace, q))
        throw Invalid("collision.point is not outside the workspace");
    }
    result.status = CheckStatus::kValid;
    result.reason = verdict + ": " + controller + " under " + failure +
                    (verdict == "safe" ? " stays in free space" : " can collide");
  } catch (const Malformed& e) {
    result.status = CheckStatus::kUnreadable;
    result.reason = e.what();
  } catch (const Invalid& e) {
    result.status = CheckStatus::kInvalid;
    result.reason = e.what();
  } catch (const json::exception& e) {
    result.status = CheckStatus::kUnreadable;
    result.reason = std::string("malformed: ") + e.what();
  } catch (const std::exception& e) {  // never valid; reported, never a crash
    result.status = CheckStatus::kUnreadable;
    result.reason = std::string("cannot check: ") + e.what();
  }
  return result;
}

int CheckMain(const std::vector<std::string>& args, const std::string& trusted_text,
              const std::string& trusted_name) {
  const char* usage = "usage: dtmr-check [--trusted FILE] [--bounds FILE] CERTIFICATE...";
  auto read = [](const std::string& path, std::string* text) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    std::ostringstream os;
    os << in.rdbuf();
    *text = os.str();
    return true;
  };
  std::vector<std::string> files;
  std::string trusted_path, bounds_path;
  for (std::size_t a = 0; a < args.size(); ++a) {
    if (args[a] == "--trusted" || args[a] == "--bounds") {
      if (a + 1 >= args.size()) {
        std::cerr << "dtmr-check: " << args[a] << " needs a file\n" << usage << "\n";
        return 2;
      }
      std::string& target = args[a] == "--trusted" ? trusted_path : bounds_path;
      target = args[a + 1];
      ++a;
    } else if (args[a] == "--help" || args[a] == "-h") {
      std::cout << usage << "\n";
      return 0;
    } else {
      files.push_back(args[a]);
    }
  }
  if (files.empty()) {
    std::cerr << "dtmr-check: no certificate given\n" << usage << "\n";
    return 2;
  }
  TrustedInputs trusted;
  TrustedBounds bounds;
  std::string text, error, name = trusted_name;
  if (!trusted_path.empty() && !read(trusted_path, &text)) {
    std::cerr << "dtmr-check: " << trusted_path << ": cannot read\n";
    return 2;
  }
  if (trusted_path.empty()) {
    text = trusted_text;
  } else {
    name = trusted_path;
  }
  const bool have_trusted = !text.empty();
  if (have_trusted && !ParseTrustedInputs(text, &trusted, &error)) {
    std::cerr << "dtmr-check: " << name << ": " << error << "\n";
    return 2;
  }
  const bool have_bounds = !bounds_path.empty();
  if (have_bounds) {
    if (!read(bounds_path, &text)) {
      std::cerr << "dtmr-check: " << bounds_path << ": cannot read\n";
      return 2;
    }
    if (!ParseTrustedBounds(text, &bounds, &error)) {
      std::cerr << "dtmr-check: " << bounds_path << ": " << error << "\n";
      return 2;
    }
  }
  int code = 0, valid = 0;
  for (const auto& f : files) {
    if (!read(f, &text)) {
      std::cerr << "dtmr-check: " << f << ": cannot read\n";
      code = 2;
      continue;
    }
    const CheckResult r =
        CheckCertificate(text, have_trusted ? &trusted : nullptr, have_bounds ? &bounds : nullptr);
    if (r.status == CheckStatus::kValid) {
      ++valid;
    } else {
      const bool unreadable = r.status == CheckStatus::kUnreadable;
      std::cerr << "dtmr-check: " << f << ": " << (unreadable ? "unreadable: " : "INVALID: ")
                << r.reason << "\n";
      code = std::max(code, unreadable ? 2 : 1);
    }
  }
  std::cout << valid << " of " << files.size() << " certificates valid"
            << (have_trusted ? " (against the trusted inputs)" : "")
            << (have_bounds ? " (against the trusted bounds)" : "") << "\n";
  return code;
}

}  // namespace dtmr::proofs
