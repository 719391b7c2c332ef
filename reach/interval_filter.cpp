#include "reach/interval_filter.hpp"

#include <algorithm>
#include <limits>

#include "common/throw.hpp"

namespace dtmr::reach::internal {

namespace {

// Coordinates, sigmas and footprint extents above this are left to the exact path: below it no
// product of the filter overflows and the a-priori bounds hold.
constexpr double kLimit = 0x1p40;  // ~1.1e12 m
// Squared chords below this are left to the exact path (their scale would leave the range).
constexpr double kShortestSquaredChord = 0x1p-600;

bool InRange(double v) {
  return std::fabs(v) <= kLimit;  // false for NaN and infinities
}

}  // namespace

FastPolygon::FastPolygon(const geometry::Polygon2& ccw) {
  const std::size_t n = ccw.size();
  for (const auto& p : ccw) {
    x.push_back(p.x);
    y.push_back(p.y);
  }
  if (n == 0) return;
  xmin = xmax = ccw[0].x;
  ymin = ymax = ccw[0].y;
  for (std::size_t i = 0; i < n; ++i) {
    xmin = std::min(xmin, x[i]);
    xmax = std::max(xmax, x[i]);
    ymin = std::min(ymin, y[i]);
    ymax = std::max(ymax, y[i]);
    max_abs_x = std::max(max_abs_x, std::fabs(x[i]));
    max_abs_y = std::max(max_abs_y, std::fabs(y[i]));
    const std::size_t j = (i + 1) % n;
    const double ex = x[j] - x[i], ey = y[j] - y[i];
    if (n >= 2 && (ex != 0 || ey != 0)) normals.push_back({ey, -ex});  // outward for ccw
  }
}

namespace {

// An upper bound of h_P(u) = max_i u . p_i over the exact vertices: the largest rounded dot
// product plus its a-priori error, (2^-52 + 2^-106)(|ux x| + |uy y|) + 3 2^-1075 per term, which
// (|ux| max|x| + |uy| max|y|) 2^-50 + 2^-1000 exceeds even after its own three roundings.
double SupportUpper(const FastPolygon& p, double ux, double uy) {
  double m = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < p.size(); ++i) m = std::max(m, ux * p.x[i] + uy * p.y[i]);
  const double err =
      (std::fabs(ux) * p.max_abs_x + std::fabs(uy) * p.max_abs_y) * 0x1p-50 + 0x1p-1000;
  return RoundUp(m + err);
}

// Lower bound of min_i n . (p_i) over the vertices of `p` for every n in the interval box.
double MinDotLower(const FastPolygon& p, const Interval& nx, const Interval& ny) {
  double m = std::numeric_limits<double>::infinity();
  for (int i = 0; i < p.size(); ++i) {
    m = std::min(m, (nx * Interval::Exact(p.x[i]) + ny * Interval::Exact(p.y[i])).lo);
  }
  return m;
}

bool PolygonInRange(const FastPolygon& p) {
  return InRange(p.max_abs_x) && InRange(p.max_abs_y) && p.size() > 0;
}

}  // namespace

FastFootprint MakeFastFootprint(const geometry::Polygon2& ccw) {
  FastFootprint f{FastPolygon(ccw), {}};
  for (const auto& n : f.polygon.normals)
    f.normal_support.push_back(SupportUpper(f.polygon, n[0], n[1]));
  return f;
}

std::size_t ValidateTube(const std::vector<geometry::Point2>& prediction,
                         const std::vector<double>& sigma_a, const std::vector<double>& sigma_b,
                         int pieces) {
  const std::size_t all = prediction.size();
  DTMR_THROW_UNLESS(all >= 2, "a prediction needs at least 2 states, got " << all);
  DTMR_THROW_UNLESS(sigma_a.size() == all && sigma_b.size() == all,
                    "sigma lengths (" << sigma_a.size() << ", " << sigma_b.size()
                                      << ") must equal the prediction's (" << all << ")");
  const std::size_t n1 = pieces >= 1 ? std::min<std::size_t>(all, pieces + 1) : all;
  for (std::size_t k = 0; k < n1; ++k) {
    const auto& p = prediction[k];
    DTMR_THROW_UNLESS(std::isfinite(p.x) && std::isfinite(p.y),
                      "prediction " << k << " is not finite: (" << p.x << ", " << p.y << ")");
    DTMR_THROW_UNLESS(std::isfinite(sigma_a[k]) && sigma_a[k] >= 0 && std::isfinite(sigma_b[k]) &&
                          sigma_b[k] >= 0,
                      "sigma " << k << " must be finite and >= 0, got (" << sigma_a[k] << ", "
                               << sigma_b[k] << ")");
  }
  return n1;
}

// An upper bound of the double that ChordScale (reachable_set.cpp) returns for sigma on a chord
// with |d|^2 >= dd_lower > 0. ChordScale starts at s0 = fl(fl(sigma / fl(sqrt(trunc(|d|^2))))
// (1 + 1e-12)) <= (sigma / |d|)(1 + 1e-12)(1 + 2^-50) and, while s^2 |d|^2 < sigma^2, multiplies
// by (1 + 1e-12): it stops at the first s >= sigma / |d|, which is <= (sigma / |d|)(1 + 1e-12)
// (1 + 2^-53). Both are below (sigma / sqrt(dd_lower))(1 + 1e-12)(1 + 2^-48), rounded up here.
double ChordScaleUpper(double sigma, double dd_lower) {
  if (sigma == 0) return 0;
  const double growth = 1 + 1e-12;  // the same double as ChordScale's factor
  const double root = RoundDown(std::sqrt(dd_lower));
  return RoundUp(RoundUp(RoundUp(sigma / root) * growth) * (1 + 0x1p-48));
}

TubeFilter::TubeFilter(const std::vector<geometry::Point2>& prediction,
                       const std::vector<double>& sigma_a, const std::vector<double>& sigma_b,
                       TubeFrame frame, const FastFootprint& footprint,
                       const FastFreeSpace& free_space, std::size_t boxes) {
  Reset(prediction, sigma_a, sigma_b, frame, footprint, free_space, boxes);
}

void TubeFilter::Reset(const std::vector<geometry::Point2>& prediction,
                       const std::vector<double>& sigma_a, const std::vector<double>& sigma_b,
                       TubeFrame frame, const FastFootprint& footprint,
                       const FastFreeSpace& free_space, std::size_t boxes) {
  footprint_ = &footprint;
  free_space_ = &free_space;
  boxes_ = boxes;
  normals_piece_ = -1;   // the normals of the last tube's piece are not this tube's
  normals_.reserve(16);  // a piece's hull of 8 corners has at most 8 edges
  usable_ = free_space.usable && PolygonInRange(footprint.polygon) && boxes >= 2 &&
            EncloseBoxes(prediction, sigma_a, sigma_b, frame);
}

bool TubeFilter::EncloseBoxes(const std::vector<geometry::Point2>& prediction,
                              const std::vector<double>& sigma_a,
                              const std::vector<double>& sigma_b, TubeFrame frame) {
  const std::size_t all = prediction.size();
  corners_.resize(boxes_);
  // Corners 0..3 are (-a, -b), (+a, -b), (+a, +b), (-a, +b) in the box's frame.
  constexpr int kSa[4] = {-1, 1, 1, -1}, kSb[4] = {-1, -1, 1, 1};
  for (std::size_t k = 0; k < boxes_; ++k) {
    const auto& p = prediction[k];
    if (!InRange(p.x) || !InRange(p.y) || !InRange(sigma_a[k]) || !InRange(sigma_b[k]))
      return false;
    BoxCorners& c = corners_[k];
    if (frame == TubeFrame::kAxes) {  // exact half-widths along exact axes
      for (int i = 0; i < 4; ++i) {
        const double x = p.x + kSa[i] * sigma_a[k], y = p.y + kSb[i] * sigma_b[k];
        c.lo_x[i] = RoundDown(x);
        c.hi_x[i] = RoundUp(x);
        c.lo_y[i] = RoundDown(y);
        c.hi_y[i] = RoundUp(y);
      }
      continue;
    }
    // Plan-chord: the chord of reach::PlanChord, enclosed; the scales bounded from above.
    const std::size_t i0 = k + 1 < all ? k : k - 1;
    const auto& from = prediction[i0];
    const auto& to = prediction[i0 + 1];
    if (!InRange(from.x) || !InRange(from.y) || !InRange(to.x) || !InRange(to.y)) return false;
    Interval dx = Interval::Exact(1), dy = Interval::Exact(0);
    if (!(from == to)) {
      dx = Interval::Exact(to.x) - Interval::Exact(from.x);
      dy = Interval::Exact(to.y) - Interval::Exact(from.y);
    }
    const double dd_lower = (dx * dx + dy * dy).lo;
    if (!(dd_lower >= kShortestSquaredChord)) return false;
    const Interval a = Interval::Exact(ChordScaleUpper(sigma_a[k], dd_lower)),
                   b = Interval::Exact(ChordScaleUpper(sigma_b[k], dd_lower));
    if (!InRange(a.hi) || !InRange(b.hi)) return false;
    const Interval ax = a * dx, ay = a * dy, bx = b * dx, by = b * dy;
    const Interval cx = Interval::Exact(p.x), cy = Interval::Exact(p.y);
    for (int i = 0; i < 4; ++i) {  // center + sa a d + sb b perp(d), perp(d) = (-dy, dx)
      const Interval x = kSa[i] > 0 ? (kSb[i] > 0 ? cx + ax - by : cx + ax + by)
                                    : (kSb[i] > 0 ? cx - ax - by : cx - ax + by);
      const Interval y = kSa[i] > 0 ? (kSb[i] > 0 ? cy + ay + bx : cy + ay - bx)
                                    : (kSb[i] > 0 ? cy - ay + bx : cy - ay - bx);
      c.lo_x[i] = x.lo;
      c.hi_x[i] = x.hi;
      c.lo_y[i] = y.lo;
      c.hi_y[i] = y.hi;
    }
  }
  return true;
}

double TubeFilter::CoreSupportUpper(int k, double ux, double uy) const {
  double m = -std::numeric_limits<double>::infinity();
  for (int box = k; box <= k + 1; ++box) {
    const BoxCorners& c = corners_[box];
    for (int i = 0; i < 4; ++i) {
      const double x = ux >= 0 ? c.hi_x[i] : c.lo_x[i], y = uy >= 0 ? c.hi_y[i] : c.lo_y[i];
      m = std::max(m, RoundUp(RoundUp(ux * x) + RoundUp(uy * y)));
    }
  }
  return m;
}

bool TubeFilter::SeparatedAlong(int k, const FastPolygon& part, double ux, double uy,
                                double footprint_upper) {
  const double piece = RoundUp(CoreSupportUpper(k, ux, uy) + footprint_upper);
  return RoundUp(piece + SupportUpper(part, -ux, -uy)) < 0;
}

// Outward normals of the hull of the midpoints of the 8 corner enclosures (Andrew's monotone
// chain in doubles): directions to try, close to the exact piece's own edge normals.
const std::vector<std::array<double, 2>>& TubeFilter::CoreNormals(int k) {
  if (normals_piece_ == k) return normals_;
  normals_piece_ = k;
  normals_.clear();
  std::array<std::array<double, 2>, 8> pts;
  for (int box = 0; box < 2; ++box) {
    const BoxCorners& c = corners_[k + box];
    for (int i = 0; i < 4; ++i)
      pts[4 * box + i] = {0.5 * (c.lo_x[i] + c.hi_x[i]), 0.5 * (c.lo_y[i] + c.hi_y[i])};
  }
  std::sort(pts.begin(), pts.end());
  std::array<std::array<double, 2>, 17> hull;
  int h = 0;
  auto cross = [](const auto& o, const auto& a, const auto& b) {
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
  };
  for (int pass = 0; pass < 2; ++pass) {
    const int start = h;
    for (int j = 0; j < 8; ++j) {
      const auto& p = pass == 0 ? pts[j] : pts[7 - j];
      while (h >= start + 2 && cross(hull[h - 2], hull[h - 1], p) <= 0) --h;
      hull[h++] = p;
    }
    --h;  // the last point starts the other chain
  }
  for (int i = 0; i < h; ++i) {
    const auto& a = hull[i];
    const auto& b = hull[(i + 1) % h];
    const double ex = b[0] - a[0], ey = b[1] - a[1];
    if (ex != 0 || ey != 0) normals_.push_back({ey, -ex});
  }
  return normals_;
}

bool TubeFilter::Separated(int k, const FastPolygon& part, FilterCounts* counts) {
  const FastPolygon& f = footprint_->polygon;
  bool separated = false;
  for (const auto& n : part.normals) {  // the part's edges: the piece beyond one of them
    if ((separated = SeparatedAlong(k, part, -n[0], -n[1], SupportUpper(f, -n[0], -n[1])))) break;
  }
  for (std::size_t j = 0; !separated && j < f.normals.size(); ++j) {  // the footprint's edges
    separated =
        SeparatedAlong(k, part, f.normals[j][0], f.normals[j][1], footprint_->normal_support[j]);
  }
  if (!separated) {  // the edges of the boxes' hull (box sides and bridges)
    for (const auto& n : CoreNormals(k)) {
      if ((separated = SeparatedAlong(k, part, n[0], n[1], SupportUpper(f, n[0], n[1])))) break;
    }
  }
  if (separated) ++counts->pairs_by_axes;
  return separated;
}

namespace {

// Closed containment of p in the half-plane left of a -> b (exact double vertices and point):
// the orientation determinant (b - a) x (p - a) computed in doubles is >= its error bound, that
// of Shewchuk's orient2d filter, (3 + 16 u) u (|l| + |r|) for the products l and r (u = 2^-53),
// plus an absolute 2^-960 for products that underflow. Otherwise: don't know.
bool LeftOrOn(double ax, double ay, double bx, double by, double px, double py) {
  const double l = (bx - ax) * (py - ay), r = (by - ay) * (px - ax);
  const double bound = (3 + 16 * 0x1p-53) * 0x1p-53 * (std::fabs(l) + std::fabs(r)) + 0x1p-960;
  return l - r >= bound;
}

}  // namespace

bool TubeFilter::InWorkspace(int k, const geometry::Box2& box) const {
  const FastPolygon& f = footprint_->polygon;
  // Edge a -> b of a convex counter-clockwise region holds the piece if it holds the piece's
  // bounding box, or if n . (q - a) >= 0 over the piece for every n in the interval of the inward
  // normal (-e_y, e_x): the corners' enclosures plus the footprint's vertices bound it below.
  auto edge_holds = [&](const FastPolygon& w, int i) {
    const int j = (i + 1) % w.size();
    const double ax = w.x[i], ay = w.y[i], bx = w.x[j], by = w.y[j];
    if (LeftOrOn(ax, ay, bx, by, box.xmin, box.ymin) &&
        LeftOrOn(ax, ay, bx, by, box.xmax, box.ymin) &&
        LeftOrOn(ax, ay, bx, by, box.xmax, box.ymax) &&
        LeftOrOn(ax, ay, bx, by, box.xmin, box.ymax))
      return true;
    const Interval nx = -(Interval::Exact(by) - Interval::Exact(ay)),
                   ny = Interval::Exact(bx) - Interval::Exact(ax);
    double core = std::numeric_limits<double>::infinity();
    for (int b = k; b <= k + 1; ++b) {
      const BoxCorners& c = corners_[b];
      for (int q = 0; q < 4; ++q) {
        const Interval qx = Interval{c.lo_x[q], c.hi_x[q]} - Interval::Exact(ax),
                       qy = Interval{c.lo_y[q], c.hi_y[q]} - Interval::Exact(ay);
        core = std::min(core, (nx * qx + ny * qy).lo);
      }
    }
    return RoundDown(core + MinDotLower(f, nx, ny)) >= 0;
  };
  auto region_holds = [&](const FastPolygon& w) {
    for (int i = 0; i < w.size(); ++i) {
      if (!edge_holds(w, i)) return false;
    }
    return true;
  };
  if (free_space_->workspace_convex) return region_holds(free_space_->workspace);
  for (const auto& part : free_space_->free_parts) {
    if (region_holds(part)) return true;
  }
  return false;
}

bool TubeFilter::ProvesSafe(int k, FilterCounts* counts) {
  FilterCounts mine;
  if (!usable_ || k < 0 || static_cast<std::size_t>(k) + 1 >= boxes_ || !ProvesPiece(k, &mine))
    return false;
  counts->pieces_proved += 1;
  counts->pairs_by_boxes += mine.pairs_by_boxes;
  counts->pairs_by_axes += mine.pairs_by_axes;
  return true;
}

bool TubeFilter::ProvesPiece(int k, FilterCounts* counts) {
  const FastPolygon& f = footprint_->polygon;
  // The piece's bounding box, outward: the corners' enclosures plus the footprint's box.
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (int b = k; b <= k + 1; ++b) {
    const BoxCorners& c = corners_[b];
    for (int i = 0; i < 4; ++i) {
      x0 = std::min(x0, c.lo_x[i]);
      y0 = std::min(y0, c.lo_y[i]);
      x1 = std::max(x1, c.hi_x[i]);
      y1 = std::max(y1, c.hi_y[i]);
    }
  }
  const geometry::Box2 box{RoundDown(x0 + f.xmin), RoundDown(y0 + f.ymin), RoundUp(x1 + f.xmax),
                           RoundUp(y1 + f.ymax)};
  if (!InWorkspace(k, box)) return false;
  // Broad phase: closed sets, so only strictly disjoint boxes reject.
  auto disjoint = [&](double xmin, double ymin, double xmax, double ymax) {
    return box.xmax < xmin || xmax < box.xmin || box.ymax < ymin || ymax < box.ymin;
  };
  const auto& all = free_space_->parts_box;
  const int parts = static_cast<int>(free_space_->parts.size());
  if (parts == 0 || disjoint(all.xmin, all.ymin, all.xmax, all.ymax)) {
    counts->pairs_by_boxes += parts;
    return true;
  }
  for (const auto& part : free_space_->parts) {
    if (disjoint(part.xmin, part.ymin, part.xmax, part.ymax)) {
      ++counts->pairs_by_boxes;
      continue;
    }
    if (!Separated(k, part, counts)) return false;
  }
  return true;
}

}  // namespace dtmr::reach::internal
