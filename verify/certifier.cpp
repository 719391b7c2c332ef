#include "verify/certifier.hpp"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/exact_double.hpp"
#include "common/throw.hpp"
#include "reach/rational.hpp"
#include "reach/reachable_set.hpp"
#include "sim/controller_factory.hpp"
#include "sim/random.hpp"
#include "verify/certificate.hpp"

namespace dtmr::verify {

namespace fs = std::filesystem;
using reach::FT;

bool CampaignOptions::IsValid(std::string* why) const {
  if (episodes < 0) {
    if (why) *why = "episodes must be >= 0, got " + std::to_string(episodes);
    return false;
  }
  if (!(duration >= 0) || !std::isfinite(duration)) {
    if (why) *why = "duration must be finite and >= 0";
    return false;
  }
  return true;
}

bool CertifyOptions::IsValid(std::string* why) const {
  if (stride < 1) {
    if (why) *why = "stride must be >= 1, got " + std::to_string(stride);
    return false;
  }
  return true;
}

void RecordEpisode(const sim::EpisodeResult& episode, const std::string& controller,
                   const std::string& failure, reach::DeviationRecorder* recorder) {
  std::vector<std::vector<geometry::Point2>> predicted;
  std::vector<geometry::Point2> realised;
  for (const auto& s : episode.steps) {
    realised.push_back({s.state[0], s.state[1]});
    std::vector<geometry::Point2> plan;
    if (mpc::IsUsable(s.status)) {
      const std::size_t n =
          std::min<std::size_t>(s.predicted.size(), recorder->horizon_steps() + 1);
      for (std::size_t j = 0; j < n; ++j) plan.push_back({s.predicted[j][0], s.predicted[j][1]});
    }
    predicted.push_back(std::move(plan));
  }
  recorder->AddEpisode(controller, failure, predicted, realised);
}

reach::DeviationRecorder CollectDeviations(const sim::Scenario& scenario,
                                           const CampaignOptions& options,
                                           const std::function<void(int, int)>& progress) {
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), "invalid campaign options: " << why);
  const int episodes = options.episodes > 0 ? options.episodes : scenario.training.episodes;
  const double duration = options.duration > 0             ? options.duration
                          : scenario.training.duration > 0 ? scenario.training.duration
                                                           : scenario.duration;
  reach::DeviationRecorder recorder(scenario.HorizonSteps());
  const auto failures = scenario.FailureNames(/*training_only=*/true);
  const int total = static_cast<int>(scenario.controllers.size() * failures.size()) * episodes;
  int done = 0, pair = 0;
  for (const auto& spec : scenario.controllers) {
    auto controller = sim::MakeController(scenario, spec);
    for (const auto& failure : failures) {
      for (int e = 0; e < episodes; ++e) {
        const std::uint64_t seed = options.seed + 7919ULL * pair + e;
        sim::Random jitter(seed ^ 0x9e3779b97f4a7c15ULL);
        sim::EpisodeOptions eo;
        eo.failure = failure;
        eo.onset = 0.0;
        eo.seed = seed;
        eo.duration = duration;
        eo.use_start_override = true;
        const auto& tr = scenario.training;
        eo.start = scenario.start + mpc::State(jitter.Uniform(-1, 1) * tr.start_jitter_xy,
                                               jitter.Uniform(-1, 1) * tr.start_jitter_xy,
                                               jitter.Uniform(-1, 1) * tr.start_jitter_theta);
        controller->Reset();
        sim::FixedControllerPolicy policy(*controller, scenario.reference, "none");
        const auto result = sim::RunEpisode(scenario, policy, eo);
        RecordEpisode(result, spec.name, failure, &recorder);
        if (progress) progress(++done, total);
      }
      ++pair;
    }
  }
  return recorder;
}

namespace {

MotionBounds ComputeMotionBounds(const sim::Scenario& scenario, const std::string& failure) {
  const mpc::FailureModel m = scenario.ModelOf(failure);
  return reach::ComputeMotionBounds(scenario.dt, scenario.robot.v_max, scenario.robot.omega_max,
                                    m.traction(), m.steering(), m.speed_loss(), m.yaw_drift());
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

CertifyReport Certify(const sim::Scenario& scenario, const reach::DeviationBounds& bounds,
                      const CertifyOptions& options, const std::string& out_dir,
                      const std::function<void(int, int)>& progress) {
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), "invalid certify options: " << why);
  CertifyReport report;
  report.certificates_written = options.write_certificates && MapIsCheckable(scenario.map, &why);
  if (options.write_certificates && !report.certificates_written) {
    report.note = "no certificates written: " + why +
                  " (dtmr-check takes convex polygons only); verdicts are still exact";
  }
  const fs::path out(out_dir);
  EnsureDirectory(out);
  if (report.certificates_written) EnsureDirectory(out / "certificates");
  const reach::ExactFreeSpace free_space(scenario.map);
  const auto failures = scenario.FailureNames(/*training_only=*/true);
  const int total = static_cast<int>(scenario.controllers.size() * failures.size());
  int done = 0;
  for (const auto& spec : scenario.controllers) {
    auto controller = sim::MakeController(scenario, spec);
    for (const auto& failure : failures) {
      PairSummary pair;
      pair.controller = spec.name;
      pair.failure = failure;
      const MotionBounds motion = ComputeMotionBounds(scenario, failure);
      const reach::PairBounds* sigma = bounds.Find(spec.name, failure);
      controller->Reset();
      sim::FixedControllerPolicy policy(*controller, scenario.reference, "none");
      sim::EpisodeOptions eo;
      eo.failure = failure;
      eo.onset = 0.0;
      eo.seed = options.seed;
      const auto run = sim::RunEpisode(scenario, policy, eo);
      for (std::size_t k = 0; k < run.steps.size(); k += options.stride) {
        const auto& s = run.steps[k];
        StepVerdict v;
        v.controller = spec.name;
        v.failure = failure;
        v.step = static_cast<int>(k);
        v.time = s.t;
        std::vector<geometry::Point2> prediction;
        bool finite = mpc::IsUsable(s.status) && s.predicted.size() >= 2;
        for (const auto& x : s.predicted) {
          finite = finite && std::isfinite(x[0]) && std::isfinite(x[1]);
          prediction.push_back({x[0], x[1]});
        }
        if (!finite) {
          v.verdict = reach::ToString(reach::Verdict::kNumericalFailure);
          v.summary = "no usable, finite plan at this step";
        } else if (!sigma || !sigma->Bounded() || sigma->sigma_x.size() != prediction.size()) {
          v.verdict = reach::ToString(reach::Verdict::kUnknown);
          v.summary = !sigma ? "no deviation bounds for this pair"
                      : !sigma->Bounded()
                          ? "deviation bounds unbounded (too few episodes for the level)"
                          : "bounds and plan differ in horizon length";
        } else {
          const auto set = reach::ReachableSet::Build(prediction, sigma->sigma_x, sigma->sigma_y,
                                                      scenario.robot.radius, motion.chord_margin);
          reach::SafetyOptions so;
          so.collect_witnesses = report.certificates_written;
          const auto result = reach::CheckReachableSet(set, free_space, so);
          v.verdict = reach::ToString(result.verdict);
          v.summary = result.summary;
          if (report.certificates_written) {
            const CertificateStatement st{scenario.name, spec.name, failure, v.step, v.time};
            const auto cert = MakeCertificate(st, scenario.map, scenario.obstacle_names, prediction,
                                              sigma->sigma_x, sigma->sigma_y, scenario.robot.radius,
                                              motion, result);
            v.certificate = "certificates/" + spec.name + "__" + failure + "__step" +
                            std::to_string(k) + ".json";
            WriteFileAtomically(out / v.certificate, cert.dump() + "\n");
          }
        }
        ++pair.steps;
        if (v.verdict == "safe") ++pair.safe;
        if (v.verdict == "unsafe") {
          ++pair.unsafe;
          if (pair.first_unsafe_time < 0) pair.first_unsafe_time = v.time;
        }
        if (v.verdict == "unknown") ++pair.unknown;
        if (v.verdict == "numerical_failure") ++pair.numerical_failure;
        report.steps.push_back(std::move(v));
      }
      report.pairs.push_back(pair);
      if (progress) progress(++done, total);
    }
  }
  std::ostringstream verdicts, summary, md;
  verdicts << "controller,failure,step,t,verdict,certificate,summary\n";
  for (const auto& v : report.steps) {
    verdicts << v.controller << "," << v.failure << "," << v.step << "," << FormatDouble(v.time)
             << "," << v.verdict << "," << v.certificate << "," << CsvField(v.summary) << "\n";
  }
  summary << "controller,failure,steps,safe,unsafe,unknown,numerical_failure,first_unsafe_time\n";
  md << "# dtmr certify: " << scenario.name << "\n\n"
     << "Every " << options.stride << "th control period of each reference run (controller c "
     << "under failure f from t = 0, seed " << options.seed
     << "); bounds: " << reach::ToString(bounds.estimator()) << ".\n\n";
  if (!report.note.empty()) md << report.note << "\n\n";
  md << "| controller \\ failure |";
  for (const auto& f : failures) md << " " << f << " |";
  md << "\n|---|";
  for (std::size_t i = 0; i < failures.size(); ++i) md << "---|";
  md << "\n";
  std::size_t idx = 0;
  for (const auto& spec : scenario.controllers) {
    md << "| " << spec.name << " |";
    for (std::size_t i = 0; i < failures.size(); ++i, ++idx) {
      const auto& p = report.pairs[idx];
      summary << p.controller << "," << p.failure << "," << p.steps << "," << p.safe << ","
              << p.unsafe << "," << p.unknown << "," << p.numerical_failure << ","
              << (p.first_unsafe_time < 0 ? std::string("") : FormatDouble(p.first_unsafe_time))
              << "\n";
      md << " " << p.safe << "/" << p.steps << " safe";
      if (p.unsafe) md << ", first unsafe t = " << p.first_unsafe_time << " s";
      if (p.unknown + p.numerical_failure)
        md << ", " << p.unknown + p.numerical_failure << " undecided";
      md << " |";
    }
    md << "\n";
  }
  WriteFileAtomically(out / "verdicts.csv", verdicts.str());
  WriteFileAtomically(out / "summary.csv", summary.str());
  WriteFileAtomically(out / "summary.md", md.str());
  WriteFileAtomically(out / "trusted_inputs.json", TrustedInputsJson(scenario));
  WriteFileAtomically(out / "bounds.json", bounds.ToJson());
  return report;
}

std::string TrustedInputsJson(const sim::Scenario& scenario) {
  using nlohmann::json;
  auto r = [](double v) { return json(reach::ExactRationalString(v)); };
  auto polygon = [&](const geometry::Polygon2& poly) {
    json a = json::array();
    for (const auto& p : poly) a.push_back(json::array({r(p.x), r(p.y)}));
    return a;
  };
  json j;
  j["format"] = "dtmr-trusted-inputs";
  j["version"] = 1;
  j["scenario"] = scenario.name;
  j["robot_radius"] = r(scenario.robot.radius);
  j["v_max"] = r(scenario.robot.v_max);
  j["omega_max"] = r(scenario.robot.omega_max);
  j["dt"] = r(scenario.dt);
  j["workspace"] = polygon(scenario.map.workspace());
  json obstacles = json::array();
  for (std::size_t i = 0; i < scenario.map.obstacles().size(); ++i) {
    obstacles.push_back(
        {{"name", i < scenario.obstacle_names.size() ? scenario.obstacle_names[i] : ""},
         {"polygon", polygon(scenario.map.obstacles()[i])}});
  }
  j["obstacles"] = std::move(obstacles);
  json failures = json::object();
  for (const auto& name : scenario.FailureNames(false)) {
    const auto m = scenario.ModelOf(name);
    failures[name] = {{"traction", r(m.traction())},
                      {"steering", r(m.steering())},
                      {"speed_loss", r(m.speed_loss())},
                      {"yaw_drift", r(m.yaw_drift())}};
  }
  j["failures"] = std::move(failures);
  return j.dump(1) + "\n";
}

}  // namespace dtmr::verify
