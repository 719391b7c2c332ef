#include "geometry/clearance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dtmr::geometry {
namespace {

double Cross(const Point2& o, const Point2& a, const Point2& b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

bool SegmentsIntersect(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  const double d1 = Cross(c, d, a), d2 = Cross(c, d, b), d3 = Cross(a, b, c), d4 = Cross(a, b, d);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) {
    return true;
  }
  auto on = [](const Point2& p, const Point2& q, const Point2& r, double cr) {
    return cr == 0 && std::min(p.x, q.x) <= r.x && r.x <= std::max(p.x, q.x) &&
           std::min(p.y, q.y) <= r.y && r.y <= std::max(p.y, q.y);
  };
  return on(c, d, a, d1) || on(c, d, b, d2) || on(a, b, c, d3) || on(a, b, d, d4);
}

}  // namespace

double PointSegmentDistance(const Point2& p, const Point2& a, const Point2& b) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  const double len2 = dx * dx + dy * dy;
  double t = len2 > 0 ? ((p.x - a.x) * dx + (p.y - a.y) * dy) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(p.x - (a.x + t * dx), p.y - (a.y + t * dy));
}

double SegmentSegmentDistance(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  if (SegmentsIntersect(a, b, c, d)) return 0.0;
  return std::min({PointSegmentDistance(a, c, d), PointSegmentDistance(b, c, d),
                   PointSegmentDistance(c, a, b), PointSegmentDistance(d, a, b)});
}

bool PointInPolygon(const Point2& p, const Polygon2& polygon) {
  bool inside = false;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Point2& a = polygon[j];
    const Point2& b = polygon[i];
    if (PointSegmentDistance(p, a, b) == 0.0) return true;
    if ((b.y > p.y) != (a.y > p.y)) {
      const double x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
      if (p.x < x) inside = !inside;
    }
  }
  return inside;
}

ClearanceField::ClearanceField(const Map& map) : map_(&map) {
  const auto add = [&](const Polygon2& poly, int index) {
    for (std::size_t i = 0; i < poly.size(); ++i) {
      edges_.push_back({poly[i], poly[(i + 1) % poly.size()], index});
    }
  };
  add(map.workspace(), -1);
  for (std::size_t i = 0; i < map.obstacles().size(); ++i) {
    add(map.obstacles()[i], static_cast<int>(i));
  }
}

double ClearanceField::Signed(const Point2& p) const {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& e : edges_) best = std::min(best, PointSegmentDistance(p, e.a, e.b));
  bool blocked = !PointInPolygon(p, map_->workspace());
  for (std::size_t i = 0; !blocked && i < map_->obstacles().size(); ++i) {
    blocked = PointInPolygon(p, map_->obstacles()[i]);
  }
  return blocked ? -best : best;
}

double ClearanceField::Segment(const Point2& a, const Point2& b) const {
  const double at_a = Signed(a);
  if (at_a <= 0) return at_a;
  double best = at_a;
  for (const auto& e : edges_) best = std::min(best, SegmentSegmentDistance(a, b, e.a, e.b));
  return best;
}

int ClearanceField::NearestObstacle(const Point2& p) const {
  double best = std::numeric_limits<double>::infinity();
  int index = -1;
  for (const auto& e : edges_) {
    const double d = PointSegmentDistance(p, e.a, e.b);
    if (d < best) {
      best = d;
      index = e.obstacle;
    }
  }
  return index;
}

}  // namespace dtmr::geometry
