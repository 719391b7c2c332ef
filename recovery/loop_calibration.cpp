#include "recovery/loop_calibration.hpp"

#include <algorithm>
#include <map>
#include <tuple>

#include "common/byte_stream.hpp"
#include "common/exact_double.hpp"
#include "common/reservoir.hpp"
#include "common/throw.hpp"
#include "reach/deviation_bounds.hpp"
#include "recovery/evidence.hpp"
#include "recovery/recovery_loop.hpp"
#include "recovery/training_episode.hpp"
#include "sim/random.hpp"
#include "sim/runner.hpp"

namespace dtmr::recovery {

namespace {

// One drawn window: its cell and the true label's score.
struct CellScore {
  int controller = 0, label = 0;
  double score = 0;
};

struct EpisodeScores {
  long windows = 0;
  std::vector<CellScore> drawn;  // one per cell the episode visited, in cell order
};

// The clean labelled windows of one loop episode, one drawn per (controller, true label) cell.
EpisodeScores DrawWindows(const sim::Scenario& scenario, const Model& model, Uncertainty scheme,
                          const std::vector<DecisionRecord>& decisions, double onset,
                          const std::string& failure, std::uint64_t seed) {
  const double window = model.deviation_steps() * scenario.dt;
  const int nominal = model.LabelCode("nominal"), acting = model.LabelCode(failure);
  struct Draw {
    const DecisionRecord* record = nullptr;
    long seen = 0;
  };
  std::map<std::pair<int, int>, Draw> draws;
  std::uint64_t rng = seed;
  EpisodeScores out;
  for (const DecisionRecord& d : decisions) {
    if (d.evidence != EvidenceSource::kFresh) continue;
    const int y = WindowLabel(d.t, window, onset, nominal, acting);
    if (y < 0) continue;
    ++out.windows;
    Draw& draw = draws[{model.ControllerCode(d.alpha_controller), y}];
    ++draw.seen;
    if (ReservoirKeeps(&rng, static_cast<std::uint64_t>(draw.seen))) draw.record = &d;
  }
  std::vector<double> scores(model.tree().num_labels());
  for (const auto& [cell, draw] : draws) {
    const auto [c, y] = cell;
    DTMR_THROW_UNLESS(c >= 0, "window of a controller the model does not know: "
                                  << draw.record->alpha_controller);
    LabelScores(scheme, model.knn(), model.set_boundary(), draw.record->alpha.data(), c,
                scores.data());
    out.drawn.push_back({c, y, scores[y]});
  }
  return out;
}

std::string Encode(const EpisodeScores& e) {
  ByteWriter w;
  w.I64(e.windows);
  w.U64(e.drawn.size());
  for (const CellScore& s : e.drawn) {
    w.I64(s.controller);
    w.I64(s.label);
    w.F64(s.score);
  }
  return w.Take();
}

EpisodeScores Decode(const std::string& bytes, const std::string& source) {
  ByteReader r(bytes, source);
  EpisodeScores e;
  e.windows = r.I64();
  const std::uint64_t n = r.U64();
  for (std::uint64_t i = 0; i < n; ++i) {
    CellScore s;
    s.controller = r.Int();
    s.label = r.Int();
    s.score = r.F64();
    e.drawn.push_back(s);
  }
  r.End();
  return e;
}

}  // namespace

bool LoopCalibrationOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (episodes < 1) return fail("episodes must be >= 1, got " + std::to_string(episodes));
  if (schemes.empty()) return fail("at least one scheme is needed");
  for (std::size_t i = 0; i < schemes.size(); ++i) {
    if (std::count(schemes.begin(), schemes.end(), schemes[i]) > 1) {
      return fail(std::string("scheme ") + ToString(schemes[i]) + " named twice");
    }
  }
  return true;
}

std::vector<LoopCalibrationSummary> RunLoopCalibration(const sim::Scenario& scenario,
                                                       const Model& model,
                                                       const LoopCalibrationOptions& options) {
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), "invalid loop calibration options: " << why);
  const std::vector<std::string>& labels = model.tree().label_names();
  const std::size_t per_scheme = static_cast<std::size_t>(options.episodes);
  JobListOptions jobs;
  jobs.name = "calibrate";
  jobs.threads = options.threads;
  jobs.record = options.record;
  jobs.record.run_id += " loop calibration 1 scenario " + scenario.digest + " episodes " +
                        std::to_string(options.episodes) + " seed " + std::to_string(options.seed) +
                        " safety check " +
                        ToString(options.safety_check.value_or(scenario.recovery.safety_check));
  for (Uncertainty s : options.schemes) jobs.record.run_id += std::string(" ") + ToString(s);
  auto scheme_of = [&](std::size_t i) { return options.schemes[i / per_scheme]; };
  jobs.describe = [&](std::size_t i) {
    return std::string("scheme ") + ToString(scheme_of(i)) + ", episode " +
           std::to_string(i % per_scheme) + ", failure " + labels[(i % per_scheme) % labels.size()];
  };
  if (options.progress) {
    jobs.progress = [&](std::size_t done, std::size_t total) {
      options.progress(static_cast<int>(done), static_cast<int>(total));
    };
  }
  const std::vector<std::string> encoded = RunJobList(
      per_scheme * options.schemes.size(),
      [&](std::size_t i) {
        const std::size_t episode = i % per_scheme;
        const std::string& failure = labels[episode % labels.size()];
        // A stream of its own (the audit's is seed ^ 0xA0D17A0D17): never a training,
        // calibration or audit seed. The same episodes for every scheme.
        const std::uint64_t seed = sim::DeriveSeed(options.seed ^ 0xCA11B4A7E5ull, episode);
        const sim::EpisodeOptions eo = RunTimeEpisodeOptions(scenario, failure, seed);
        RecoveryOptions ro;
        ro.mode = Mode::kFull;
        ro.uncertainty = scheme_of(i);
        ro.safety_check = options.safety_check;
        RecoveryLoop loop(scenario, model, ro);
        sim::RunEpisode(scenario, loop, eo);
        return Encode(DrawWindows(scenario, model, ro.uncertainty, loop.decisions(), eo.onset,
                                  failure, sim::DeriveSeed(seed, 1)));
      },
      jobs);

  const int num_controllers = static_cast<int>(model.tree().controller_names().size());
  const int num_labels = model.tree().num_labels();
  const double a = scenario.recovery.plausible_alpha;
  const long needed = reach::MinimumCalibrationSize(a);
  std::vector<LoopCalibrationSummary> out;
  for (std::size_t s = 0; s < options.schemes.size(); ++s) {
    LoopCalibrationSummary sum;
    sum.scheme = options.schemes[s];
    sum.scores.episodes = options.episodes;
    sum.scores.seed = options.seed;
    sum.scores.scores.assign(num_controllers, std::vector<std::vector<double>>(num_labels));
    for (std::size_t e = 0; e < per_scheme; ++e) {
      const std::size_t i = s * per_scheme + e;
      const EpisodeScores scores = Decode(encoded[i], "calibrate job " + std::to_string(i));
      sum.windows += scores.windows;
      for (const CellScore& c : scores.drawn) {
        DTMR_THROW_UNLESS(c.controller >= 0 && c.controller < num_controllers && c.label >= 0 &&
                              c.label < num_labels,
                          "calibrate job " << i << ": cell (" << c.controller << ", " << c.label
                                           << ") out of range");
        sum.scores.scores[c.controller][c.label].push_back(c.score);
      }
    }
    for (auto& per_controller : sum.scores.scores) {
      for (auto& v : per_controller) std::sort(v.begin(), v.end());
    }
    // What the loop scores change at the scenario's level.
    PlausibleSetCalibration with = model.plausible();
    with.AddLoopRound(sum.scheme, sum.scores);
    const auto before = model.plausible().Thresholds(sum.scheme, a);
    const auto after = with.Thresholds(sum.scheme, a);
    for (int c = 0; c < num_controllers; ++c) {
      for (int l = 0; l < num_labels; ++l) {
        sum.cells_raised += after[c][l] > before[c][l];
        sum.cells_lowered += after[c][l] < before[c][l];
        sum.cells_calibrated += static_cast<long>(sum.scores.scores[c][l].size()) >= needed;
      }
    }
    out.push_back(std::move(sum));
  }
  return out;
}

}  // namespace dtmr::recovery
