#include "verify/certifier.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "common/atomic_file.hpp"
#include "common/input_error.hpp"
#include "reach/deviation_bounds.hpp"
#include "sim/controller_factory.hpp"
#include "sim/random.hpp"

namespace dtmr::verify {
namespace {

namespace fs = std::filesystem;

sim::Scenario Shipped() {
  return sim::LoadScenario(std::string(DTMR_SOURCE_DIR) + "/scenarios/paper_sim.yaml");
}

// Episodes of one pair with jittered starts, as CollectDeviations runs them.
reach::DeviationRecorder Episodes(const sim::Scenario& s, const std::string& c,
                                  const std::string& f, int n, std::uint64_t seed0) {
  reach::DeviationRecorder rec(s.HorizonSteps());
  auto controller = sim::MakeController(s, c);
  for (int e = 0; e < n; ++e) {
    sim::Random jitter(seed0 + e);
    sim::EpisodeOptions o;
    o.failure = f;
    o.seed = seed0 + e;
    o.duration = 12.0;
    o.use_start_override = true;
    o.start = s.start + mpc::State(jitter.Uniform(-0.1, 0.1), jitter.Uniform(-0.1, 0.1),
                                   jitter.Uniform(-0.05, 0.05));
    controller->Reset();
    sim::FixedControllerPolicy policy(*controller, s.reference);
    RecordEpisode(sim::RunEpisode(s, policy, o), c, f, &rec);
  }
  return rec;
}

// Split-conformal coverage on fresh episodes: for a fresh episode the per-episode score is
// <= sigma with probability >= 1 - alpha. Checked averaged over steps and axes on 80 fresh
// episodes. The steps of one episode are correlated, so the spread is that of ~80 draws plus the
// calibration's own (coverage ~ Beta(32, 8) for n = 39): about 0.08 in all, hence the 0.12 slack.
TEST(Certifier, ConformalBoundsCoverFreshEpisodes) {
  const auto s = Shipped();
  reach::BoundsOptions o;
  o.estimator = reach::Estimator::kConformal;
  o.alpha = 0.2;
  const auto cal = Episodes(s, "c0", "f2", 39, 1000);
  const auto bounds = reach::DeviationBounds::Estimate(cal, o);
  const auto* b = bounds.Find("c0", "f2");
  ASSERT_NE(b, nullptr);
  ASSERT_TRUE(b->Bounded());
  const auto fresh = Episodes(s, "c0", "f2", 80, 5000);
  const auto& scores = fresh.scores().at({"c0", "f2"});
  long covered = 0, total = 0;
  for (const auto& episode : scores.episode_max) {
    for (std::size_t j = 0; j < episode.size(); ++j) {
      if (episode[j][0] < 0) continue;  // the episode never reached step j
      covered += (episode[j][0] <= b->sigma_x[j]) + (episode[j][1] <= b->sigma_y[j]);
      total += 2;
    }
  }
  const double coverage = double(covered) / total;
  std::cout << "[ coverage ] conformal level 0.8 on 80 fresh episodes: " << coverage << "\n";
  EXPECT_GE(coverage, 0.8 - 0.12);
  // The max estimator is never below the conformal one on the same scores.
  const auto max_bounds = reach::DeviationBounds::Estimate(cal, {});
  for (std::size_t j = 0; j < b->sigma_x.size(); ++j) {
    EXPECT_GE(max_bounds.pairs()[0].sigma_x[j], b->sigma_x[j]);
  }
}

TEST(Certifier, CertifiesEveryPairAndWritesTheTables) {
  const auto s = Shipped();
  CampaignOptions co;
  co.episodes = 2;
  co.duration = 15;
  const auto bounds = reach::DeviationBounds::Estimate(CollectDeviations(s, co), {});
  EXPECT_EQ(bounds.pairs().size(), s.controllers.size() * s.FailureNames(true).size());
  const fs::path dir = fs::path(DTMR_BINARY_DIR) / "tests" / "verify" / "certify_out";
  fs::remove_all(dir);
  CertifyOptions opt;
  opt.stride = 40;
  const auto report = Certify(s, bounds, opt, dir.string());
  EXPECT_TRUE(report.certificates_written);
  EXPECT_EQ(report.pairs.size(), bounds.pairs().size());
  int certificates = 0;
  for (const auto& v : report.steps) {
    if (v.verdict == "safe" || v.verdict == "unsafe") {
      EXPECT_TRUE(fs::exists(dir / v.certificate)) << v.certificate;
      ++certificates;
    }
  }
  EXPECT_GT(certificates, 0);
  for (const char* f :
       {"verdicts.csv", "summary.csv", "summary.md", "trusted_inputs.json", "bounds.json"}) {
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  }
  // Unbounded sigmas (conformal with too few episodes) make every verdict unknown, not safe.
  reach::BoundsOptions conformal;
  conformal.estimator = reach::Estimator::kConformal;
  conformal.alpha = 0.05;
  const auto loose = reach::DeviationBounds::Estimate(CollectDeviations(s, co), conformal);
  opt.write_certificates = false;
  const auto unknown = Certify(s, loose, opt, (dir / "unknown").string());
  for (const auto& v : unknown.steps) EXPECT_EQ(v.verdict, "unknown") << v.summary;
}

// A non-convex obstacle: verdicts are still exact (through its convex partition), but the checker
// takes convex polygons only, so no certificates are written and the report says why.
TEST(Certifier, NonConvexMapGetsVerdictsButNoCertificates) {
  std::string yaml = ReadFileToString(std::string(DTMR_SOURCE_DIR) + "/scenarios/paper_sim.yaml");
  const auto begin = yaml.find("obstacles:");
  const auto end = yaml.find("failure_onset:");
  yaml.replace(begin, end - begin, R"(obstacles:
  - {name: ell, polygon: [[9.0, 1.0], [12.0, 1.0], [12.0, 2.0], [10.0, 2.0], [10.0, 4.0], [9.0, 4.0]]}
)");
  const auto s = sim::ParseScenario(yaml, "ell.yaml");
  ASSERT_EQ(s.map.obstacle_parts().size(), 2u);
  CampaignOptions co;
  co.episodes = 1;
  co.duration = 10;
  const auto bounds = reach::DeviationBounds::Estimate(CollectDeviations(s, co), {});
  CertifyOptions opt;
  opt.stride = 50;
  const fs::path dir = fs::path(DTMR_BINARY_DIR) / "tests" / "verify" / "nonconvex_out";
  fs::remove_all(dir);
  const auto report = Certify(s, bounds, opt, dir.string());
  EXPECT_FALSE(report.certificates_written);
  EXPECT_NE(report.note.find("not convex"), std::string::npos) << report.note;
  EXPECT_FALSE(fs::exists(dir / "certificates"));
  int decided = 0;
  for (const auto& v : report.steps) {
    decided += v.verdict == "safe" || v.verdict == "unsafe";
    EXPECT_TRUE(v.certificate.empty());
  }
  EXPECT_GT(decided, 0);
}

TEST(Certifier, RejectsBadOptions) {
  CertifyOptions o;
  o.stride = 0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  CampaignOptions c;
  c.episodes = -1;
  EXPECT_FALSE(c.IsValid(&why));
}

}  // namespace
}  // namespace dtmr::verify
