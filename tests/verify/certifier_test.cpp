#include "verify/certifier.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/input_error.hpp"
#include "proofs/checker.hpp"
#include "proofs/sha256.hpp"
#include "reach/deviation_bounds.hpp"
#include "reach/rational.hpp"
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
    RecordEpisode(s, sim::RunEpisode(s, policy, o), c, f, &rec);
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
  auto s = Shipped();
  s.duration = 12.0;  // reference runs of 120 steps keep the test quick
  CampaignOptions co;
  co.episodes = 2;
  co.duration = 15;
  const auto bounds = reach::DeviationBounds::Estimate(CollectDeviations(s, co), {});
  // Every library controller, the holds and the fail-safe stop included, under every training
  // failure.
  EXPECT_EQ(bounds.pairs().size(),
            sim::LibraryControllerNames(s).size() * s.FailureNames(true).size());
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
  for (const char* f : {"verdicts.csv", "summary.csv", "summary.md", "run.json", "bounds.json"}) {
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  }
  // The certifier does not write the trusted inputs next to its certificates (dtmr trusted does).
  EXPECT_FALSE(fs::exists(dir / "trusted_inputs.json"));
  // Unbounded sigmas (conformal with too few episodes) make every verdict unknown, not safe.
  reach::BoundsOptions conformal;
  conformal.estimator = reach::Estimator::kConformal;
  conformal.alpha = 0.05;
  const auto loose = reach::DeviationBounds::Estimate(CollectDeviations(s, co), conformal);
  opt.write_certificates = false;
  const auto unknown = Certify(s, loose, opt, (dir / "unknown").string());
  for (const auto& v : unknown.steps) EXPECT_EQ(v.verdict, "unknown") << v.summary;
}

// The checker's trusted inputs and bounds for `s` and `bounds`, as dtmr trusted writes them.
void ParseTrusted(const sim::Scenario& s, const reach::DeviationBounds& bounds,
                  proofs::TrustedInputs* trusted, proofs::TrustedBounds* tb) {
  std::string error;
  ASSERT_TRUE(proofs::ParseTrustedInputs(TrustedInputsJson(s, bounds.ToJson()), trusted, &error))
      << error;
  ASSERT_TRUE(proofs::ParseTrustedBounds(bounds.ToJson(), tb, &error)) << error;
}

// A small non-convex map: an L-shaped obstacle and a notched workspace, two controllers.
sim::Scenario NonConvexMap() {
  std::string yaml = ReadFileToString(std::string(DTMR_SOURCE_DIR) + "/scenarios/paper_sim.yaml");
  auto replace = [&](const std::string& from, const std::string& to, const std::string& with) {
    const auto begin = yaml.find(from), end = yaml.find(to);
    yaml.replace(begin, end - begin, with);
  };
  replace(
      "workspace:", "failure_onset:",
      R"(workspace: [[-2, -5], [27, -5], [27, 5], [14, 5], [14, 4], [12.5, 4], [12.5, 5], [-2, 5]]
obstacles:
  - {name: ell, polygon: [[9.0, 1.0], [12.0, 1.0], [12.0, 2.0], [10.0, 2.0], [10.0, 4.0], [9.0, 4.0]]}
)");
  replace("controllers:", "nominal_controller:", R"(controllers:
  c0: {type: mpc, model: nominal, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.05}}
  pp: {type: pure_pursuit, model: nominal}
)");
  // paper_sim's hold is of c3, which this map does not have.
  const std::string holds = ", holds: [c3]}";
  const auto at = yaml.find(holds);
  if (at != std::string::npos) yaml.replace(at, holds.size(), "}");
  auto s = sim::ParseScenario(yaml, "ell.yaml");
  s.duration = 12.0;  // reference runs of 120 steps keep the tests quick
  return s;
}

// Non-convex maps are certified end to end: the certificates carry the convex partitions, and
// the independent checker accepts them against the trusted inputs.
TEST(Certifier, NonConvexMapIsCertifiedEndToEnd) {
  const auto s = NonConvexMap();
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
  EXPECT_TRUE(report.certificates_written) << report.note;
  proofs::TrustedInputs trusted;
  proofs::TrustedBounds tb;
  ASSERT_NO_FATAL_FAILURE(ParseTrusted(s, bounds, &trusted, &tb));
  int checked = 0;
  for (const auto& v : report.steps) {
    if (v.certificate.empty()) continue;
    const auto r = proofs::CheckCertificate(ReadFileToString(dir / v.certificate), &trusted, &tb);
    EXPECT_EQ(r.status, proofs::CheckStatus::kValid) << v.certificate << ": " << r.reason;
    EXPECT_EQ(r.statement.verdict, v.verdict);
    ++checked;
  }
  EXPECT_GT(checked, 10);
}

// The fail-safe is certified like any controller (issue 11.5): the stop (mpc::BrakeController,
// its plan the exact closed-form braking rollout) has its own tube per failure, a reference run
// per failure and certificates that the independent checker accepts against the trusted inputs.
TEST(Certifier, TheFailSafeStopIsCertifiedUnderEveryFailure) {
  const auto s = NonConvexMap();
  CampaignOptions co;
  co.episodes = 1;
  co.duration = 10;
  const auto bounds = reach::DeviationBounds::Estimate(CollectDeviations(s, co), {});
  const fs::path dir = fs::path(DTMR_BINARY_DIR) / "tests" / "verify" / "stop_out";
  fs::remove_all(dir);
  CertifyOptions opt;
  opt.stride = 40;
  const auto report = Certify(s, bounds, opt, dir.string());
  proofs::TrustedInputs trusted;
  proofs::TrustedBounds tb;
  ASSERT_NO_FATAL_FAILURE(ParseTrusted(s, bounds, &trusted, &tb));
  EXPECT_EQ(trusted.controllers.at(sim::kStopController), "nominal");
  for (const auto& f : s.FailureNames(true)) {
    ASSERT_NE(bounds.Find(sim::kStopController, f), nullptr) << f;
    int safe = 0;
    for (const auto& v : report.steps) {
      if (v.controller != sim::kStopController || v.failure != f) continue;
      ASSERT_FALSE(v.certificate.empty()) << f << " step " << v.step << ": " << v.summary;
      const auto r = proofs::CheckCertificate(ReadFileToString(dir / v.certificate), &trusted, &tb);
      EXPECT_EQ(r.status, proofs::CheckStatus::kValid) << v.certificate << ": " << r.reason;
      EXPECT_EQ(r.statement.controller, sim::kStopController);
      safe += v.verdict == "safe";
    }
    // The stop from the start pose, far from every obstacle, is safe under every failure.
    EXPECT_GT(safe, 0) << f;
  }
  // The whole run, the stop's pairs included, checks; and replay reproduces the stop's plans.
  const fs::path trusted_file = dir / "trusted.json", bounds_file = dir / "bounds.json";
  WriteFileAtomically(trusted_file, TrustedInputsJson(s, ReadFileToString(bounds_file)));
  EXPECT_EQ(proofs::CheckMain({"--trusted", trusted_file.string(), "--bounds", bounds_file.string(),
                               "--run", dir.string()}),
            0);
  const auto replay = Replay(s, bounds, dir.string());
  EXPECT_TRUE(replay.mismatches.empty()) << replay.mismatches.front();
}

// --replay re-solves every reference run and confirms the logged states, the verdicts and each
// certificate's plan bit for bit; it finds a tampered plan, state or verdict.
TEST(Certifier, ReplayReproducesTheRunAndFindsTampering) {
  const auto s = NonConvexMap();
  CampaignOptions co;
  co.episodes = 1;
  co.duration = 10;
  const auto bounds = reach::DeviationBounds::Estimate(CollectDeviations(s, co), {});
  CertifyOptions opt;
  opt.stride = 60;
  opt.footprint.shape = reach::FootprintShape::kSquare;
  const fs::path dir = fs::path(DTMR_BINARY_DIR) / "tests" / "verify" / "replay_out";
  fs::remove_all(dir);
  const auto report = Certify(s, bounds, opt, dir.string());
  const auto replay = Replay(s, bounds, dir.string());
  EXPECT_TRUE(replay.mismatches.empty()) << replay.mismatches.front();
  EXPECT_EQ(replay.pairs, static_cast<int>(report.pairs.size()));
  EXPECT_EQ(replay.steps, static_cast<int>(report.steps.size()));
  // A plan moved by 1e-9 m in one certificate, a logged state, a verdict: each found.
  const StepVerdict* decided = nullptr;
  for (const auto& v : report.steps) decided = v.certificate.empty() ? decided : &v;
  ASSERT_NE(decided, nullptr);
  const fs::path cert = dir / decided->certificate;
  const std::string original = ReadFileToString(cert);
  nlohmann::json j = nlohmann::json::parse(original);
  j["prediction"][7][0] = reach::ExactRationalString(std::nextafter(
      reach::RoundUpToDouble(mpq_class(j["prediction"][7][0].get<std::string>())), 1e9));
  WriteFileAtomically(cert, j.dump());
  EXPECT_EQ(Replay(s, bounds, dir.string()).mismatches.size(), 1u);
  WriteFileAtomically(cert, original);
  const std::string run = ReadFileToString(dir / "run.json");
  nlohmann::json r = nlohmann::json::parse(run);
  r["pairs"][0]["states"][3][2] = "1";
  r["pairs"][1]["verdicts"][0] = r["pairs"][1]["verdicts"][0] == "safe" ? "unsafe" : "safe";
  WriteFileAtomically(dir / "run.json", r.dump());
  EXPECT_EQ(Replay(s, bounds, dir.string()).mismatches.size(), 2u);
  // Another scenario's run is bad input.
  EXPECT_THROW(Replay(Shipped(), bounds, dir.string()), InputError);
}

// The trusted inputs name the scenario by its digest and pin the bounds file by its digest.
TEST(Certifier, TrustedInputsPinTheScenarioAndTheBounds) {
  const auto s = Shipped();
  const auto j = nlohmann::json::parse(TrustedInputsJson(s, "bounds bytes"));
  EXPECT_EQ(j["scenario_digest"], s.digest);
  EXPECT_EQ(j["bounds_digest"], proofs::Sha256Hex("bounds bytes"));
  EXPECT_EQ(j["controllers"]["c4"]["model"], "f4");
  EXPECT_EQ(j["failures"]["f4"]["wind_y"], reach::ExactRationalString(-0.45));
  EXPECT_EQ(j["controllers"].size(), CertifiedControllers(s).size());
}

// With the same bounds, the disc footprint (inside the square) certifies every step that the
// square does, and more where the square's corners reach an obstacle.
TEST(Certifier, TheDiscFootprintNeverCertifiesLessThanTheSquare) {
  const auto s = NonConvexMap();
  CampaignOptions co;
  co.episodes = 1;
  co.duration = 10;
  const auto bounds = reach::DeviationBounds::Estimate(CollectDeviations(s, co), {});
  CertifyOptions square, disc;
  square.stride = disc.stride = 5;
  square.write_certificates = disc.write_certificates = false;
  square.footprint.shape = reach::FootprintShape::kSquare;
  const fs::path dir = fs::path(DTMR_BINARY_DIR) / "tests" / "verify" / "footprints_out";
  const auto a = Certify(s, bounds, square, (dir / "square").string());
  const auto b = Certify(s, bounds, disc, (dir / "disc").string());
  ASSERT_EQ(a.steps.size(), b.steps.size());
  int safe_a = 0, safe_b = 0;
  for (std::size_t i = 0; i < a.steps.size(); ++i) {
    if (a.steps[i].verdict == "safe") {
      EXPECT_EQ(b.steps[i].verdict, "safe") << i;
    }
    safe_a += a.steps[i].verdict == "safe";
    safe_b += b.steps[i].verdict == "safe";
  }
  std::cout << "[ footprint] safe steps: square " << safe_a << ", disc16 " << safe_b << " of "
            << a.steps.size() << "\n";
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
