#include "geometry/exact.hpp"

#include <CGAL/intersections.h>
#include <CGAL/squared_distance_2.h>

#include <algorithm>

namespace dtmr::geometry {

ExactPolygon ToExact(const Polygon2& polygon) {
  ExactPolygon out;
  for (const auto& p : polygon) out.push_back(ToExact(p));
  return out;
}

bool ClosedContains(const ExactPolygon& polygon, const ExactPoint& point) {
  return polygon.bounded_side(point) != CGAL::ON_UNBOUNDED_SIDE;
}

bool ClosedIntersect(const ExactSegment& s, const ExactPolygon& polygon) {
  if (ClosedContains(polygon, s.source())) return true;
  for (auto e = polygon.edges_begin(); e != polygon.edges_end(); ++e) {
    if (CGAL::do_intersect(s, *e)) return true;
  }
  return false;
}

bool ClosedIntersect(const ExactPolygon& a, const ExactPolygon& b) {
  // Either a boundary crossing/touching, or one polygon inside the other.
  for (auto ea = a.edges_begin(); ea != a.edges_end(); ++ea) {
    for (auto eb = b.edges_begin(); eb != b.edges_end(); ++eb) {
      if (CGAL::do_intersect(*ea, *eb)) return true;
    }
  }
  return ClosedContains(a, b.vertex(0)) || ClosedContains(b, a.vertex(0));
}

std::optional<ExactPoint> BoundaryPointOutside(const ExactPolygon& inner,
                                               const ExactPolygon& outer) {
  for (auto e = inner.edges_begin(); e != inner.edges_end(); ++e) {
    std::vector<ExactPoint> cuts{e->source(), e->target()};
    for (auto f = outer.edges_begin(); f != outer.edges_end(); ++f) {
      const auto hit = CGAL::intersection(*e, *f);
      if (!hit) continue;
      if (const ExactPoint* p = boost::get<ExactPoint>(&*hit)) {
        cuts.push_back(*p);
      } else if (const ExactSegment* s = boost::get<ExactSegment>(&*hit)) {
        cuts.push_back(s->source());
        cuts.push_back(s->target());
      }
    }
    const ExactPoint origin = e->source();
    std::sort(cuts.begin(), cuts.end(), [&](const ExactPoint& a, const ExactPoint& b) {
      return CGAL::has_smaller_distance_to_point(origin, a, b);
    });
    for (const auto& c : cuts) {
      if (!ClosedContains(outer, c)) return c;
    }
    for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
      const ExactPoint m = CGAL::midpoint(cuts[k], cuts[k + 1]);
      if (!ClosedContains(outer, m)) return m;
    }
  }
  return std::nullopt;
}

FT SquaredDistanceToBoundary(const ExactPoint& p, const ExactPolygon& polygon) {
  FT best = CGAL::squared_distance(p, *polygon.edges_begin());
  for (auto e = polygon.edges_begin(); e != polygon.edges_end(); ++e) {
    best = std::min(best, CGAL::squared_distance(p, *e));
  }
  return best;
}

FT SquaredDistanceToBoundary(const ExactSegment& s, const ExactPolygon& polygon) {
  FT best = CGAL::squared_distance(s, *polygon.edges_begin());
  for (auto e = polygon.edges_begin(); e != polygon.edges_end(); ++e) {
    best = std::min(best, CGAL::squared_distance(s, *e));
  }
  return best;
}

FT SquaredDistance(const ExactSegment& s, const ExactPolygon& polygon) {
  if (ClosedContains(polygon, s.source())) return FT(0);
  return SquaredDistanceToBoundary(s, polygon);
}

FT SquaredDistance(const ExactPolygon& a, const ExactPolygon& b) {
  if (ClosedIntersect(a, b)) return FT(0);
  FT best = SquaredDistanceToBoundary(*a.edges_begin(), b);
  for (auto e = a.edges_begin(); e != a.edges_end(); ++e) {
    best = std::min(best, SquaredDistanceToBoundary(*e, b));
  }
  return best;
}

ExactMap::ExactMap(const Map& map) : workspace_(ToExact(map.workspace())) {
  for (const auto& o : map.obstacles()) obstacles_.push_back(ToExact(o));
}

FT ExactMap::SquaredClearance(const ExactSegment& s) const {
  if (s.is_degenerate()) return SquaredClearance(s.source());
  if (!ClosedContains(workspace_, s.source()) || !ClosedContains(workspace_, s.target())) {
    return FT(0);
  }
  FT best = SquaredDistanceToBoundary(s, workspace_);
  for (const auto& o : obstacles_) {
    if (best == FT(0)) break;
    best = std::min(best, SquaredDistance(s, o));
  }
  return best;
}

FT ExactMap::SquaredClearance(const ExactPoint& p) const {
  if (!ClosedContains(workspace_, p)) return FT(0);
  FT best = SquaredDistanceToBoundary(p, workspace_);
  for (const auto& o : obstacles_) {
    if (best == FT(0)) break;
    best = ClosedContains(o, p) ? FT(0) : std::min(best, SquaredDistanceToBoundary(p, o));
  }
  return best;
}

}  // namespace dtmr::geometry
