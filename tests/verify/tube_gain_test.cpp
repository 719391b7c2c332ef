// The gain of the tighter exact tubes on the shipped scenario: bounds in both tube frames from the
// very same training episodes (tests/verify/episodes.hpp), and the share of safe verdicts along
// the same reference runs for the four kinds (axes or plan-chord tube, square or disc16
// footprint). Recorded in docs/certificates.md. Labelled long (about a minute).
#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>

#include "tests/verify/episodes.hpp"
#include "verify/certifier.hpp"

namespace dtmr::verify {
namespace {

namespace fs = std::filesystem;

TEST(TubeGain, PaperSimSafeVerdictsPerTubeKind) {
  const auto s = sim::LoadScenario(std::string(DTMR_SOURCE_DIR) + "/scenarios/paper_sim.yaml");
  const auto recorders =
      testing::RecordEpisodes(s, {reach::TubeFrame::kAxes, reach::TubeFrame::kPlanChord}, 4, 0.0);
  std::map<std::string, int> safe;
  int steps = 0;
  for (int frame = 0; frame < 2; ++frame) {
    reach::BoundsOptions bo;
    bo.frame = frame ? reach::TubeFrame::kPlanChord : reach::TubeFrame::kAxes;
    const auto bounds = reach::DeviationBounds::Estimate(recorders[frame], bo);
    for (auto shape : {reach::FootprintShape::kSquare, reach::FootprintShape::kDisc}) {
      CertifyOptions o;
      o.stride = 5;
      o.write_certificates = false;
      o.footprint.shape = shape;
      const std::string kind =
          std::string(frame ? "plan-chord" : "axes") + " + " + reach::ToString(shape);
      const auto report =
          Certify(s, bounds, o, (fs::path(DTMR_BINARY_DIR) / "tests/verify/gain_out").string());
      steps = static_cast<int>(report.steps.size());
      for (const auto& v : report.steps) safe[kind] += v.verdict == "safe";
      // Per controller, for the table in docs/certificates.md.
      std::map<std::string, int> per;
      for (const auto& v : report.steps) per[v.controller] += v.verdict == "safe";
      std::cout << "[ gain     ] " << kind << ": " << safe[kind] << " of " << steps
                << " steps safe;";
      for (const auto& [c, n] : per) std::cout << " " << c << " " << n;
      std::cout << "\n";
    }
  }
  // The disc lies inside the square: with the same (axes) bounds it certifies at least as much.
  EXPECT_GE(safe["axes + disc"], safe["axes + square"]);
  EXPECT_GT(safe["plan-chord + disc"], safe["axes + square"]);
}

}  // namespace
}  // namespace dtmr::verify
