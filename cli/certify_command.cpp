// dtmr bounds, dtmr certify: deviation bounds from simulated episodes, and exact verdicts with
// certificates for every controller-failure pair along the reference task.
#include <filesystem>
#include <iostream>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/job_options.hpp"
#include "cli/options.hpp"
#include "cli/progress.hpp"
#include "common/atomic_file.hpp"
#include "common/input_error.hpp"
#include "reach/deviation_bounds.hpp"
#include "sim/scenario.hpp"
#include "verify/certifier.hpp"

namespace dtmr::cli {
namespace {

struct BoundsCommandOptions {
  std::string scenario, out, estimator = "max";
  int episodes = 0;
  double alpha = 0.1;
  std::uint64_t seed = 1;
};

int RunBounds(const BoundsCommandOptions& o) {
  CheckOutputFile(o.out);  // before the episodes, not after
  const sim::Scenario scenario = sim::LoadScenario(o.scenario);
  reach::BoundsOptions bo;
  bo.estimator = ParseEstimator(o.estimator, "--estimator");
  bo.alpha = o.alpha;
  std::string why;
  if (!bo.IsValid(&why)) throw InputError("command line", 0, "--alpha", why);
  verify::CampaignOptions co;
  co.episodes = o.episodes;
  co.seed = o.seed;
  if (!co.IsValid(&why)) throw InputError("command line", 0, "--episodes", why);
  Progress progress("bounds");
  const auto recorder = verify::CollectDeviations(scenario, co, [&](int done, int total) {
    progress.Update(done, total, std::to_string(done) + "/" + std::to_string(total) + " episodes");
  });
  const auto bounds = reach::DeviationBounds::Estimate(recorder, bo);
  WriteFileAtomically(o.out, bounds.ToJson());
  int unbounded = 0;
  for (const auto& p : bounds.pairs()) unbounded += p.Bounded() ? 0 : 1;
  std::cout << "wrote " << o.out << ": " << bounds.pairs().size() << " pairs, estimator "
            << o.estimator << ", " << unbounded << " pairs unbounded\n";
  return 0;
}

struct CertifyCommandOptions {
  std::string scenario, model, bounds, out, replay, footprint = "disc";
  int stride = 10, sides = 16, threads = 0;
  std::uint64_t seed = 1;
  bool resume = false;
};

reach::DeviationBounds LoadBounds(const CertifyCommandOptions& o, const sim::Scenario& scenario) {
  if (o.model.empty() == o.bounds.empty())
    throw InputError("command line", 0, "--model/--bounds",
                     "give exactly one of --model DIR or --bounds FILE");
  const std::string bounds_file =
      o.bounds.empty() ? (std::filesystem::path(o.model) / "bounds.json").string() : o.bounds;
  const auto bounds = reach::DeviationBounds::Load(bounds_file);
  if (bounds.horizon_steps() != scenario.HorizonSteps()) {
    throw InputError(bounds_file, 0, "horizon_steps",
                     "is " + std::to_string(bounds.horizon_steps()) + ", the scenario's is " +
                         std::to_string(scenario.HorizonSteps()));
  }
  return bounds;
}

// --replay CERT_DIR: the reference runs again, every logged state, verdict and plan confirmed.
int RunReplay(const CertifyCommandOptions& o, const sim::Scenario& scenario,
              const reach::DeviationBounds& bounds) {
  Progress progress("replay");
  const auto report = verify::Replay(scenario, bounds, o.replay, [&](int done, int total) {
    progress.Update(done, total, std::to_string(done) + "/" + std::to_string(total) + " pairs");
  });
  for (const auto& m : report.mismatches) std::cerr << "dtmr certify --replay: " << m << "\n";
  std::cout << "replayed " << report.pairs << " reference runs, " << report.steps << " steps, "
            << report.certificates << " certificates: "
            << (report.mismatches.empty()
                    ? "every state, verdict and plan reproduced bit for bit"
                    : std::to_string(report.mismatches.size()) + " mismatches")
            << "\n";
  return report.mismatches.empty() ? 0 : 1;
}

int RunCertify(const CertifyCommandOptions& o) {
  const sim::Scenario scenario = sim::LoadScenario(o.scenario);
  if (o.out.empty() == o.replay.empty())
    throw InputError("command line", 0, "--out/--replay", "give exactly one of --out or --replay");
  if (!o.out.empty()) CheckOutputDirectory(o.out);  // before the work, not after
  const auto bounds = LoadBounds(o, scenario);
  if (!o.replay.empty()) return RunReplay(o, scenario, bounds);
  verify::CertifyOptions co;
  co.stride = o.stride;
  co.seed = o.seed;
  if (!reach::ParseFootprintShape(o.footprint, &co.footprint.shape))
    throw InputError("command line", 0, "--footprint",
                     "must be disc or square, got " + o.footprint);
  co.footprint.sides = o.sides;
  co.threads = o.threads;
  co.record.dir = o.out;
  co.record.resume = o.resume;
  std::string why;
  if (!co.IsValid(&why)) throw InputError("command line", 0, "--stride/--sides", why);
  JobProgress progress("certify", "pairs");
  const auto report = verify::Certify(scenario, bounds, co, o.out,
                                      [&](int done, int total) { progress.Update(done, total); });
  progress.Done();
  RemoveJobRecord(co.record);
  int safe = 0, unsafe = 0, other = 0;
  for (const auto& p : report.pairs) {
    safe += p.safe;
    unsafe += p.unsafe;
    other += p.unknown + p.numerical_failure;
  }
  std::cout << "certified " << report.pairs.size() << " pairs, " << report.steps.size()
            << " steps: " << safe << " safe, " << unsafe << " unsafe, " << other << " undecided\n";
  if (!report.note.empty()) std::cout << report.note << "\n";
  std::cout << "wrote " << o.out << "/{summary.md,summary.csv,verdicts.csv,run.json,bounds.json"
            << (report.certificates_written ? ",certificates/" : "") << "}\n";
  return 0;
}

}  // namespace

void AddCertifyCommands(CLI::App& app, Context& context) {
  auto bo = std::make_shared<BoundsCommandOptions>();
  auto* bounds = app.add_subcommand(
      "bounds", "Deviation bounds sigma[c][f][k] from simulated episodes (bounds.json)");
  bounds->add_option("--scenario", bo->scenario, "scenario YAML")->required();
  bounds->add_option("--out", bo->out, "bounds.json to write")->required();
  bounds->add_option("--episodes", bo->episodes, "episodes per pair (default: training.episodes)")
      ->check(IntegerIn(1, 1000000));
  bounds->add_option("--estimator", bo->estimator, "max | conformal")
      ->check(OneOf({"max", "conformal"}));
  bounds->add_option("--alpha", bo->alpha, "conformal miscoverage (level 1 - alpha)")
      ->check(NumberIn(0, 1, true, true));
  bounds->add_option("--seed", bo->seed, "base seed")->check(Seed());
  bounds->callback([bo, &context] { context.exit_code = RunBounds(*bo); });

  auto co = std::make_shared<CertifyCommandOptions>();
  auto* certify = app.add_subcommand(
      "certify", "Exact safe/unsafe verdicts with certificates for every controller-failure pair");
  certify->add_option("--scenario", co->scenario, "scenario YAML")->required();
  certify->add_option("--model", co->model, "model directory (reads MODEL_DIR/bounds.json)");
  certify->add_option("--bounds", co->bounds, "bounds.json (instead of --model)");
  certify->add_option("--out", co->out, "certificate directory to write");
  certify->add_option("--replay", co->replay,
                      "CERT_DIR of an earlier run: re-solve it and confirm it bit for bit");
  certify->add_option("--stride", co->stride, "certify every stride-th control period")
      ->check(IntegerIn(1, 1000000));
  certify->add_option("--seed", co->seed, "seed of the reference runs")->check(Seed());
  certify->add_option("--footprint", co->footprint, "disc (circumscribed polygon) | square")
      ->check(OneOf({"disc", "square"}));
  certify->add_option("--sides", co->sides, "sides of the disc footprint: 8, 12 or 16")
      ->check(OneOf({"8", "12", "16"}));
  certify->add_option("--threads", co->threads, "Worker threads (default: all cores)")
      ->check(IntegerIn(0, kMaxThreads));
  AddResumeFlag(certify, &co->resume);
  certify->callback([co, &context] {
    if (co->resume && co->out.empty())
      throw InputError("command line", 0, "--resume", "continues an --out run, not a --replay");
    context.exit_code = RunCertify(*co);
  });
}

}  // namespace dtmr::cli
