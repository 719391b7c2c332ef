// The checker against certificates that `dtmr certify` produces for the shipped scenario, against
// >= 1000 random single mutations of them, and against malformed input.
#include "proofs/checker.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "reach/reachable_set.hpp"
#include "sim/scenario.hpp"
#include "verify/certifier.hpp"

namespace dtmr::proofs {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Source {
  std::string name;
  std::vector<std::string> certificates;  // texts
  std::string trusted_text, bounds_text;
  TrustedInputs trusted;
  TrustedBounds bounds;
};

Source Certified(const std::string& name, const sim::Scenario& scenario, int stride) {
  Source c;
  c.name = name;
  verify::CampaignOptions co;
  co.episodes = 4;
  const auto bounds = reach::DeviationBounds::Estimate(verify::CollectDeviations(scenario, co), {});
  // Per process: ctest runs each test of this file as its own process, possibly in parallel.
  const fs::path dir =
      fs::temp_directory_path() / ("dtmr_corpus_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  verify::CertifyOptions opt;
  opt.stride = stride;
  const auto report = verify::Certify(scenario, bounds, opt, dir.string());
  EXPECT_TRUE(report.certificates_written) << report.note;
  for (const auto& s : report.steps) {
    if (!s.certificate.empty()) c.certificates.push_back(ReadFileToString(dir / s.certificate));
  }
  c.trusted_text = ReadFileToString(dir / "trusted_inputs.json");
  c.bounds_text = ReadFileToString(dir / "bounds.json");
  std::string error;
  EXPECT_TRUE(ParseTrustedInputs(c.trusted_text, &c.trusted, &error)) << error;
  EXPECT_TRUE(ParseTrustedBounds(c.bounds_text, &c.bounds, &error)) << error;
  fs::remove_all(dir);
  return c;
}

// The shipped scenario, and a variant whose obstacles are diamonds next to the route: with
// axis-aligned blocks nearly every safe pair is decided by bounding boxes, with diamonds many
// need a separating line, so the witnesses are exercised too.
const Source& Shipped() {
  static const Source source =
      Certified("paper_sim",
                sim::LoadScenario(std::string(DTMR_SOURCE_DIR) + "/scenarios/paper_sim.yaml"), 20);
  return source;
}

const Source& Diamonds() {
  static const Source source = [] {
    std::string yaml = ReadFileToString(std::string(DTMR_SOURCE_DIR) + "/scenarios/paper_sim.yaml");
    const auto begin = yaml.find("obstacles:");
    const auto end = yaml.find("failure_onset:");
    yaml.replace(begin, end - begin, R"(obstacles:
  - {name: d1, polygon: [[3.0, 1.1], [3.9, 2.0], [3.0, 2.9], [2.1, 2.0]]}
  - {name: d2, polygon: [[10.0, -1.6], [11.0, -0.6], [10.0, 0.4], [9.0, -0.6]]}
  - {name: d3, polygon: [[16.5, -2.5], [17.5, -1.5], [16.5, -0.5], [15.5, -1.5]]}
  - {name: d4, polygon: [[20.5, 3.3], [21.3, 4.1], [20.5, 4.9], [19.7, 4.1]]}
  - {name: tri, polygon: [[6.0, -4.5], [8.0, -4.5], [7.0, -3.6]]}
)");
    return Certified("diamonds", sim::ParseScenario(yaml, "diamonds.yaml"), 10);
  }();
  return source;
}

// The shipped scenario, and a variant whose obstacles are diamonds next to the route: with
// axis-aligned blocks nearly every safe pair is decided by bounding boxes, with diamonds many
// need a separating line, so the witnesses are exercised too.
std::vector<const Source*> GetCorpus() {
  return {&Shipped(), &Diamonds()};
}

TEST(Checker, EveryCertificateOfTheShippedScenarioIsValid) {
  for (const Source* source : GetCorpus()) {
    const Source& c = *source;
    ASSERT_GT(c.certificates.size(), 50u);
    int safe = 0, unsafe = 0, witnessed = 0;
    for (const auto& text : c.certificates) {
      const auto r = CheckCertificate(text, &c.trusted, &c.bounds);
      ASSERT_EQ(r.status, CheckStatus::kValid) << r.reason;
      (r.verdict == "safe" ? safe : unsafe)++;
      if (r.verdict == "safe" && !json::parse(text)["separations"].empty()) ++witnessed;
      EXPECT_EQ(CheckCertificate(text, nullptr, nullptr).status, CheckStatus::kValid);
    }
    EXPECT_GT(safe, 0);
    EXPECT_GT(unsafe, 0);
    std::cout << "[ checker  ] " << c.name << ": " << c.certificates.size()
              << " certificates valid (" << safe << " safe, " << witnessed
              << " of them with separating lines, " << unsafe << " unsafe)\n";
  }
}

reach::FT ToFt(const std::string& rational) {
  reach::FT x;
  std::istringstream is(rational);
  is >> x;
  return x;
}

// The exact verdict of the (possibly mutated) statement, recomputed by reach/ (the oracle).
std::string OracleVerdict(const json& cert) {
  auto d = [](const json& s) { return CGAL::to_double(ToFt(s.get<std::string>())); };
  std::vector<geometry::Point2> pred;
  std::vector<double> sx, sy;
  for (const auto& p : cert["prediction"]) pred.push_back({d(p[0]), d(p[1])});
  for (const auto& s : cert["sigma_x"]) sx.push_back(d(s));
  for (const auto& s : cert["sigma_y"]) sy.push_back(d(s));
  geometry::Polygon2 ws;
  for (const auto& p : cert["workspace"]) ws.push_back({d(p[0]), d(p[1])});
  std::vector<geometry::Polygon2> obs;
  for (const auto& o : cert["obstacles"]) {
    geometry::Polygon2 poly;
    for (const auto& p : o["polygon"]) poly.push_back({d(p[0]), d(p[1])});
    obs.push_back(poly);
  }
  const auto set = reach::ReachableSet::Build(pred, sx, sy, d(cert["robot_radius"]),
                                              ToFt(cert["chord_margin"]["value"]));
  const reach::ExactFreeSpace free_space(geometry::Map::Create(ws, obs));
  return reach::ToString(reach::CheckReachableSet(set, free_space).verdict);
}

class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : rng_(seed) {}
  int Int(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  double Double() { return std::uniform_real_distribution<double>(0, 1)(rng_); }

  // A different rational near or far from `text`.
  std::string Perturb(const std::string& text) {
    mpq_class q(text);
    q.canonicalize();
    mpq_class r = q;
    while (r == q) {
      switch (Int(0, 3)) {
        case 0: {  // add +-2^-k
          mpq_class e(1);
          e /= mpz_class(1) << Int(1, 60);
          r = q + (Int(0, 1) ? e : -e);
          break;
        }
        case 1: {  // scale by 1 +- 2^-k
          mpq_class e(1);
          e /= mpz_class(1) << Int(1, 40);
          r = q * (1 + (Int(0, 1) ? e : -e));
          break;
        }
        case 2:
          r = mpq_class(Int(-30, 30));
          break;
        default:
          r = -q;
          break;
      }
    }
    return r.get_str();
  }
  // A double-valued perturbation (keeps a prediction a double so the oracle can take it).
  std::string PerturbDouble(const std::string& text) {
    const double v = mpq_class(text).get_d();
    const double step = std::ldexp(1.0, -Int(1, 40));
    const double w = v + (Int(0, 1) ? step : -step) * (1 + Int(0, 7));
    mpq_class q;
    mpq_set_d(q.get_mpq_t(), w);
    return q.get_str();
  }

 private:
  std::mt19937_64 rng_;
};

bool Rejected(const CheckResult& r) {
  return r.status != CheckStatus::kValid;
}

TEST(Checker, TamperedCertificatesAreRejected) {
  const auto& corpus = GetCorpus();
  std::vector<int> witnessed;  // safe certificates of the diamond map with separating lines
  for (std::size_t i = 0; i < corpus[1]->certificates.size(); ++i) {
    const json j = json::parse(corpus[1]->certificates[i]);
    if (j["verdict"] == "safe" && !j["separations"].empty()) witnessed.push_back(int(i));
  }
  ASSERT_FALSE(witnessed.empty());
  Mutator m(20261213);
  std::map<std::string, int> total, rejected, accepted_true;
  const int kMutations = 1500;
  for (int n = 0; n < kMutations; ++n) {
    // Witness mutations mostly go to safe certificates that have separating lines.
    const int kind_index = m.Int(0, 11);
    const bool wants_witness =
        (kind_index == 5 || kind_index == 6 || kind_index == 7 || kind_index == 10) && m.Int(0, 3);
    const Source& c = *corpus[wants_witness ? 1 : m.Int(0, 1)];
    const std::string& text =
        wants_witness ? c.certificates[witnessed[m.Int(0, static_cast<int>(witnessed.size()) - 1)]]
                      : c.certificates[m.Int(0, static_cast<int>(c.certificates.size()) - 1)];
    json cert = json::parse(text);
    const bool safe = cert["verdict"] == "safe";
    std::string kind;
    switch (kind_index) {
      case 0: {
        kind = "move a workspace vertex";
        auto& v = cert["workspace"][m.Int(0, static_cast<int>(cert["workspace"].size()) - 1)];
        const int axis = m.Int(0, 1);
        v[axis] = m.Perturb(v[axis].get<std::string>());
        break;
      }
      case 1: {
        kind = "move an obstacle vertex";
        auto& o = cert["obstacles"][m.Int(0, static_cast<int>(cert["obstacles"].size()) - 1)];
        auto& v = o["polygon"][m.Int(0, static_cast<int>(o["polygon"].size()) - 1)];
        const int axis = m.Int(0, 1);
        v[axis] = m.Perturb(v[axis].get<std::string>());
        break;
      }
      case 2: {
        kind = "drop an obstacle";
        cert["obstacles"].erase(m.Int(0, static_cast<int>(cert["obstacles"].size()) - 1));
        break;
      }
      case 3: {
        kind = "shrink a sigma";
        const char* axis = m.Int(0, 1) ? "sigma_x" : "sigma_y";
        auto& s = cert[axis][m.Int(0, static_cast<int>(cert[axis].size()) - 1)];
        mpq_class q(s.get<std::string>());
        mpq_class f(1);
        f /= mpz_class(1) << m.Int(1, 50);
        s = mpq_class(q * (1 - f) - f * f).get_str();
        break;
      }
      case 4: {
        kind = "perturb the radius, margin or motion bounds";
        const int which = m.Int(0, 4);
        if (which == 0) {
          cert["robot_radius"] = m.Perturb(cert["robot_radius"].get<std::string>());
        } else {
          const char* keys[] = {"dt", "speed_bound", "turn_rate_bound", "value"};
          auto& v = cert["chord_margin"][keys[which - 1]];
          v = m.Perturb(v.get<std::string>());
        }
        break;
      }
      case 5: {
        kind = "drop a witness";
        if (safe) {
          if (cert["separations"].empty()) {
            kind = "";
            break;
          }
          cert["separations"].erase(m.Int(0, static_cast<int>(cert["separations"].size()) - 1));
        } else {
          cert.erase("collision");
        }
        break;
      }
      case 6: {
        kind = "flip a line";
        if (!safe || cert["separations"].empty()) {
          kind = "";
          break;
        }
        auto& s = cert["separations"][m.Int(0, static_cast<int>(cert["separations"].size()) - 1)];
        for (const char* k : {"a", "b", "c"})
          s[k] = mpq_class(-mpq_class(s[k].get<std::string>())).get_str();
        break;
      }
      case 7: {
        kind = "perturb a witness rational";
        if (safe) {
          if (cert["separations"].empty()) {
            kind = "";
            break;
          }
          auto& s = cert["separations"][m.Int(0, static_cast<int>(cert["separations"].size()) - 1)];
          const char* k = m.Int(0, 1) ? "a" : (m.Int(0, 1) ? "b" : "c");
          s[k] = m.Perturb(s[k].get<std::string>());
        } else {
          auto& w = cert["collision"];
          if (m.Int(0, 1)) {
            w["lambda"] = m.Perturb(w["lambda"].get<std::string>());
          } else {
            const int axis = m.Int(0, 1);
            w["point"][axis] = m.Perturb(w["point"][axis].get<std::string>());
          }
        }
        break;
      }
      case 8: {
        kind = "flip the verdict";
        cert["verdict"] = safe ? "unsafe" : "safe";
        break;
      }
      case 9: {
        kind = "move a prediction point";
        auto& p = cert["prediction"][m.Int(0, static_cast<int>(cert["prediction"].size()) - 1)];
        const int axis = m.Int(0, 1);
        p[axis] = m.PerturbDouble(p[axis].get<std::string>());
        break;
      }
      case 10: {
        kind = "retarget a witness";
        if (safe) {
          if (cert["separations"].empty()) {
            kind = "";
            break;
          }
          auto& s = cert["separations"][m.Int(0, static_cast<int>(cert["separations"].size()) - 1)];
          s["obstacle"] =
              (s["obstacle"].get<int>() + m.Int(1, 3)) % static_cast<int>(cert["obstacles"].size());
        } else {
          auto& w = cert["collision"];
          w["piece"] = (w["piece"].get<int>() + m.Int(1, 10)) %
                       (static_cast<int>(cert["prediction"].size()) - 1);
        }
        break;
      }
      default: {
        kind = "swap the pair";
        cert["statement"]["failure"] = cert["statement"]["failure"] == "f2" ? "f3" : "f2";
        break;
      }
    }
    if (kind.empty() || cert == json::parse(text)) {  // not applicable, or no change
      --n;
      continue;
    }
    ++total[kind];
    const std::string mutated = cert.dump();
    const auto with_trust = CheckCertificate(mutated, &c.trusted, &c.bounds);
    if (Rejected(with_trust)) {
      ++rejected[kind];
      continue;
    }
    // Accepted: only a mutation that keeps the statement true may be, and never one that
    // touches the trusted inputs or drops or flips a witness.
    const bool meaning_preserving = kind == "perturb a witness rational" ||
                                    kind == "move a prediction point" ||
                                    kind == "retarget a witness";
    ASSERT_TRUE(meaning_preserving) << kind << " was accepted: " << with_trust.reason;
    if (kind == "move a prediction point") {
      ASSERT_EQ(OracleVerdict(cert), cert["verdict"].get<std::string>())
          << "the checker accepted a false statement";
    }
    ++accepted_true[kind];
  }
  int all = 0, all_rejected = 0;
  std::cout << "[ tamper   ] mutation: count / rejected / accepted (statement still true)\n";
  for (const auto& [kind, count] : total) {
    all += count;
    all_rejected += rejected[kind];
    std::cout << "[ tamper   ]   " << kind << ": " << count << " / " << rejected[kind] << " / "
              << accepted_true[kind] << "\n";
  }
  std::cout << "[ tamper   ] " << all << " mutations, " << all_rejected << " rejected\n";
  RecordProperty("mutations", all);
  RecordProperty("rejected", all_rejected);
  EXPECT_GE(all, 1000);
}

// Without the trusted inputs a shrunk sigma may still prove its own (weaker) statement; with
// them it never passes.
TEST(Checker, ShrunkSigmaIsCaughtOnlyWithTrustedBounds) {
  const Source& c = Shipped();
  int caught_without = 0, tried = 0;
  for (const auto& text : c.certificates) {
    json cert = json::parse(text);
    if (cert["verdict"] != "safe") continue;
    mpq_class s(cert["sigma_x"][5].get<std::string>());
    cert["sigma_x"][5] = mpq_class(s / 2).get_str();
    ++tried;
    EXPECT_EQ(CheckCertificate(cert.dump(), &c.trusted, &c.bounds).status, CheckStatus::kInvalid);
    if (Rejected(CheckCertificate(cert.dump(), nullptr, nullptr))) ++caught_without;
  }
  EXPECT_GT(tried, 0);
  EXPECT_LT(caught_without, tried);  // a smaller sigma is, by itself, still a true statement
}

TEST(Checker, MalformedInputIsUnreadableNotACrash) {
  const Source& c = Shipped();
  const std::string good = c.certificates.front();
  json base = json::parse(good);
  std::vector<std::pair<std::string, std::string>> cases;
  cases.push_back({"truncated", good.substr(0, good.size() / 2)});
  cases.push_back({"empty", ""});
  cases.push_back({"not an object", "[1, 2, 3]"});
  cases.push_back({"deep nesting", std::string(100000, '[') + std::string(100000, ']')});
  auto variant = [&](const std::string& name, auto&& edit) {
    json j = base;
    edit(j);
    cases.push_back({name, j.dump()});
  };
  variant("number instead of string", [](json& j) { j["robot_radius"] = 0.3; });
  variant("string instead of array", [](json& j) { j["prediction"] = "none"; });
  variant("non-rational string", [](json& j) { j["sigma_x"][0] = "0.25"; });
  variant("non-rational word", [](json& j) { j["workspace"][0][0] = "minus two"; });
  variant("zero denominator", [](json& j) { j["sigma_y"][1] = "1/0"; });
  variant("negative denominator", [](json& j) { j["sigma_y"][1] = "1/-3"; });
  variant("huge number", [](json& j) { j["prediction"][0][0] = std::string(5000, '9'); });
  variant("huge integer index", [](json& j) {
    j["verdict"] = "unsafe";
    j.erase("separations");
    j["collision"] = {{"piece", 18446744073709551615ULL},
                      {"obstacle", 0},
                      {"lambda", "0"},
                      {"point", {"0", "0"}}};
  });
  variant("self-intersecting obstacle", [](json& j) {
    j["obstacles"][0]["polygon"] = {{"0", "0"}, {"2", "2"}, {"2", "0"}, {"0", "2"}};
  });
  variant("clockwise workspace", [](json& j) {
    json w = json::array();
    for (auto it = j["workspace"].rbegin(); it != j["workspace"].rend(); ++it) w.push_back(*it);
    j["workspace"] = w;
  });
  variant("star polygon winding twice", [](json& j) {
    j["obstacles"][0]["polygon"] = {
        {"10", "0"}, {"-8", "6"}, {"3", "-10"}, {"3", "10"}, {"-8", "-6"}};
  });
  variant("unknown key", [](json& j) { j["comment"] = "trust me"; });
  variant("missing key", [](json& j) { j.erase("sigma_x"); });
  variant("short sigma", [](json& j) { j["sigma_x"].erase(0); });
  variant("negative sigma", [](json& j) { j["sigma_x"][0] = "-1/2"; });
  variant("bad verdict", [](json& j) { j["verdict"] = "probably"; });
  for (const auto& [name, text] : cases) {
    const auto r = CheckCertificate(text, &c.trusted, &c.bounds);
    EXPECT_EQ(r.status, CheckStatus::kUnreadable) << name << ": " << r.reason;
    EXPECT_FALSE(r.reason.empty()) << name;
  }
}

TEST(Checker, MalformedTrustedFilesAreErrorsNotCrashes) {
  const Source& c = Shipped();
  TrustedInputs t;
  TrustedBounds b;
  std::string error;
  for (const std::string& text :
       {std::string("[]"), std::string("{\"format\": 3}"), c.trusted_text.substr(0, 50),
        std::string("{\"format\": \"dtmr-trusted-inputs\", \"version\": 1, \"failures\": []}")}) {
    EXPECT_FALSE(ParseTrustedInputs(text, &t, &error)) << text;
    EXPECT_FALSE(error.empty());
    EXPECT_FALSE(ParseTrustedBounds(text, &b, &error)) << text;
  }
  json bad = json::parse(c.bounds_text);
  bad["pairs"][0]["sigma_x"][3] = "1/0";
  EXPECT_FALSE(ParseTrustedBounds(bad.dump(), &b, &error));
  bad = json::parse(c.trusted_text);
  bad["obstacles"][0]["polygon"] = {{"0", "0"}, {"2", "2"}, {"2", "0"}, {"0", "2"}};
  EXPECT_FALSE(ParseTrustedInputs(bad.dump(), &t, &error));
}

int RunCheck(const std::string& args) {
  const std::string cmd =
      std::string(DTMR_BINARY_DIR) + "/proofs/dtmr-check " + args + " 2>/dev/null >/dev/null";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(Checker, ExitCodesOfTheStandaloneProgram) {
  const Source& c = Shipped();
  const fs::path dir =
      fs::temp_directory_path() / ("dtmr_exit_codes_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  json cert = json::parse(c.certificates.front());
  WriteFileAtomically(dir / "good.json", cert.dump());
  cert["robot_radius"] = "1/10";
  WriteFileAtomically(dir / "shrunk.json", cert.dump());
  WriteFileAtomically(dir / "truncated.json", c.certificates.front().substr(0, 100));
  WriteFileAtomically(dir / "trusted.json", c.trusted_text);
  WriteFileAtomically(dir / "bounds.json", c.bounds_text);
  const std::string trust = "--trusted " + (dir / "trusted.json").string() + " --bounds " +
                            (dir / "bounds.json").string() + " ";
  EXPECT_EQ(RunCheck(trust + (dir / "good.json").string()), 0);
  EXPECT_EQ(RunCheck(trust + (dir / "shrunk.json").string()), 1);
  EXPECT_EQ(RunCheck(trust + (dir / "good.json").string() + " " + (dir / "shrunk.json").string()),
            1);
  EXPECT_EQ(RunCheck(trust + (dir / "truncated.json").string()), 2);
  EXPECT_EQ(RunCheck(trust + (dir / "missing.json").string()), 2);
  EXPECT_EQ(RunCheck("--trusted " + (dir / "truncated.json").string() + " " +
                     (dir / "good.json").string()),
            2);
  EXPECT_EQ(RunCheck(""), 2);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dtmr::proofs
