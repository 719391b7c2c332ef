#include "reach/interval_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "common/atomic_file.hpp"
#include "reach/rational.hpp"
#include "reach/reachable_set.hpp"
#include "tests/reach/differential_cases.hpp"

namespace dtmr::reach {
namespace {

using geometry::Point2;
using internal::Interval;

// Doubles of every scale, subnormals, zero and signs included.
double RandomDouble(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> mantissa(1, 2);
  std::uniform_int_distribution<int> exponent(-1074, 200), kind(0, 9);
  const double sign = rng() % 2 ? -1 : 1;
  switch (kind(rng)) {
    case 0:
      return 0;
    case 1:
      return sign * std::numeric_limits<double>::denorm_min() * (1 + rng() % 1000);
    default:
      return sign * std::ldexp(mantissa(rng), exponent(rng) / 4);
  }
}

bool Encloses(const Interval& i, const mpq_class& exact) {
  return mpq_class(i.lo) <= exact && exact <= mpq_class(i.hi);
}

TEST(IntervalFilter, OutwardRoundingEnclosesEveryExactResult) {
  std::mt19937_64 rng(1);
  for (int n = 0; n < 200000; ++n) {
    const double a = RandomDouble(rng), b = RandomDouble(rng), c = RandomDouble(rng);
    const mpq_class qa(a), qb(b), qc(c);
    const Interval ia = Interval::Exact(a), ib = Interval::Exact(b);
    ASSERT_TRUE(Encloses(ia + ib, qa + qb)) << a << " + " << b;
    ASSERT_TRUE(Encloses(ia - ib, qa - qb)) << a << " - " << b;
    ASSERT_TRUE(Encloses(ia * ib, qa * qb)) << a << " * " << b;
    // Compound: (a - b) * c + a, each step on enclosures.
    ASSERT_TRUE(Encloses((ia - ib) * Interval::Exact(c) + ia, (qa - qb) * qc + qa));
    ASSERT_LE(mpq_class(internal::RoundDown(a * b)), qa * qb);
    ASSERT_GE(mpq_class(internal::RoundUp(a * b)), qa * qb);
  }
}

// The scale bound covers the exact path's plan-chord scales, on chords from 1e-80 m to 1e3 m.
TEST(IntervalFilter, ChordScaleUpperBoundsTheExactScale) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-1, 1), s(0, 0.5);
  const Footprint f(0.3, 0);
  for (int n = 0; n < 3000; ++n) {
    const double scale = std::pow(10.0, -80 + (n % 84));
    const Point2 a{u(rng) * 10, u(rng) * 10};
    const Point2 b{a.x + u(rng) * scale, a.y + u(rng) * scale};
    if (a == b) continue;
    const double sigma = n % 7 == 0 ? 0 : s(rng);
    const auto set =
        ReachableSet::Build({a, b}, {sigma, sigma}, {sigma, sigma}, TubeFrame::kPlanChord, f);
    const mpq_class dx = mpq_class(b.x) - mpq_class(a.x), dy = mpq_class(b.y) - mpq_class(a.y);
    const mpq_class dd = dx * dx + dy * dy;
    const Interval idx = Interval::Exact(b.x) - Interval::Exact(a.x),
                   idy = Interval::Exact(b.y) - Interval::Exact(a.y);
    const double dd_lower = (idx * idx + idy * idy).lo;
    ASSERT_LE(mpq_class(dd_lower), dd);
    if (dd_lower <= 0) continue;
    ASSERT_GE(internal::ChordScaleUpper(sigma, dd_lower), set.scale_a()[0]) << scale;
  }
}

// Cases the generator does not make: a non-convex (L-shaped) workspace, many obstacles, the
// zero-size square footprint, and the filter off: DecideTube gives the exact path's verdict.
TEST(IntervalFilter, DecideTubeMatchesTheExactPathOnANonConvexWorkspace) {
  const auto map = geometry::Map::Create(
      {{0, 0}, {6, 0}, {6, 2}, {2, 2}, {2, 6}, {0, 6}},
      {{{3, 0.3}, {3.4, 0.3}, {3.4, 0.7}, {3, 0.7}}, {{0.3, 3}, {0.7, 3}, {0.5, 3.4}}});
  const ExactFreeSpace fs(map);
  EXPECT_TRUE(fs.fast().usable);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 6), s(0, 0.2);
  int safe = 0, proved = 0;
  for (int n = 0; n < 3000; ++n) {
    const Point2 a{u(rng), u(rng)}, b{a.x + s(rng) - 0.1, a.y + s(rng) - 0.1};
    const std::vector<double> sa{s(rng), s(rng)}, sb{s(rng), s(rng)};
    const auto frame = n % 2 ? TubeFrame::kAxes : TubeFrame::kPlanChord;
    const Footprint f = n % 3 == 0 ? Footprint(0, 0, {FootprintShape::kSquare})
                                   : Footprint(s(rng) + 0.01, 0, {FootprintShape::kDisc, 16});
    const auto exact = CheckReachableSet(ReachableSet::Build({a, b}, sa, sb, frame, f), fs);
    const auto fast = internal::DecideTube({a, b}, sa, sb, frame, f, fs);
    ASSERT_EQ(fast.verdict, exact.verdict) << exact.summary << " / " << fast.Summary();
    if (exact.verdict != Verdict::kSafe) {
      EXPECT_EQ(fast.Summary(), exact.summary);
    }
    const auto off = internal::DecideTube({a, b}, sa, sb, frame, f, fs, -1, false);
    ASSERT_EQ(off.verdict, exact.verdict);
    EXPECT_EQ(off.filter.pieces_proved, 0);
    safe += exact.verdict == Verdict::kSafe;
    proved += fast.filter.pieces_proved;
  }
  EXPECT_GT(safe, 300);
  EXPECT_GT(proved, safe / 2);  // the filter decides pieces inside one convex part of the L
}

TEST(IntervalFilter, RejectsWhatBuildRejects) {
  const ExactFreeSpace fs(geometry::Map::Create({{-5, -5}, {5, -5}, {5, 5}, {-5, 5}}, {}));
  const Footprint f(0.3, 0);
  const std::vector<Point2> two{{0, 0}, {1, 0}};
  EXPECT_THROW(internal::DecideTube({{0, 0}}, {0}, {0}, TubeFrame::kAxes, f, fs),
               std::invalid_argument);
  EXPECT_THROW(internal::DecideTube(two, {0.1}, {0.1, 0.1}, TubeFrame::kAxes, f, fs),
               std::invalid_argument);
  EXPECT_THROW(internal::DecideTube(two, {-0.1, 0.1}, {0.1, 0.1}, TubeFrame::kAxes, f, fs),
               std::invalid_argument);
  EXPECT_THROW(internal::DecideTube({{0, NAN}, {1, 0}}, {0, 0}, {0, 0}, TubeFrame::kAxes, f, fs),
               std::invalid_argument);
  // Beyond the filter's range the exact path decides alone (here: safe, far inside).
  const ExactFreeSpace huge(
      geometry::Map::Create({{-1e13, -1e13}, {1e13, -1e13}, {1e13, 1e13}, {-1e13, 1e13}}, {}));
  EXPECT_FALSE(huge.fast().usable);
  const auto d = internal::DecideTube(two, {0.1, 0.1}, {0.1, 0.1}, TubeFrame::kAxes, f, huge);
  EXPECT_EQ(d.verdict, Verdict::kSafe);
  EXPECT_EQ(d.exact_pieces, 1);
}

// The loop's own sets (benchmarks/reach/loop_sets.json, paper_sim): the same verdicts as the
// exact path, over the loop's safety horizon and over the whole plan, and nearly all pieces
// decided by the filter alone.
TEST(IntervalFilter, DecidesTheLoopsOwnSetsAsTheExactPath) {
  const std::string file = std::string(DTMR_SOURCE_DIR) + "/benchmarks/reach/loop_sets.json";
  const auto j = nlohmann::json::parse(ReadFileToString(file));
  auto polygon = [](const nlohmann::json& a) {
    geometry::Polygon2 p;
    for (const auto& q : a) p.push_back({q[0].get<double>(), q[1].get<double>()});
    return p;
  };
  std::vector<geometry::Polygon2> obstacles;
  for (const auto& o : j["obstacles"]) obstacles.push_back(polygon(o));
  const ExactFreeSpace fs(geometry::Map::Create(polygon(j["workspace"]), obstacles));
  long sets = 0, unsafe = 0, pieces = 0, exact_pieces = 0;
  for (const char* frame : {"axes", "plan-chord"}) {
    const auto bounds = DeviationBounds::FromJson(j["bounds"][frame].dump(), file);
    for (const auto& pj : j["plans"]) {
      std::vector<Point2> plan;
      for (const auto& q : pj["prediction"]) plan.push_back({q[0], q[1]});
      for (const auto& [label, fj] : j["footprints"].items()) {
        const auto* b = bounds.Find(pj["controller"].get<std::string>(), label);
        if (!b || !b->Bounded() || b->sigma_x.size() != plan.size()) continue;
        mpq_class margin;
        ASSERT_TRUE(ParseRational(fj["chord_margin"].get<std::string>(), &margin));
        const Footprint f(fj["radius"].get<double>(), margin);
        for (int steps : {j["check_steps"].get<int>(), -1}) {
          const auto exact = CheckReachableSet(
              ReachableSet::Build(plan, b->sigma_x, b->sigma_y, bounds.frame(), f, steps), fs);
          const auto fast =
              internal::DecideTube(plan, b->sigma_x, b->sigma_y, bounds.frame(), f, fs, steps);
          ASSERT_EQ(fast.verdict, exact.verdict) << exact.summary << " / " << fast.Summary();
          if (exact.verdict != Verdict::kSafe) {
            ASSERT_EQ(fast.Summary(), exact.summary);
            ++unsafe;
          }
          ++sets;
          pieces += fast.pieces;
          exact_pieces += fast.exact_pieces;
        }
      }
    }
  }
  std::printf("%ld loop sets (%ld unsafe), %ld pieces, %ld decided exactly\n", sets, unsafe, pieces,
              exact_pieces);
  EXPECT_GT(sets, 300);
  EXPECT_LE(exact_pieces, pieces / 100);
}

// The adversarial sample of the normal suite: 2 10^4 near-contact cases (differential_cases.hpp).
TEST(IntervalFilter, AgreesWithTheExactPathNearContact) {
  testing::RunDifferential(20261215, 20000);
}

}  // namespace
}  // namespace dtmr::reach
