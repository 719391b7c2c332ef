#include "verify/certifier.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/byte_stream.hpp"
#include "common/exact_double.hpp"
#include "common/input_error.hpp"
#include "common/throw.hpp"
#include "proofs/sha256.hpp"
#include "reach/rational.hpp"
#include "reach/reachable_set.hpp"
#include "sim/controller_factory.hpp"
#include "sim/random.hpp"
#include "verify/certificate.hpp"

namespace dtmr::verify {

namespace fs = std::filesystem;
using nlohmann::json;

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
  if (threads < 0) {
    if (why) *why = "threads must be >= 0 (0: all cores), got " + std::to_string(threads);
    return false;
  }
  return footprint.IsValid(why);
}

namespace {

// The centre of controller's tube under `failure` at step k of a run of it under that failure:
// its logged plan, or for the stop its plan rolled out in the failure's model
// (sim::StopPlanUnder; docs/recovery.md, "The stop under each failure"). Empty if the step has
// no usable plan.
std::vector<geometry::Point2> TubeCentre(const sim::Scenario& scenario,
                                         const sim::EpisodeResult& episode, std::size_t k,
                                         const std::string& controller,
                                         const std::string& failure) {
  const sim::StepRecord& s = episode.steps[k];
  std::vector<geometry::Point2> plan;
  if (!mpc::IsUsable(s.status) || s.predicted.empty()) return plan;
  std::vector<mpc::State> stop;
  const std::vector<mpc::State>* states = &s.predicted;
  if (controller == sim::kStopController) {
    sim::StopPlanUnder(scenario, episode, k, scenario.ModelOf(failure), &stop);
    states = &stop;
  }
  for (const auto& x : *states) plan.push_back({x[0], x[1]});
  return plan;
}

}  // namespace

void RecordEpisode(const sim::Scenario& scenario, const sim::EpisodeResult& episode,
                   const std::string& controller, const std::string& failure,
                   reach::DeviationRecorder* recorder) {
  std::vector<std::vector<geometry::Point2>> predicted;
  std::vector<geometry::Point2> realised;
  for (std::size_t k = 0; k < episode.steps.size(); ++k) {
    const sim::StepRecord& s = episode.steps[k];
    realised.push_back({s.state[0], s.state[1]});
    std::vector<geometry::Point2> plan = TubeCentre(scenario, episode, k, controller, failure);
    if (plan.size() > static_cast<std::size_t>(recorder->horizon_steps()) + 1) {
      plan.resize(recorder->horizon_steps() + 1);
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
  const auto controllers = CertifiedControllers(scenario);
  const int total = static_cast<int>(controllers.size() * failures.size()) * episodes;
  int done = 0, pair = 0;
  for (const auto& name : controllers) {
    auto controller = sim::MakeController(scenario, name);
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
        RecordEpisode(scenario, result, name, failure, &recorder);
        if (progress) progress(++done, total);
      }
      ++pair;
    }
  }
  return recorder;
}

namespace {

reach::MotionBounds MotionOf(const sim::Scenario& scenario, const std::string& failure) {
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

std::string FootprintName(const reach::FootprintOptions& o) {
  return o.shape == reach::FootprintShape::kSquare ? "square" : "disc" + std::to_string(o.sides);
}

std::string CertificateName(const std::string& c, const std::string& f, int step) {
  return "certificates/" + c + "__" + f + "__step" + std::to_string(step) + ".json";
}

json StateJson(const mpc::State& x) {
  return json::array({reach::ExactRationalString(x[0]), reach::ExactRationalString(x[1]),
                      reach::ExactRationalString(x[2])});
}

json PlanJson(const std::vector<geometry::Point2>& plan) {
  json a = json::array();
  for (const auto& p : plan)
    a.push_back({reach::ExactRationalString(p.x), reach::ExactRationalString(p.y)});
  return a;
}

// Everything one pair's steps are decided with.
struct PairContext {
  const sim::Scenario& scenario;
  const reach::FreeSpace& free_space;
  const reach::DeviationBounds& bounds;
  std::string controller, failure;
  reach::MotionBounds motion;
  reach::Footprint footprint;
  bool write = false;
  fs::path out;
};

PairContext MakePairContext(const sim::Scenario& scenario, const reach::FreeSpace& free_space,
                            const reach::DeviationBounds& bounds, const std::string& controller,
                            const std::string& failure, const reach::FootprintOptions& footprint,
                            bool write, const fs::path& out) {
  const reach::MotionBounds motion = MotionOf(scenario, failure);
  return {scenario,
          free_space,
          bounds,
          controller,
          failure,
          motion,
          reach::Footprint(scenario.robot.radius, motion.chord_margin, footprint),
          write,
          out};
}

// The verdict of one step of the reference run, and its certificate's text (if `ctx.write`).
StepVerdict DecideStep(const PairContext& ctx, const std::vector<ReferenceStep>& run, int k,
                       std::string* certificate_text = nullptr) {
  const sim::Scenario& scenario = ctx.scenario;
  StepVerdict v;
  v.controller = ctx.controller;
  v.failure = ctx.failure;
  v.step = k;
  v.time = k * scenario.dt;
  const auto& plan = run[k].plan;
  const reach::PairBounds* sigma = ctx.bounds.Find(ctx.controller, ctx.failure);
  bool finite = plan.size() >= 2;
  for (const auto& p : plan) finite = finite && std::isfinite(p.x) && std::isfinite(p.y);
  if (!finite) {
    v.verdict = reach::ToString(reach::Verdict::kNumericalFailure);
    v.summary = "no usable, finite plan at this step";
    return v;
  }
  if (!sigma || !sigma->Bounded() || sigma->sigma_x.size() != plan.size()) {
    v.verdict = reach::ToString(reach::Verdict::kUnknown);
    v.summary = !sigma              ? "no deviation bounds for this pair"
                : !sigma->Bounded() ? "deviation bounds unbounded (too few episodes for the level)"
                                    : "bounds and plan differ in horizon length";
    return v;
  }
  const auto set = reach::ReachableSet::Build(plan, sigma->sigma_x, sigma->sigma_y,
                                              ctx.bounds.frame(), ctx.footprint);
  reach::SafetyOptions so;
  so.collect_witnesses = ctx.write;
  const auto result = reach::CheckReachableSet(set, ctx.free_space.exact(), so);
  v.verdict = reach::ToString(result.verdict);
  v.summary = result.summary;
  if (ctx.write) {
    const CertificateStatement st{scenario.name, scenario.digest, ctx.controller, ctx.failure, k,
                                  scenario.dt,   run[k].observed};
    const auto cert =
        MakeCertificate(st, scenario.map, scenario.obstacle_names, ctx.free_space.exact(), plan,
                        sigma->sigma_x, sigma->sigma_y, set, ctx.motion, result);
    v.certificate = CertificateName(ctx.controller, ctx.failure, k);
    if (certificate_text) *certificate_text = cert.dump() + "\n";
  }
  return v;
}

// One pair's outcome: its verdicts (with their certificates' texts), its summary and its entry of
// run.json; a certification job's result.
struct PairOutcome {
  PairSummary summary;
  std::vector<StepVerdict> steps;
  std::vector<std::string> certificates;  // per step, "" if it has none
  std::string run_entry;                  // JSON
};

// One pair: its reference run, a verdict every stride steps, and its entry of run.json.
PairOutcome CertifyPair(const PairContext& ctx, const CertifyOptions& options) {
  const auto run = RunReference(ctx.scenario, ctx.controller, ctx.failure, options.seed);
  PairOutcome out;
  PairSummary& pair = out.summary;
  pair.controller = ctx.controller;
  pair.failure = ctx.failure;
  json states = json::array(), verdicts = json::array();
  for (const auto& s : run) states.push_back(StateJson(s.observed));
  for (std::size_t k = 0; k < run.size(); k += options.stride) {
    std::string certificate;
    StepVerdict v = DecideStep(ctx, run, static_cast<int>(k), &certificate);
    ++pair.steps;
    if (v.verdict == "safe") ++pair.safe;
    if (v.verdict == "unsafe" && pair.unsafe++ == 0) pair.first_unsafe_time = v.time;
    if (v.verdict == "unknown") ++pair.unknown;
    if (v.verdict == "numerical_failure") ++pair.numerical_failure;
    verdicts.push_back(v.verdict);
    out.steps.push_back(std::move(v));
    out.certificates.push_back(std::move(certificate));
  }
  out.run_entry = json{{"controller", ctx.controller},
                       {"failure", ctx.failure},
                       {"states", std::move(states)},
                       {"verdicts", std::move(verdicts)}}
                      .dump();
  return out;
}

// A PairOutcome as bytes and back (common/byte_stream.hpp: doubles bit for bit).
std::string EncodePairOutcome(const PairOutcome& o) {
  ByteWriter w;
  const PairSummary& p = o.summary;
  w.Str(p.controller);
  w.Str(p.failure);
  for (int n : {p.steps, p.safe, p.unsafe, p.unknown, p.numerical_failure}) w.I64(n);
  w.F64(p.first_unsafe_time);
  w.U64(o.steps.size());
  for (std::size_t i = 0; i < o.steps.size(); ++i) {
    const StepVerdict& v = o.steps[i];
    for (const std::string* t : {&v.controller, &v.failure}) w.Str(*t);
    w.I64(v.step);
    w.F64(v.time);
    for (const std::string* t : {&v.verdict, &v.summary, &v.certificate, &o.certificates[i]})
      w.Str(*t);
  }
  w.Str(o.run_entry);
  return w.Take();
}

PairOutcome DecodePairOutcome(const std::string& bytes, const std::string& source) {
  ByteReader r(bytes, source);
  PairOutcome o;
  PairSummary& p = o.summary;
  p.controller = r.Str();
  p.failure = r.Str();
  for (int* n : {&p.steps, &p.safe, &p.unsafe, &p.unknown, &p.numerical_failure}) *n = r.Int();
  p.first_unsafe_time = r.F64();
  o.steps.resize(r.Count(8 * 8));
  o.certificates.resize(o.steps.size());
  for (std::size_t i = 0; i < o.steps.size(); ++i) {
    StepVerdict& v = o.steps[i];
    for (std::string* t : {&v.controller, &v.failure}) *t = r.Str();
    v.step = r.Int();
    v.time = r.F64();
    for (std::string* t : {&v.verdict, &v.summary, &v.certificate, &o.certificates[i]})
      *t = r.Str();
  }
  o.run_entry = r.Str();
  r.End();
  return o;
}

// What the pairs' outcomes depend on, for the record of a resumed run.
std::string CertifyRunId(const sim::Scenario& scenario, const reach::DeviationBounds& bounds,
                         const CertifyOptions& options) {
  return "certify scenario " + scenario.digest + " bounds " + proofs::Sha256Hex(bounds.ToJson()) +
         " seed " + std::to_string(options.seed) + " stride " + std::to_string(options.stride) +
         " footprint " + FootprintName(options.footprint) + " certificates " +
         (options.write_certificates ? "yes" : "no");
}

void WriteTables(const sim::Scenario& scenario, const reach::DeviationBounds& bounds,
                 const CertifyOptions& options, const CertifyReport& report,
                 const std::vector<std::string>& failures, const fs::path& out) {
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
     << "); bounds: " << reach::ToString(bounds.estimator()) << ", tube frame "
     << reach::ToString(bounds.frame()) << "; footprint "
     << reach::ToString(options.footprint.shape) << ".\n\n";
  if (!report.note.empty()) md << report.note << "\n\n";
  md << "| controller \\ failure |";
  for (const auto& f : failures) md << " " << f << " |";
  md << "\n|---|";
  for (std::size_t i = 0; i < failures.size(); ++i) md << "---|";
  md << "\n";
  for (std::size_t idx = 0; idx < report.pairs.size(); ++idx) {
    const auto& p = report.pairs[idx];
    if (idx % failures.size() == 0) md << "| " << p.controller << " |";
    summary << p.controller << "," << p.failure << "," << p.steps << "," << p.safe << ","
            << p.unsafe << "," << p.unknown << "," << p.numerical_failure << ","
            << (p.first_unsafe_time < 0 ? std::string("") : FormatDouble(p.first_unsafe_time))
            << "\n";
    md << " " << p.safe << "/" << p.steps << " safe";
    if (p.unsafe) md << ", first unsafe t = " << p.first_unsafe_time << " s";
    if (p.unknown + p.numerical_failure)
      md << ", " << p.unknown + p.numerical_failure << " undecided";
    md << " |" << (idx % failures.size() + 1 == failures.size() ? "\n" : "");
  }
  WriteFileAtomically(out / "verdicts.csv", verdicts.str());
  WriteFileAtomically(out / "summary.csv", summary.str());
  WriteFileAtomically(out / "summary.md", md.str());
}

}  // namespace

std::vector<std::string> CertifiedControllers(const sim::Scenario& scenario) {
  return sim::LibraryControllerNames(scenario);  // the scenario's, its holds, then the stop
}

std::vector<ReferenceStep> RunReference(const sim::Scenario& scenario,
                                        const std::string& controller, const std::string& failure,
                                        std::uint64_t seed) {
  auto c = sim::MakeController(scenario, controller);
  sim::FixedControllerPolicy policy(*c, scenario.reference, "none");
  sim::EpisodeOptions eo;
  eo.failure = failure;
  eo.onset = 0.0;
  eo.seed = seed;
  const auto episode = sim::RunEpisode(scenario, policy, eo);
  std::vector<ReferenceStep> run;
  for (std::size_t k = 0; k < episode.steps.size(); ++k) {
    ReferenceStep r;
    r.observed = episode.steps[k].observed;
    r.plan = TubeCentre(scenario, episode, k, controller, failure);
    run.push_back(std::move(r));
  }
  return run;
}

CertifyReport Certify(const sim::Scenario& scenario, const reach::DeviationBounds& bounds,
                      const CertifyOptions& options, const std::string& out_dir,
                      const std::function<void(int, int)>& progress) {
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), "invalid certify options: " << why);
  CertifyReport report;
  report.certificates_written = options.write_certificates;
  const fs::path out(out_dir);
  EnsureDirectory(out);
  if (report.certificates_written) EnsureDirectory(out / "certificates");
  const auto failures = scenario.FailureNames(/*training_only=*/true);
  std::vector<std::pair<std::string, std::string>> pairs;  // (controller, failure), the jobs
  for (const auto& c : CertifiedControllers(scenario)) {
    for (const auto& f : failures) pairs.emplace_back(c, f);
  }
  JobListOptions jobs;
  jobs.name = "certify";
  jobs.threads = options.threads;
  jobs.record = options.record;
  jobs.record.run_id = CertifyRunId(scenario, bounds, options);
  jobs.describe = [&](std::size_t i) {
    return "controller " + pairs[i].first + ", failure " + pairs[i].second;
  };
  if (progress) {
    jobs.progress = [&](std::size_t done, std::size_t total) {
      progress(static_cast<int>(done), static_cast<int>(total));
    };
  }
  const std::vector<std::string> encoded = RunJobList(
      pairs.size(),
      [&](std::size_t i) {
        // A free space per job: the jobs' threads share no CGAL object.
        const reach::FreeSpace free_space(scenario.map);
        const PairContext ctx =
            MakePairContext(scenario, free_space, bounds, pairs[i].first, pairs[i].second,
                            options.footprint, report.certificates_written, out);
        return EncodePairOutcome(CertifyPair(ctx, options));
      },
      jobs);
  // Merged in job order: the files are those of one process certifying the pairs in turn.
  json run_pairs = json::array();
  for (std::size_t i = 0; i < encoded.size(); ++i) {
    PairOutcome o = DecodePairOutcome(encoded[i], "certify job " + std::to_string(i));
    for (std::size_t k = 0; k < o.steps.size(); ++k) {
      if (!o.steps[k].certificate.empty())
        WriteFileAtomically(out / o.steps[k].certificate, o.certificates[k]);
      report.steps.push_back(std::move(o.steps[k]));
    }
    report.pairs.push_back(std::move(o.summary));
    run_pairs.push_back(json::parse(o.run_entry));
  }
  const json run = {{"format", "dtmr-certify-run"},
                    {"version", 1},
                    {"scenario", scenario.name},
                    {"scenario_digest", scenario.digest},
                    {"seed", options.seed},
                    {"stride", options.stride},
                    {"dt", reach::ExactRationalString(scenario.dt)},
                    {"footprint", FootprintName(options.footprint)},
                    {"pairs", std::move(run_pairs)}};
  WriteFileAtomically(out / "run.json", run.dump() + "\n");
  WriteTables(scenario, bounds, options, report, failures, out);
  WriteFileAtomically(out / "bounds.json", bounds.ToJson());
  return report;
}

std::string MatchCertificate(const std::string& certificate_text, const sim::Scenario& scenario,
                             const std::vector<ReferenceStep>& run) {
  json c;
  try {
    c = json::parse(certificate_text);
    const json& st = c.at("statement");
    if (st.at("scenario") != scenario.name || st.at("scenario_digest") != scenario.digest)
      return "another scenario";
    const long step = st.at("step").get<long>();
    if (step < 0 || step >= static_cast<long>(run.size()))
      return "step " + std::to_string(step) + " is not in the reference run";
    if (st.at("state") != StateJson(run[step].observed))
      return "the state at step " + std::to_string(step) + " is not the reference run's";
    if (c.at("prediction") != PlanJson(run[step].plan))
      return "the plan at step " + std::to_string(step) + " is not the controller's re-solved one";
  } catch (const json::exception& e) {
    return std::string("unreadable: ") + e.what();
  }
  return "";
}

ReplayReport Replay(const sim::Scenario& scenario, const reach::DeviationBounds& bounds,
                    const std::string& cert_dir, const std::function<void(int, int)>& progress) {
  const fs::path dir(cert_dir);
  const std::string file = (dir / "run.json").string();
  json run;
  try {
    run = json::parse(ReadFileToString(file));
  } catch (const json::exception& e) {
    throw InputError(file, 0, "", std::string("not valid JSON: ") + e.what());
  }
  if (!run.is_object() || run.value("format", "") != "dtmr-certify-run" ||
      run.value("version", 0) != 1 || !run.contains("pairs") || !run["pairs"].is_array())
    throw InputError(file, 0, "format", "must be dtmr-certify-run, version 1");
  if (run.value("scenario_digest", "") != scenario.digest)
    throw InputError(file, 0, "scenario_digest", "is not the digest of " + scenario.file);
  CertifyOptions options;
  options.seed = run.value("seed", std::uint64_t{1});
  options.stride = run.value("stride", 0);
  const std::string footprint = run.value("footprint", "");
  for (int sides : {8, 12, 16}) {
    if (footprint == "disc" + std::to_string(sides)) options.footprint.sides = sides;
  }
  if (footprint == "square") options.footprint.shape = reach::FootprintShape::kSquare;
  std::string why;
  if (!options.IsValid(&why) || FootprintName(options.footprint) != footprint)
    throw InputError(file, 0, "stride/footprint", "not a stride >= 1 and a footprint: " + why);
  const reach::FreeSpace free_space(scenario.map);
  ReplayReport report;
  const int total = static_cast<int>(run["pairs"].size());
  for (const auto& p : run["pairs"]) {
    const std::string c = p.value("controller", ""), f = p.value("failure", "");
    const auto known = CertifiedControllers(scenario);
    if (std::find(known.begin(), known.end(), c) == known.end() ||
        (f != "nominal" && !scenario.FindFailure(f)))
      throw InputError(file, 0, "pairs", "names an unknown pair " + c + "/" + f);
    const auto ref = RunReference(scenario, c, f, options.seed);
    ++report.pairs;
    auto mismatch = [&](const std::string& what) {
      report.mismatches.push_back(c + "/" + f + ": " + what);
    };
    json states = json::array();
    for (const auto& s : ref) states.push_back(StateJson(s.observed));
    if (p.value("states", json()) != states)
      mismatch("the logged states are not the replayed run's");
    const json verdicts = p.value("verdicts", json::array());
    const PairContext ctx =
        MakePairContext(scenario, free_space, bounds, c, f, options.footprint, false, dir);
    for (std::size_t k = 0, s = 0; k < ref.size(); k += options.stride, ++s) {
      ++report.steps;
      const StepVerdict v = DecideStep(ctx, ref, static_cast<int>(k));
      const std::string listed = s < verdicts.size() ? verdicts[s].dump() : "nothing";
      if (listed != json(v.verdict).dump())
        mismatch("step " + std::to_string(k) + " is listed " + listed + ", replayed " + v.verdict);
      if (v.verdict != "safe" && v.verdict != "unsafe") continue;
      const fs::path cert = dir / CertificateName(c, f, static_cast<int>(k));
      ++report.certificates;
      const std::string m = fs::is_regular_file(cert)
                                ? MatchCertificate(ReadFileToString(cert), scenario, ref)
                                : "missing";
      if (!m.empty()) mismatch(CertificateName(c, f, static_cast<int>(k)) + ": " + m);
    }
    if (progress) progress(report.pairs, total);
  }
  return report;
}

std::string TrustedInputsJson(const sim::Scenario& scenario, const std::string& bounds_text) {
  auto r = [](double v) { return json(reach::ExactRationalString(v)); };
  auto polygon = [&](const geometry::Polygon2& poly) {
    json a = json::array();
    for (const auto& p : poly) a.push_back(json::array({r(p.x), r(p.y)}));
    return a;
  };
  json j;
  j["format"] = "dtmr-trusted-inputs";
  j["version"] = 2;
  j["scenario"] = scenario.name;
  j["scenario_digest"] = scenario.digest;
  j["bounds_digest"] = proofs::Sha256Hex(bounds_text);
  j["robot"] = {{"radius", r(scenario.robot.radius)},
                {"v_max", r(scenario.robot.v_max)},
                {"omega_max", r(scenario.robot.omega_max)}};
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
    failures[name] = {{"traction", r(m.traction())},     {"steering", r(m.steering())},
                      {"speed_loss", r(m.speed_loss())}, {"yaw_drift", r(m.yaw_drift())},
                      {"wind_x", r(m.wind_x())},         {"wind_y", r(m.wind_y())}};
  }
  j["failures"] = std::move(failures);
  json controllers = json::object();
  for (const auto& c : CertifiedControllers(scenario))
    controllers[c] = {{"model", sim::PlanningModelName(scenario, c)}};
  j["controllers"] = std::move(controllers);
  return j.dump(1) + "\n";
}

}  // namespace dtmr::verify
