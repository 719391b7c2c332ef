// Coverage study (a benchmark program, not a test): on held-out noisy samples, how often the
// plausible set holds the true label, against the mean set size, for the paper's kNN scheme
// (N_s varies) and for the exact boundary-distance scheme (radius r varies), under the same
// metric (weighted by the inverse training standard deviation). Writes a CSV; plot it with
// plot_coverage.py.
//
//   coverage_study [--out coverage.csv] [--train N] [--test N] [--extra-noise S]
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "benchmarks/trees/synthetic_data.hpp"
#include "common/atomic_file.hpp"
#include "trees/boundary_distance.hpp"
#include "trees/decision_tree.hpp"
#include "trees/knn_perturbation.hpp"

namespace dtmr::trees {
namespace {

struct Row {
  std::string scheme;
  double parameter, coverage, mean_size, median_ns;
};

template <class F>
Row Evaluate(const std::string& scheme, double parameter, const SampleSet& test, F&& set_of) {
  std::size_t covered = 0, size = 0;
  std::vector<double> ns(test.size());
  for (std::size_t i = 0; i < test.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::uint64_t set = set_of(i);
    ns[i] = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
    covered += (set >> test.label[i]) & 1u;
    size += static_cast<std::size_t>(__builtin_popcountll(set));
  }
  std::nth_element(ns.begin(), ns.begin() + ns.size() / 2, ns.end());
  const double n = static_cast<double>(test.size());
  return {scheme, parameter, covered / n, size / n, ns[ns.size() / 2]};
}

int Main(int argc, char** argv) {
  std::string out = "coverage.csv";
  std::size_t n_train = 20000, n_test = 20000;
  double extra_noise = 0.05;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--out"))
      out = argv[i + 1];
    else if (!std::strcmp(argv[i], "--train"))
      n_train = std::stoul(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--test"))
      n_test = std::stoul(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--extra-noise"))
      extra_noise = std::stod(argv[i + 1]);
    else {
      std::cerr << "unknown option " << argv[i] << "\n";
      return 2;
    }
  }
  const SampleSet train = bench::SyntheticSamples(n_train, 21);
  // Held-out samples: the same signatures, observed with extra sensor noise.
  SampleSet test =
      bench::SyntheticSamples(n_test, 22, std::sqrt(0.12 * 0.12 + extra_noise * extra_noise));
  TreeOptions o;
  o.min_samples_leaf = 20;
  const DecisionTree tree = DecisionTree::Fit(train, o);
  std::size_t correct = 0;
  for (std::size_t i = 0; i < test.size(); ++i)
    correct += tree.Predict(test.x[i].data(), test.controller[i]) == test.label[i];
  std::cerr << "tree: " << tree.num_leaves() << " leaves, held-out accuracy "
            << 100.0 * correct / test.size() << " %\n";

  std::vector<Row> rows;
  for (MetricKind kind : {MetricKind::kL2, MetricKind::kLinf}) {
    const std::string suffix = kind == MetricKind::kL2 ? "-l2" : "-linf";
    Metric m;
    m.kind = kind;
    m.weights = tree.metric_weights();
    const BoundaryDistanceQuery boundary(tree, m);
    BoundaryResult br;
    for (double r : {0.0, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.25, 1.5}) {
      rows.push_back(Evaluate("boundary" + suffix, r, test, [&](std::size_t i) {
        boundary.Query(test.x[i].data(), test.controller[i], r, &br);
        return br.within_radius;
      }));
      std::cerr << "boundary" << suffix << " r=" << r << " done\n";
    }
    for (int ns : {1, 2, 5, 10, 20, 50, 100, 200, 400}) {
      KnnOptions k;
      k.neighbors = ns;
      k.metric = m;
      const KnnPerturbation knn(train, k);
      KnnResult kr;
      rows.push_back(Evaluate("knn" + suffix, ns, test, [&](std::size_t i) {
        knn.Query(test.x[i].data(), test.controller[i], &kr);
        return kr.plausible;
      }));
      std::cerr << "knn" << suffix << " N_s=" << ns << " done\n";
    }
  }
  std::ostringstream os;
  os << "scheme,parameter,coverage,mean_set_size,median_query_ns\n";
  for (const Row& r : rows)
    os << r.scheme << "," << r.parameter << "," << r.coverage << "," << r.mean_size << ","
       << r.median_ns << "\n";
  WriteFileAtomically(out, os.str());
  std::cout << os.str();
  return 0;
}

}  // namespace
}  // namespace dtmr::trees

int main(int argc, char** argv) {
  return dtmr::trees::Main(argc, argv);
}
