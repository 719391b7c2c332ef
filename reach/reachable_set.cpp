#include "reach/reachable_set.hpp"

#include <CGAL/Partition_traits_2.h>
#include <CGAL/convex_hull_2.h>
#include <CGAL/intersections.h>
#include <CGAL/partition_2.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <list>
#include <sstream>
#include <type_traits>

#include "common/throw.hpp"
#include "geometry/chord_margin.hpp"

namespace dtmr::reach {

using geometry::ExactSegment;

// Epeck's exact number type is mpq_class when CGAL is configured with gmpxx (as here), else
// boost's gmp_rational: both wrap an mpq_t.
using ExactNumber = std::decay_t<decltype(CGAL::exact(FT(0)))>;

template <typename E>
E FromMpq(const mpq_class& q) {
  if constexpr (std::is_same_v<E, mpq_class>) {
    return q;
  } else {
    return E(q.get_mpq_t());
  }
}

template <typename E>
mpq_class AsMpq(const E& e) {
  if constexpr (std::is_same_v<E, mpq_class>) {
    return e;
  } else {
    return mpq_class(e.backend().data());
  }
}

FT ToFt(const mpq_class& q) {
  return FT(FromMpq<ExactNumber>(q));
}

mpq_class ToMpq(const FT& x) {
  return AsMpq(CGAL::exact(x));
}

MotionBounds ComputeMotionBounds(double dt, double v_max, double omega_max, double traction,
                                 double steering, double speed_loss, double yaw_drift) {
  for (double v : {dt, v_max, omega_max, traction, steering, speed_loss, yaw_drift})
    DTMR_THROW_UNLESS(std::isfinite(v), "motion bounds need finite parameters, got " << v);
  MotionBounds b;
  b.dt = mpq_class(dt);
  const mpq_class vmax(v_max), wmax(omega_max);
  b.speed = abs(mpq_class(traction)) * vmax;
  const mpq_class factor = std::max(mpq_class(1), mpq_class(abs(1 - mpq_class(speed_loss) * vmax)));
  b.turn_rate = abs(mpq_class(steering)) * wmax * factor + abs(mpq_class(yaw_drift));
  b.chord_margin = geometry::ExactChordMargin(b.dt, b.speed, b.turn_rate);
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

const char* ToString(FootprintShape shape) {
  return shape == FootprintShape::kDisc ? "disc" : "square";
}

bool ParseFootprintShape(const std::string& name, FootprintShape* shape) {
  if (name != "disc" && name != "square") return false;
  *shape = name == "disc" ? FootprintShape::kDisc : FootprintShape::kSquare;
  return true;
}

bool FootprintOptions::IsValid(std::string* why) const {
  if (shape == FootprintShape::kDisc && (sides < 8 || sides > 16 || sides % 4 != 0)) {
    if (why) *why = "a disc footprint has 8, 12 or 16 sides, got " + std::to_string(sides);
    return false;
  }
  return true;
}

namespace {

// The regular polygon with vertices at angles (2 i + 1) pi / n + kTilt and radius R: its edges
// are tangent near the directions 2 pi i / n, the axes among them, so that it lies within the
// square up to a factor 1 + kTilt tan(pi / n) (< 1 + 4e-4). The small tilt keeps every edge off
// the axes: no edge is parallel to an axis-aligned box side, and Epeck's interval filter decides
// the Minkowski sum's predicates without falling back to exact arithmetic (20x faster).
constexpr double kTilt = 1.0 / 512;
std::vector<std::array<double, 2>> RegularPolygon(int n, double R) {
  std::vector<std::array<double, 2>> out;
  for (int i = 0; i < n; ++i) {
    const double a = (2 * i + 1) * M_PI / n + kTilt;
    out.push_back({R * std::cos(a), R * std::sin(a)});
  }
  return out;
}

// True iff every edge line of the counter-clockwise polygon is at distance >= g from the origin.
bool Circumscribes(const std::vector<std::array<double, 2>>& p, const mpq_class& g) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& a = p[i];
    const auto& b = p[(i + 1) % p.size()];
    const mpq_class ax(a[0]), ay(a[1]), bx(b[0]), by(b[1]);
    const mpq_class cross = ax * by - ay * bx, dx = bx - ax, dy = by - ay;
    if (cross < 0 || cross * cross < g * g * (dx * dx + dy * dy)) return false;
  }
  return true;
}

}  // namespace

Footprint::Footprint(double radius, const mpq_class& chord_margin,
                     const FootprintOptions& options) {
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), "invalid footprint: " << why);
  DTMR_THROW_UNLESS(std::isfinite(radius) && radius >= 0 && chord_margin >= 0,
                    "footprint radius and chord margin must be finite and >= 0, got "
                        << radius << ", " << chord_margin);
  auto f = std::make_shared<internal::ExactFootprint>();
  f->radius = radius;
  f->chord_margin = chord_margin;
  f->options = options;
  const mpq_class g = mpq_class(radius) + chord_margin;
  f->grow = ToFt(g);
  if (options.shape == FootprintShape::kSquare) {
    const FT& h = f->grow;
    if (CGAL::is_zero(h)) {
      f->polygon.push_back(ExactPoint(0, 0));
    } else {  // corners in the box corner order: (-,-), (+,-), (+,+), (-,+)
      for (const auto& s : {std::array<int, 2>{-1, -1}, {1, -1}, {1, 1}, {-1, 1}})
        f->polygon.push_back(ExactPoint(s[0] * h, s[1] * h));
    }
  } else {
    DTMR_THROW_UNLESS(g > 0, "a disc footprint needs radius + chord margin > 0");
    // R cos(pi / n) = g: each edge touches the circle of radius g. Rounded vertices may cut it by
    // a few ulps; grow R until the exact test passes.
    double R = geometry::RoundUpToDouble(g) / std::cos(M_PI / options.sides) * (1 + 1e-15);
    auto p = RegularPolygon(options.sides, R);
    for (int attempt = 0; !Circumscribes(p, g); ++attempt) {
      DTMR_THROW_UNLESS(attempt < 100, "internal: no circumscribed footprint polygon");
      R *= 1 + std::ldexp(1.0, -40);
      p = RegularPolygon(options.sides, R);
    }
    for (const auto& v : p) f->polygon.push_back(ExactPoint(v[0], v[1]));
  }
  // The filter's polygon: the disc's own double vertices; the square with its half-width r + m
  // rounded up to a double (a superset).
  geometry::Polygon2 fast;
  if (options.shape == FootprintShape::kSquare) {
    const double h = geometry::RoundUpToDouble(g);
    if (h == 0) {
      fast.push_back({0, 0});
    } else {
      fast = {{-h, -h}, {h, -h}, {h, h}, {-h, h}};
    }
  } else {
    for (const auto& v : f->polygon.vertices())
      fast.push_back({CGAL::to_double(v.x()), CGAL::to_double(v.y())});
  }
  f->fast = internal::MakeFastFootprint(fast);
  for (std::size_t i = 0; i < f->polygon.size(); ++i) {
    f->offsets.push_back(f->polygon[i] - CGAL::ORIGIN);
    f->edges.push_back(f->polygon[(i + 1) % f->polygon.size()] - f->polygon[i]);
  }
  f->bounds = {f->polygon[0].x(), f->polygon[0].y(), f->polygon[0].x(), f->polygon[0].y()};
  for (const auto& v : f->polygon.vertices()) {
    f->bounds = {std::min(f->bounds[0], v.x()), std::min(f->bounds[1], v.y()),
                 std::max(f->bounds[2], v.x()), std::max(f->bounds[3], v.y())};
  }
  impl_ = std::move(f);
}

double Footprint::radius() const {
  return impl_->radius;
}
const mpq_class& Footprint::chord_margin() const {
  return impl_->chord_margin;
}
FootprintShape Footprint::shape() const {
  return impl_->options.shape;
}
std::string Footprint::Name() const {
  return shape() == FootprintShape::kSquare ? "square"
                                            : "disc" + std::to_string(impl_->options.sides);
}
std::vector<std::array<mpq_class, 2>> Footprint::Vertices() const {
  std::vector<std::array<mpq_class, 2>> out;
  for (const auto& v : impl_->polygon.vertices()) out.push_back({ToMpq(v.x()), ToMpq(v.y())});
  return out;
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

template <typename T>
void SetBounds(T* t, const ExactPolygon& p) {
  t->xmin = t->xmax = p.vertex(0).x();
  t->ymin = t->ymax = p.vertex(0).y();
  for (const auto& v : p.vertices()) {
    t->xmin = std::min(t->xmin, v.x());
    t->xmax = std::max(t->xmax, v.x());
    t->ymin = std::min(t->ymin, v.y());
    t->ymax = std::max(t->ymax, v.y());
  }
  t->bbox = IntervalBox(t->xmin, t->ymin, t->xmax, t->ymax);
}

// True iff every vertex of `poly` is strictly right of (or, `weak`, on or right of) p -> q.
bool AllRight(const ExactPoint& p, const ExactPoint& q, const ExactPolygon& poly, bool weak) {
  for (const auto& v : poly.vertices()) {
    const auto o = CGAL::orientation(p, q, v);
    if (o == CGAL::LEFT_TURN || (!weak && o == CGAL::COLLINEAR)) return false;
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

// Separating-axis test between two convex counter-clockwise polygons: separated if some edge line
// of one has the other strictly (or, `weak`, possibly touching) on its outer side.
std::optional<SeparationWitness> Separate(const ExactPolygon& piece, const ExactPolygon& part,
                                          bool want_line, bool weak = false) {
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
    if (AllRight(piece[i], piece[(i + 1) % n], part, weak))
      return line(piece[i], piece[(i + 1) % n], true);
  }
  for (std::size_t i = 0, n = part.size(); i < n; ++i) {
    if (AllRight(part[i], part[(i + 1) % n], piece, weak))
      return line(part[i], part[(i + 1) % n], false);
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

// A point of the convex polygon outside the closed simple polygon `outer`, if there is one.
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

// The polygon without vertices collinear with their neighbours (the same point set).
ExactPolygon WithoutCollinear(const ExactPolygon& p) {
  ExactPolygon out;
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (CGAL::orientation(p[(i + n - 1) % n], p[i], p[(i + 1) % n]) != CGAL::COLLINEAR)
      out.push_back(p[i]);
  }
  return out;
}

// Convex parts of a simple counter-clockwise polygon (itself if convex), collinear vertices
// dropped so that every part is strictly convex.
std::vector<ExactPolygon> ConvexParts(const ExactPolygon& polygon) {
  if (polygon.is_convex()) return {WithoutCollinear(polygon)};
  using Traits = CGAL::Partition_traits_2<geometry::Kernel>;
  Traits::Polygon_2 input(polygon.vertices_begin(), polygon.vertices_end());
  std::list<Traits::Polygon_2> parts;
  if (polygon.size() <= 40) {
    CGAL::optimal_convex_partition_2(input.vertices_begin(), input.vertices_end(),
                                     std::back_inserter(parts));
  } else {
    CGAL::approx_convex_partition_2(input.vertices_begin(), input.vertices_end(),
                                    std::back_inserter(parts));
  }
  std::vector<ExactPolygon> out;
  for (const auto& part : parts)
    out.push_back(WithoutCollinear(ExactPolygon(part.vertices_begin(), part.vertices_end())));
  return out;
}

// The pockets of hull(w) minus w: the chains of w between consecutive vertices on the hull's
// boundary, closed by the hull edge, as counter-clockwise polygons.
std::vector<ExactPolygon> Pockets(const ExactPolygon& w, const ExactPolygon& hull) {
  const std::size_t n = w.size();
  std::vector<std::size_t> on;
  for (std::size_t i = 0; i < n; ++i) {
    if (hull.bounded_side(w[i]) == CGAL::ON_BOUNDARY) on.push_back(i);
  }
  std::vector<ExactPolygon> out;
  for (std::size_t k = 0; k < on.size(); ++k) {
    const std::size_t i = on[k], j = on[(k + 1) % on.size()];
    if ((i + 1) % n == j) continue;  // a hull edge of w itself
    ExactPolygon pocket;
    for (std::size_t v = j;; v = (v + n - 1) % n) {  // reversed: the pocket's own ccw order
      pocket.push_back(w[v]);
      if (v == i) break;
    }
    out.push_back(std::move(pocket));
  }
  return out;
}

internal::FastFreeSpace MakeFastFreeSpace(const ExactFreeSpace& fs);  // below

}  // namespace

ExactFreeSpace::ExactFreeSpace(const geometry::Map& map)
    : workspace_(geometry::ToExact(map.workspace())) {
  workspace_convex_ = workspace_.is_convex();
  std::vector<int> count(map.obstacles().size(), 0);
  for (const auto& part : map.obstacle_parts()) {
    Part p;
    p.obstacle = part.obstacle;
    p.index = count[part.obstacle]++;
    p.polygon = geometry::ToExact(part.polygon);
    if (p.polygon.orientation() != CGAL::COUNTERCLOCKWISE) p.polygon.reverse_orientation();
    p.polygon = WithoutCollinear(p.polygon);
    SetBounds(&p, p.polygon);
    parts_.push_back(std::move(p));
  }
  std::vector<ExactPoint> hull;
  CGAL::convex_hull_2(workspace_.vertices_begin(), workspace_.vertices_end(),
                      std::back_inserter(hull));
  hull_ = ExactPolygon(hull.begin(), hull.end());
  free_parts_ = ConvexParts(workspace_);
  if (!workspace_convex_) {
    for (const auto& pocket : Pockets(workspace_, hull_)) {
      for (auto& polygon : ConvexParts(pocket)) {
        Part p;
        p.index = static_cast<int>(walls_.size());
        p.polygon = std::move(polygon);
        SetBounds(&p, p.polygon);
        walls_.push_back(std::move(p));
      }
    }
  }
  fast_ = MakeFastFreeSpace(*this);
}

namespace {

// The polygon's vertices as doubles, if every coordinate is one exactly (nullopt otherwise).
std::optional<geometry::Polygon2> ExactDoubles(const ExactPolygon& p) {
  geometry::Polygon2 out;
  for (const auto& v : p.vertices()) {
    const auto x = CGAL::to_interval(v.x()), y = CGAL::to_interval(v.y());
    if (x.first != x.second || y.first != y.second) return std::nullopt;
    out.push_back({x.first, y.first});
  }
  return out;
}

// The filter's copy of the free space: the same exact polygons, in doubles.
internal::FastFreeSpace MakeFastFreeSpace(const ExactFreeSpace& fs) {
  internal::FastFreeSpace out;
  out.workspace_convex = fs.workspace_convex();
  bool exact = fs.workspace().size() >= 3 && fs.workspace().orientation() == CGAL::COUNTERCLOCKWISE;
  auto add = [&](const ExactPolygon& p, std::vector<internal::FastPolygon>* to) {
    const auto d = ExactDoubles(p);
    exact = exact && d.has_value();
    if (d) to->emplace_back(*d);
  };
  std::vector<internal::FastPolygon> workspace;
  add(fs.workspace(), &workspace);
  if (!workspace.empty()) out.workspace = workspace[0];
  if (!out.workspace_convex) {
    for (const auto& p : fs.free_parts()) add(p, &out.free_parts);
  }
  for (const auto& part : fs.parts()) add(part.polygon, &out.parts);
  for (std::size_t i = 0; i < out.parts.size(); ++i) {
    const auto& p = out.parts[i];
    const geometry::Box2 b{p.xmin, p.ymin, p.xmax, p.ymax};
    auto& all = out.parts_box;
    all = i == 0 ? b
                 : geometry::Box2{std::min(all.xmin, b.xmin), std::min(all.ymin, b.ymin),
                                  std::max(all.xmax, b.xmax), std::max(all.ymax, b.ymax)};
  }
  // Magnitudes the filter's error bounds cover (else the exact path decides everything).
  auto in_range = [](const internal::FastPolygon& p) {
    return p.max_abs_x <= 0x1p40 && p.max_abs_y <= 0x1p40;
  };
  out.usable = exact && in_range(out.workspace) &&
               std::all_of(out.parts.begin(), out.parts.end(), in_range) &&
               std::all_of(out.free_parts.begin(), out.free_parts.end(), in_range);
  return out;
}

}  // namespace

FreeSpace::FreeSpace(const geometry::Map& map)
    : impl_(std::make_shared<const ExactFreeSpace>(map)) {}

namespace {

// A double s >= 0 with s^2 |d|^2 >= sigma^2 (an exact test in GMP rationals; d = (dx, dy) is the
// exact difference of two pairs of doubles): the box scale along a chord d that holds a deviation
// of sigma. Within 1e-12 of the least such value.
double ChordScale(double sigma, const geometry::Point2& from, const geometry::Point2& to) {
  if (sigma == 0) return 0;
  const mpq_class dx = mpq_class(to.x) - mpq_class(from.x),
                  dy = mpq_class(to.y) - mpq_class(from.y);
  const mpq_class dd = dx == 0 && dy == 0 ? mpq_class(1) : mpq_class(dx * dx + dy * dy);
  const mpq_class target = mpq_class(sigma) * mpq_class(sigma);
  double s = sigma / std::sqrt(dd.get_d()) * (1 + 1e-12);
  while (mpq_class(s) * mpq_class(s) * dd < target) s *= 1 + 1e-12;
  return s;
}

// The hull of two axis-aligned boxes, built directly: in each quadrant of outward directions the
// support point is that quadrant's corner of one of the two boxes and switches at most once, so
// the hull is at most two corners per quadrant. `corners` are the boxes' corners, possibly grown
// by the square footprint (which then is folded into the boxes). Decided on the exact values of the
// doubles; equal inputs are recognised without arithmetic, and the bounding box is read off the
// extreme boxes (comparisons of corners that share a coordinate would defeat the interval filter: 2
// ms -> 0.09 ms per set).
void AxesHull(const std::vector<geometry::Point2>& p, const std::vector<double>& sa,
              const std::vector<double>& sb, std::size_t k,
              const std::vector<std::array<ExactPoint, 4>>& corners, bool may_degenerate,
              std::vector<ExactPoint>* hull, std::vector<VertexSource>* sources,
              std::array<FT, 4>* bounds) {
  auto corner = [&](int box, int c) -> const ExactPoint& { return corners[k + box][c]; };
  auto further = [&](int axis, int sign) {  // 0: box k, 1: box k+1, -1: tie
    const double ca = axis == 0 ? p[k].x : p[k].y, cb = axis == 0 ? p[k + 1].x : p[k + 1].y;
    const double s0 = axis == 0 ? sa[k] : sb[k], s1 = axis == 0 ? sa[k + 1] : sb[k + 1];
    if (ca == cb && s0 == s1) return -1;
    const auto c = sign > 0 ? CGAL::compare(FT(ca) + FT(s0), FT(cb) + FT(s1))
                            : CGAL::compare(FT(cb) - FT(s1), FT(ca) - FT(s0));
    return c == CGAL::EQUAL ? -1 : (c == CGAL::LARGER ? 0 : 1);
  };
  // Quadrants SE, NE, NW, SW start at the directions -y, +x, +y, -x; their corners are 1, 2, 3, 0.
  const std::array<int, 4> extreme{further(1, -1), further(0, +1), further(1, +1), further(0, -1)};
  for (int q = 0; q < 4; ++q) {
    int first = extreme[q], last = extreme[(q + 1) % 4];
    if (first < 0) first = last < 0 ? 0 : last;
    if (last < 0) last = first;
    auto add = [&](int box) {
      const ExactPoint v = corner(box, (q + 1) % 4);
      if (may_degenerate && !hull->empty() && hull->back() == v) return;
      hull->push_back(v);
      sources->push_back({box, (q + 1) % 4, (q + 1) % 4});
    };
    add(first);
    if (last != first) add(last);
  }
  while (may_degenerate && hull->size() > 1 && hull->front() == hull->back()) {
    hull->pop_back();
    sources->pop_back();
  }
  auto pick = [&](int e) { return e < 0 ? 0 : e; };
  *bounds = {corner(pick(extreme[3]), 0).x(), corner(pick(extreme[0]), 0).y(),
             corner(pick(extreme[1]), 2).x(), corner(pick(extreme[2]), 2).y()};
}

// Andrew's monotone chain on the corners of two boxes (exact, collinear points dropped).
void CornerHull(const std::vector<ExactPoint>& corners, std::vector<ExactPoint>* hull,
                std::vector<VertexSource>* sources) {
  std::vector<int> order(corners.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return CGAL::compare_xy(corners[a], corners[b]) == CGAL::SMALLER;
  });
  std::vector<int> chain;
  for (int pass = 0; pass < 2; ++pass) {
    const std::size_t start = chain.size();
    for (int i : order) {
      while (chain.size() >= start + 2 &&
             CGAL::orientation(corners[chain[chain.size() - 2]], corners[chain.back()],
                               corners[i]) != CGAL::LEFT_TURN)
        chain.pop_back();
      chain.push_back(i);
    }
    chain.pop_back();  // the last point starts the other chain
    std::reverse(order.begin(), order.end());
  }
  for (int i : chain) {
    if (!hull->empty() && hull->back() == corners[i]) continue;
    hull->push_back(corners[i]);
    sources->push_back({i / 4, i % 4, 0});
  }
  if (hull->size() > 1 && hull->front() == hull->back()) {
    hull->pop_back();
    sources->pop_back();
  }
}

// The Minkowski sum of the convex polygon `p` (with sources) and the footprint f: the edges of
// both merged by direction. It starts at p[0] + f[j0], f[j0] the footprint's support for the
// directions just after the outward normal of p's last edge e: the vertex whose incoming edge is
// not after e and whose outgoing edge is strictly after it (in angle, within half a turn). Only
// orientation predicates on precomputed edge vectors: no constructions but the sums themselves.
void MinkowskiSum(const std::vector<ExactPoint>& p, const std::vector<VertexSource>& ps,
                  const internal::ExactFootprint& f, ReachablePiece* piece) {
  using Vector = geometry::Kernel::Vector_2;
  const std::size_t m = p.size(), n = f.offsets.size();
  std::vector<Vector> pe;
  for (std::size_t i = 0; m > 1 && i < m; ++i) pe.push_back(p[(i + 1) % m] - p[i]);
  std::size_t j0 = 0;
  if (m > 1 && n > 1) {
    const Vector& e = pe[m - 1];
    for (std::size_t j = 0; j < n; ++j) {
      if (CGAL::orientation(f.edges[(j + n - 1) % n], e) != CGAL::RIGHT_TURN &&
          CGAL::orientation(e, f.edges[j]) == CGAL::LEFT_TURN) {
        j0 = j;
        break;
      }
    }
  }
  std::vector<ExactPoint> out;
  const std::size_t em = m > 1 ? m : 0, en = n > 1 ? n : 0;  // edges to merge
  std::size_t i = 0, j = 0;
  do {
    const std::size_t a = i % m, b = (j0 + j) % n;
    out.push_back(p[a] + f.offsets[b]);
    piece->sources.push_back({ps[a].box, ps[a].corner, static_cast<int>(b)});
    if (i == em) {
      ++j;
    } else if (j == en) {
      ++i;
    } else {
      const auto turn = CGAL::orientation(pe[a], f.edges[b]);
      if (turn == CGAL::LEFT_TURN) {
        ++i;
      } else if (turn == CGAL::RIGHT_TURN) {
        ++j;
      } else {
        ++i;
        ++j;
      }
    }
  } while (i < em || j < en);
  piece->hull = ExactPolygon(out.begin(), out.end());
}

}  // namespace

ExactPoint ReachableSet::Corner(int box, int corner) const {
  const ReachableBox& b = boxes_.at(box);
  const FT sa = corner == 1 || corner == 2 ? b.a : -b.a, sb = corner >= 2 ? b.b : -b.b;
  return ExactPoint(b.center.x() + sa * b.dx - sb * b.dy, b.center.y() + sa * b.dy + sb * b.dx);
}

ReachableSet ReachableSet::Build(const std::vector<geometry::Point2>& prediction,
                                 const std::vector<double>& sigma_a,
                                 const std::vector<double>& sigma_b, TubeFrame frame,
                                 const Footprint& footprint, int pieces) {
  const std::size_t all = prediction.size();
  const std::size_t n1 = internal::ValidateTube(prediction, sigma_a, sigma_b, pieces);
  ReachableSet set(footprint);
  set.frame_ = frame;
  for (std::size_t k = 0; k < n1; ++k) {
    const auto& p = prediction[k];
    ReachableBox b{geometry::ToExact(p), FT(1), FT(0), FT(sigma_a[k]), FT(sigma_b[k])};
    if (frame == TubeFrame::kPlanChord) {
      const std::size_t i = k + 1 < all ? k : k - 1;
      const auto& a = prediction[i];
      const auto& c = prediction[i + 1];
      if (!(a == c)) {
        b.dx = FT(c.x) - FT(a.x);
        b.dy = FT(c.y) - FT(a.y);
      }
      set.scale_a_.push_back(ChordScale(sigma_a[k], a, c));
      set.scale_b_.push_back(ChordScale(sigma_b[k], a, c));
      b.a = FT(set.scale_a_.back());
      b.b = FT(set.scale_b_.back());
    }
    set.boxes_.push_back(b);
  }
  const internal::ExactFootprint& f = footprint.exact();
  const bool square = frame == TubeFrame::kAxes && footprint.shape() == FootprintShape::kSquare;
  // Corners once per box (each is shared by two pieces): grown by the square footprint when it is
  // folded into axis-aligned boxes.
  std::vector<std::array<ExactPoint, 4>> corners(n1);
  std::vector<std::array<FT, 4>> extent(n1);  // plan-chord: each box's bounding box
  for (std::size_t k = 0; k < n1; ++k) {
    if (frame == TubeFrame::kAxes) {
      const FT grow = square ? f.grow : FT(0);
      const FT hx = set.boxes_[k].a + grow, hy = set.boxes_[k].b + grow;
      const FT x0 = set.boxes_[k].center.x() - hx, x1 = set.boxes_[k].center.x() + hx;
      const FT y0 = set.boxes_[k].center.y() - hy, y1 = set.boxes_[k].center.y() + hy;
      corners[k] = {ExactPoint(x0, y0), ExactPoint(x1, y0), ExactPoint(x1, y1), ExactPoint(x0, y1)};
    } else {
      for (int c = 0; c < 4; ++c) corners[k][c] = set.Corner(static_cast<int>(k), c);
      // The box's bounding box: half-extents a |dx| + b |dy| and a |dy| + b |dx|, with the signs
      // of the chord read off the doubles it is the difference of (no comparison of FTs).
      const auto& b = set.boxes_[k];
      const std::size_t i = k + 1 < all ? k : k - 1;
      const bool nx = prediction[i + 1].x < prediction[i].x,
                 ny = prediction[i + 1].y < prediction[i].y;
      const FT ax = nx ? -b.dx : b.dx, ay = ny ? -b.dy : b.dy;
      const FT ex = b.a * ax + b.b * ay, ey = b.a * ay + b.b * ax;
      extent[k] = {b.center.x() - ex, b.center.y() - ey, b.center.x() + ex, b.center.y() + ey};
    }
  }
  set.pieces_.reserve(n1 - 1);
  for (std::size_t k = 0; k + 1 < n1; ++k) {
    ReachablePiece piece;
    piece.step = static_cast<int>(k);
    std::vector<ExactPoint> hull;
    std::vector<VertexSource> sources;
    std::array<FT, 4> bounds;  // of the boxes' hull: xmin, ymin, xmax, ymax
    // Consecutive hull corners coincide only if a box has a zero half-width.
    const bool zero =
        sigma_a[k] == 0 || sigma_b[k] == 0 || sigma_a[k + 1] == 0 || sigma_b[k + 1] == 0;
    if (square) {  // the square footprint folded into the boxes; sources name its corners
      AxesHull(prediction, sigma_a, sigma_b, k, corners, zero && CGAL::is_zero(f.grow), &hull,
               &sources, &bounds);
      piece.hull = ExactPolygon(hull.begin(), hull.end());
      piece.sources = std::move(sources);
      if (CGAL::is_zero(f.grow)) {
        for (auto& s : piece.sources) s.footprint = 0;
      }
    } else if (frame == TubeFrame::kAxes) {
      AxesHull(prediction, sigma_a, sigma_b, k, corners, zero, &hull, &sources, &bounds);
    } else {
      std::vector<ExactPoint> eight(corners[k].begin(), corners[k].end());
      eight.insert(eight.end(), corners[k + 1].begin(), corners[k + 1].end());
      CornerHull(eight, &hull, &sources);
      const auto& b0 = extent[k];
      const auto& b1 = extent[k + 1];
      bounds = {std::min(b0[0], b1[0]), std::min(b0[1], b1[1]), std::max(b0[2], b1[2]),
                std::max(b0[3], b1[3])};
    }
    if (!square) {  // the sum with the footprint is built when first needed (Hull)
      piece.core = std::move(hull);
      piece.core_sources = std::move(sources);
      bounds = {bounds[0] + f.bounds[0], bounds[1] + f.bounds[1], bounds[2] + f.bounds[2],
                bounds[3] + f.bounds[3]};
    }
    piece.xmin = bounds[0];
    piece.ymin = bounds[1];
    piece.xmax = bounds[2];
    piece.ymax = bounds[3];
    piece.bbox = IntervalBox(piece.xmin, piece.ymin, piece.xmax, piece.ymax);
    set.pieces_.push_back(std::move(piece));
  }
  return set;
}

const ExactPolygon& ReachableSet::Hull(int k) const {
  ReachablePiece& piece = pieces_.at(k);
  if (!piece.core.empty()) {
    MinkowskiSum(piece.core, piece.core_sources, footprint_.exact(), &piece);
    piece.core.clear();
    piece.core_sources.clear();
  }
  return piece.hull;
}

const std::vector<ReachablePiece>& ReachableSet::pieces() const {
  for (std::size_t k = 0; k < pieces_.size(); ++k) Hull(static_cast<int>(k));
  return pieces_;
}

std::optional<PieceCoordinates> ReachableSet::Coordinates(int piece, const ExactPoint& q) const {
  DTMR_THROW_UNLESS(piece >= 0 && piece < static_cast<int>(pieces_.size()),
                    "piece index " << piece << " out of range");
  const ExactPolygon& w = Hull(piece);
  const ReachablePiece& p = pieces_[piece];
  const std::size_t n = w.size();
  // Barycentric weights of q in a triangle of the fan from vertex 0 (or on a degenerate piece).
  std::vector<std::pair<std::size_t, FT>> weights;
  if (n == 1 && w[0] == q) weights = {{0, FT(1)}};
  if (n == 2 && CGAL::collinear_are_ordered_along_line(w[0], q, w[1])) {
    const auto e = w[1] - w[0];
    const FT t = ((q - w[0]) * e) / (e * e);
    weights = {{0, FT(1) - t}, {1, t}};
  }
  for (std::size_t t = 1; t + 1 < n && weights.empty(); ++t) {
    const FT area = CGAL::area(w[0], w[t], w[t + 1]);
    if (CGAL::is_zero(area)) continue;
    const FT b0 = CGAL::area(q, w[t], w[t + 1]) / area, b1 = CGAL::area(w[0], q, w[t + 1]) / area;
    const FT b2 = FT(1) - b0 - b1;
    if (b0 >= 0 && b1 >= 0 && b2 >= 0) weights = {{0, b0}, {t, b1}, {t + 1, b2}};
  }
  if (weights.empty()) return std::nullopt;
  const ExactPolygon& f = footprint_.exact().polygon;
  PieceCoordinates c;
  FT ox = 0, oy = 0, sum[2][2] = {{0, 0}, {0, 0}};
  c.lambda = 0;
  for (const auto& [i, beta] : weights) {
    const VertexSource& s = p.sources[i];
    ox += beta * f[s.footprint].x();
    oy += beta * f[s.footprint].y();
    const ExactPoint corner = Corner(piece + s.box, s.corner);
    sum[s.box][0] += beta * corner.x();
    sum[s.box][1] += beta * corner.y();
    if (s.box == 1) c.lambda += beta;
  }
  c.offset = ExactPoint(ox, oy);
  const FT l0 = FT(1) - c.lambda;
  c.from = CGAL::is_zero(l0) ? boxes_[piece].center : ExactPoint(sum[0][0] / l0, sum[0][1] / l0);
  c.to = CGAL::is_zero(c.lambda) ? boxes_[piece + 1].center
                                 : ExactPoint(sum[1][0] / c.lambda, sum[1][1] / c.lambda);
  return c;
}

SafetyResult CheckReachableSet(const ReachableSet& set, const ExactFreeSpace& free_space,
                               const SafetyOptions& options) {
  SafetyResult result;
  const auto& pieces = set.bounds();
  const auto& parts = free_space.parts();
  bool collided = false;
  auto record_collision = [&](int piece, int obstacle, int part, const ExactPoint& q) {
    if (!collided) {
      const auto where = set.Coordinates(piece, q);
      DTMR_THROW_UNLESS(where.has_value(), "internal: a collision point is not in its piece");
      result.collision = CollisionWitness{piece, obstacle, part, q, *where};
    }
    collided = true;
  };
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    const ReachablePiece& piece = pieces[k];
    const int pk = static_cast<int>(k);
    // A piece whose bounding box is in a convex workspace is in it; else its vertices decide.
    const bool boxed = free_space.workspace_convex() &&
                       InsideConvex(free_space.workspace(), ExactPoint(piece.xmin, piece.ymin)) &&
                       InsideConvex(free_space.workspace(), ExactPoint(piece.xmax, piece.ymin)) &&
                       InsideConvex(free_space.workspace(), ExactPoint(piece.xmax, piece.ymax)) &&
                       InsideConvex(free_space.workspace(), ExactPoint(piece.xmin, piece.ymax));
    if (auto q = boxed ? std::nullopt
                       : PointOutside(set.Hull(pk), free_space.workspace(),
                                      free_space.workspace_convex())) {
      record_collision(pk, -1, -1, *q);
      if (options.stop_at_first_collision) break;
    }
    for (const auto& wall : free_space.walls()) {  // witnesses of containment in a non-convex one
      if (!options.collect_witnesses || collided || !ExactBoxesMeet(piece, wall)) continue;
      if (auto w = Separate(set.Hull(pk), wall.polygon, true, /*weak=*/true)) {
        w->piece = pk;
        w->obstacle = -1;
        w->part = wall.index;
        result.separations.push_back(*w);
      }
    }
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (!ExactBoxesMeet(piece, parts[i])) {
        ++result.box_rejections;
        continue;
      }
      ++result.exact_tests;
      auto w = Separate(set.Hull(pk), parts[i].polygon, options.collect_witnesses);
      if (w) {
        if (options.collect_witnesses) {
          w->piece = pk;
          w->obstacle = parts[i].obstacle;
          w->part = parts[i].index;
          result.separations.push_back(*w);
        }
        continue;
      }
      record_collision(pk, parts[i].obstacle, static_cast<int>(i),
                       CommonPoint(set.Hull(pk), parts[i].polygon));
      if (options.stop_at_first_collision) break;
    }
    if (collided && options.stop_at_first_collision) break;
  }
  std::ostringstream os;
  if (collided) {
    result.verdict = Verdict::kUnsafe;
    result.summary = internal::UnsafeSummary(*result.collision);
    return result;
  }
  result.verdict = Verdict::kSafe;
  os << "safe: " << pieces.size() << " pieces inside the workspace and clear of " << parts.size()
     << " obstacle parts (" << result.box_rejections << " pairs by boxes, " << result.exact_tests
     << " by separating axes)";
  result.summary = os.str();
  return result;
}

namespace internal {

std::string UnsafeSummary(const CollisionWitness& c) {
  std::ostringstream os;
  os << "unsafe: piece " << c.piece << " (steps " << c.piece << "-" << c.piece + 1 << ") "
     << (c.obstacle < 0 ? std::string("leaves the workspace")
                        : "meets obstacle " + std::to_string(c.obstacle) + " (part " +
                              std::to_string(c.part) + ")")
     << " at (" << CGAL::to_double(c.point.x()) << ", " << CGAL::to_double(c.point.y())
     << ") [printed rounded; decided exactly]";
  return os.str();
}

SafetyResult CheckPieceExactly(const std::vector<geometry::Point2>& prediction,
                               const std::vector<double>& sigma_a,
                               const std::vector<double>& sigma_b, TubeFrame frame,
                               const Footprint& footprint, const ExactFreeSpace& free_space,
                               int piece) {
  const std::size_t all = prediction.size();
  DTMR_THROW_UNLESS(piece >= 0 && static_cast<std::size_t>(piece) + 1 < all,
                    "piece " << piece << " out of range for " << all << " states");
  // Boxes k and k + 1 take their chords from states k..k+2 (the last box from k..k+1), so the
  // slice of up to three states builds the same two boxes, and so the same piece, as the whole.
  const std::size_t first = piece, last = std::min(all, first + 3);
  auto slice = [&](const auto& v) {
    using V = std::decay_t<decltype(v)>;
    return V(v.begin() + first, v.begin() + last);
  };
  const auto set =
      ReachableSet::Build(slice(prediction), slice(sigma_a), slice(sigma_b), frame, footprint, 1);
  SafetyResult r = CheckReachableSet(set, free_space);
  if (r.collision) {
    r.collision->piece += piece;
    r.summary = UnsafeSummary(*r.collision);
  }
  return r;
}

std::string TubeDecision::Summary() const {
  if (verdict != Verdict::kSafe) return unsafe_summary;
  std::ostringstream os;
  os << "safe: " << pieces << " pieces inside the workspace and clear of " << parts
     << " obstacle parts (" << filter.pieces_proved
     << " pieces by the interval filter: " << filter.pairs_by_boxes << " pairs by boxes, "
     << filter.pairs_by_axes << " by separating lines; " << exact_pieces
     << " exactly: " << exact_box_rejections << " pairs by boxes, " << exact_tests
     << " by separating axes)";
  return os.str();
}

TubeDecision DecideTube(const std::vector<geometry::Point2>& prediction,
                        const std::vector<double>& sigma_a, const std::vector<double>& sigma_b,
                        TubeFrame frame, const Footprint& footprint,
                        const ExactFreeSpace& free_space, int pieces, bool use_filter) {
  TubeFilter filter;
  return DecideTube(prediction, sigma_a, sigma_b, frame, footprint, free_space, pieces, use_filter,
                    &filter);
}

TubeDecision DecideTube(const std::vector<geometry::Point2>& prediction,
                        const std::vector<double>& sigma_a, const std::vector<double>& sigma_b,
                        TubeFrame frame, const Footprint& footprint,
                        const ExactFreeSpace& free_space, int pieces, bool use_filter,
                        TubeFilter* filter_scratch) {
  const std::size_t n1 = ValidateTube(prediction, sigma_a, sigma_b, pieces);
  TubeDecision d;
  d.pieces = static_cast<int>(n1) - 1;
  d.parts = static_cast<int>(free_space.parts().size());
  auto take = [&](const SafetyResult& r) {
    d.exact_box_rejections += r.box_rejections;
    d.exact_tests += r.exact_tests;
    if (r.verdict != Verdict::kSafe) {
      d.verdict = r.verdict;
      d.unsafe_summary = r.summary;
    }
  };
  TubeFilter& filter = *filter_scratch;
  filter.Reset(prediction, sigma_a, sigma_b, frame, footprint.exact().fast, free_space.fast(),
               use_filter ? n1 : 0);
  if (!filter.usable()) {
    take(CheckReachableSet(
        ReachableSet::Build(prediction, sigma_a, sigma_b, frame, footprint, pieces), free_space));
    d.exact_pieces = d.pieces;
    return d;
  }
  for (int k = 0; k < d.pieces && d.verdict == Verdict::kSafe; ++k) {
    if (filter.ProvesSafe(k, &d.filter)) continue;
    ++d.exact_pieces;
    take(CheckPieceExactly(prediction, sigma_a, sigma_b, frame, footprint, free_space, k));
  }
  return d;
}

}  // namespace internal

PlanVerdict DecidePlan(const std::vector<geometry::Point2>& prediction,
                       const std::vector<double>& sigma_a, const std::vector<double>& sigma_b,
                       TubeFrame frame, const Footprint& footprint, const FreeSpace& free_space) {
  const auto d =
      internal::DecideTube(prediction, sigma_a, sigma_b, frame, footprint, free_space.exact());
  return {d.verdict, d.Summary()};
}

}  // namespace dtmr::reach
