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
  auto edge = [](const geometry::Point2& a, const geometry::Point2& b, double sign) {
    Edge e;
    e.ax = a.x, e.ay = a.y, e.bx = b.x, e.by = b.y, e.dx = b.x - a.x, e.dy = b.y - a.y;
    e.len2 = e.dx * e.dx + e.dy * e.dy;
    const double len = std::sqrt(e.len2);
    e.nx = sign * e.dy / len, e.ny = -sign * e.dx / len;
    return e;
  };
  for (const auto& part : map.obstacle_parts()) {
    const auto& v = part.polygon;
    Piece pc;
    pc.min_x = pc.max_x = v[0].x;
    pc.min_y = pc.max_y = v[0].y;
    for (std::size_t i = 0; i < v.size(); ++i) {
      pc.edges.push_back(edge(v[i], v[(i + 1) % v.size()], 1.0));  // outward of a CCW part
      pc.min_x = std::min(pc.min_x, v[i].x), pc.max_x = std::max(pc.max_x, v[i].x);
      pc.min_y = std::min(pc.min_y, v[i].y), pc.max_y = std::max(pc.max_y, v[i].y);
    }
    pieces_.push_back(pc);
  }
  const auto& w = map.workspace();
  for (std::size_t i = 0; i < w.size(); ++i) {
    Piece pc;
    pc.edges.push_back(edge(w[i], w[(i + 1) % w.size()], -1.0));  // inward: left of a CCW edge
    pc.workspace_edge = true;
    pc.min_x = pc.min_y = pc.max_x = pc.max_y = 0.0;
    pieces_.push_back(pc);
  }
  distance_.resize(pieces_.size());
  bound_.resize(pieces_.size());
  scratch_.resize(pieces_.size());
  taken_.resize(pieces_.size());
  order_.resize(pieces_.size());
}

double ObstacleHalfPlanes::BoxDistance(const Piece& pc, double px, double py) {
  const double gx = std::max({pc.min_x - px, px - pc.max_x, 0.0});
  const double gy = std::max({pc.min_y - py, py - pc.max_y, 0.0});
  return std::sqrt(gx * gx + gy * gy);
}

HalfPlane ObstacleHalfPlanes::ForPiece(int piece, double px, double py, double* distance) const {
  const Piece& pc = pieces_[piece];
  HalfPlane h;
  if (pc.workspace_edge) {
    const Edge& e = pc.edges[0];
    const double t = ((px - e.ax) * e.dx + (py - e.ay) * e.dy) / e.len2;
    const double signed_dist = e.nx * (px - e.ax) + e.ny * (py - e.ay);
    const double endx = t < 0.0 ? e.ax : e.bx, endy = t < 0.0 ? e.ay : e.by;
    const double ex = px - endx, ey = py - endy, d = std::sqrt(ex * ex + ey * ey);
    if ((t >= 0.0 && t <= 1.0) || signed_dist < 0.0 || d < 1e-9) {
      h.nx = e.nx, h.ny = e.ny, h.lb = e.nx * e.ax + e.ny * e.ay + padding_;
      *distance = signed_dist;
      return h;
    }
    h.nx = ex / d, h.ny = ey / d, h.lb = h.nx * endx + h.ny * endy + padding_;
    *distance = d;
    return h;
  }
  // Convex polygon: nearest boundary point, and the edge of least penetration.
  double best = std::numeric_limits<double>::infinity(), cx = 0, cy = 0;
  double max_edge = -std::numeric_limits<double>::infinity();
  double ex_n = 1, ey_n = 0, e_off = 0;
  for (const Edge& e : pc.edges) {
    const double rx = px - e.ax, ry = py - e.ay;
    const double t = std::clamp((rx * e.dx + ry * e.dy) / e.len2, 0.0, 1.0);
    const double qx = e.ax + t * e.dx, qy = e.ay + t * e.dy;
    const double d2 = (px - qx) * (px - qx) + (py - qy) * (py - qy);
    if (d2 < best) best = d2, cx = qx, cy = qy;
    const double sd = e.nx * rx + e.ny * ry;
    if (sd > max_edge) max_edge = sd, ex_n = e.nx, ey_n = e.ny, e_off = e.nx * e.ax + e.ny * e.ay;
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
  const int m = num_pieces();
  if (count == 0) return;
  // Workspace edges always, convex parts in the order of their box bound (insertion sort: a
  // handful of pieces), until the bound exceeds the count-th smallest distance so far. The
  // margin covers the rounding of both sides, so a skipped part is strictly farther than every
  // selected one and the selection equals that of a full scan (non-finite points: full scan).
  constexpr int kMaxPruned = 64;  // the scratch list of kth() below
  const bool finite = std::isfinite(px) && std::isfinite(py) && count <= kMaxPruned;
  int parts = 0;
  for (int i = 0; i < m; ++i) {
    taken_[i] = 0;
    distance_[i] = std::numeric_limits<double>::infinity();
    if (pieces_[i].workspace_edge || !finite) {
      scratch_[i] = ForPiece(i, px, py, &distance_[i]);
      continue;
    }
    bound_[i] = BoxDistance(pieces_[i], px, py);
    int j = parts++;
    while (j > 0 && bound_[order_[j - 1]] > bound_[i]) order_[j] = order_[j - 1], --j;
    order_[j] = i;
  }
  if (finite) {
    // The count-th smallest distance among the evaluated pieces (count is small).
    auto kth = [&] {
      double top[kMaxPruned];
      int filled = 0;
      for (int i = 0; i < m; ++i) {
        const double d = distance_[i];
        if (!(d < std::numeric_limits<double>::infinity())) continue;
        int j = std::min(filled, count);
        if (j == count && !(d < top[count - 1])) continue;
        if (j == count) --j;
        while (j > 0 && top[j - 1] > d) top[j] = top[j - 1], --j;
        top[j] = d;
        filled = std::min(filled + 1, count);
      }
      return filled < count ? std::numeric_limits<double>::infinity() : top[count - 1];
    };
    double threshold = kth();
    for (int r = 0; r < parts; ++r) {
      const int i = order_[r];
      if (bound_[i] - 1e-9 * (1.0 + bound_[i]) > threshold) break;
      scratch_[i] = ForPiece(i, px, py, &distance_[i]);
      if (distance_[i] < threshold) threshold = kth();
    }
  }
  // Partial selection sort over the evaluated pieces (skipped ones are at +inf, beyond every
  // evaluated one; any distance, even a non-finite one, yields `count` pieces).
  for (int j = 0; j < count; ++j) {
    int best = -1;
    for (int i = 0; i < m; ++i) {
      if (taken_[i]) continue;
      if (best < 0 || distance_[i] < distance_[best]) best = i;
    }
    out[j] = scratch_[best];
    taken_[best] = 1;
  }
}

}  // namespace dtmr::mpc
