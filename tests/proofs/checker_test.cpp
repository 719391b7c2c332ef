// The checker on the corpus that `dtmr certify` produces (tests/proofs/corpus.hpp), on the
// reproducers of the holes an independent red team found (issue 11), on whole certify runs, on
// exact partitions of non-convex maps, and on malformed input.
#include "proofs/checker.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <iostream>

#include "proofs/sha256.hpp"
#include "tests/proofs/corpus.hpp"

namespace dtmr::proofs {
namespace {

using namespace testing;

std::vector<const Corpus*> All() {
  return {&PaperSim(), &Diamonds(), &NonConvex()};
}

// A scratch directory per test process (ctest may run the tests of this file in parallel).
fs::path Scratch(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("dtmr_checker_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

struct Result {
  int code = -1;
  std::string out, err;
};

Result Execute(const std::string& program, const std::string& args) {
  const fs::path dir = fs::temp_directory_path() / ("dtmr_exec_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string cmd =
      program + " " + args + " >" + (dir / "out").string() + " 2>" + (dir / "err").string();
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFileToString(dir / "out");
  r.err = ReadFileToString(dir / "err");
  return r;
}

Result Check(const std::string& args) {
  return Execute(std::string(DTMR_BINARY_DIR) + "/proofs/dtmr-check", args);
}

std::string Trust(const Corpus& c) {
  return "--trusted " + (c.dir / "trusted.json").string() + " --bounds " +
         (c.dir / "bounds.json").string() + " ";
}

const std::string& FirstWith(const Corpus& c, const std::string& verdict) {
  for (const auto& t : c.certificates) {
    if (json::parse(t)["verdict"] == verdict) return t;
  }
  ADD_FAILURE() << "no " << verdict << " certificate in " << c.name;
  return c.certificates.front();
}

CheckStatus Status(const Corpus& c, const json& cert) {
  return CheckCertificate(cert.dump(), &c.trusted, &c.bounds).status;
}

TEST(Checker, EveryCertificateOfTheCorpusIsValid) {
  for (const Corpus* corpus : All()) {
    const Corpus& c = *corpus;
    ASSERT_GT(c.certificates.size(), 50u) << c.name;
    int safe = 0, unsafe = 0, witnessed = 0;
    for (std::size_t i = 0; i < c.certificates.size(); ++i) {
      const auto r = CheckCertificate(c.certificates[i], &c.trusted, &c.bounds);
      ASSERT_EQ(r.status, CheckStatus::kValid) << c.files[i] << ": " << r.reason;
      (r.statement.verdict == "safe" ? safe : unsafe)++;
      const json j = json::parse(c.certificates[i]);
      if (r.statement.verdict == "safe" && !j["separations"].empty()) ++witnessed;
      EXPECT_EQ(CheckCertificate(c.certificates[i], nullptr, nullptr).status, CheckStatus::kValid);
      EXPECT_EQ(ReplayMismatch(c, c.certificates[i]),
                c.replay.empty() ? "no reference run of this pair" : "");
    }
    EXPECT_GT(safe, 0) << c.name;
    EXPECT_GT(unsafe, 0) << c.name;
    std::cout << "[ checker  ] " << c.name << ": " << c.certificates.size()
              << " certificates valid (" << safe << " safe, " << witnessed
              << " of them with separating lines, " << unsafe << " unsafe)\n";
  }
  // The non-convex corpus exercises wall parts of the workspace and the L's two parts.
  const json nc = json::parse(FirstWith(NonConvex(), "safe"));
  EXPECT_EQ(nc["obstacles"][0]["parts"].size(), 2u);
  int walls = 0;
  for (const auto& p : nc["workspace"]["parts"]) walls += !p["free"].get<bool>();
  EXPECT_GT(walls, 0);
  EXPECT_EQ(nc["tube"]["frame"], "plan-chord");
  EXPECT_EQ(json::parse(FirstWith(Diamonds(), "safe"))["footprint"]["shape"], "square");
  EXPECT_EQ(json::parse(FirstWith(PaperSim(), "safe"))["footprint"]["shape"], "disc16");
}

// The command line prints each file's statement and the counts per verdict, and the digests of
// the trusted files.
TEST(Checker, PrintsStatementsCountsAndDigests) {
  const Corpus& c = Diamonds();
  const Result r = Check(Trust(c) + "-- " + c.files[0] + " " + c.files[1]);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("sha256 " + Sha256Hex(c.trusted_text)), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("sha256 " + Sha256Hex(c.bounds_text)), std::string::npos);
  const auto st = CheckCertificate(c.certificates[0], nullptr, nullptr).statement;
  EXPECT_NE(r.out.find(c.files[0] + ": valid: " + st.ToString()), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" " + st.verdict + ";"), std::string::npos) << r.out;
}

// --- The reproducers of issue 11, each rejected. ---

// 1. A --trusted file that cannot be read, is empty or is a directory is exit 2 (it used to be
//    ignored, so that a certificate with an obstacle deleted was accepted).
TEST(Checker, Reproducer1UnreadableTrustedInputsAreExit2) {
  const Corpus& c = PaperSim();
  const fs::path dir = Scratch("r1");
  json cert = json::parse(FirstWith(c, "safe"));
  cert["obstacles"].erase(0);
  WriteFileAtomically(dir / "dropped.json", cert.dump());
  WriteFileAtomically(dir / "empty.json", "");
  const std::string bounds = " --bounds " + (c.dir / "bounds.json").string() + " ";
  const std::string file = (dir / "dropped.json").string();
  EXPECT_EQ(Check("--trusted /dev/null" + bounds + file).code, 2);
  EXPECT_EQ(Check("--trusted " + dir.string() + bounds + file).code, 2);
  EXPECT_EQ(Check("--trusted " + (dir / "empty.json").string() + bounds + file).code, 2);
  EXPECT_EQ(Check("--trusted " + (dir / "missing.json").string() + bounds + file).code, 2);
  // An empty path is not "no trusted inputs".
  EXPECT_EQ(Check("--trusted ''" + bounds + file).code, 2);
  EXPECT_EQ(Check(Trust(c) + file).code, 1);
  // dtmr check: --scenario and --trusted together is a usage error, not the scenario dropped.
  const std::string dtmr = std::string(DTMR_BINARY_DIR) + "/cli/dtmr";
  EXPECT_EQ(Execute(dtmr, "check --scenario " + std::string(DTMR_SOURCE_DIR) +
                              "/scenarios/paper_sim.yaml --trusted /dev/null" + bounds + file)
                .code,
            2);
  EXPECT_EQ(Execute(dtmr, "check --scenario " + std::string(DTMR_SOURCE_DIR) +
                              "/scenarios/paper_sim.yaml" + bounds + file)
                .code,
            1);
  fs::remove_all(dir);
}

// 2. The prediction is bound to its run: the forgeries of the red team, each with trusted inputs.
TEST(Checker, Reproducer2UnboundPlansAreRejected) {
  const Corpus& c = NonConvex();
  int tried = 0;
  for (const auto& text : c.certificates) {
    const json good = json::parse(text);
    if (good["verdict"] != "safe" || good["statement"]["step"] == 0) continue;
    ++tried;
    auto pred = good["prediction"];
    const json start = json::array({reach::ExactRationalString(c.scenario.start[0]),
                                    reach::ExactRationalString(c.scenario.start[1])});
    // Parked at its start pose.
    json parked = good;
    for (auto& p : parked["prediction"]) p = start;
    EXPECT_NE(Status(c, parked), CheckStatus::kValid);
    // The same with the stated state moved there too: valid for the checker alone (a parked
    // robot is a true statement about that state), caught against the run.
    parked["statement"]["state"][0] = start[0];
    parked["statement"]["state"][1] = start[1];
    EXPECT_FALSE(ReplayMismatch(c, parked.dump()).empty());
    // Shifted by 5 cm; time-reversed.
    json shifted = good, reversed = good;
    for (auto& p : shifted["prediction"])
      p[0] = mpq_class(mpq_class(p[0].get<std::string>()) + mpq_class(1, 20)).get_str();
    std::reverse(reversed["prediction"].begin(), reversed["prediction"].end());
    EXPECT_NE(Status(c, shifted), CheckStatus::kValid);
    EXPECT_NE(Status(c, reversed), CheckStatus::kValid);
    shifted["statement"]["state"][0] = shifted["prediction"][0][0];
    EXPECT_FALSE(ReplayMismatch(c, shifted.dump()).empty());
    // A 5 m jump in one period (the speed bound is 1.5 m/s, 0.15 m a period).
    json jump = good;
    jump["prediction"][25][1] =
        mpq_class(mpq_class(jump["prediction"][25][1].get<std::string>()) + 5).get_str();
    EXPECT_EQ(Status(c, jump), CheckStatus::kInvalid);
    // Time 999 with step 3, and another scenario's name.
    json time = good, other = good;
    time["statement"]["step"] = 3;
    time["statement"]["time"] = "999";
    other["statement"]["scenario"] = "paper_sim";
    EXPECT_EQ(Status(c, time), CheckStatus::kInvalid);
    EXPECT_EQ(Status(c, other), CheckStatus::kInvalid);
    if (tried == 20) break;
  }
  EXPECT_EQ(tried, 20);
}

// 3. --trusted without --bounds is a usage error; sigmas set to 0 are caught by the bounds.
TEST(Checker, Reproducer3TrustedInputsNeedBounds) {
  const Corpus& c = PaperSim();
  const fs::path dir = Scratch("r3");
  json cert = json::parse(FirstWith(c, "unsafe"));
  for (auto& s : cert["tube"]["sigma_x"]) s = "0";
  for (auto& s : cert["tube"]["sigma_y"]) s = "0";
  WriteFileAtomically(dir / "zero.json", cert.dump());
  const std::string file = (dir / "zero.json").string();
  EXPECT_EQ(Check("--trusted " + (c.dir / "trusted.json").string() + " " + file).code, 2);
  EXPECT_EQ(Check(Trust(c) + file).code, 1);
  // A bounds file that the trusted inputs do not pin is refused.
  json bounds = json::parse(c.bounds_text);
  bounds["pairs"][0]["sigma_x"][3] = "1";
  WriteFileAtomically(dir / "bounds.json", bounds.dump());
  EXPECT_EQ(Check("--trusted " + (c.dir / "trusted.json").string() + " --bounds " +
                  (dir / "bounds.json").string() + " " + c.files[0])
                .code,
            2);
  fs::remove_all(dir);
}

// 4. Duplicate keys anywhere are unreadable: an unsafe certificate with a leading
//    "verdict": "safe" is not valid (the last key used to win).
TEST(Checker, Reproducer4DuplicateKeysAreUnreadable) {
  const Corpus& c = PaperSim();
  const std::string unsafe = FirstWith(c, "unsafe");
  const std::string leading = "{\"verdict\": \"safe\", " + unsafe.substr(1);
  EXPECT_EQ(CheckCertificate(leading, &c.trusted, &c.bounds).status, CheckStatus::kUnreadable);
  std::string nested = unsafe;
  const auto at = nested.find("\"piece\":");
  nested.insert(at, "\"piece\":0,");
  EXPECT_EQ(CheckCertificate(nested, &c.trusted, &c.bounds).status, CheckStatus::kUnreadable);
  std::string trusted = c.trusted_text;
  trusted.insert(1, "\"dt\": \"1\", ");
  TrustedInputs t;
  std::string error;
  EXPECT_FALSE(ParseTrustedInputs(trusted, &t, &error));
  EXPECT_NE(error.find("twice"), std::string::npos) << error;
}

// 5. A self-intersecting 7-vertex polygon that turns twice (every turn left, the fan from vertex
//    0 counter-clockwise: it passed the old test) is not strictly convex.
TEST(Checker, Reproducer5PolygonThatTurnsTwiceIsUnreadable) {
  const Corpus& c = PaperSim();
  const json star = json::parse(
      R"([["41", "35"], ["-34", "25"], ["25", "-33"], ["58", "3"], ["47", "46"], ["42", "50"],
          ["-3", "-51"]])");
  json cert = json::parse(FirstWith(c, "safe"));
  json as_footprint = cert, as_part = cert, as_hull = cert;
  as_footprint["footprint"]["vertices"] = star;
  as_part["obstacles"][0]["parts"][0] = star;
  as_hull["workspace"]["hull"] = star;
  for (const json* j : {&as_footprint, &as_part, &as_hull})
    EXPECT_EQ(Status(c, *j), CheckStatus::kUnreadable) << *j;
  json trusted = json::parse(c.trusted_text);
  trusted["obstacles"][0]["polygon"] = star;  // not simple either
  TrustedInputs t;
  std::string error;
  EXPECT_FALSE(ParseTrustedInputs(trusted.dump(), &t, &error));
}

// 6. Help is honoured only alone; after -- or after a certificate, a file named -h is a file.
TEST(Checker, Reproducer6HelpOnlyAlone) {
  const Corpus& c = PaperSim();
  const fs::path dir = Scratch("r6");
  json cert = json::parse(FirstWith(c, "safe"));
  cert["robot_radius"] = "1/10";
  WriteFileAtomically(dir / "-h", cert.dump());
  const std::string cd = "cd " + dir.string() + " && ";
  EXPECT_EQ(Check("-h").code, 0);
  EXPECT_EQ(Check("--help").code, 0);
  EXPECT_EQ(Check(Trust(c) + c.files[0] + " -h").code, 2);  // no file -h here: unreadable
  EXPECT_EQ(Execute(cd + std::string(DTMR_BINARY_DIR) + "/proofs/dtmr-check",
                    Trust(c) + c.files[0] + " -h")
                .code,
            1);  // the shrunk certificate -h is checked
  EXPECT_EQ(
      Execute(cd + std::string(DTMR_BINARY_DIR) + "/proofs/dtmr-check", Trust(c) + "-- -h").code,
      1);
  EXPECT_EQ(Check(Trust(c) + "--frobnicate " + c.files[0]).code, 2);
  EXPECT_EQ(Check(Trust(c) + "--bounds x " + c.files[0]).code, 2);  // given twice
  fs::remove_all(dir);
}

// --- Whole runs ---

fs::path CopyRun(const Corpus& c, const std::string& name) {
  const fs::path dir = Scratch(name);
  fs::copy(c.dir / "cert", dir / "cert", fs::copy_options::recursive);
  return dir / "cert";
}

TEST(Checker, WholeRunsAndRunsWithGaps) {
  const Corpus& c = Diamonds();
  EXPECT_EQ(Check(Trust(c) + "--run " + (c.dir / "cert").string()).code, 0);
  const fs::path run = CopyRun(c, "runs");
  const json good = json::parse(ReadFileToString(run / "run.json"));
  auto with = [&](auto&& edit) {
    json j = good;
    edit(j);
    WriteFileAtomically(run / "run.json", j.dump());
    return Check(Trust(c) + "--run " + run.string()).code;
  };
  EXPECT_EQ(with([](json&) {}), 0);
  EXPECT_EQ(with([](json& j) { j["pairs"].erase(3); }), 1);                   // a pair missing
  EXPECT_EQ(with([](json& j) { j["pairs"][2]["verdicts"].erase(4); }), 1);    // a gap
  EXPECT_EQ(with([](json& j) { j["stride"] = 20; }), 1);                      // steps not covered
  EXPECT_EQ(with([](json& j) { j["pairs"][1]["states"][30][0] = "7"; }), 1);  // another state
  EXPECT_EQ(with([](json& j) { j["pairs"][1] = j["pairs"][0]; }), 1);         // a pair twice
  EXPECT_EQ(with([](json& j) {  // an unsafe step listed as undecided: its certificate is unused,
              for (auto& v : j["pairs"][0]["verdicts"]) v = "unknown";  // the count shows it
            }),
            0);
  EXPECT_EQ(with([](json& j) { j["pairs"][0]["verdicts"][0] = "probably"; }), 1);
  EXPECT_EQ(with([](json& j) { j["scenario_digest"] = "0"; }), 1);
  EXPECT_EQ(with([](json& j) { j["extra"] = 1; }), 2);
  WriteFileAtomically(run / "run.json", good.dump());
  fs::remove(run / "certificates" / fs::path(c.files[5]).filename());
  EXPECT_EQ(Check(Trust(c) + "--run " + run.string()).code, 2);  // a certificate cannot be read
  EXPECT_EQ(Check("--run " + run.string()).code, 2);             // --run needs trusted inputs
  fs::remove_all(run.parent_path());
}

// --- Exact partitions of non-convex maps ---

TEST(Checker, PartitionsAreVerifiedExactly) {
  const Corpus& c = NonConvex();
  const json good = json::parse(FirstWith(c, "safe"));
  ASSERT_EQ(good["obstacles"][0]["parts"].size(), 2u);
  auto status = [&](auto&& edit) {
    json j = good;
    edit(j);
    return Status(c, j);
  };
  // The L without one of its parts (the areas no longer add up).
  EXPECT_EQ(status([](json& j) { j["obstacles"][0]["parts"].erase(1); }), CheckStatus::kInvalid);
  // A part grown past the L's boundary, or doubled (overlapping itself).
  EXPECT_EQ(status([](json& j) {
              auto& p = j["obstacles"][0]["parts"][0];
              for (auto& v : p) v[0] = mpq_class(mpq_class(v[0].get<std::string>()) * 2).get_str();
            }),
            CheckStatus::kInvalid);
  EXPECT_EQ(
      status([](json& j) { j["obstacles"][0]["parts"].push_back(j["obstacles"][0]["parts"][0]); }),
      CheckStatus::kInvalid);
  // A square part of the right area that is not inside the L.
  EXPECT_EQ(status([](json& j) {
              j["obstacles"][0]["parts"] = json::parse(
                  R"([[["0", "0"], ["4", "0"], ["4", "4"], ["0", "4"]],
                      [["20", "-4"], ["22", "-4"], ["22", "-3"], ["20", "-3"]]])");
            }),
            CheckStatus::kInvalid);
  // The workspace's wall part declared free, or dropped.
  auto wall = [](json& j) -> json& {
    for (auto& p : j["workspace"]["parts"]) {
      if (!p["free"].get<bool>()) return p;
    }
    throw std::runtime_error("no wall part");
  };
  EXPECT_EQ(status([&](json& j) { wall(j)["free"] = true; }), CheckStatus::kInvalid);
  EXPECT_EQ(status([&](json& j) {
              auto& parts = j["workspace"]["parts"];
              for (std::size_t i = 0; i < parts.size(); ++i) {
                if (!parts[i]["free"].get<bool>()) {
                  parts.erase(i);
                  break;
                }
              }
            }),
            CheckStatus::kInvalid);
  // A hull that does not contain the workspace's parts.
  EXPECT_EQ(status([](json& j) {
              for (auto& v : j["workspace"]["hull"])
                v[1] = mpq_class(mpq_class(v[1].get<std::string>()) / 2).get_str();
            }),
            CheckStatus::kInvalid);
  // A part with a collinear vertex is not strictly convex.
  EXPECT_EQ(status([](json& j) {
              auto& p = j["obstacles"][1]["parts"][0];
              const mpq_class x0(p[0][0].get<std::string>()), x1(p[1][0].get<std::string>());
              const mpq_class mid = (x0 + x1) / 2;
              p.insert(p.begin() + 1, json::array({mid.get_str(), p[0][1]}));
            }),
            CheckStatus::kUnreadable);
}

TEST(Checker, TubeScalesAndFootprintMustHoldTheirBounds) {
  const Corpus& c = NonConvex();
  json cert = json::parse(FirstWith(c, "safe"));
  json narrow = cert, inward = cert, outward = cert;
  narrow["tube"]["scale_across"][10] =
      mpq_class(mpq_class(narrow["tube"]["scale_across"][10].get<std::string>()) * 99 / 100)
          .get_str();
  EXPECT_EQ(Status(c, narrow), CheckStatus::kInvalid);
  for (auto& v : inward["footprint"]["vertices"])
    v[0] = mpq_class(mpq_class(v[0].get<std::string>()) * 99 / 100).get_str();
  EXPECT_EQ(Status(c, inward), CheckStatus::kInvalid);
  // A larger footprint still contains the disc: it proves the same statement (if it still fits).
  for (auto& v : outward["footprint"]["vertices"]) {
    v[0] = mpq_class(mpq_class(v[0].get<std::string>()) * 101 / 100).get_str();
    v[1] = mpq_class(mpq_class(v[1].get<std::string>()) * 101 / 100).get_str();
  }
  const auto r = CheckCertificate(outward.dump(), &c.trusted, &c.bounds);
  EXPECT_NE(r.status, CheckStatus::kUnreadable) << r.reason;
}

// --- Malformed input ---

TEST(Checker, MalformedInputIsUnreadableNotACrash) {
  const Corpus& c = PaperSim();
  const std::string good = FirstWith(c, "safe");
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
  variant("non-rational string", [](json& j) { j["tube"]["sigma_x"][0] = "0.25"; });
  variant("non-rational word", [](json& j) { j["workspace"]["polygon"][0][0] = "minus two"; });
  variant("zero denominator", [](json& j) { j["tube"]["sigma_y"][1] = "1/0"; });
  variant("negative denominator", [](json& j) { j["tube"]["sigma_y"][1] = "1/-3"; });
  variant("huge number", [](json& j) { j["prediction"][0][0] = std::string(5000, '9'); });
  variant("huge integer index", [](json& j) {
    j["verdict"] = "unsafe";
    j.erase("separations");
    j["collision"] = {{"piece", 18446744073709551615ULL},
                      {"obstacle", 0},
                      {"lambda", "0"},
                      {"from", {"0", "0"}},
                      {"to", {"0", "0"}},
                      {"offset", {"0", "0"}}};
  });
  variant("self-intersecting obstacle", [](json& j) {
    j["obstacles"][0]["polygon"] =
        json::parse(R"([["0", "0"], ["2", "2"], ["2", "0"], ["0", "2"]])");
  });
  variant("clockwise workspace", [](json& j) {
    json w = json::array();
    for (auto it = j["workspace"]["polygon"].rbegin(); it != j["workspace"]["polygon"].rend(); ++it)
      w.push_back(*it);
    j["workspace"]["polygon"] = w;
  });
  variant("star polygon winding twice", [](json& j) {
    j["obstacles"][0]["parts"][0] =
        json::parse(R"([["10", "0"], ["-8", "6"], ["3", "-10"], ["3", "10"], ["-8", "-6"]])");
  });
  variant("unknown key", [](json& j) { j["comment"] = "trust me"; });
  variant("missing key", [](json& j) { j.erase("tube"); });
  variant("short sigma", [](json& j) { j["tube"]["sigma_x"].erase(0); });
  variant("negative sigma", [](json& j) { j["tube"]["sigma_x"][0] = "-1/2"; });
  variant("bad verdict", [](json& j) { j["verdict"] = "probably"; });
  variant("version 1", [](json& j) { j["version"] = 1; });
  variant("unknown frame", [](json& j) { j["tube"]["frame"] = "polar"; });
  variant("free is not a boolean", [](json& j) { j["workspace"]["parts"][0]["free"] = 1; });
  variant("state of two numbers", [](json& j) { j["statement"]["state"].erase(2); });
  for (const auto& [name, text] : cases) {
    const auto r = CheckCertificate(text, &c.trusted, &c.bounds);
    EXPECT_EQ(r.status, CheckStatus::kUnreadable) << name << ": " << r.reason;
    EXPECT_FALSE(r.reason.empty()) << name;
  }
}

TEST(Checker, MalformedTrustedFilesAreErrorsNotCrashes) {
  const Corpus& c = PaperSim();
  TrustedInputs t;
  TrustedBounds b;
  std::string error;
  for (const std::string& text :
       {std::string("[]"), std::string("{\"format\": 3}"), c.trusted_text.substr(0, 50),
        std::string("{\"format\": \"dtmr-trusted-inputs\", \"version\": 2, \"failures\": []}")}) {
    EXPECT_FALSE(ParseTrustedInputs(text, &t, &error)) << text;
    EXPECT_FALSE(error.empty());
    EXPECT_FALSE(ParseTrustedBounds(text, &b, &error)) << text;
  }
  json bad = json::parse(c.bounds_text);
  bad["pairs"][0]["sigma_x"][3] = "1/0";
  EXPECT_FALSE(ParseTrustedBounds(bad.dump(), &b, &error));
  bad = json::parse(c.bounds_text);
  bad["pairs"][0]["sigma_along"] = bad["pairs"][0]["sigma_x"];  // the other frame's sigmas
  EXPECT_FALSE(ParseTrustedBounds(bad.dump(), &b, &error));
  bad = json::parse(c.trusted_text);
  bad["version"] = 1;
  EXPECT_FALSE(ParseTrustedInputs(bad.dump(), &t, &error));
  bad = json::parse(c.trusted_text);
  bad["controllers"]["c0"]["model"] = "f9";
  EXPECT_FALSE(ParseTrustedInputs(bad.dump(), &t, &error));
}

TEST(Checker, ExitCodesOfTheStandaloneProgram) {
  const Corpus& c = PaperSim();
  const fs::path dir = Scratch("exit");
  json cert = json::parse(c.certificates.front());
  WriteFileAtomically(dir / "good.json", cert.dump());
  cert["robot_radius"] = "1/10";
  WriteFileAtomically(dir / "shrunk.json", cert.dump());
  WriteFileAtomically(dir / "truncated.json", c.certificates.front().substr(0, 100));
  const std::string trust = Trust(c);
  EXPECT_EQ(Check(trust + (dir / "good.json").string()).code, 0);
  EXPECT_EQ(Check(trust + (dir / "shrunk.json").string()).code, 1);
  EXPECT_EQ(Check(trust + (dir / "good.json").string() + " " + (dir / "shrunk.json").string()).code,
            1);
  EXPECT_EQ(Check(trust + (dir / "truncated.json").string()).code, 2);
  EXPECT_EQ(Check(trust + (dir / "missing.json").string()).code, 2);
  EXPECT_EQ(Check("--trusted " + (dir / "truncated.json").string() + " --bounds " +
                  (c.dir / "bounds.json").string() + " " + (dir / "good.json").string())
                .code,
            2);
  EXPECT_EQ(Check("").code, 2);
  EXPECT_EQ(Check((dir / "good.json").string()).code, 0);  // self-contained
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dtmr::proofs
