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
    const double len2 = e.dx * e.dx + e.dy * e.dy;
    e.inv_len2 = 1.0 / len2;
    const double len = std::sqrt(len2);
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
  scratch_.resize(pieces_.size());
  taken_.resize(pieces_.size());
  evaluated_.resize(pieces_.size());
  seeds_.reserve(pieces_.size());
}

double ObstacleHalfPlanes::LowerBound2(const Piece& pc, double px, double py) {
  const double gx = std::max(std::max(pc.min_x - px, px - pc.max_x), 0.0);
  const double gy = std::max(std::max(pc.min_y - py, py - pc.max_y), 0.0);
  return gx * gx + gy * gy;
}

HalfPlane ObstacleHalfPlanes::ForPiece(int piece, double px, double py, double* distance) const {
  const Piece& pc = pieces_[piece];
  HalfPlane h;
  if (pc.workspace_edge) {
    const Edge& e = pc.edges[0];
    const double t = ((px - e.ax) * e.dx + (py - e.ay) * e.dy) * e.inv_len2;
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
    const double t = std::clamp((rx * e.dx + ry * e.dy) * e.inv_len2, 0.0, 1.0);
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
  // Exact distances first for the pieces the last call selected (the previous stage's: usually
  // the same), then for every other piece unless a lower bound of its distance exceeds the
  // count-th smallest distance so far: the distance to the bounding box for a convex part, the
  // signed distance to the line for a workspace edge (ForPiece returns that, or the larger
  // distance to an endpoint). The margin covers the rounding of both sides, so a skipped piece
  // is strictly farther than every selected one, and the selection equals that of a full scan
  // whatever the seeds (non-finite points: full scan).
  constexpr int kMaxPruned = 64;  // the list `top` below
  const bool finite = std::isfinite(px) && std::isfinite(py) && count <= kMaxPruned;
  double top[kMaxPruned];  // the smallest distances so far, sorted
  int filled = 0, evaluated = 0;
  auto evaluate = [&](int i) {
    taken_[i] = 1;
    evaluated_[evaluated++] = i;
    scratch_[i] = ForPiece(i, px, py, &distance_[i]);
    const double d = distance_[i];
    if (!finite || !(d < std::numeric_limits<double>::infinity())) return;
    if (filled == count && !(d < top[count - 1])) return;
    int j = filled < count ? filled++ : count - 1;
    while (j > 0 && top[j - 1] > d) top[j] = top[j - 1], --j;
    top[j] = d;
  };
  for (int i = 0; i < m; ++i) taken_[i] = 0;
  if (!finite) {
    for (int i = 0; i < m; ++i) evaluate(i);
  } else {
    for (int i : seeds_) {
      if (i < m && !taken_[i]) evaluate(i);
    }
    for (int i = 0; i < m; ++i) {
      if (taken_[i]) continue;
      if (filled == count) {
        const double t = top[count - 1];
        const double tm = t + 1e-9 * (1.0 + std::abs(t));  // the threshold with the margin
        const Piece& pc = pieces_[i];
        if (pc.workspace_edge) {
          const Edge& e = pc.edges[0];
          const double line = e.nx * (px - e.ax) + e.ny * (py - e.ay);
          if (line - 1e-9 * (1.0 + std::abs(line)) > tm) continue;
        } else {
          // Outside the box by more than 1e-9 the part's distance is at least the box distance
          // (and positive); compare squares.
          const double b2 = LowerBound2(pc, px, py);
          if (tm < 0.0 ? b2 > 1e-18 : b2 > 1e-18 && b2 > tm * tm * (1.0 + 1e-9)) continue;
        }
      }
      evaluate(i);
    }
  }
  // Partial selection sort over the evaluated pieces, in piece order for equal distances (any
  // distance, even a non-finite one, yields `count` pieces).
  for (int r = 1; r < evaluated; ++r) {  // insertion sort: a handful of indices
    const int v = evaluated_[r];
    int q = r;
    while (q > 0 && evaluated_[q - 1] > v) evaluated_[q] = evaluated_[q - 1], --q;
    evaluated_[q] = v;
  }
  seeds_.clear();  // capacity num_pieces(): no allocation
  for (int j = 0; j < count; ++j) {
    int best = -1;
    for (int r = 0; r < evaluated; ++r) {
      const int i = evaluated_[r];
      if (taken_[i] == 2) continue;
      if (best < 0 || distance_[i] < distance_[best]) best = i;
    }
    out[j] = scratch_[best];
    taken_[best] = 2;
    seeds_.push_back(best);
  }
}

}  // namespace dtmr::mpc
