#pragma once
// The checker tests' corpus (written once per build by make_corpus, the proofs_corpus fixture):
// certificates of three test scenarios with their trusted inputs, bounds and an independent
// re-run of their reference runs.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "proofs/checker.hpp"
#include "reach/rational.hpp"
#include "sim/scenario.hpp"
#include "verify/certifier.hpp"

namespace dtmr::proofs::testing {

namespace fs = std::filesystem;
using nlohmann::json;

struct Corpus {
  std::string name;
  fs::path dir;
  sim::Scenario scenario;
  std::vector<std::string> files, certificates;  // cert/certificates/*.json and their texts
  std::string trusted_text, bounds_text;
  TrustedInputs trusted;
  TrustedBounds bounds;
  std::map<std::pair<std::string, std::string>, std::vector<verify::ReferenceStep>> replay;
};

inline fs::path CorpusDir() {
  return fs::path(DTMR_BINARY_DIR) / "tests" / "proofs" / "corpus";
}

inline double Exact(const json& rational) {
  mpq_class q;
  EXPECT_TRUE(reach::ParseRational(rational.get<std::string>(), &q));
  return q.get_d();  // exact: the corpus writes the rationals of doubles
}

inline Corpus LoadCorpus(const std::string& name, const std::string& scenario_file) {
  Corpus c;
  c.name = name;
  c.dir = CorpusDir() / name;
  c.scenario = sim::LoadScenario(std::string(DTMR_SOURCE_DIR) + "/" + scenario_file);
  for (const auto& e : fs::directory_iterator(c.dir / "cert" / "certificates"))
    c.files.push_back(e.path().string());
  std::sort(c.files.begin(), c.files.end());
  for (const auto& f : c.files) c.certificates.push_back(ReadFileToString(f));
  c.trusted_text = ReadFileToString(c.dir / "trusted.json");
  c.bounds_text = ReadFileToString(c.dir / "bounds.json");
  std::string error;
  EXPECT_TRUE(ParseTrustedInputs(c.trusted_text, &c.trusted, &error)) << error;
  EXPECT_TRUE(ParseTrustedBounds(c.bounds_text, &c.bounds, &error)) << error;
  if (fs::exists(c.dir / "replay.json")) {
    for (const auto& p : json::parse(ReadFileToString(c.dir / "replay.json"))) {
      auto& run = c.replay[{p["controller"], p["failure"]}];
      for (std::size_t k = 0; k < p["states"].size(); ++k) {
        verify::ReferenceStep s;
        const auto& x = p["states"][k];
        s.observed = mpc::State(Exact(x[0]), Exact(x[1]), Exact(x[2]));
        for (const auto& q : p["plans"][k]) s.plan.push_back({Exact(q[0]), Exact(q[1])});
        run.push_back(std::move(s));
      }
    }
  }
  return c;
}

inline const Corpus& PaperSim() {
  static const Corpus c = LoadCorpus("paper_sim", "scenarios/paper_sim.yaml");
  return c;
}
inline const Corpus& Diamonds() {
  static const Corpus c = LoadCorpus("diamonds", "tests/proofs/data/diamonds.yaml");
  return c;
}
inline const Corpus& NonConvex() {
  static const Corpus c = LoadCorpus("nonconvex", "tests/proofs/data/nonconvex.yaml");
  return c;
}

// Why a certificate is not the one its claimed pair's replayed reference run gives ("" if it is).
inline std::string ReplayMismatch(const Corpus& c, const std::string& text) {
  try {
    const json st = json::parse(text).at("statement");
    const auto run = c.replay.find({st.at("controller"), st.at("failure")});
    if (run == c.replay.end()) return "no reference run of this pair";
    return verify::MatchCertificate(text, c.scenario, run->second);
  } catch (const json::exception& e) {
    return e.what();
  }
}

inline bool Valid(const Corpus& c, const std::string& text) {
  return CheckCertificate(text, &c.trusted, &c.bounds).status == CheckStatus::kValid;
}

}  // namespace dtmr::proofs::testing
