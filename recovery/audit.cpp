#include "recovery/audit.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>

#include "common/byte_stream.hpp"
#include "common/csv.hpp"
#include "common/exact_double.hpp"
#include "common/job_runner.hpp"
#include "common/svg.hpp"
#include "common/throw.hpp"
#include "recovery/calibration.hpp"
#include "recovery/run_io.hpp"
#include "recovery/training_episode.hpp"
#include "sim/episode_io.hpp"
#include "sim/random.hpp"

namespace dtmr::recovery {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::array<Uncertainty, 2> kSchemes{Uncertainty::kKnn, Uncertainty::kBoundary};
// The grid of miscoverage levels of the coverage-against-size curve.
constexpr double kLevels[] = {0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5};

void Add(Rate* r, bool event) {
  r->k += event;
  ++r->n;
}
void Merge(Rate* into, const Rate& r) {
  into->k += r.k;
  into->n += r.n;
}

// What one episode contributes; merged in episode order.
struct EpisodeAudit {
  std::string failure;
  bool collided = false, reached_goal = false, stuck = false;
  EpisodeOutcome outcome;
  std::map<std::string, std::map<std::pair<std::string, std::string>, Rate>> tubes;
  std::array<std::map<std::string, Rate>, 2> misses;
  std::array<double, 2> size_sum{};
  long windows = 0;
  Rate held, fresh, false_alarms, tree_false_alarms;
  std::array<std::vector<long>, 2> level_covered, level_size;
  std::optional<double> set_delay, detection_delay;
};

void AuditTubes(const sim::Scenario& scenario, const sim::EpisodeResult& r, double onset,
                const std::map<std::string, reach::DeviationBounds>& tubes, EpisodeAudit* out) {
  ForEachRealisedPlan(
      scenario, r, r.failure, onset,
      [&](const std::string& c, const std::string& f, const std::vector<geometry::Point2>& plan,
          const std::vector<geometry::Point2>& truth) {
        for (const auto& [name, bounds] : tubes) {
          const reach::PairBounds* b = bounds.FindForPlan(c, f, plan);
          if (!b) continue;
          bool left = false;
          for (std::size_t j = 0; j < truth.size() && !left; ++j) {
            const auto d = reach::TubeDeviation(bounds.frame(), plan, j, truth[j]);
            left = d[0] > b->sigma_x[j] || d[1] > b->sigma_y[j];
          }
          Add(&out->tubes[name][{c, f}], left);
          Add(&out->tubes[name][{"*", "*"}], left);
        }
      });
}

void AuditEvidence(const sim::Scenario& scenario, const Model& model,
                   const std::vector<DecisionRecord>& decisions, double onset,
                   const std::string& failure,
                   const std::array<std::vector<std::vector<double>>, 2>& q,
                   const std::array<std::vector<std::vector<std::vector<double>>>, 2>& q_grid,
                   EpisodeAudit* out) {
  const auto& labels = model.tree().label_names();
  const int num_labels = model.tree().num_labels();
  const double window = model.deviation_steps() * scenario.dt;
  std::vector<double> scores(num_labels);
  for (auto& v : out->level_covered) v.assign(std::size(kLevels), 0);
  for (auto& v : out->level_size) v.assign(std::size(kLevels), 0);
  for (const DecisionRecord& d : decisions) {
    // The monitor: false alarms while nominal acts, delays after the onset.
    if (d.t < onset && !d.detection.empty()) Add(&out->false_alarms, d.detection != "nominal");
    if (d.t < onset && !d.tree_detection.empty()) {
      Add(&out->tree_false_alarms, d.tree_detection != "nominal");
    }
    if (d.t >= onset - 1e-9) {
      const bool in_set =
          std::find(d.plausible.begin(), d.plausible.end(), failure) != d.plausible.end();
      if (in_set && !out->set_delay) out->set_delay = d.t - onset;
      if (d.detection == failure && !out->detection_delay) out->detection_delay = d.t - onset;
    }
    const int y =
        WindowLabel(d.t, window, onset, model.LabelCode("nominal"), model.LabelCode(failure));
    if (y < 0) continue;
    const std::string& truth = labels[y];
    const bool set_covers =
        std::find(d.plausible.begin(), d.plausible.end(), truth) != d.plausible.end();
    if (d.evidence == EvidenceSource::kHeld) Add(&out->held, !set_covers);
    if (d.evidence != EvidenceSource::kFresh) continue;
    Add(&out->fresh, !set_covers);
    // Both schemes on the same window, at the stated level and over the grid.
    const int code = model.ControllerCode(d.alpha_controller);
    // The loop's sets hold the tree's label at the window (recovery_loop.cpp, UpdateEvidence).
    const int tree_label = model.LabelCode(d.tree_detection);
    ++out->windows;
    for (int s = 0; s < 2; ++s) {
      LabelScores(kSchemes[s], model.knn(), model.set_boundary(), d.alpha.data(), code,
                  scores.data());
      auto member = [&](int l, const std::vector<std::vector<double>>& qs) {
        return l == tree_label || WithinThreshold(scores[l], qs[code][l]);
      };
      Add(&out->misses[s][truth], !member(y, q[s]));
      for (int l = 0; l < num_labels; ++l) out->size_sum[s] += member(l, q[s]);
      for (std::size_t g = 0; g < std::size(kLevels); ++g) {
        out->level_covered[s][g] += member(y, q_grid[s][g]);
        for (int l = 0; l < num_labels; ++l) out->level_size[s][g] += member(l, q_grid[s][g]);
      }
    }
  }
}

EpisodeOutcome OutcomeOf(int index, const sim::EpisodeOptions& eo, const sim::EpisodeResult& r,
                         const RecoveryLoop& loop, bool stuck) {
  EpisodeOutcome o;
  o.index = index;
  o.failure = eo.failure;
  o.seed = eo.seed;
  o.onset = eo.onset;
  o.start = eo.start;
  o.outcome = r.reached_goal ? "goal" : r.collided ? "collided" : stuck ? "stuck" : "timeout";
  o.end_time = r.end_time;
  o.collision_time = r.collided ? r.collision_time : -1;
  o.min_clearance = r.min_clearance;
  o.periods = loop.periods();
  o.stopped_periods = r.fail_safe_steps;
  o.toggles = loop.toggles();
  for (const DecisionRecord& d : loop.decisions()) {
    o.no_safe_action += d.rule == SelectionRule::kNoSafeAction;
    o.fallback += d.rule == SelectionRule::kFallback;
  }
  if (!loop.decisions().empty()) o.last_rule = ToString(loop.decisions().back().rule);
  return o;
}

void WriteReplay(const std::filesystem::path& dir, const sim::Scenario& scenario,
                 const EpisodeOutcome& o, const sim::EpisodeResult& r, const RecoveryLoop& loop,
                 const Model& model) {
  char index[16];
  std::snprintf(index, sizeof index, "%03d", o.index);
  const std::string title =
      scenario.name + ", audit episode " + index + " (" + o.failure + ", " + o.outcome + ")";
  const std::filesystem::path d =
      dir / ("episode-" + std::string(index) + "-" + o.failure + "-" + o.outcome);
  sim::WriteEpisode(d, scenario, r, title, {.plans = true});
  WriteDecisions(d, scenario, loop, model.tree().label_names(), title);
}

// An EpisodeAudit as bytes and back, for the job runner (common/byte_stream.hpp: doubles bit for
// bit).
void WriteRate(const Rate& r, ByteWriter* w) {
  w->I64(r.k);
  w->I64(r.n);
}

Rate ReadRate(ByteReader* r) {
  Rate rate;
  rate.k = r->I64();
  rate.n = r->I64();
  return rate;
}

void WriteOptional(const std::optional<double>& x, ByteWriter* w) {
  w->Bool(x.has_value());
  w->F64(x.value_or(0));
}

std::optional<double> ReadOptional(ByteReader* r) {
  const bool has = r->Bool();
  const double x = r->F64();
  return has ? std::optional<double>(x) : std::nullopt;
}

void WriteOutcome(const EpisodeOutcome& o, ByteWriter* w) {
  w->I64(o.index);
  w->Str(o.failure);
  w->U64(o.seed);
  for (double x : {o.onset, o.start[0], o.start[1], o.start[2]}) w->F64(x);
  w->Str(o.outcome);
  for (double x : {o.end_time, o.collision_time, o.min_clearance}) w->F64(x);
  for (int n : {o.periods, o.stopped_periods, o.toggles, o.no_safe_action, o.fallback}) w->I64(n);
  w->Str(o.last_rule);
}

EpisodeOutcome ReadOutcome(ByteReader* r) {
  EpisodeOutcome o;
  o.index = r->Int();
  o.failure = r->Str();
  o.seed = r->U64();
  for (double* x : {&o.onset, &o.start[0], &o.start[1], &o.start[2]}) *x = r->F64();
  o.outcome = r->Str();
  for (double* x : {&o.end_time, &o.collision_time, &o.min_clearance}) *x = r->F64();
  for (int* n : {&o.periods, &o.stopped_periods, &o.toggles, &o.no_safe_action, &o.fallback})
    *n = r->Int();
  o.last_rule = r->Str();
  return o;
}

std::string EncodeEpisodeAudit(const EpisodeAudit& e) {
  ByteWriter w;
  w.Str(e.failure);
  for (bool b : {e.collided, e.reached_goal, e.stuck}) w.Bool(b);
  WriteOutcome(e.outcome, &w);
  w.U64(e.tubes.size());
  for (const auto& [name, pairs] : e.tubes) {
    w.Str(name);
    w.U64(pairs.size());
    for (const auto& [pair, rate] : pairs) {
      w.Str(pair.first);
      w.Str(pair.second);
      WriteRate(rate, &w);
    }
  }
  for (const auto& scheme : e.misses) {
    w.U64(scheme.size());
    for (const auto& [failure, rate] : scheme) {
      w.Str(failure);
      WriteRate(rate, &w);
    }
  }
  for (double x : e.size_sum) w.F64(x);
  w.I64(e.windows);
  for (const Rate* r : {&e.held, &e.fresh, &e.false_alarms, &e.tree_false_alarms}) {
    WriteRate(*r, &w);
  }
  for (const auto* counts : {&e.level_covered, &e.level_size}) {
    for (const auto& v : *counts) {
      w.U64(v.size());
      for (long n : v) w.I64(n);
    }
  }
  WriteOptional(e.set_delay, &w);
  WriteOptional(e.detection_delay, &w);
  return w.Take();
}

EpisodeAudit DecodeEpisodeAudit(const std::string& bytes, const std::string& source) {
  ByteReader r(bytes, source);
  EpisodeAudit e;
  e.failure = r.Str();
  for (bool* b : {&e.collided, &e.reached_goal, &e.stuck}) *b = r.Bool();
  e.outcome = ReadOutcome(&r);
  for (std::size_t t = 0, tubes = r.Count(16); t < tubes; ++t) {
    auto& pairs = e.tubes[r.Str()];
    for (std::size_t p = 0, n = r.Count(32); p < n; ++p) {
      std::string controller = r.Str(), failure = r.Str();
      pairs[{std::move(controller), std::move(failure)}] = ReadRate(&r);
    }
  }
  for (auto& scheme : e.misses) {
    for (std::size_t f = 0, n = r.Count(24); f < n; ++f) {
      std::string failure = r.Str();
      scheme[std::move(failure)] = ReadRate(&r);
    }
  }
  for (double& x : e.size_sum) x = r.F64();
  e.windows = r.I64();
  for (Rate* rate : {&e.held, &e.fresh, &e.false_alarms, &e.tree_false_alarms}) {
    *rate = ReadRate(&r);
  }
  for (auto* counts : {&e.level_covered, &e.level_size}) {
    for (auto& v : *counts) {
      v.resize(r.Count(8));
      for (long& n : v) n = r.I64();
    }
  }
  e.set_delay = ReadOptional(&r);
  e.detection_delay = ReadOptional(&r);
  r.End();
  return e;
}

// What the audited episodes depend on besides the model, for the record of a resumed run.
std::string AuditRunId(const sim::Scenario& scenario, const AuditOptions& options, double alpha) {
  // "record 2": EncodeEpisodeAudit's layout with the tree's own false alarms.
  std::string id = " audit record 2 scenario " + scenario.digest + " episodes " +
                   std::to_string(options.episodes) + " seed " + std::to_string(options.seed) +
                   " mode " + std::to_string(static_cast<int>(options.mode)) + " uncertainty " +
                   std::to_string(static_cast<int>(options.uncertainty)) + " alpha " +
                   FormatDouble(alpha) + " safety check " +
                   ToString(options.safety_check.value_or(scenario.recovery.safety_check)) +
                   " tubes";
  for (const auto& [name, bounds] : options.tubes) id += " " + name;
  return id + (options.replay_dir.empty() ? "" : " replays " + options.replay_dir);
}

}  // namespace

bool AuditOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (episodes < 1) return fail("episodes must be >= 1, got " + std::to_string(episodes));
  if (plausible_alpha != 0 && !(plausible_alpha > 0 && plausible_alpha < 1)) {
    return fail("plausible_alpha must be in (0, 1), got " + FormatDouble(plausible_alpha));
  }
  return true;
}

AuditReport RunAudit(const sim::Scenario& scenario, const Model& model,
                     const AuditOptions& options) {
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), "invalid audit options: " << why);
  const double a =
      options.plausible_alpha > 0 ? options.plausible_alpha : scenario.recovery.plausible_alpha;
  std::array<std::vector<std::vector<double>>, 2> q;
  std::array<std::vector<std::vector<std::vector<double>>>, 2> q_grid;
  for (int s = 0; s < 2; ++s) {
    q[s] = model.plausible().Thresholds(kSchemes[s], a);
    for (double level : kLevels)
      q_grid[s].push_back(model.plausible().Thresholds(kSchemes[s], level));
  }
  const std::vector<std::string>& labels = model.tree().label_names();
  JobListOptions jobs;
  jobs.name = "audit";
  jobs.threads = options.threads;
  jobs.record = options.record;
  jobs.record.run_id += AuditRunId(scenario, options, a);
  jobs.describe = [&](std::size_t i) {
    return "episode " + std::to_string(i) + ", failure " + labels[i % labels.size()];
  };
  if (options.progress) {
    jobs.progress = [&](std::size_t done, std::size_t total) {
      options.progress(static_cast<int>(done), static_cast<int>(total));
    };
  }
  const std::vector<std::string> encoded = RunJobList(
      options.episodes,
      [&](std::size_t i) {
        const std::string& failure = labels[i % labels.size()];
        // A seed stream of its own: never a training or calibration seed.
        const std::uint64_t seed = sim::DeriveSeed(options.seed ^ 0xA0D17A0D17ull, i);
        const sim::EpisodeOptions eo = RunTimeEpisodeOptions(scenario, failure, seed);
        RecoveryOptions ro;
        ro.mode = options.mode;
        ro.uncertainty = options.uncertainty;
        ro.plausible_alpha = a;
        ro.safety_check = options.safety_check;
        RecoveryLoop loop(scenario, model, ro);
        const sim::EpisodeResult r = sim::RunEpisode(scenario, loop, eo);
        EpisodeAudit out;
        out.failure = failure;
        out.collided = r.collided;
        out.reached_goal = r.reached_goal;
        out.stuck = r.ended_stuck;
        out.outcome = OutcomeOf(static_cast<int>(i), eo, r, loop, out.stuck);
        if (!options.replay_dir.empty() && !r.reached_goal) {
          WriteReplay(options.replay_dir, scenario, out.outcome, r, loop, model);
        }
        AuditTubes(scenario, r, eo.onset, options.tubes, &out);
        AuditEvidence(scenario, model, loop.decisions(), eo.onset, failure, q, q_grid, &out);
        return EncodeEpisodeAudit(out);
      },
      jobs);
  std::vector<EpisodeAudit> audits;
  for (std::size_t i = 0; i < encoded.size(); ++i)
    audits.push_back(DecodeEpisodeAudit(encoded[i], "audit job " + std::to_string(i)));

  AuditReport rep;
  rep.episodes = options.episodes;
  rep.plausible_alpha = a;
  rep.false_alarm_target = scenario.recovery.false_alarm;
  rep.levels.assign(std::begin(kLevels), std::end(kLevels));
  long windows = 0;
  std::array<std::vector<long>, 2> covered, size;
  for (int s = 0; s < 2; ++s) {
    covered[s].assign(rep.levels.size(), 0);
    size[s].assign(rep.levels.size(), 0);
  }
  for (const auto& e : audits) {
    rep.collided += e.collided;
    rep.reached_goal += e.reached_goal;
    rep.stuck += e.stuck;
    rep.outcomes.push_back(e.outcome);
    for (const auto& [name, pairs] : e.tubes) {
      for (const auto& [pair, r] : pairs) Merge(&rep.tube_violations[name][pair], r);
    }
    for (int s = 0; s < 2; ++s) {
      for (const auto& [f, r] : e.misses[s]) Merge(&rep.set_misses[s][f], r);
      rep.mean_set_size[s] += e.size_sum[s];
      for (std::size_t g = 0; g < rep.levels.size(); ++g) {
        covered[s][g] += e.level_covered[s][g];
        size[s][g] += e.level_size[s][g];
      }
    }
    windows += e.windows;
    Merge(&rep.held_misses, e.held);
    Merge(&rep.fresh_misses, e.fresh);
    Merge(&rep.false_alarms, e.false_alarms);
    Merge(&rep.tree_false_alarms, e.tree_false_alarms);
    if (e.failure != "nominal") {
      rep.set_delays[e.failure].push_back(e.set_delay.value_or(kInf));
      rep.detection_delays[e.failure].push_back(e.detection_delay.value_or(kInf));
    }
  }
  for (int s = 0; s < 2; ++s) {
    rep.mean_set_size[s] /= std::max<long>(1, windows);
    for (std::size_t g = 0; g < rep.levels.size(); ++g) {
      rep.level_coverage[s].push_back(static_cast<double>(covered[s][g]) /
                                      std::max<long>(1, windows));
      rep.level_size[s].push_back(static_cast<double>(size[s][g]) / std::max<long>(1, windows));
    }
  }
  // Stated levels exceeded beyond their interval.
  for (const auto& [name, bounds] : options.tubes) {
    const double level = bounds.estimator() == reach::Estimator::kMax ? 0 : bounds.alpha();
    rep.tube_alpha[name] = level;
    const Rate& all = rep.tube_violations[name][{"*", "*"}];
    if (level > 0 && all.n > 0 && all.Wilson().lo > level) {
      rep.exceeded.push_back("tubes (" + name + "): " + std::to_string(all.k) + " of " +
                             std::to_string(all.n) + " plans left their tube, level " +
                             FormatDouble(level));
    }
    // The joint tubes' level holds for every pair on its own (calibrated per pair and plan
    // class): a pair beyond it is flagged too. The per-step estimator states no level per plan.
    if (bounds.estimator() != reach::Estimator::kJointConformal) continue;
    for (const auto& [pair, r] : rep.tube_violations[name]) {
      if (pair.first == "*" || r.n == 0 || !(r.Wilson().lo > level)) continue;
      rep.exceeded.push_back("tubes (" + name + ") of " + pair.first + "/" + pair.second + ": " +
                             std::to_string(r.k) + " of " + std::to_string(r.n) +
                             " plans left their tube, level " + FormatDouble(level));
    }
  }
  for (int s = 0; s < 2; ++s) {
    for (const auto& [f, r] : rep.set_misses[s]) {
      if (r.n > 0 && r.Wilson().lo > a) {
        rep.exceeded.push_back(std::string("plausible sets (") + ToString(kSchemes[s]) + ") miss " +
                               f + " in " + std::to_string(r.k) + " of " + std::to_string(r.n) +
                               " windows, level " + FormatDouble(a));
      }
    }
  }
  if (rep.false_alarms.n > 0 && rep.false_alarms.Wilson().lo > rep.false_alarm_target) {
    rep.exceeded.push_back("false alarms: " + std::to_string(rep.false_alarms.k) + " of " +
                           std::to_string(rep.false_alarms.n) +
                           " periods before the onset, "
                           "target " +
                           FormatDouble(rep.false_alarm_target));
  }
  return rep;
}

namespace {

std::string Percent(const Rate& r) {
  if (r.n == 0) return "-";
  const Interval i = r.Wilson();
  std::ostringstream os;
  os << std::fixed << std::setprecision(3) << i.value << " [" << i.lo << ", " << i.hi << "] ("
     << r.k << "/" << r.n << ")";
  return os.str();
}

// Median, 95th percentile and the share within `target` of delays (+inf: never).
std::string Delays(std::vector<double> d, double target) {
  if (d.empty()) return "-";
  std::sort(d.begin(), d.end());
  auto fmt = [](double v) {
    if (!std::isfinite(v)) return std::string("never");
    std::ostringstream os;
    os << std::fixed << std::setprecision(1) << v;
    return os.str();
  };
  long within = 0;
  for (double v : d) within += v <= target + 1e-9;
  std::ostringstream os;
  os << "median " << fmt(d[d.size() / 2]) << " s, p95 " << fmt(d[d.size() * 95 / 100])
     << " s; within " << fmt(target) << " s: " << Percent({within, static_cast<long>(d.size())});
  return os.str();
}

bool SteeringFamily(const sim::Scenario& scenario, const std::string& failure) {
  const mpc::FailureModel m = scenario.ModelOf(failure);
  return m.wind_x() == 0 && m.wind_y() == 0 && m.yaw_drift() == 0 && m.traction() == 1;
}

}  // namespace

std::string AuditMarkdown(const sim::Scenario& scenario, const AuditReport& r,
                          const AuditOptions& options) {
  std::ostringstream md;
  md << "# Audit: " << scenario.name << "\n\n"
     << r.episodes << " fresh episodes (failure labels in turn, onset uniform in ["
     << FormatDouble(scenario.training.onset[0]) << ", " << FormatDouble(scenario.training.onset[1])
     << "] s, seeds never used in training or calibration), policy "
     << ToString(PolicyOf(options.mode, options.uncertainty)) << ", safety check "
     << ToString(options.safety_check.value_or(scenario.recovery.safety_check))
     << ". Rates with Wilson 95% intervals.\n\n"
     << "Outcomes: " << r.collided << " collided, " << r.reached_goal << " reached the goal, "
     << r.stuck << " ended stuck (stopped for the last " << sim::kStuckSeconds << " s).\n\n";
  md << "## Deviation tubes\n\nShare of deployed plans that leave their tube at some step while "
        "their controller stays deployed and their failure acts.\n\n"
     << "| estimator | stated level | all plans | worst pair |\n|---|---|---|---|\n";
  for (const auto& [name, pairs] : r.tube_violations) {
    std::string worst = "-";
    double worst_rate = -1;
    for (const auto& [pair, rate] : pairs) {
      if (pair.first == "*" || rate.n < 20) continue;
      const double v = static_cast<double>(rate.k) / rate.n;
      if (v > worst_rate) {
        worst_rate = v;
        worst = pair.first + "/" + pair.second + " " + Percent(rate);
      }
    }
    const double level = r.tube_alpha.count(name) ? r.tube_alpha.at(name) : 0;
    md << "| " << name << " | " << (level > 0 ? FormatDouble(level) : std::string("none")) << " | "
       << Percent(pairs.count({"*", "*"}) ? pairs.at({"*", "*"}) : Rate{}) << " | " << worst
       << " |\n";
  }
  md << "\n## Plausible sets\n\nMiscoverage level " << FormatDouble(r.plausible_alpha)
     << " per failure; the share of clean windows whose true failure is not in the set.\n\n"
     << "| failure | kNN (calibrated) | boundary (calibrated) |\n|---|---|---|\n";
  for (const auto& [f, rate] : r.set_misses[0]) {
    const auto b = r.set_misses[1].find(f);
    md << "| " << f << " | " << Percent(rate) << " | "
       << (b == r.set_misses[1].end() ? "-" : Percent(b->second)) << " |\n";
  }
  md << "\nMean set size: kNN " << std::fixed << std::setprecision(2) << r.mean_set_size[0]
     << ", boundary " << r.mean_set_size[1] << " labels.\n\n"
     << "The loop's own set (" << ToString(options.uncertainty)
     << ") misses the true failure in clean windows " << Percent(r.fresh_misses)
     << " and, held, in windows that span a switch " << Percent(r.held_misses) << ".\n\n"
     << "Coverage against mean set size (audit-sets.csv, audit-sets.svg):\n\n"
     << "| miscoverage | kNN coverage | kNN size | boundary coverage | boundary size |\n"
     << "|---|---|---|---|---|\n";
  for (std::size_t g = 0; g < r.levels.size(); ++g) {
    md << "| " << FormatDouble(r.levels[g]) << " | " << std::setprecision(3)
       << r.level_coverage[0][g] << " | " << std::setprecision(2) << r.level_size[0][g] << " | "
       << std::setprecision(3) << r.level_coverage[1][g] << " | " << std::setprecision(2)
       << r.level_size[1][g] << " |\n";
  }
  md << "\n## Monitor\n\nFalse alarms (a failure detected in a period before the onset): "
     << Percent(r.false_alarms) << ", target " << FormatDouble(r.false_alarm_target)
     << "; the tree's own label at the clean windows before the onset: "
     << Percent(r.tree_false_alarms) << " (recovery.detection_confirm "
     << scenario.recovery.detection_confirm << ").\n\n"
     << "| failure | onset to the failure in the plausible set | onset to its detection |\n"
     << "|---|---|---|\n";
  for (const auto& [f, d] : r.set_delays) {
    const double target = SteeringFamily(scenario, f) ? 3.0 : 1.5;
    md << "| " << f << " | " << Delays(d, target) << " | "
       << Delays(r.detection_delays.at(f), target) << " |\n";
  }
  md << "\n## Stated levels exceeded beyond their interval\n\n";
  if (r.exceeded.empty()) md << "None.\n";
  for (const auto& e : r.exceeded) md << "- " << e << "\n";
  return md.str();
}

std::string AuditCsv(const AuditReport& r) {
  std::ostringstream os;
  os << "metric,scope,k,n,rate,lo,hi,level\n";
  auto row = [&](const std::string& metric, const std::string& scope, const Rate& rate,
                 double level) {
    const Interval i = rate.Wilson();
    os << metric << ',' << scope << ',' << rate.k << ',' << rate.n << ','
       << (rate.n ? FormatDouble(i.value) : "") << ',' << (rate.n ? FormatDouble(i.lo) : "") << ','
       << (rate.n ? FormatDouble(i.hi) : "") << ',' << (level > 0 ? FormatDouble(level) : "")
       << '\n';
  };
  for (const auto& [name, pairs] : r.tube_violations) {
    const double level = r.tube_alpha.count(name) ? r.tube_alpha.at(name) : 0;
    for (const auto& [pair, rate] : pairs) {
      row("tube_violation_" + name, pair.first == "*" ? "all" : pair.first + "/" + pair.second,
          rate, level);
    }
  }
  for (int s = 0; s < 2; ++s) {
    for (const auto& [f, rate] : r.set_misses[s]) {
      row(std::string("set_miss_") + ToString(kSchemes[s]), f, rate, r.plausible_alpha);
    }
  }
  row("set_miss_loop", "fresh", r.fresh_misses, r.plausible_alpha);
  row("set_miss_loop", "held", r.held_misses, r.plausible_alpha);
  row("false_alarm", "before_onset", r.false_alarms, r.false_alarm_target);
  row("false_alarm_tree", "clean_before_onset", r.tree_false_alarms, r.false_alarm_target);
  row("collision", "episodes", {r.collided, r.episodes}, 0);
  row("goal", "episodes", {r.reached_goal, r.episodes}, 0);
  row("stuck", "episodes", {r.stuck, r.episodes}, 0);
  return os.str();
}

std::string AuditSetsCsv(const AuditReport& r) {
  std::ostringstream os;
  os << "scheme,alpha,coverage,mean_set_size\n";
  for (int s = 0; s < 2; ++s) {
    for (std::size_t g = 0; g < r.levels.size(); ++g) {
      os << ToString(kSchemes[s]) << ',' << FormatDouble(r.levels[g]) << ','
         << FormatDouble(r.level_coverage[s][g]) << ',' << FormatDouble(r.level_size[s][g]) << '\n';
    }
  }
  return os.str();
}

std::string AuditEpisodesCsv(const AuditReport& r) {
  std::ostringstream os;
  os << "episode,failure,seed,onset,start_x,start_y,start_theta,outcome,end_time,collision_time,"
        "min_clearance,periods,stopped_periods,toggles,no_safe_action,fallback,last_rule\n";
  for (const EpisodeOutcome& o : r.outcomes) {
    os << o.index << ',' << o.failure << ',' << o.seed << ',' << FormatCell(o.onset) << ','
       << FormatDouble(o.start[0]) << ',' << FormatDouble(o.start[1]) << ','
       << FormatDouble(o.start[2]) << ',' << o.outcome << ',' << FormatDouble(o.end_time) << ','
       << (o.collision_time >= 0 ? FormatDouble(o.collision_time) : std::string()) << ','
       << FormatDouble(o.min_clearance) << ',' << o.periods << ',' << o.stopped_periods << ','
       << o.toggles << ',' << o.no_safe_action << ',' << o.fallback << ',' << o.last_rule << '\n';
  }
  return os.str();
}

std::string AuditSetsSvg(const AuditReport& r, const std::string& title) {
  double max_size = 1;
  for (const auto& v : r.level_size) {
    for (double x : v) max_size = std::max(max_size, x);
  }
  SvgCanvas canvas(0, std::ceil(max_size), 0.5, 1.0, 700, 400);
  canvas.Title(title);
  canvas.AxisLabels("mean plausible-set size [labels]", "coverage of the true failure");
  const std::array<SvgStyle, 2> styles{SvgStyle{"#1f77b4", "#1f77b4", 2, 1, ""},
                                       SvgStyle{"#d62728", "#d62728", 2, 1, ""}};
  for (int s = 0; s < 2; ++s) {
    std::vector<std::pair<double, double>> line;
    for (std::size_t g = 0; g < r.levels.size(); ++g) {
      line.emplace_back(r.level_size[s][g], r.level_coverage[s][g]);
      canvas.Marker(r.level_size[s][g], r.level_coverage[s][g], 3, styles[s]);
    }
    canvas.Polyline(line, styles[s]);
    canvas.LegendEntry(std::string(ToString(kSchemes[s])) + " (calibrated)", styles[s]);
  }
  return canvas.ToString();
}

}  // namespace dtmr::recovery
