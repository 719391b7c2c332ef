// The checker tests' corpus, generated once per build by a ctest fixture (proofs_corpus): for each
// test scenario its bounds, trusted.json, a certify run (cert/) and an independent re-run of its
// reference runs (replay.json: the states at every step and the plans at the certified steps, what
// `dtmr certify --replay` re-solves). The work is skipped when the stamp says that this program
// and the scenario files are unchanged.
//   make_corpus OUT_DIR SOURCE_DIR
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "proofs/sha256.hpp"
#include "reach/rational.hpp"
#include "tests/verify/episodes.hpp"
#include "verify/certifier.hpp"

namespace {

namespace fs = std::filesystem;
using namespace dtmr;
using nlohmann::json;

struct Corpus {
  const char* name;
  const char* scenario;  // relative to the source directory
  reach::TubeFrame frame;
  reach::FootprintShape footprint;
  int stride;
  bool replay;
};

const Corpus kCorpora[] = {
    {"paper_sim", "scenarios/paper_sim.yaml", reach::TubeFrame::kAxes, reach::FootprintShape::kDisc,
     20, false},
    {"diamonds", "tests/proofs/data/diamonds.yaml", reach::TubeFrame::kAxes,
     reach::FootprintShape::kSquare, 10, true},
    {"nonconvex", "tests/proofs/data/nonconvex.yaml", reach::TubeFrame::kPlanChord,
     reach::FootprintShape::kDisc, 10, true},
};

json Replay(const sim::Scenario& scenario, int stride) {
  json pairs = json::array();
  for (const auto& c : verify::CertifiedControllers(scenario)) {
    for (const auto& f : scenario.FailureNames(true)) {
      const auto run = verify::RunReference(scenario, c, f, 1);
      json states = json::array(), plans = json::array();
      for (std::size_t k = 0; k < run.size(); ++k) {
        const auto& x = run[k].observed;
        states.push_back({reach::ExactRationalString(x[0]), reach::ExactRationalString(x[1]),
                          reach::ExactRationalString(x[2])});
        json plan = json::array();
        for (const auto& p : k % stride ? std::vector<geometry::Point2>{} : run[k].plan)
          plan.push_back({reach::ExactRationalString(p.x), reach::ExactRationalString(p.y)});
        plans.push_back(std::move(plan));
      }
      pairs.push_back({{"controller", c}, {"failure", f}, {"states", states}, {"plans", plans}});
    }
  }
  return pairs;
}

void Generate(const Corpus& corpus, const fs::path& source, const fs::path& out) {
  const sim::Scenario scenario = sim::LoadScenario((source / corpus.scenario).string());
  const auto recorders = verify::testing::RecordEpisodes(scenario, {corpus.frame}, 2, 20.0);
  reach::BoundsOptions bo;
  bo.frame = corpus.frame;
  const auto bounds = reach::DeviationBounds::Estimate(recorders[0], bo);
  const std::string bounds_text = bounds.ToJson();
  fs::create_directories(out);
  WriteFileAtomically(out / "bounds.json", bounds_text);
  WriteFileAtomically(out / "trusted.json", verify::TrustedInputsJson(scenario, bounds_text));
  verify::CertifyOptions co;
  co.stride = corpus.stride;
  co.footprint.shape = corpus.footprint;
  verify::Certify(scenario, bounds, co, (out / "cert").string());
  if (corpus.replay)
    WriteFileAtomically(out / "replay.json", Replay(scenario, corpus.stride).dump() + "\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: make_corpus OUT_DIR SOURCE_DIR\n";
    return 2;
  }
  const fs::path out(argv[1]), source(argv[2]);
  std::string stamp = proofs::Sha256Hex(ReadFileToString(fs::canonical("/proc/self/exe")));
  for (const auto& c : kCorpora) stamp += proofs::Sha256Hex(ReadFileToString(source / c.scenario));
  if (fs::exists(out / "stamp") && ReadFileToString(out / "stamp") == stamp) {
    std::cout << "corpus up to date in " << out << "\n";
    return 0;
  }
  fs::remove_all(out);
  for (const auto& c : kCorpora) {
    Generate(c, source, out / c.name);
    std::cout << "corpus " << c.name << " written\n";
  }
  WriteFileAtomically(out / "stamp", stamp);
  return 0;
}
