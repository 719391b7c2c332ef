// dtmr_fuzz: the parser fuzz test. From base inputs that dtmr wrote itself (tests/fuzz/
// make_corpus.sh: a scenario, a model directory, certificates and trusted inputs), it derives a
// deterministic corpus of mutated files, feeds each to the dtmr command that reads it, and checks
// that every run ends by itself within a time limit with exit code 0, 1 or 2 (never a signal, never
// 3, the internal-error code; exit 2 with a message on stderr).
//
//   dtmr_fuzz --dtmr EXE --corpus DIR --kind KIND --count N [--seed S] [--timeout SECONDS]
//             [--jobs J] [--keep DIR] [--log FILE]
//
// KIND: scenario, tree, samples, bounds, manifest, calibration, certificate, trusted. Failing
// inputs are copied to --keep (default: the working directory's dtmr_fuzz_failures/) with the
// command to reproduce.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;

// splitmix64: a small generator whose sequence is the same on every platform (the corpus must be).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, n) (n >= 1); the modulo bias is irrelevant here.
  std::size_t Below(std::size_t n) { return static_cast<std::size_t>(Next() % n); }

 private:
  std::uint64_t state_;
};

std::string Read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

void Write(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

// Tokens that parsers get wrong: out-of-range and non-finite numbers, signs, structure, YAML
// anchors and aliases, escapes, rationals with zero denominators.
const std::vector<std::string> kTokens = {"-",
                                          "0",
                                          "-1",
                                          "1e400",
                                          "-1e400",
                                          "1e-400",
                                          "nan",
                                          ".nan",
                                          "inf",
                                          ".inf",
                                          "-0",
                                          "4294967296",
                                          "18446744073709551616",
                                          "9223372036854775808",
                                          "\"",
                                          "'",
                                          "{",
                                          "}",
                                          "[",
                                          "]",
                                          ",",
                                          ":",
                                          "null",
                                          "true",
                                          "~",
                                          "\n",
                                          " ",
                                          "#",
                                          "&a ",
                                          "*a",
                                          "!!str ",
                                          "\\u0000",
                                          "\\ud800",
                                          "0.1",
                                          "1/0",
                                          "-1/3",
                                          "0/1",
                                          "1e308",
                                          "2.5e-324",
                                          "1000000",
                                          "\t",
                                          "- - -",
                                          "{}",
                                          "[]",
                                          "<<: *a",
                                          "\xff",
                                          "\xc3",
                                          "\"\"",
                                          "key: "};
const std::vector<std::string> kNumbers = {
    "0",      "-1",         "1e400",      "nan",  "-0",
    "1e-320", "1000000000", "2147483648", "0.5",  "1e9",
    "-1e9",   "3.5",        "7",          "1e-9", "99999999999999999999",
    "0x10",   "1/3",        "0/0",        "-2/0", "1e400/1",
    "inf",    "+1",         ".5",         "5."};

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::string line;
  std::istringstream is(text);
  while (std::getline(is, line)) lines.push_back(line);
  return lines;
}

std::string Join(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += l + "\n";
  return out;
}

// One random edit of `text`.
std::string Mutate(std::string text, Rng& rng) {
  if (text.empty()) return kTokens[rng.Below(kTokens.size())];
  const std::size_t at = rng.Below(text.size());
  switch (rng.Below(11)) {
    case 0:  // flip one byte
      text[at] = static_cast<char>(rng.Below(256));
      return text;
    case 1:  // delete a span
      return text.erase(at, 1 + rng.Below(16));
    case 2: {  // copy a span elsewhere
      const std::string span = text.substr(at, 1 + rng.Below(32));
      return text.insert(rng.Below(text.size()), span);
    }
    case 3:  // insert a token
      return text.insert(at, kTokens[rng.Below(kTokens.size())]);
    case 4: {  // replace a number
      std::vector<std::size_t> starts;
      for (std::size_t i = 0; i < text.size(); ++i) {
        if (std::isdigit(static_cast<unsigned char>(text[i])) &&
            (i == 0 || !std::isalnum(static_cast<unsigned char>(text[i - 1])))) {
          starts.push_back(i);
        }
      }
      if (starts.empty()) return text.insert(at, "1e400");
      const std::size_t s = starts[rng.Below(starts.size())];
      std::size_t e = s;
      while (e < text.size() &&
             (std::isalnum(static_cast<unsigned char>(text[e])) || text[e] == '.' ||
              text[e] == '-' || text[e] == '+' || text[e] == '/')) {
        ++e;
      }
      return text.replace(s, e - s, kNumbers[rng.Below(kNumbers.size())]);
    }
    case 5: {  // duplicate a line (duplicate keys in YAML and pretty-printed JSON)
      auto lines = Lines(text);
      if (lines.empty()) return text;
      const std::size_t l = rng.Below(lines.size());
      lines.insert(lines.begin() + l, lines[l]);
      return Join(lines);
    }
    case 6: {  // delete a line
      auto lines = Lines(text);
      if (lines.empty()) return text;
      lines.erase(lines.begin() + rng.Below(lines.size()));
      return Join(lines);
    }
    case 7: {  // swap two lines
      auto lines = Lines(text);
      if (lines.size() < 2) return text;
      std::swap(lines[rng.Below(lines.size())], lines[rng.Below(lines.size())]);
      return Join(lines);
    }
    case 8:  // truncate
      return text.substr(0, at);
    case 9: {  // replace a word by another word of the file (swapped keys, names, types)
      std::vector<std::pair<std::size_t, std::size_t>> words;
      for (std::size_t i = 0; i < text.size();) {
        if (std::isalpha(static_cast<unsigned char>(text[i])) || text[i] == '_') {
          std::size_t e = i;
          while (e < text.size() &&
                 (std::isalnum(static_cast<unsigned char>(text[e])) || text[e] == '_')) {
            ++e;
          }
          words.emplace_back(i, e - i);
          i = e;
        } else {
          ++i;
        }
      }
      if (words.size() < 2) return text;
      const auto [s, n] = words[rng.Below(words.size())];
      const auto [s2, n2] = words[rng.Below(words.size())];
      const std::string other = text.substr(s2, n2);
      return text.replace(s, n, other);
    }
    default: {  // repeat a span many times (long lines, deep nesting)
      const std::string span = text.substr(at, 1 + rng.Below(4));
      std::string many;
      for (std::size_t i = 0, n = 2 + rng.Below(200); i < n; ++i) many += span;
      return text.insert(at, many);
    }
  }
}

// One structural edit of a JSON document (a value replaced by an unexpected one, or removed), so
// that mutated files get past the syntax check into the readers' own validation.
std::string MutateJson(const std::string& text, Rng& rng) {
  using nlohmann::json;
  json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return text;
  const json flat = j.flatten();
  if (flat.empty() || !flat.is_object()) return text;
  auto it = flat.begin();
  std::advance(it, static_cast<long>(rng.Below(flat.size())));
  const json::json_pointer leaf(it.key());
  const std::vector<json> values = {0,
                                    -1,
                                    1.5,
                                    -0.0,
                                    1e308,
                                    -1e308,
                                    4.9e-324,
                                    9223372036854775807LL,
                                    -9223372036854775807LL - 1,
                                    18446744073709551615ULL,
                                    "",
                                    "x",
                                    "1/0",
                                    "-1/3",
                                    "0/1",
                                    "nan",
                                    "123456789012345678901234567890/7",
                                    nullptr,
                                    true,
                                    json::array(),
                                    json::object(),
                                    json::array({1, 2, 3}),
                                    json::object({{"x", 1}}),
                                    std::string(5000, 'a')};
  switch (rng.Below(4)) {
    case 0:
    case 1:  // replace a leaf
      j[leaf] = values[rng.Below(values.size())];
      break;
    case 2: {  // remove a leaf or its parent's entry
      json::json_pointer target = rng.Below(2) ? leaf : leaf.parent_pointer();
      if (target.empty()) break;
      const std::string last = target.back();
      json& parent = j[target.parent_pointer()];
      if (parent.is_object()) {
        parent.erase(last);
      } else if (parent.is_array() && !parent.empty()) {
        parent.erase(std::min<std::size_t>(std::stoul(last), parent.size() - 1));
      }
      break;
    }
    default: {  // copy one leaf's value over another (a plausible value in the wrong place)
      auto other = flat.begin();
      std::advance(other, static_cast<long>(rng.Below(flat.size())));
      j[leaf] = other.value();
    }
  }
  return j.dump(1);
}

struct Job {
  std::string name;               // kind_index
  fs::path work;                  // scratch directory of this input
  fs::path input;                 // the mutated file
  std::vector<std::string> argv;  // dtmr arguments
};

struct Outcome {
  int code = -1;   // exit code, or -1
  int signal = 0;  // terminating signal, or 0
  bool timed_out = false;
  std::string err;
};

// Links every file of `from` into `to` except `replaced`, which is written with `text`.
void ModelDirWith(const fs::path& from, const fs::path& to, const std::string& replaced,
                  const std::string& text) {
  fs::create_directories(to);
  for (const auto& e : fs::directory_iterator(from)) {
    if (e.path().filename() == replaced) continue;
    fs::create_symlink(fs::absolute(e.path()), to / e.path().filename());
  }
  Write(to / replaced, text);
}

class Fuzzer {
 public:
  Fuzzer(std::string dtmr, fs::path corpus, fs::path scratch)
      : dtmr_(std::move(dtmr)), corpus_(std::move(corpus)), scratch_(std::move(scratch)) {
    for (const auto& e : fs::directory_iterator(corpus_ / "cert" / "certificates")) {
      certificates_.push_back(e.path());
    }
    std::sort(certificates_.begin(), certificates_.end());
    if (certificates_.empty()) throw std::runtime_error("no certificates in the corpus");
  }

  // The base files of a kind and the command that reads a mutated one.
  std::vector<fs::path> Bases(const std::string& kind) const {
    const fs::path m = corpus_ / "model", c = corpus_ / "cert";
    if (kind == "scenario") {
      return {corpus_ / "tiny.yaml", fs::path(DTMR_SOURCE_DIR) / "scenarios" / "paper_sim.yaml",
              fs::path(DTMR_SOURCE_DIR) / "scenarios" / "jackal_lab.yaml",
              fs::path(DTMR_SOURCE_DIR) / "scenarios" / "jackal_ellipse.yaml"};
    }
    if (kind == "tree") return {m / "tree.json"};
    if (kind == "samples") return {m / "samples.csv", corpus_ / "queries.csv"};
    if (kind == "bounds") return {m / "bounds.json"};
    if (kind == "manifest") return {m / "manifest.json"};
    if (kind == "calibration") return {m / "calibration.json"};
    if (kind == "certificate") {
      std::vector<fs::path> some;
      for (std::size_t i = 0; i < certificates_.size(); i += 1 + certificates_.size() / 6) {
        some.push_back(certificates_[i]);
      }
      return some;
    }
    if (kind == "trusted") return {c / "trusted_inputs.json"};
    throw std::runtime_error("unknown kind '" + kind + "'");
  }

  Job Make(const std::string& kind, std::size_t index, std::uint64_t seed) const {
    std::uint64_t kind_hash = 1469598103934665603ull;  // FNV-1a: the same on every platform
    for (const char ch : kind)
      kind_hash = (kind_hash ^ static_cast<unsigned char>(ch)) * 1099511628211ull;
    Rng rng(seed * 0x100000001b3ull + index * 0x9e3779b97f4a7c15ull + kind_hash);
    const auto bases = Bases(kind);
    const fs::path base = bases[index % bases.size()];
    std::string text = Read(base);
    if (base.extension() == ".json" && rng.Below(2) == 0) {
      for (std::size_t n = 1 + rng.Below(2); n > 0; --n) text = MutateJson(text, rng);
      if (rng.Below(3) == 0) text = Mutate(text, rng);
    } else {
      for (std::size_t n = 1 + rng.Below(3); n > 0; --n) text = Mutate(text, rng);
    }
    Job job;
    job.name = kind + "_" + std::to_string(index);
    job.work = scratch_ / job.name;
    fs::create_directories(job.work);
    job.input = job.work / base.filename();
    Write(job.input, text);
    const std::string in = job.input.string(), out = (job.work / "out").string();
    const fs::path m = corpus_ / "model", c = corpus_ / "cert";
    const std::string tiny = (corpus_ / "tiny.yaml").string(),
                      queries = (corpus_ / "queries.csv").string();
    const std::string trusted = (c / "trusted_inputs.json").string(),
                      bounds = (c / "bounds.json").string();
    const std::string cert = certificates_[index % certificates_.size()].string();
    const std::string model = (job.work / "model").string();
    const std::size_t variant = (index / bases.size()) % 3;
    auto& a = job.argv;
    if (kind == "scenario") {
      if (base.filename() == "tiny.yaml" && variant != 2) {
        a = {"simulate", "--quiet", "--scenario", in, "--failure", variant ? "wind" : "s30",
             "--out",    out};
      } else if (base.filename() == "jackal_lab.yaml" && variant == 0) {
        a = {"simulate", "--quiet", "--scenario", in, "--controller", "pp", "--out", out};
      } else {
        // The whole loader, with the scenario converted to trusted inputs, and no episode.
        a = {"check", "--scenario", in, "--bounds", bounds, cert};
      }
    } else if (kind == "tree") {
      if (variant == 0) a = {"tree", "predict", "--tree", in, "--samples", queries};
      if (variant == 1)
        a = {"tree", "margin", "--tree", in, "--samples", queries, "--radius", "0.1"};
      if (variant == 2) {
        ModelDirWith(m, model, "tree.json", text);
        a = {"explain", "--model", model, "--controller", "c1", "--obs", "0.05,-0.02,0.1"};
      }
    } else if (kind == "samples") {
      const bool training = base.filename() == "samples.csv";
      if (training && variant == 0) a = {"tree", "fit", "--samples", in, "--out", out + ".json"};
      if (training && variant == 1) {
        a = {"tree", "knn", "--samples", in, "--queries", queries, "--neighbors", "3"};
      }
      if (training && variant == 2) {
        ModelDirWith(m, model, "samples.csv", text);
        a = {"explain", "--model", model, "--controller", "c0", "--obs", "0,0,0"};
      }
      if (!training) {
        a = {"tree",      variant == 1 ? "margin" : "predict",
             "--tree",    (m / "tree.json").string(),
             "--samples", in};
        if (variant == 2) {
          a = {"tree", "knn", "--samples", (m / "samples.csv").string(), "--queries", in};
        }
      }
    } else if (kind == "bounds") {
      if (variant == 0) a = {"check", "--trusted", trusted, "--bounds", in, cert};
      if (variant >= 1) {
        ModelDirWith(m, model, "bounds.json", text);
        a = {"run",       "--quiet", "--scenario", tiny,      "--model", model,
             "--failure", "s30",     "--policy",   "dt-only", "--out",   out};
      }
    } else if (kind == "manifest") {
      ModelDirWith(m, model, "manifest.json", text);
      a = {"explain", "--model", model, "--controller", "c2", "--obs", "0.1,0.1,-0.1", "--json"};
    } else if (kind == "calibration") {
      // Model::Load reads calibration.json for every command that loads a model; run also
      // computes the plausible sets' thresholds from it.
      ModelDirWith(m, model, "calibration.json", text);
      if (variant == 0) {
        a = {"explain", "--model", model, "--controller", "c0", "--obs", "0.05,0,0.1", "--json"};
      } else {
        a = {"run",      "--quiet", "--scenario",    tiny,
             "--model",  model,     "--failure",     "wind",
             "--policy", "full",    "--uncertainty", variant == 1 ? "knn" : "boundary",
             "--out",    out};
      }
    } else if (kind == "certificate") {
      a = {"check", "--trusted", trusted, "--bounds", bounds, in};
    } else if (kind == "trusted") {
      a = {"check", "--trusted", in, "--bounds", bounds, cert};
    }
    return job;
  }

  const std::string& dtmr() const { return dtmr_; }

 private:
  std::string dtmr_;
  fs::path corpus_, scratch_;
  std::vector<fs::path> certificates_;
};

pid_t Start(const std::string& dtmr, const Job& job) {
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  const int out = ::open((job.work / "stdout").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int err = ::open((job.work / "stderr").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int in = ::open("/dev/null", O_RDONLY);
  ::dup2(in, 0);
  ::dup2(out, 1);
  ::dup2(err, 2);
  ::setpgid(0, 0);  // its own process group, so that a timeout kills everything it started
  std::vector<char*> argv{const_cast<char*>(dtmr.c_str())};
  for (const auto& a : job.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  ::execv(dtmr.c_str(), argv.data());
  ::_exit(127);
}

std::string Command(const std::string& dtmr, const Job& job) {
  std::string cmd = dtmr;
  for (const auto& a : job.argv) cmd += " '" + a + "'";
  return cmd;
}

}  // namespace

int main(int argc, char** argv) {
  std::map<std::string, std::string> args{
      {"--seed", "1"}, {"--timeout", "60"}, {"--jobs", "2"}, {"--keep", "dtmr_fuzz_failures"}};
  for (int i = 1; i + 1 < argc; i += 2) args[argv[i]] = argv[i + 1];
  for (const char* required : {"--dtmr", "--corpus", "--kind", "--count"}) {
    if (!args.count(required)) {
      std::cerr << "usage: dtmr_fuzz --dtmr EXE --corpus DIR --kind KIND --count N [--seed S] "
                   "[--timeout SECONDS] [--jobs J] [--keep DIR]\n";
      return 2;
    }
  }
  const std::string kind = args["--kind"];
  const std::size_t count = std::stoul(args["--count"]);
  const std::uint64_t seed = std::stoull(args["--seed"]);
  const double timeout = std::stod(args["--timeout"]);
  const std::size_t jobs = std::max<std::size_t>(1, std::stoul(args["--jobs"]));
  const fs::path scratch =
      fs::temp_directory_path() / ("dtmr_fuzz_" + kind + "_" + std::to_string(::getpid()));
  fs::remove_all(scratch);
  fs::create_directories(scratch);
  const Fuzzer fuzzer(args["--dtmr"], args["--corpus"], scratch);

  struct Running {
    Job job;
    pid_t pid;
    std::chrono::steady_clock::time_point start;
  };
  std::unique_ptr<std::ofstream> log;  // --log FILE: one line per input (name, outcome, message)
  if (args.count("--log")) log = std::make_unique<std::ofstream>(args["--log"]);
  std::vector<Running> running;
  std::map<std::string, int> tally;  // "exit 0", "exit 2", "signal 11", "timeout", ...
  int failures = 0;
  const auto finish = [&](const Running& r, const Outcome& o) {
    std::string what = o.timed_out ? "timeout"
                       : o.signal  ? "signal " + std::to_string(o.signal)
                                   : "exit " + std::to_string(o.code);
    ++tally[what];
    if (log)
      *log << r.job.name << "\t" << what << "\t" << o.err.substr(0, o.err.find('\n')) << "\n";
    const bool ok = !o.timed_out && o.signal == 0 && o.code >= 0 && o.code <= 2 &&
                    (o.code != 2 || !o.err.empty());
    if (!ok) {
      ++failures;
      const fs::path keep = fs::path(args["--keep"]) / r.job.name;
      fs::create_directories(keep);
      fs::copy_file(r.job.input, keep / r.job.input.filename(),
                    fs::copy_options::overwrite_existing);
      Write(keep / "command", Command(fuzzer.dtmr(), r.job) + "\n");
      std::cerr << "FAIL " << r.job.name << ": " << what << "\n  " << Command(fuzzer.dtmr(), r.job)
                << "\n  stderr: " << o.err.substr(0, 500) << "\n  input kept in " << keep << "\n";
    }
    fs::remove_all(r.job.work);
  };
  std::size_t next = 0;
  while (next < count || !running.empty()) {
    while (next < count && running.size() < jobs) {
      Job job = fuzzer.Make(kind, next++, seed);
      const pid_t pid = Start(fuzzer.dtmr(), job);
      running.push_back({std::move(job), pid, std::chrono::steady_clock::now()});
    }
    bool reaped = false;
    for (std::size_t i = 0; i < running.size(); ++i) {
      int status = 0;
      const pid_t done = ::waitpid(running[i].pid, &status, WNOHANG);
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - running[i].start)
              .count();
      Outcome o;
      if (done == 0 && seconds <= timeout) continue;
      if (done == 0) {  // over the time limit
        ::kill(-running[i].pid, SIGKILL);
        ::waitpid(running[i].pid, &status, 0);
        o.timed_out = true;
      } else if (WIFEXITED(status)) {
        o.code = WEXITSTATUS(status);
      } else if (WIFSIGNALED(status)) {
        o.signal = WTERMSIG(status);
      }
      o.err = Read(running[i].job.work / "stderr");
      finish(running[i], o);
      running.erase(running.begin() + i);
      --i;
      reaped = true;
    }
    if (!reaped) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  fs::remove_all(scratch);
  std::cout << "dtmr_fuzz " << kind << ": " << count << " inputs (seed " << seed << "):";
  for (const auto& [what, n] : tally) std::cout << " " << what << " x" << n << ";";
  std::cout << " " << failures << " failures\n";
  return failures == 0 ? 0 : 1;
}
