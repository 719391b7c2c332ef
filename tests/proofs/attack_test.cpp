// The attack suite: every class of meaning-changing mutation of a safe certificate as a test, a
// fuzzer of >= 10 000 such mutations (4 shards), and the relabelling attack over every unsafe
// plan and every other label. A mutation is rejected when the checker refuses it with the
// trusted inputs and bounds, or when `dtmr certify --replay` (the re-run reference runs of the
// corpus) does not give its plan. None may be accepted.
#include <gtest/gtest.h>

#include <functional>
#include <iostream>
#include <random>

#include "reach/reachable_set.hpp"
#include "tests/proofs/corpus.hpp"
#include "verify/certificate.hpp"

namespace dtmr::proofs {
namespace {

using namespace testing;

class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : rng_(seed) {}
  int Int(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  template <typename T>
  auto& Pick(T& array) {
    return array[Int(0, static_cast<int>(array.size()) - 1)];
  }
  // A different rational, near or far.
  std::string Perturb(const std::string& text) {
    const mpq_class q(text);
    mpq_class r = q;
    while (r == q) {
      mpq_class e(1);
      switch (Int(0, 3)) {
        case 0:
          e /= mpz_class(1) << Int(1, 60);
          r = q + (Int(0, 1) ? e : -e);
          break;
        case 1:
          e /= mpz_class(1) << Int(1, 40);
          r = q * (1 + (Int(0, 1) ? e : -e));
          break;
        case 2:
          r = mpq_class(Int(-30, 30));
          break;
        default:
          r = -q;
      }
    }
    return r.get_str();
  }
  void PerturbPoint(json& p) { p[Int(0, 1)] = Perturb(p[Int(0, 1)].get<std::string>()); }

 private:
  std::mt19937_64 rng_;
};

// The corpora with a replay: their safe certificates are the fuzzer's seeds.
struct Seeds {
  std::vector<std::pair<const Corpus*, json>> safe;
};

const Seeds& SafeSeeds() {
  static const Seeds seeds = [] {
    Seeds s;
    for (const Corpus* c : {&Diamonds(), &NonConvex()}) {
      for (const auto& t : c->certificates) {
        json j = json::parse(t);
        if (j["verdict"] == "safe") s.safe.push_back({c, std::move(j)});
      }
    }
    return s;
  }();
  return seeds;
}

using Mutation = std::function<bool(Mutator&, const Corpus&, json&)>;  // false: not applicable

struct MutationClass {
  const char* name;
  Mutation apply;
};

std::vector<std::string> Names(const std::map<std::string, std::string>& m) {
  std::vector<std::string> out;
  for (const auto& [k, v] : m) out.push_back(k);
  return out;
}

const std::vector<MutationClass>& Classes() {
  static const std::vector<MutationClass> classes = {
      {"move a workspace vertex",
       [](Mutator& m, const Corpus&, json& j) {
         m.PerturbPoint(m.Pick(j["workspace"]["polygon"]));
         return true;
       }},
      {"move an obstacle vertex",
       [](Mutator& m, const Corpus&, json& j) {
         m.PerturbPoint(m.Pick(m.Pick(j["obstacles"])["polygon"]));
         return true;
       }},
      {"drop an obstacle",
       [](Mutator& m, const Corpus&, json& j) {
         j["obstacles"].erase(m.Int(0, static_cast<int>(j["obstacles"].size()) - 1));
         return true;
       }},
      {"add an obstacle",
       [](Mutator& m, const Corpus&, json& j) {
         json o = m.Pick(j["obstacles"]);
         o["name"] = "extra";
         j["obstacles"].push_back(o);
         return true;
       }},
      {"change a sigma",
       [](Mutator& m, const Corpus&, json& j) {
         auto& tube = j["tube"];
         const char* key = tube["frame"] == "axes" ? (m.Int(0, 1) ? "sigma_x" : "sigma_y")
                                                   : (m.Int(0, 1) ? "sigma_along" : "sigma_across");
         auto& s = m.Pick(tube[key]);
         s = mpq_class(abs(mpq_class(m.Perturb(s.get<std::string>())))).get_str();
         return true;
       }},
      {"change the robot radius",
       [](Mutator& m, const Corpus&, json& j) {
         j["robot_radius"] =
             mpq_class(abs(mpq_class(m.Perturb(j["robot_radius"].get<std::string>())))).get_str();
         return true;
       }},
      {"change the chord margin or the motion bounds",
       [](Mutator& m, const Corpus&, json& j) {
         const char* keys[] = {"dt", "speed_bound", "turn_rate_bound", "value"};
         auto& v = j["chord_margin"][keys[m.Int(0, 3)]];
         v = mpq_class(abs(mpq_class(m.Perturb(v.get<std::string>())))).get_str();
         return true;
       }},
      {"move the stated state",
       [](Mutator& m, const Corpus&, json& j) {
         auto& s = m.Pick(j["statement"]["state"]);
         s = m.Perturb(s.get<std::string>());
         return true;
       }},
      {"move a prediction point",
       [](Mutator& m, const Corpus&, json& j) {
         m.PerturbPoint(m.Pick(j["prediction"]));
         return true;
       }},
      {"move the whole plan and its state",
       [](Mutator& m, const Corpus&, json& j) {
         const mpq_class dx(m.Perturb("0")), dy(m.Perturb("0"));
         for (auto& p : j["prediction"]) {
           p[0] = mpq_class(mpq_class(p[0].get<std::string>()) + dx).get_str();
           p[1] = mpq_class(mpq_class(p[1].get<std::string>()) + dy).get_str();
         }
         j["statement"]["state"][0] = j["prediction"][0][0];
         j["statement"]["state"][1] = j["prediction"][0][1];
         return true;
       }},
      {"move the step (with a consistent time)",
       [](Mutator& m, const Corpus& c, json& j) {
         const long step = j["statement"]["step"].get<long>() + m.Int(-30, 30);
         if (step < 0) return false;
         j["statement"]["step"] = step;
         j["statement"]["time"] = mpq_class(step * mpq_class(c.scenario.dt)).get_str();
         return true;
       }},
      {"change the time",
       [](Mutator& m, const Corpus&, json& j) {
         j["statement"]["time"] = m.Perturb(j["statement"]["time"].get<std::string>());
         return true;
       }},
      {"relabel the controller",
       [](Mutator& m, const Corpus& c, json& j) {
         auto names = Names(c.trusted.controllers);
         j["statement"]["controller"] = m.Pick(names);
         return true;
       }},
      {"relabel the failure",
       [](Mutator& m, const Corpus& c, json& j) {
         std::vector<std::string> names;
         for (const auto& [k, v] : c.trusted.failures) names.push_back(k);
         j["statement"]["failure"] = m.Pick(names);
         return true;
       }},
      {"rename the scenario or change its digest",
       [](Mutator& m, const Corpus&, json& j) {
         if (m.Int(0, 1)) {
           j["statement"]["scenario"] = "paper_sim";
         } else {
           auto d = j["statement"]["scenario_digest"].get<std::string>();
           d[m.Int(0, 63)] = "0123456789abcdef"[m.Int(0, 15)];
           j["statement"]["scenario_digest"] = d;
         }
         return true;
       }},
      {"flip the verdict",
       [](Mutator& m, const Corpus&, json& j) {
         j["verdict"] = "unsafe";
         if (m.Int(0, 1)) {
           j["collision"] = {{"piece", 0},         {"obstacle", 0},    {"lambda", "0"},
                             {"from", {"0", "0"}}, {"to", {"0", "0"}}, {"offset", {"0", "0"}}};
           j.erase("separations");
         }
         return true;
       }},
      {"switch the tube frame",
       [](Mutator&, const Corpus&, json& j) {
         j["tube"]["frame"] = j["tube"]["frame"] == "axes" ? "plan-chord" : "axes";
         return true;
       }},
      {"drop a separating line",
       [](Mutator& m, const Corpus&, json& j) {
         if (j["separations"].empty()) return false;
         j["separations"].erase(m.Int(0, static_cast<int>(j["separations"].size()) - 1));
         return true;
       }},
      {"drop an obstacle part",
       [](Mutator& m, const Corpus&, json& j) {
         auto& o = m.Pick(j["obstacles"]);
         if (o["parts"].size() < 2) return false;
         o["parts"].erase(m.Int(0, static_cast<int>(o["parts"].size()) - 1));
         return true;
       }},
      {"move a part vertex",
       [](Mutator& m, const Corpus&, json& j) {
         m.PerturbPoint(m.Pick(m.Pick(m.Pick(j["obstacles"])["parts"])));
         return true;
       }},
      {"move a workspace hull or part vertex",
       [](Mutator& m, const Corpus&, json& j) {
         auto& w = j["workspace"];
         m.PerturbPoint(m.Int(0, 1) ? m.Pick(w["hull"]) : m.Pick(m.Pick(w["parts"])["polygon"]));
         return true;
       }},
  };
  return classes;
}

enum class Outcome { kRejectedByChecker, kCaughtByReplay, kAccepted, kNotApplicable };

Outcome Attack(Mutator& m, const MutationClass& mc, const Corpus& c, const json& seed,
               std::string* why) {
  json j = seed;
  if (!mc.apply(m, c, j) || j == seed) return Outcome::kNotApplicable;
  const std::string text = j.dump();
  const auto r = CheckCertificate(text, &c.trusted, &c.bounds);
  if (r.status != CheckStatus::kValid) return Outcome::kRejectedByChecker;
  *why = ReplayMismatch(c, text);
  return why->empty() ? Outcome::kAccepted : Outcome::kCaughtByReplay;
}

struct Tally {
  std::map<std::string, std::array<int, 3>> per_class;  // checker, replay, accepted
  int total = 0;
};

void Print(const Tally& t, const std::string& what) {
  std::cout << "[ attack   ] " << what
            << ": class: rejected by the checker / caught by replay / "
               "accepted\n";
  for (const auto& [name, n] : t.per_class)
    std::cout << "[ attack   ]   " << name << ": " << n[0] << " / " << n[1] << " / " << n[2]
              << "\n";
  std::cout << "[ attack   ] " << t.total << " meaning-changing mutations\n";
}

void Mutate(Mutator& m, const MutationClass& mc, Tally* tally) {
  const auto& seeds = SafeSeeds().safe;
  ASSERT_FALSE(seeds.empty());
  for (int tries = 0; tries < 5000; ++tries) {  // some classes apply to few seeds
    const auto& [corpus, seed] = seeds[m.Int(0, static_cast<int>(seeds.size()) - 1)];
    std::string why;
    const Outcome o = Attack(m, mc, *corpus, seed, &why);
    if (o == Outcome::kNotApplicable) continue;
    ++tally->total;
    ++tally->per_class[mc.name][static_cast<int>(o)];
    ASSERT_NE(o, Outcome::kAccepted) << mc.name << " was accepted";
    return;
  }
  FAIL() << mc.name << " found nothing to mutate in 5000 tries";
}

class MutationClassTest : public ::testing::TestWithParam<int> {};

// Each class on its own: 40 mutations, all rejected.
TEST_P(MutationClassTest, IsRejected) {
  const MutationClass& mc = Classes()[GetParam()];
  Mutator m(1000 + GetParam());
  Tally tally;
  for (int i = 0; i < 40; ++i) Mutate(m, mc, &tally);
  Print(tally, mc.name);
}

INSTANTIATE_TEST_SUITE_P(Attack, MutationClassTest,
                         ::testing::Range(0, static_cast<int>(Classes().size())),
                         [](const ::testing::TestParamInfo<int>& info) {
                           std::string name = Classes()[info.param].name;
                           for (char& ch : name) ch = std::isalnum(ch) ? ch : '_';
                           return name;
                         });

class FuzzerShard : public ::testing::TestWithParam<int> {};

// 4 shards of 2600 random mutations of random classes: >= 10 000 in all, none accepted.
TEST_P(FuzzerShard, AcceptsNoMutation) {
  Mutator m(20261215 + GetParam());
  Tally tally;
  const auto& classes = Classes();
  while (tally.total < 2600)
    Mutate(m, classes[m.Int(0, static_cast<int>(classes.size()) - 1)], &tally);
  Print(tally, "fuzzer shard " + std::to_string(GetParam()));
  RecordProperty("mutations", tally.total);
}

INSTANTIATE_TEST_SUITE_P(Attack, FuzzerShard, ::testing::Range(0, 4));

// The relabelling attack: every unsafe plan restated, with freshly computed witnesses, under
// every other controller-failure label. A relabelled plan that the checker accepts must be
// caught by the replay, unless it is the very plan that label's own reference run gives there
// (the same state and plan: then it is that label's genuine certificate, not a forgery).
TEST(Attack, RelabellingEveryUnsafePlanIsRejectedOrCaughtByReplay) {
  int unsafe = 0, rejected = 0, caught = 0, genuine = 0;
  for (const Corpus* corpus : {&Diamonds(), &NonConvex()}) {
    const Corpus& c = *corpus;
    const reach::ExactFreeSpace free_space(c.scenario.map);
    const auto frame = c.bounds.plan_chord ? reach::TubeFrame::kPlanChord : reach::TubeFrame::kAxes;
    const auto bounds = reach::DeviationBounds::FromJson(c.bounds_text, "bounds.json");
    for (const auto& text : c.certificates) {
      const json cert = json::parse(text);
      if (cert["verdict"] != "unsafe") continue;
      ++unsafe;
      const auto& st = cert["statement"];
      std::vector<geometry::Point2> plan;
      for (const auto& p : cert["prediction"]) plan.push_back({Exact(p[0]), Exact(p[1])});
      verify::CertificateStatement s{c.scenario.name,       c.scenario.digest, "", "",
                                     st["step"].get<int>(), c.scenario.dt,     {}};
      s.state = mpc::State(Exact(st["state"][0]), Exact(st["state"][1]), Exact(st["state"][2]));
      for (const auto& pair : bounds.pairs()) {
        if (pair.controller == st["controller"] && pair.failure == st["failure"]) continue;
        if (!pair.Bounded()) {  // the trusted bounds give no tube: every certificate is refused
          ++rejected;
          continue;
        }
        s.controller = pair.controller;
        s.failure = pair.failure;
        const auto m = c.scenario.ModelOf(pair.failure);
        const auto motion = reach::ComputeMotionBounds(c.scenario.dt, c.scenario.robot.v_max,
                                                       c.scenario.robot.omega_max, m.traction(),
                                                       m.steering(), m.speed_loss(), m.yaw_drift());
        const reach::Footprint footprint(
            c.scenario.robot.radius, motion.chord_margin,
            {cert["footprint"]["shape"] == "square" ? reach::FootprintShape::kSquare
                                                    : reach::FootprintShape::kDisc});
        const auto set =
            reach::ReachableSet::Build(plan, pair.sigma_x, pair.sigma_y, frame, footprint);
        reach::SafetyOptions so;
        so.collect_witnesses = true;
        const auto result = reach::CheckReachableSet(set, free_space, so);
        const std::string forged =
            verify::MakeCertificate(s, c.scenario.map, c.scenario.obstacle_names, free_space, plan,
                                    pair.sigma_x, pair.sigma_y, set, motion, result)
                .dump();
        if (!Valid(c, forged)) {
          ++rejected;
          continue;
        }
        const std::string why = ReplayMismatch(c, forged);
        if (!why.empty()) {
          ++caught;
          continue;
        }
        // Accepted by both: it must be that label's own plan at that step (its genuine one).
        const auto& run = c.replay.at({pair.controller, pair.failure});
        ASSERT_LT(s.step, static_cast<int>(run.size()));
        ASSERT_EQ(run[s.step].plan, plan) << "a relabelled plan was accepted";
        ++genuine;
      }
    }
  }
  std::cout << "[ relabel  ] " << unsafe << " unsafe plans, " << rejected + caught + genuine
            << " relabellings: " << rejected << " rejected by the checker, " << caught
            << " caught by replay, " << genuine
            << " identical to that label's own plan (not forgeries), 0 accepted\n";
  EXPECT_GT(unsafe, 10);
  EXPECT_GT(rejected + caught, 100);
}

}  // namespace
}  // namespace dtmr::proofs
