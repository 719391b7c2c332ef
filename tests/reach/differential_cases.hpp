#pragma once
// Random near-contact cases for the differential test of the interval filter against the exact
// path (interval_filter_test.cpp: 2 10^4 cases; interval_filter_long_test.cpp: 10^6, label slow).
//
// A group is one map and one tube (1 to 3 pieces, frame axes or plan-chord, footprint square or
// disc8/12/16, the loop's disc16 with paper_sim's chord margin among them) translated along a
// direction towards a target: an obstacle (a random convex polygon or an axis-aligned box) or a
// workspace wall. The translation of first contact is bisected down to
// adjacent doubles; the group's cases are the tube at the two doubles around contact (touching
// or overlapping by an ulp, and clear by an ulp) and at offsets of 1e-14, 3e-14, 1e-13, ...,
// 1e-6 m on either side (36 cases). Dyadic groups (axes frame, square footprint, zero margin,
// dyadic boxes) touch exactly at the bisected double. Every case checks:
//  - the verdict of internal::DecideTube (filter + exact fallback) equals that of
//    ReachableSet::Build + CheckReachableSet, and so does the summary of an unsafe verdict;
//  - every piece the filter proves safe is safe exactly (CheckPieceExactly), whatever the verdict.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "geometry/chord_margin.hpp"
#include "reach/reachable_set.hpp"

namespace dtmr::reach::testing {

using geometry::Point2;
using geometry::Polygon2;

struct Tube {
  std::vector<Point2> plan;
  std::vector<double> sa, sb;
  TubeFrame frame = TubeFrame::kAxes;
  Footprint footprint{0.3, 0};
};

struct DifferentialStats {
  long cases = 0, safe = 0, unsafe = 0;
  long pieces = 0, pieces_proved = 0;
  long clear_cases = 0, clear_cases_proved = 0;  // safe cases at offset >= 1e-6 m
  long exact_touch_groups = 0;
};

inline std::vector<Point2> Translate(const std::vector<Point2>& p, double t, double ux, double uy) {
  std::vector<Point2> out;
  for (const auto& q : p) out.push_back({q.x + t * ux, q.y + t * uy});
  return out;
}

// One case: the checks above, counted in `stats`. Returns false after the first failure.
inline bool CheckCase(const Tube& tube, const ExactFreeSpace& fs, double offset,
                      DifferentialStats* stats, std::string* why) {
  const auto set = ReachableSet::Build(tube.plan, tube.sa, tube.sb, tube.frame, tube.footprint);
  const SafetyResult exact = CheckReachableSet(set, fs);
  const internal::TubeDecision fast =
      internal::DecideTube(tube.plan, tube.sa, tube.sb, tube.frame, tube.footprint, fs);
  ++stats->cases;
  (exact.verdict == Verdict::kSafe ? stats->safe : stats->unsafe) += 1;
  if (fast.verdict != exact.verdict ||
      (exact.verdict != Verdict::kSafe && fast.Summary() != exact.summary)) {
    *why = std::string("verdicts differ: exact ") + ToString(exact.verdict) + " (" + exact.summary +
           "), fast " + ToString(fast.verdict) + " (" + fast.Summary() + ")";
    return false;
  }
  const std::size_t boxes = tube.plan.size();
  internal::TubeFilter filter(tube.plan, tube.sa, tube.sb, tube.frame, tube.footprint.exact().fast,
                              fs.fast(), boxes);
  internal::FilterCounts counts;
  int proved = 0;
  for (int k = 0; k + 1 < static_cast<int>(boxes); ++k) {
    ++stats->pieces;
    if (!filter.ProvesSafe(k, &counts)) continue;
    ++proved;
    ++stats->pieces_proved;
    // A safe set has only safe pieces; otherwise check this piece on its own.
    if (exact.verdict != Verdict::kSafe &&
        internal::CheckPieceExactly(tube.plan, tube.sa, tube.sb, tube.frame, tube.footprint, fs, k)
                .verdict != Verdict::kSafe) {
      *why = "the filter proved piece " + std::to_string(k) + " safe, the exact test does not";
      return false;
    }
  }
  if (exact.verdict == Verdict::kSafe && std::fabs(offset) >= 0.5e-6) {
    ++stats->clear_cases;
    if (proved + 1 == static_cast<int>(boxes)) ++stats->clear_cases_proved;
  }
  return true;
}

class CaseGenerator {
 public:
  explicit CaseGenerator(std::uint64_t seed) : rng_(seed) {}

  // Runs one group; returns false (with `why`) on the first failing case.
  bool RunGroup(DifferentialStats* stats, std::string* why) {
    const bool dyadic = Uniform() < 0.2;
    Tube tube = dyadic ? DyadicTube() : RandomTube();
    // Direction of approach and the target.
    const double angle = dyadic ? kHalfPi * Int(0, 3) : Uniform(0, 2 * kPi);
    const double ux = dyadic ? std::round(std::cos(angle)) : std::cos(angle),
                 uy = dyadic ? std::round(std::sin(angle)) : std::sin(angle);
    const Point2 c = tube.plan[0];
    const bool wall = Uniform() < 0.15;
    std::vector<Polygon2> obstacles;
    Polygon2 workspace{{-60, -60}, {60, -60}, {60, 60}, {-60, 60}};
    // Target straight ahead at 2 m: the tube translated by t = -2 is clear of it, by t = 2.5 it
    // overlaps it.
    const Point2 target{c.x + 2 * ux, c.y + 2 * uy};
    if (wall) {  // a workspace edge across the direction of approach (a rotated square)
      workspace = RotatedSquare(target, ux, uy, dyadic);
    } else {
      obstacles.push_back(dyadic ? DyadicBox(target) : RandomConvex(target));
    }
    for (int i = Int(0, 2); i > 0; --i) obstacles.push_back(RandomConvex(Beside(c, ux, uy)));
    const geometry::Map map = MakeMap(workspace, obstacles);
    const ExactFreeSpace fs(map);
    // The bisection asks the fast path (quick far from contact); its two final doubles are
    // cases, checked against the exact path like every other.
    auto safe_at = [&](double t) {
      return internal::DecideTube(Translate(tube.plan, t, ux, uy), tube.sa, tube.sb, tube.frame,
                                  tube.footprint, fs)
                 .verdict == Verdict::kSafe;
    };
    double lo = -2, hi = 2.5;  // safe at lo, unsafe at hi (else: a case at each end only)
    if (safe_at(lo) && !safe_at(hi)) {
      while (true) {
        const double mid = 0.5 * (lo + hi);
        if (mid <= lo || mid >= hi) break;
        (safe_at(mid) ? lo : hi) = mid;
      }
    }
    if (dyadic) ++stats->exact_touch_groups;
    std::vector<std::pair<double, double>> offsets{{lo, 0}, {hi, 0}};
    for (int e = -14; e <= -6; ++e) {
      for (double m : {1.0, 3.0}) {
        const double g = m * std::pow(10.0, e);
        if (g > 1.01e-6) continue;
        offsets.push_back({lo - g, -g});
        offsets.push_back({hi + g, g});
      }
    }
    for (const auto& [t, off] : offsets) {
      const Tube moved{Translate(tube.plan, t, ux, uy), tube.sa, tube.sb, tube.frame,
                       tube.footprint};
      if (!CheckCase(moved, fs, off, stats, why)) {
        *why += " (offset " + std::to_string(off) + ", frame " + ToString(tube.frame) +
                ", footprint " + tube.footprint.Name() + ")";
        return false;
      }
    }
    return true;
  }

 private:
  static constexpr double kPi = 3.14159265358979323846, kHalfPi = kPi / 2;

  double Uniform(double a = 0, double b = 1) {
    return std::uniform_real_distribution<double>(a, b)(rng_);
  }
  int Int(int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng_); }
  double Dyadic(double a, double b) {  // a multiple of 2^-6 in [a, b]
    return std::ldexp(std::round(std::ldexp(Uniform(a, b), 6)), -6);
  }

  // The loop's tubes and others: a plan of 1 to 3 steps of up to 0.25 m (sometimes standing
  // still), sigmas up to 0.3 m (sometimes zero), a footprint of radius 0.05-0.5 m with a chord
  // margin (paper_sim's nominal disc16 among them).
  Tube RandomTube() {
    Tube t;
    const int n = Int(1, 3);
    double x = Uniform(-40, 40), y = Uniform(-40, 40), th = Uniform(0, 2 * kPi);
    for (int k = 0; k <= n; ++k) {
      t.plan.push_back({x, y});
      const double step = Uniform() < 0.1 ? 0 : Uniform(0, 0.25);
      th += Uniform(-0.3, 0.3);
      x += step * std::cos(th);
      y += step * std::sin(th);
      t.sa.push_back(Uniform() < 0.1 ? 0 : Uniform(0, 0.3));
      t.sb.push_back(Uniform() < 0.1 ? 0 : Uniform(0, 0.3));
    }
    t.frame = Uniform() < 0.5 ? TubeFrame::kAxes : TubeFrame::kPlanChord;
    const int shape = Int(0, 4);
    if (shape == 0) {  // the loop's own footprint on paper_sim: r 0.3, disc16, nominal margin
      t.footprint = Footprint(0.3, ComputeMotionBounds(0.1, 1.5, 1.0, 1, 1, 0, 0).chord_margin);
    } else {
      const mpq_class margin =
          Uniform() < 0.3 ? mpq_class(0) : geometry::ExactChordMargin(0.1, Uniform(0.2, 2), 1.0);
      const double r = Uniform(0.05, 0.5);
      t.footprint = shape == 1 ? Footprint(r, margin, {FootprintShape::kSquare})
                               : Footprint(r, margin, {FootprintShape::kDisc, 4 * shape});
    }
    return t;
  }

  // Axes frame, square footprint of dyadic radius without margin, dyadic plan and sigmas: every
  // vertex of the exact set is a double and contact with a dyadic box along an axis happens at a
  // dyadic translation, which the bisection reaches exactly (exact touching).
  Tube DyadicTube() {
    Tube t;
    const int n = Int(1, 3);
    double x = Dyadic(-30, 30), y = Dyadic(-30, 30);
    for (int k = 0; k <= n; ++k) {
      t.plan.push_back({x, y});
      x += Dyadic(-0.25, 0.25);
      y += Dyadic(-0.25, 0.25);
      t.sa.push_back(Dyadic(0, 0.3));
      t.sb.push_back(Dyadic(0, 0.3));
    }
    t.frame = TubeFrame::kAxes;
    t.footprint = Footprint(Dyadic(0.05, 0.5), 0, {FootprintShape::kSquare});
    return t;
  }

  Polygon2 DyadicBox(const Point2& c) {
    const double x = std::ldexp(std::round(std::ldexp(c.x, 6)), -6),
                 y = std::ldexp(std::round(std::ldexp(c.y, 6)), -6);
    const double w = Dyadic(0.1, 1), h = Dyadic(0.1, 1);
    return {{x - w, y - h}, {x + w, y - h}, {x + w, y + h}, {x - w, y + h}};
  }

  // A random convex polygon (3 to 6 vertices on an ellipse) around c, or an axis-aligned box.
  Polygon2 RandomConvex(const Point2& c) {
    if (Uniform() < 0.3) {
      const double w = Uniform(0.1, 1), h = Uniform(0.1, 1);
      return {{c.x - w, c.y - h}, {c.x + w, c.y - h}, {c.x + w, c.y + h}, {c.x - w, c.y + h}};
    }
    const int n = Int(3, 6);
    const double a = Uniform(0.1, 1), b = Uniform(0.1, 1), rot = Uniform(0, 2 * kPi);
    std::vector<double> angles;
    for (int i = 0; i < n; ++i) angles.push_back(Uniform(0, 2 * kPi));
    std::sort(angles.begin(), angles.end());
    Polygon2 p;
    for (double t : angles) {
      const double ex = a * std::cos(t), ey = b * std::sin(t);
      p.push_back({c.x + ex * std::cos(rot) - ey * std::sin(rot),
                   c.y + ex * std::sin(rot) + ey * std::cos(rot)});
    }
    return p;
  }

  // Somewhere off to the side of the tube's path (a second obstacle, maybe also near).
  Point2 Beside(const Point2& c, double ux, double uy) {
    const double along = Uniform(-3, 3), side = (Uniform() < 0.5 ? -1 : 1) * Uniform(1.5, 4);
    return {c.x + along * ux - side * uy, c.y + along * uy + side * ux};
  }

  // A square workspace of half-width 40 whose edge passes through `edge`, facing the approach.
  Polygon2 RotatedSquare(const Point2& edge, double ux, double uy, bool dyadic) {
    const double h = 40;
    const Point2 center{edge.x - h * ux, edge.y - h * uy};
    Polygon2 out;
    for (int i = 0; i < 4; ++i) {  // corners at +-h along u and its normal, counter-clockwise
      const double s = (i == 0 || i == 3) ? 1 : -1, t = (i < 2) ? -1 : 1;
      const double px = center.x + h * (s * ux - t * uy), py = center.y + h * (s * uy + t * ux);
      out.push_back(dyadic ? Point2{std::ldexp(std::round(std::ldexp(px, 6)), -6),
                                    std::ldexp(std::round(std::ldexp(py, 6)), -6)}
                           : Point2{px, py});
    }
    if ((out[1].x - out[0].x) * (out[2].y - out[0].y) -
            (out[1].y - out[0].y) * (out[2].x - out[0].x) <
        0)
      std::reverse(out.begin(), out.end());
    return out;
  }

  // The map, dropping side obstacles that the map rejects (overlapping the workspace border).
  static geometry::Map MakeMap(const Polygon2& workspace, std::vector<Polygon2> obstacles) {
    while (true) {
      try {
        return geometry::Map::Create(workspace, obstacles);
      } catch (const std::exception&) {
        if (obstacles.empty()) throw;
        obstacles.pop_back();
      }
    }
  }

  std::mt19937_64 rng_;
};

// Runs `groups` groups from `seed` and checks the filter's effect: with near contact only at the
// target, most clear cases (>= 1e-6 m) are proved by the filter alone.
inline void RunDifferential(std::uint64_t seed, long min_cases) {
  CaseGenerator gen(seed);
  DifferentialStats stats;
  std::string why;
  while (stats.cases < min_cases) {
    ASSERT_TRUE(gen.RunGroup(&stats, &why)) << why << " after " << stats.cases << " cases";
  }
  std::printf(
      "%ld cases (%ld safe, %ld unsafe; %ld exact-touching groups); the filter proved %ld of %ld "
      "pieces; %ld of %ld safe cases at >= 1e-6 m wholly\n",
      stats.cases, stats.safe, stats.unsafe, stats.exact_touch_groups, stats.pieces_proved,
      stats.pieces, stats.clear_cases_proved, stats.clear_cases);
  EXPECT_GT(stats.unsafe, stats.cases / 10);
  EXPECT_GT(stats.safe, stats.cases / 10);
  EXPECT_GE(stats.clear_cases_proved, stats.clear_cases * 9 / 10);
}

}  // namespace dtmr::reach::testing
