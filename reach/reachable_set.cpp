#include "reach/reachable_set.hpp"

#include <CGAL/intersections.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/throw.hpp"

namespace dtmr::reach {

using geometry::ExactSegment;

FT ChordMargin(double dt, double speed_bound, double turn_rate_bound) {
  DTMR_THROW_UNLESS(std::isfinite(dt) && dt > 0, "dt must be finite and > 0, got " << dt);
  DTMR_THROW_UNLESS(std::isfinite(speed_bound) && speed_bound >= 0,
                    "speed bound must be finite and >= 0, got " << speed_bound);
  DTMR_THROW_UNLESS(std::isfinite(turn_rate_bound) && turn_rate_bound >= 0,
                    "turn-rate bound must be finite and >= 0, got " << turn_rate_bound);
  return FT(dt) * FT(dt) * FT(speed_bound) * FT(turn_rate_bound) / FT(8);
}

MotionBounds ComputeMotionBounds(double dt, double v_max, double omega_max, double traction,
                                 double steering, double speed_loss, double yaw_drift) {
  MotionBounds b;
  b.dt = FT(dt);
  const FT vmax(v_max), wmax(omega_max);
  b.speed = CGAL::abs(FT(traction)) * vmax;
  const FT factor = std::max(FT(1), CGAL::abs(FT(1) - FT(speed_loss) * vmax));
  b.turn_rate = CGAL::abs(FT(steering)) * wmax * factor + CGAL::abs(FT(yaw_drift));
  b.chord_margin = b.dt * b.dt * b.speed * b.turn_rate / FT(8);
  return b;
}

const char* ToString(Verdict verdict) {
  switch (verdict) {
    case Verdict::kSafe:
      return "safe";
    case Verdict::kUnsafe:
      return "unsafe";
    case Verdict::kUnknown:
      return "unknown";
    case Verdict::kNumericalFailure:
      return "numerical_failure";
  }
  return "unknown";
}

namespace {

CGAL::Bbox_2 IntervalBox(const FT& xmin, const FT& ymin, const FT& xmax, const FT& ymax) {
  // to_interval encloses the exact value, so this box contains the exact one.
  return CGAL::Bbox_2(CGAL::to_interval(xmin).first, CGAL::to_interval(ymin).first,
                      CGAL::to_interval(xmax).second, CGAL::to_interval(ymax).second);
}

template <typename A, typename B>
bool ExactBoxesMeet(const A& a, const B& b) {
  if (!CGAL::do_overlap(a.bbox, b.bbox)) return false;  // outward-rounded: exactly disjoint
  return !(a.xmax < b.xmin || b.xmax < a.xmin || a.ymax < b.ymin || b.ymax < a.ymin);
}

// True iff every vertex of `poly` is strictly right of the directed line p -> q.
bool AllStrictlyRight(const ExactPoint& p, const ExactPoint& q, const ExactPolygon& poly) {
  for (const auto& v : poly.vertices()) {
    if (CGAL::orientation(p, q, v) != CGAL::RIGHT_TURN) return false;
  }
  return true;
}

// Vertices are read directly: iterating edges would construct a lazy segment per edge.
bool InsideConvex(const ExactPolygon& convex, const ExactPoint& v) {
  const std::size_t n = convex.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (CGAL::orientation(convex[i], convex[(i + 1) % n], v) == CGAL::RIGHT_TURN) return false;
  }
  return true;
}

// Separating-axis test between two convex counter-clockwise polygons, closed: separated only if
// some edge line has the other polygon strictly on its outer side.
std::optional<SeparationWitness> Separate(const ExactPolygon& piece, const ExactPolygon& part,
                                          bool want_line) {
  auto line = [&](const ExactPoint& p, const ExactPoint& q, bool piece_edge) {
    SeparationWitness w;
    if (want_line) {
      const FT a = q.y() - p.y(), b = p.x() - q.x();
      const FT c = a * p.x() + b * p.y();
      w.a = piece_edge ? a : -a;
      w.b = piece_edge ? b : -b;
      w.c = piece_edge ? c : -c;
    }
    return w;
  };
  for (std::size_t i = 0, n = piece.size(); i < n; ++i) {
    if (AllStrictlyRight(piece[i], piece[(i + 1) % n], part)) {
      return line(piece[i], piece[(i + 1) % n], true);
    }
  }
  for (std::size_t i = 0, n = part.size(); i < n; ++i) {
    if (AllStrictlyRight(part[i], part[(i + 1) % n], piece)) {
      return line(part[i], part[(i + 1) % n], false);
    }
  }
  return std::nullopt;
}

// A point common to two convex polygons already known to meet.
ExactPoint CommonPoint(const ExactPolygon& a, const ExactPolygon& b) {
  for (const auto& v : b.vertices()) {
    if (InsideConvex(a, v)) return v;
  }
  for (const auto& v : a.vertices()) {
    if (InsideConvex(b, v)) return v;
  }
  for (auto ea = a.edges_begin(); ea != a.edges_end(); ++ea) {
    for (auto eb = b.edges_begin(); eb != b.edges_end(); ++eb) {
      const auto hit = CGAL::intersection(*ea, *eb);
      if (!hit) continue;
      if (const ExactPoint* p = boost::get<ExactPoint>(&*hit)) return *p;
      if (const ExactSegment* s = boost::get<ExactSegment>(&*hit)) return s->source();
    }
  }
  DTMR_THROW_UNLESS(false, "internal: polygons that meet have no common point");
}

// A point of the convex polygon outside the closed simple polygon `outer`, if there is one. For a
// simple `outer`, a convex polygon is inside it iff its boundary is: each edge is cut where it
// meets the boundary of `outer`; between cuts an edge is wholly in or out, so midpoints decide.
std::optional<ExactPoint> PointOutside(const ExactPolygon& convex, const ExactPolygon& outer,
                                       bool outer_convex) {
  if (outer_convex) {
    for (const auto& v : convex.vertices()) {
      if (!InsideConvex(outer, v)) return v;
    }
    return std::nullopt;
  }
  return geometry::BoundaryPointOutside(convex, outer);
}

}  // namespace

ReachableSet ReachableSet::Build(const std::vector<geometry::Point2>& prediction,
                                 const std::vector<double>& sigma_x,
                                 const std::vector<double>& sigma_y, double robot_radius,
                                 const FT& chord_margin) {
  const std::size_t n1 = prediction.size();
  DTMR_THROW_UNLESS(n1 >= 2, "a prediction needs at least 2 states, got " << n1);
  DTMR_THROW_UNLESS(sigma_x.size() == n1 && sigma_y.size() == n1,
                    "sigma lengths (" << sigma_x.size() << ", " << sigma_y.size()
                                      << ") must equal the prediction's (" << n1 << ")");
  DTMR_THROW_UNLESS(std::isfinite(robot_radius) && robot_radius >= 0,
                    "robot radius must be finite and >= 0, got " << robot_radius);
  DTMR_THROW_UNLESS(chord_margin >= 0, "chord margin must be >= 0");
  const FT grow = FT(robot_radius) + chord_margin;
  ReachableSet set;
  set.boxes_.reserve(n1);
  for (std::size_t k = 0; k < n1; ++k) {
    const auto& p = prediction[k];
    DTMR_THROW_UNLESS(std::isfinite(p.x) && std::isfinite(p.y),
                      "prediction " << k << " is not finite: (" << p.x << ", " << p.y << ")");
    DTMR_THROW_UNLESS(std::isfinite(sigma_x[k]) && sigma_x[k] >= 0 && std::isfinite(sigma_y[k]) &&
                          sigma_y[k] >= 0,
                      "sigma " << k << " must be finite and >= 0, got (" << sigma_x[k] << ", "
                               << sigma_y[k] << ")");
    set.boxes_.push_back({geometry::ToExact(p), FT(sigma_x[k]) + grow, FT(sigma_y[k]) + grow});
  }
  // Corner types in counter-clockwise order of their outward directions: SE, NE, NW, SW.
  std::vector<std::array<ExactPoint, 4>> corners(n1);
  for (std::size_t k = 0; k < n1; ++k) {
    const auto& b = set.boxes_[k];
    const FT x0 = b.center.x() - b.half_x, x1 = b.center.x() + b.half_x;
    const FT y0 = b.center.y() - b.half_y, y1 = b.center.y() + b.half_y;
    corners[k] = {ExactPoint(x1, y0), ExactPoint(x1, y1), ExactPoint(x0, y1), ExactPoint(x0, y0)};
  }
  const bool may_degenerate = robot_radius == 0 && CGAL::is_zero(chord_margin);
  set.pieces_.reserve(n1 - 1);
  for (std::size_t k = 0; k + 1 < n1; ++k) {
    // Which box reaches farther along each axis direction. The common growth r + m cancels, so
    // the exact comparison is of (centre +- sigma) of the two boxes, decided on the doubles'
    // exact values; equal inputs are recognised without any arithmetic.
    auto further = [&](int axis, int sign) {  // 0: box k, 1: box k+1, -1: tie
      const auto& a = prediction[k];
      const auto& b = prediction[k + 1];
      const double ca = axis == 0 ? a.x : a.y, cb = axis == 0 ? b.x : b.y;
      const double sa = axis == 0 ? sigma_x[k] : sigma_y[k];
      const double sb = axis == 0 ? sigma_x[k + 1] : sigma_y[k + 1];
      if (ca == cb && sa == sb) return -1;
      const auto c = sign > 0 ? CGAL::compare(FT(ca) + FT(sa), FT(cb) + FT(sb))
                              : CGAL::compare(FT(cb) - FT(sb), FT(ca) - FT(sa));
      return c == CGAL::EQUAL ? -1 : (c == CGAL::LARGER ? 0 : 1);
    };
    // Extreme box in the directions -y, +x, +y, -x (the starts of the quadrants SE, NE, NW, SW).
    const std::array<int, 4> extreme{further(1, -1), further(0, +1), further(1, +1),
                                     further(0, -1)};
    // The support point in a quadrant is that quadrant's corner of one of the two boxes; it
    // switches at most once (from the box extreme at the quadrant's start to the one extreme at
    // its end), so the hull is at most two corners per quadrant.
    ReachablePiece piece;
    piece.step = static_cast<int>(k);
    std::vector<ExactPoint> hull;
    for (int q = 0; q < 4; ++q) {
      int first = extreme[q], last = extreme[(q + 1) % 4];
      if (first < 0) first = last < 0 ? 0 : last;
      if (last < 0) last = first;
      hull.push_back(corners[k + first][q]);
      if (last != first) hull.push_back(corners[k + last][q]);
    }
    // Consecutive corners are distinct unless a box has a zero half-width, which needs r + m = 0
    // and a zero sigma; only then compare (point equality on corners that share a coordinate
    // would defeat the interval filter and force exact arithmetic).
    std::vector<ExactPoint> unique;
    if (may_degenerate) {
      for (const auto& p : hull) {
        if (unique.empty() || !(unique.back() == p)) unique.push_back(p);
      }
      while (unique.size() > 1 && unique.front() == unique.back()) unique.pop_back();
    } else {
      unique = std::move(hull);
    }
    piece.hull = ExactPolygon(unique.begin(), unique.end());
    auto pick = [&](int e) { return e < 0 ? 0 : e; };
    piece.ymin = corners[k + pick(extreme[0])][0].y();
    piece.xmax = corners[k + pick(extreme[1])][0].x();
    piece.ymax = corners[k + pick(extreme[2])][1].y();
    piece.xmin = corners[k + pick(extreme[3])][2].x();
    piece.bbox = IntervalBox(piece.xmin, piece.ymin, piece.xmax, piece.ymax);
    set.pieces_.push_back(std::move(piece));
  }
  return set;
}

std::optional<FT> ReachableSet::LambdaOf(int piece, const ExactPoint& q) const {
  DTMR_THROW_UNLESS(piece >= 0 && piece + 1 < static_cast<int>(boxes_.size()),
                    "piece index " << piece << " out of range");
  const ReachableBox& b0 = boxes_[piece];
  const ReachableBox& b1 = boxes_[piece + 1];
  FT lo = 0, hi = 1;
  // Each constraint reads alpha + beta lambda <= 0.
  auto add = [&](const FT& alpha, const FT& beta) {
    if (beta == 0) {
      if (alpha > 0) hi = FT(-1);  // infeasible
    } else if (beta > 0) {
      hi = std::min(hi, -alpha / beta);
    } else {
      lo = std::max(lo, -alpha / beta);
    }
  };
  const FT dcx = b1.center.x() - b0.center.x(), dcy = b1.center.y() - b0.center.y();
  const FT dhx = b1.half_x - b0.half_x, dhy = b1.half_y - b0.half_y;
  add(q.x() - b0.center.x() - b0.half_x, -dcx - dhx);
  add(b0.center.x() - q.x() - b0.half_x, dcx - dhx);
  add(q.y() - b0.center.y() - b0.half_y, -dcy - dhy);
  add(b0.center.y() - q.y() - b0.half_y, dcy - dhy);
  if (lo > hi) return std::nullopt;
  return lo;
}

ExactFreeSpace::ExactFreeSpace(const geometry::Map& map)
    : workspace_(geometry::ToExact(map.workspace())) {
  workspace_convex_ = workspace_.is_convex();
  for (const auto& part : map.obstacle_parts()) {
    Part p;
    p.obstacle = part.obstacle;
    p.polygon = geometry::ToExact(part.polygon);
    if (p.polygon.orientation() != CGAL::COUNTERCLOCKWISE) p.polygon.reverse_orientation();
    p.xmin = p.xmax = p.polygon.vertex(0).x();
    p.ymin = p.ymax = p.polygon.vertex(0).y();
    for (const auto& v : p.polygon.vertices()) {
      p.xmin = std::min(p.xmin, v.x());
      p.xmax = std::max(p.xmax, v.x());
      p.ymin = std::min(p.ymin, v.y());
      p.ymax = std::max(p.ymax, v.y());
    }
    p.bbox = IntervalBox(p.xmin, p.ymin, p.xmax, p.ymax);
    parts_.push_back(std::move(p));
  }
}

SafetyResult CheckReachableSet(const ReachableSet& set, const ExactFreeSpace& free_space,
                               const SafetyOptions& options) {
  SafetyResult result;
  const auto& pieces = set.pieces();
  const auto& parts = free_space.parts();
  bool collided = false;
  auto record_collision = [&](int piece, int part, const ExactPoint& q) {
    if (!collided) {
      const auto lambda = set.LambdaOf(piece, q);
      DTMR_THROW_UNLESS(lambda.has_value(), "internal: a collision point is not in its piece");
      result.collision = CollisionWitness{piece, part, q, *lambda};
    }
    collided = true;
  };
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    const ReachablePiece& piece = pieces[k];
    if (auto q = PointOutside(piece.hull, free_space.workspace(), free_space.workspace_convex())) {
      record_collision(static_cast<int>(k), -1, *q);
      if (options.stop_at_first_collision) break;
    }
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (!ExactBoxesMeet(piece, parts[i])) {
        ++result.box_rejections;
        continue;
      }
      ++result.exact_tests;
      auto w = Separate(piece.hull, parts[i].polygon, options.collect_witnesses);
      if (w) {
        if (options.collect_witnesses) {
          w->piece = static_cast<int>(k);
          w->part = static_cast<int>(i);
          result.separations.push_back(*w);
        }
        continue;
      }
      record_collision(static_cast<int>(k), static_cast<int>(i),
                       CommonPoint(piece.hull, parts[i].polygon));
      if (options.stop_at_first_collision) break;
    }
    if (collided && options.stop_at_first_collision) break;
  }
  std::ostringstream os;
  if (collided) {
    result.verdict = Verdict::kUnsafe;
    const auto& c = *result.collision;
    os << "unsafe: piece " << c.piece << " (steps " << c.piece << "-" << c.piece + 1 << ") "
       << (c.part < 0 ? std::string("leaves the workspace")
                      : "meets obstacle " + std::to_string(parts[c.part].obstacle) + " (part " +
                            std::to_string(c.part) + ")")
       << " at (" << CGAL::to_double(c.point.x()) << ", " << CGAL::to_double(c.point.y())
       << ") [printed rounded; decided exactly]";
  } else {
    result.verdict = Verdict::kSafe;
    os << "safe: " << pieces.size() << " pieces inside the workspace and clear of " << parts.size()
       << " obstacle parts (" << result.box_rejections << " pairs by boxes, " << result.exact_tests
       << " by separating axes)";
  }
  result.summary = os.str();
  return result;
}

}  // namespace dtmr::reach
