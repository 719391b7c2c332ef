#pragma once
// Obstacle constraints of the tracking NMPC as separating half-planes, one per selected convex
// piece and stage, chosen from a point of the warm-start trajectory and then held fixed for the
// solve (a linearisation of the distance to each convex piece).
//
// Pieces are the convex obstacle parts of the map and the edges of the workspace. For a convex
// part and a point p outside it, the half-plane has the normal n = (p - c) / |p - c| through the
// nearest point c, shifted by the padding: n . q >= n . c + padding. The part lies entirely in
// n . q <= n . c, so any q in the half-plane keeps a distance >= padding from the part (a
// conservative, convex inner approximation of the padded free space near p). For p inside a
// part, the edge of least penetration gives the normal. For a workspace edge the normal is the
// inward edge normal while p projects onto the edge, else the direction from the nearest
// endpoint (a reflex corner of the workspace is locally a convex obstacle).
//
// Double precision: these constraints shape the plan; they are not a safety verdict.
// Nearest() uses scratch space: one instance must not be queried from two threads at once.
// Edge directions, lengths and normals are computed once; Nearest() evaluates first the pieces
// its last call selected, then skips every piece whose lower bound (the distance to a convex
// part's bounding box, to a workspace edge's line) exceeds the count-th distance found, which
// selects exactly the pieces a full scan selects.
#include <vector>

#include "geometry/map.hpp"
#include "mpc/tracking_problem.hpp"

namespace dtmr::mpc {

class ObstacleHalfPlanes {
 public:
  // padding: robot radius plus safety margin [m].
  ObstacleHalfPlanes(const geometry::Map& map, double padding);

  int num_pieces() const { return static_cast<int>(pieces_.size()); }
  // Writes the half-planes of the `count` pieces nearest to p (nearest first) to out[0..count);
  // requires count <= num_pieces(). Allocation-free.
  void Nearest(double px, double py, int count, HalfPlane* out) const;
  // The half-plane of one piece for p and p's signed distance to it (negative inside).
  HalfPlane ForPiece(int piece, double px, double py, double* distance) const;

 private:
  struct Edge {
    // Start a, end b, direction d = b - a, 1 / |d|^2, unit normal (outward of a part, inward of
    // the workspace).
    double ax, ay, bx, by, dx, dy, inv_len2, nx, ny;
  };
  struct Piece {
    std::vector<Edge> edges;  // CCW; one edge for a workspace edge
    bool workspace_edge = false;
    double min_x, min_y, max_x, max_y;  // bounding box of a convex part
  };
  // The squared distance from p to the piece's bounding box (0 inside): a lower bound of a
  // convex part's distance as ForPiece computes it.
  static double LowerBound2(const Piece& pc, double px, double py);
  std::vector<Piece> pieces_;
  double padding_;
  mutable std::vector<double> distance_;  // scratch of Nearest
  mutable std::vector<HalfPlane> scratch_;
  mutable std::vector<char> taken_;
  mutable std::vector<int> seeds_;  // the last selection, evaluated first by the next call
  mutable std::vector<int> evaluated_;
};

}  // namespace dtmr::mpc
