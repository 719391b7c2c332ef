// Reachable-set construction + exact safety decision (N = 50, 10 obstacles), and checking one
// certificate with the independent checker. Run:
//   build/benchmarks/reach/reach_benchmark --benchmark_repetitions=5
//   --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/convex_hull_2.h>

#include <cmath>

#include "geometry/chord_margin.hpp"
#include "proofs/checker.hpp"
#include "reach/reachable_set.hpp"
#include "verify/certificate.hpp"

namespace {

using namespace dtmr;

// A gentle S-curve of 51 samples through a corridor with 10 obstacles on both sides: half of
// them diamonds (their bounding boxes overlap the pieces, so separating axes are needed).
struct Scene {
  std::vector<geometry::Point2> prediction;
  std::vector<double> sigma_x, sigma_y;
  geometry::Map map = geometry::Map::Create({{-5, -10}, {20, -10}, {20, 10}, {-5, 10}}, {});
  reach::Footprint square{
      0.3, geometry::ExactChordMargin(0.1, 1.5, 1.0), {reach::FootprintShape::kSquare}};
};

reach::ReachableSet Build(const Scene& s, const reach::Footprint& f,
                          reach::TubeFrame frame = reach::TubeFrame::kAxes) {
  return reach::ReachableSet::Build(s.prediction, s.sigma_x, s.sigma_y, frame, f);
}

Scene MakeScene() {
  Scene s;
  for (int k = 0; k <= 50; ++k) {
    const double t = 0.1 * k;
    s.prediction.push_back({3.0 * t, std::sin(0.6 * t)});
    s.sigma_x.push_back(0.02 + 0.004 * k);
    s.sigma_y.push_back(0.03 + 0.005 * k);
  }
  // Ten diamonds alternating above and below the path, each pushed as close as the exact test
  // allows (bisection on its offset) plus 1 mm: their boxes overlap the pieces, so most pairs
  // need the separating-axis test, as near a narrow passage.
  const geometry::Polygon2 workspace{{-5, -10}, {20, -10}, {20, 10}, {-5, 10}};
  const auto set = Build(s, s.square);
  auto diamond = [](double cx, double cy) {
    return geometry::Polygon2{{cx, cy - 0.5}, {cx + 0.5, cy}, {cx, cy + 0.5}, {cx - 0.5, cy}};
  };
  std::vector<geometry::Polygon2> obstacles;
  for (int i = 0; i < 10; ++i) {
    const double cx = 0.75 + 1.4 * i, side = i % 2 ? 1.0 : -1.0;
    const double cy = std::sin(0.6 * cx / 3.0);
    double lo = 0.0, hi = 3.0;  // unsafe at lo, safe at hi
    for (int it = 0; it < 30; ++it) {
      const double mid = 0.5 * (lo + hi);
      const reach::ExactFreeSpace one(
          geometry::Map::Create(workspace, {diamond(cx, cy + side * mid)}));
      (reach::CheckReachableSet(set, one).verdict == reach::Verdict::kSafe ? hi : lo) = mid;
    }
    obstacles.push_back(diamond(cx, cy + side * (hi + 1e-3)));
  }
  s.map = geometry::Map::Create(workspace, obstacles);
  return s;
}

void BM_BuildAndDecide(benchmark::State& state) {
  const Scene s = MakeScene();
  const reach::ExactFreeSpace free_space(s.map);
  reach::SafetyOptions options;
  options.collect_witnesses = state.range(0) != 0;
  for (auto _ : state) {
    const auto set = Build(s, s.square);
    const auto result = reach::CheckReachableSet(set, free_space, options);
    if (result.verdict != reach::Verdict::kSafe) state.SkipWithError("scene should be safe");
    benchmark::DoNotOptimize(result.exact_tests);
  }
  const auto set = Build(s, s.square);
  const auto r = reach::CheckReachableSet(set, free_space, options);
  state.counters["box_rejections"] = r.box_rejections;
  state.counters["sat_tests"] = r.exact_tests;
}
BENCHMARK(BM_BuildAndDecide)->Arg(0)->Arg(1)->ArgName("witnesses")->Unit(benchmark::kMicrosecond);

void BM_BuildOnly(benchmark::State& state) {
  const Scene s = MakeScene();
  for (auto _ : state) {
    auto set = Build(s, s.square);
    benchmark::DoNotOptimize(set);
  }
}
BENCHMARK(BM_BuildOnly)->Unit(benchmark::kMicrosecond);

// The tighter tubes on the same scene and sigmas: footprint square (0) or disc16 (1), frame axes
// (0) or plan-chord (1, the sigmas read as along / across half-widths).
void BM_BuildAndDecideTube(benchmark::State& state) {
  const Scene s = MakeScene();
  const reach::ExactFreeSpace free_space(s.map);
  const reach::Footprint f(
      0.3, s.square.chord_margin(),
      {state.range(0) ? reach::FootprintShape::kDisc : reach::FootprintShape::kSquare});
  const auto frame = state.range(1) ? reach::TubeFrame::kPlanChord : reach::TubeFrame::kAxes;
  for (auto _ : state) {
    const auto result = reach::CheckReachableSet(Build(s, f, frame), free_space);
    benchmark::DoNotOptimize(result.exact_tests);
  }
}
BENCHMARK(BM_BuildAndDecideTube)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->ArgNames({"disc", "plan_chord"})
    ->Unit(benchmark::kMicrosecond);

// Reference, same inputs: the generic CGAL hull of the 8 corners per piece (what Build did first).
// Corners of one box share coordinates, so Epeck's interval filter fails on many comparisons.
void BM_BuildWithGenericHull(benchmark::State& state) {
  const Scene s = MakeScene();
  const reach::FT grow = reach::ToFt(mpq_class(0.3) + s.square.chord_margin());
  for (auto _ : state) {
    std::vector<std::array<reach::ExactPoint, 4>> corners;
    for (std::size_t k = 0; k < s.prediction.size(); ++k) {
      const reach::FT cx(s.prediction[k].x), cy(s.prediction[k].y);
      const reach::FT hx = reach::FT(s.sigma_x[k]) + grow, hy = reach::FT(s.sigma_y[k]) + grow;
      corners.push_back({reach::ExactPoint(cx - hx, cy - hy), reach::ExactPoint(cx + hx, cy - hy),
                         reach::ExactPoint(cx + hx, cy + hy), reach::ExactPoint(cx - hx, cy + hy)});
    }
    std::size_t total = 0;
    for (std::size_t k = 0; k + 1 < corners.size(); ++k) {
      std::vector<reach::ExactPoint> pts(corners[k].begin(), corners[k].end());
      pts.insert(pts.end(), corners[k + 1].begin(), corners[k + 1].end());
      std::vector<reach::ExactPoint> hull;
      CGAL::convex_hull_2(pts.begin(), pts.end(), std::back_inserter(hull));
      total += hull.size();
    }
    benchmark::DoNotOptimize(total);
  }
}
BENCHMARK(BM_BuildWithGenericHull)->Unit(benchmark::kMicrosecond);

// Reference, same pieces and obstacles: CGAL's regularized Boolean do_intersect for every pair
// (arrangement-based; it also calls touching polygons disjoint, so it cannot decide a verdict).
void BM_RegularizedBooleanReference(benchmark::State& state) {
  const Scene s = MakeScene();
  const reach::ExactFreeSpace free_space(s.map);
  const auto set = Build(s, s.square);
  for (auto _ : state) {
    int hits = 0;
    for (const auto& piece : set.pieces()) {
      for (const auto& part : free_space.parts())
        hits += CGAL::do_intersect(piece.hull, part.polygon);
    }
    benchmark::DoNotOptimize(hits);
  }
}
BENCHMARK(BM_RegularizedBooleanReference)->Unit(benchmark::kMicrosecond);

std::string CertificateText(const Scene& s) {
  const reach::ExactFreeSpace free_space(s.map);
  reach::SafetyOptions options;
  options.collect_witnesses = true;
  const auto set = Build(s, s.square);
  const auto result = reach::CheckReachableSet(set, free_space, options);
  const reach::MotionBounds motion{mpq_class(0.1), mpq_class(1.5), mpq_class(1.0),
                                   s.square.chord_margin()};
  verify::CertificateStatement st{"bench", "", "c", "f", 0, 0.1, {}};
  st.state << s.prediction[0].x, s.prediction[0].y, 0;
  return verify::MakeCertificate(st, s.map, {}, free_space, s.prediction, s.sigma_x, s.sigma_y, set,
                                 motion, result)
      .dump();
}

void BM_CheckCertificate(benchmark::State& state) {
  const Scene s = MakeScene();
  const std::string text = CertificateText(s);
  for (auto _ : state) {
    const auto r = proofs::CheckCertificate(text, nullptr, nullptr);
    if (r.status != proofs::CheckStatus::kValid) state.SkipWithError(r.reason.c_str());
    benchmark::DoNotOptimize(r);
  }
  state.counters["bytes"] = static_cast<double>(text.size());
}
BENCHMARK(BM_CheckCertificate)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
