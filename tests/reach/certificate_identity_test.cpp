// Certificates are unaffected by the interval filter: the certificate writer keeps the exact path
// (ReachableSet::Build + CheckReachableSet with witnesses), and its output for a fixed set of
// inputs is byte-identical to that of main at 01a868b, before the filter. The digests below were
// computed by this very test built against 01a868b (commit d37d2be: 01a868b plus this file and
// the loop-set data; the SHA-256 of the certificates' JSON text, concatenated), and the test fails
// if one byte of one certificate changes.
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/atomic_file.hpp"
#include "geometry/chord_margin.hpp"
#include "proofs/sha256.hpp"
#include "reach/rational.hpp"
#include "reach/reachable_set.hpp"
#include "verify/certificate.hpp"

namespace dtmr::reach {
namespace {

using geometry::Point2;
using geometry::Polygon2;

geometry::Polygon2 PolygonOf(const nlohmann::json& j) {
  geometry::Polygon2 p;
  for (const auto& q : j) p.push_back({q[0].get<double>(), q[1].get<double>()});
  return p;
}

std::string Certificate(const geometry::Map& map, const ExactFreeSpace& fs,
                        const std::vector<Point2>& plan, const std::vector<double>& sa,
                        const std::vector<double>& sb, TubeFrame frame, const Footprint& f,
                        int pieces) {
  const auto set = ReachableSet::Build(plan, sa, sb, frame, f, pieces);
  SafetyOptions o;
  o.collect_witnesses = true;
  const auto result = CheckReachableSet(set, fs, o);
  const MotionBounds motion{mpq_class(0.1), mpq_class(1.5), mpq_class(1.0), f.chord_margin()};
  verify::CertificateStatement st{"identity", "", "c", "f", 3, 0.1, {}};
  st.state << plan[0].x, plan[0].y, 0.25;
  return verify::MakeCertificate(st, map, {}, fs, plan, sa, sb, set, motion, result).dump();
}

// The loop's own sets (benchmarks/reach/loop_sets.json): every 4th plan under every failure with
// bounds, in both frames (a certificate covers the whole plan).
TEST(CertificateIdentity, LoopSetsAreCertifiedAsBeforeTheFilter) {
  const std::string file = std::string(DTMR_SOURCE_DIR) + "/benchmarks/reach/loop_sets.json";
  const auto j = nlohmann::json::parse(ReadFileToString(file));
  std::vector<Polygon2> obstacles;
  for (const auto& o : j["obstacles"]) obstacles.push_back(PolygonOf(o));
  const auto map = geometry::Map::Create(PolygonOf(j["workspace"]), obstacles);
  const ExactFreeSpace fs(map);
  std::string all;
  int count = 0;
  for (const char* frame : {"axes", "plan-chord"}) {
    const auto bounds = DeviationBounds::FromJson(j["bounds"][frame].dump(), file);
    for (std::size_t p = 0; p < j["plans"].size(); p += 4) {
      const auto& plan_json = j["plans"][p];
      std::vector<Point2> plan;
      for (const auto& q : plan_json["prediction"]) plan.push_back({q[0], q[1]});
      for (const auto& [label, fj] : j["footprints"].items()) {
        const auto* b = bounds.Find(plan_json["controller"].get<std::string>(), label);
        if (!b || !b->Bounded() || b->sigma_x.size() != plan.size()) continue;
        mpq_class margin;
        ASSERT_TRUE(ParseRational(fj["chord_margin"].get<std::string>(), &margin));
        const Footprint f(fj["radius"].get<double>(), margin);
        all += Certificate(map, fs, plan, b->sigma_x, b->sigma_y, bounds.frame(), f, -1);
        ++count;
      }
    }
  }
  EXPECT_EQ(count, 80);
  const std::string digest = proofs::Sha256Hex(all);
  std::printf("%d certificates, %zu bytes, sha256 %s\n", count, all.size(), digest.c_str());
  EXPECT_EQ(digest, "c44d9880edaa1b5e5fb228c1f19c3c79560fa95f065b7e03f413acbba139b060");
}

// Unsafe verdicts (collision witnesses), a non-convex workspace (wall separations), the square
// footprint, both frames.
TEST(CertificateIdentity, UnsafeAndNonConvexCasesAreCertifiedAsBeforeTheFilter) {
  const auto map = geometry::Map::Create(
      {{0, 0}, {6, 0}, {6, 2}, {2, 2}, {2, 6}, {0, 6}},
      {{{3, 0.3}, {3.4, 0.3}, {3.4, 0.7}, {3, 0.7}}, {{0.3, 3}, {0.7, 3}, {0.5, 3.4}}});
  const ExactFreeSpace fs(map);
  const std::vector<std::vector<Point2>> plans{
      {{0.5, 0.5}, {1.5, 0.6}, {2.5, 0.7}, {3.5, 0.8}},    // through the box: unsafe
      {{0.8, 0.8}, {1.0, 1.6}, {1.1, 2.5}, {1.0, 3.5}},    // past the triangle
      {{1.0, 1.0}, {1.5, 1.5}, {2.2, 2.2}, {2.6, 2.6}},    // out of the L: unsafe
      {{4.0, 1.2}, {4.5, 1.3}, {5.0, 1.4}, {5.2, 1.45}}};  // in the foot of the L
  const std::vector<double> sa{0.02, 0.04, 0.06, 0.08}, sb{0.03, 0.05, 0.07, 0.09};
  std::string all;
  for (const auto& plan : plans) {
    for (const auto frame : {TubeFrame::kAxes, TubeFrame::kPlanChord}) {
      for (const auto shape : {FootprintShape::kSquare, FootprintShape::kDisc}) {
        const Footprint f(0.2, geometry::ExactChordMargin(0.1, 1.5, 1.0), {shape});
        all += Certificate(map, fs, plan, sa, sb, frame, f, -1);
      }
    }
  }
  const std::string digest = proofs::Sha256Hex(all);
  std::printf("%zu bytes, sha256 %s\n", all.size(), digest.c_str());
  EXPECT_EQ(digest, "6728786a322189fd0ffa8fb723b850319f2f5223695a80a33c9eb444856c8029");
}

}  // namespace
}  // namespace dtmr::reach
