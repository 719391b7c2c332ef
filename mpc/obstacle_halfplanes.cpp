#include "mpc/obstacle_halfplanes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/throw.hpp"

namespace dtmr::mpc {

ObstacleHalfPlanes::ObstacleHalfPlanes(const geometry::Map& map, double padding)
    : padding_(padding) {
  DTMR_THROW_UNLESS(std::isfinite(padding) && padding >= 0,
                    "padding must be finite and >= 0, got " << padding);
  for (const auto& part : map.obstacle_parts()) pieces_.push_back({part.polygon, false});
  const auto& w = map.workspace();
  for (std::size_t i = 0; i < w.size(); ++i) {
    pieces_.push_back({{w[i], w[(i + 1) % w.size()]}, true});
  }
  distance_.resize(pieces_.size());
  scratch_.resize(pieces_.size());
  taken_.resize(pieces_.size());
}

HalfPlane ObstacleHalfPlanes::ForPiece(int piece, double px, double py, double* distance) const {
  const Piece& pc = pieces_[piece];
  const auto& v = pc.vertices;
  HalfPlane h;
  if (pc.workspace_edge) {
    const double dx = v[1].x - v[0].x, dy = v[1].y - v[0].y, len = std::sqrt(dx * dx + dy * dy);
    const double nx = -dy / len, ny = dx / len;  // inward (left of a CCW edge)
    const double t = ((px - v[0].x) * dx + (py - v[0].y) * dy) / (len * len);
    const double signed_dist = nx * (px - v[0].x) + ny * (py - v[0].y);
    const geometry::Point2& e = t < 0.0 ? v[0] : v[1];
    const double ex = px - e.x, ey = py - e.y, d = std::sqrt(ex * ex + ey * ey);
    if ((t >= 0.0 && t <= 1.0) || signed_dist < 0.0 || d < 1e-9) {
      h.nx = nx, h.ny = ny, h.lb = nx * v[0].x + ny * v[0].y + padding_;
      *distance = signed_dist;
      return h;
    }
    h.nx = ex / d, h.ny = ey / d, h.lb = h.nx * e.x + h.ny * e.y + padding_;
    *distance = d;
    return h;
  }
  // Convex polygon: nearest boundary point, and the edge of least penetration.
  double best = std::numeric_limits<double>::infinity(), cx = 0, cy = 0;
  double max_edge = -std::numeric_limits<double>::infinity();
  double ex_n = 1, ey_n = 0, e_off = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const auto& a = v[i];
    const auto& b = v[(i + 1) % v.size()];
    const double dx = b.x - a.x, dy = b.y - a.y, len2 = dx * dx + dy * dy;
    const double t = std::clamp(((px - a.x) * dx + (py - a.y) * dy) / len2, 0.0, 1.0);
    const double qx = a.x + t * dx, qy = a.y + t * dy;
    const double d2 = (px - qx) * (px - qx) + (py - qy) * (py - qy);
    if (d2 < best) best = d2, cx = qx, cy = qy;
    const double len = std::sqrt(len2);
    const double onx = dy / len, ony = -dx / len;  // outward normal
    const double sd = onx * (px - a.x) + ony * (py - a.y);
    if (sd > max_edge) max_edge = sd, ex_n = onx, ey_n = ony, e_off = onx * a.x + ony * a.y;
  }
  best = std::sqrt(best);
  if (max_edge > 0.0 && best > 1e-9) {
    h.nx = (px - cx) / best, h.ny = (py - cy) / best;
    h.lb = h.nx * cx + h.ny * cy + padding_;
    *distance = best;
  } else {  // inside or on the boundary
    h.nx = ex_n, h.ny = ey_n, h.lb = e_off + padding_;
    *distance = max_edge;
  }
  return h;
}

void ObstacleHalfPlanes::Nearest(double px, double py, int count, HalfPlane* out) const {
  DTMR_THROW_UNLESS(count >= 0 && count <= num_pieces(),
                    "count must be in [0, " << num_pieces() << "], got " << count);
  for (int i = 0; i < num_pieces(); ++i) {
    scratch_[i] = ForPiece(i, px, py, &distance_[i]);
    taken_[i] = 0;
  }
  // Partial selection sort: count is small (a handful of pieces). Any distance (even a non-finite
  // one from a non-finite point) yields `count` pieces.
  for (int j = 0; j < count; ++j) {
    int best = -1;
    for (int i = 0; i < num_pieces(); ++i) {
      if (taken_[i]) continue;
      if (best < 0 || distance_[i] < distance_[best]) best = i;
    }
    out[j] = scratch_[best];
    taken_[best] = 1;
  }
}

}  // namespace dtmr::mpc
