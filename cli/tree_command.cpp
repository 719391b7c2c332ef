// dtmr tree fit | predict | margin | knn: the trees/ library from the command line.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "common/atomic_file.hpp"
#include "common/exact_double.hpp"
#include "common/input_error.hpp"
#include "trees/boundary_distance.hpp"
#include "trees/decision_tree.hpp"
#include "trees/knn_perturbation.hpp"
#include "trees/samples.hpp"

namespace dtmr::cli {
namespace {

struct TreeFitOptions {
  std::string samples, out, criterion = "gini";
  std::vector<std::string> class_weights;  // NAME=WEIGHT
  int max_depth = -1, min_samples_leaf = 1, min_samples_split = 2;
};

int RunTreeFit(const TreeFitOptions& o) {
  CheckOutputFile(o.out);
  trees::TreeOptions options;
  if (o.criterion == "gini")
    options.criterion = trees::Criterion::kGini;
  else if (o.criterion == "entropy")
    options.criterion = trees::Criterion::kEntropy;
  else
    throw InputError("command line", 0, "--criterion",
                     "must be gini or entropy, got '" + o.criterion + "'");
  options.max_depth = o.max_depth;
  options.min_samples_leaf = o.min_samples_leaf;
  options.min_samples_split = o.min_samples_split;
  const trees::SampleSet samples = trees::ReadSamples(o.samples);
  if (!o.class_weights.empty()) {
    options.class_weights.assign(samples.label_names.size(), 1.0);
    for (const std::string& item : o.class_weights) {
      const auto eq = item.find('=');
      double w = 0;
      if (eq == std::string::npos || !ParseFiniteDouble(item.substr(eq + 1), &w) || !(w > 0))
        throw InputError("command line", 0, "--class-weights",
                         "expected NAME=WEIGHT with a positive weight, got '" + item + "'");
      const std::string name = item.substr(0, eq);
      const auto it = std::find(samples.label_names.begin(), samples.label_names.end(), name);
      if (it == samples.label_names.end())
        throw InputError(o.samples, 0, "--class-weights",
                         "label '" + name + "' does not occur in the samples");
      options.class_weights[it - samples.label_names.begin()] = w;
    }
  }
  std::string why;
  if (!options.IsValid(&why)) throw InputError("command line", 0, "options", why);
  if (samples.controller_names.size() > trees::TreeOptions::kMaxControllersForSubsetSearch)
    throw InputError(o.samples, 0, "controller", "more than 16 controllers");
  const trees::DecisionTree tree = trees::DecisionTree::Fit(samples, options);
  tree.Save(o.out);
  std::cout << "fitted " << tree.num_leaves() << " leaves, depth " << tree.depth() << " on "
            << samples.size() << " samples; wrote " << o.out << "\n";
  return 0;
}

int RunTreePredict(const std::string& tree_file, const std::string& samples_file,
                   const std::string& out) {
  if (!out.empty()) CheckOutputFile(out);
  const trees::DecisionTree tree = trees::DecisionTree::Load(tree_file);
  trees::SampleReadOptions read;
  read.require_label = false;
  read.controller_names = tree.controller_names();
  const trees::SampleSet q = trees::ReadSamples(samples_file, read);
  std::ostringstream os;
  os << "label,explanation\n";
  for (std::size_t i = 0; i < q.size(); ++i) {
    const trees::Explanation e = tree.Explain(q.x[i].data(), q.controller[i]);
    os << tree.label_names()[e.label] << "," << tree.ExplanationText(e) << "\n";
  }
  if (out.empty())
    std::cout << os.str();
  else
    WriteFileAtomically(out, os.str());
  return 0;
}

struct MarginOptions {
  std::string tree, samples, out, metric = "l2";
  double radius = 0;
  std::vector<double> weights;  // empty: the tree's metric_weights
};

trees::Metric ParseMetric(const std::string& kind, const std::vector<double>& weights,
                          const std::array<double, trees::kNumAxes>& defaults) {
  trees::Metric m;
  if (kind == "l2")
    m.kind = trees::MetricKind::kL2;
  else if (kind == "linf")
    m.kind = trees::MetricKind::kLinf;
  else
    throw InputError("command line", 0, "--metric", "must be l2 or linf, got '" + kind + "'");
  m.weights = defaults;
  if (!weights.empty()) {
    if (weights.size() != trees::kNumAxes)
      throw InputError("command line", 0, "--weights", "needs 3 values WDX,WDY,WDTHETA");
    for (int a = 0; a < trees::kNumAxes; ++a) m.weights[a] = weights[a];
  }
  std::string why;
  if (!m.IsValid(&why)) throw InputError("command line", 0, "--weights", why);
  return m;
}

std::string LabelSet(std::uint64_t mask, const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t l = 0; l < names.size(); ++l)
    if ((mask >> l) & 1u) out += (out.empty() ? "" : ";") + names[l];
  return out;
}

int RunTreeMargin(const MarginOptions& o) {
  if (!o.out.empty()) CheckOutputFile(o.out);
  const trees::DecisionTree tree = trees::DecisionTree::Load(o.tree);
  const trees::Metric metric = ParseMetric(o.metric, o.weights, tree.metric_weights());
  if (!(std::isfinite(o.radius) && o.radius >= 0))
    throw InputError("command line", 0, "--radius", "must be finite and >= 0");
  trees::SampleReadOptions read;
  read.require_label = false;
  read.controller_names = tree.controller_names();
  const trees::SampleSet q = trees::ReadSamples(o.samples, read);
  const trees::BoundaryDistanceQuery query(tree, metric);
  trees::BoundaryResult r;
  std::ostringstream os;
  os << "label,distance,nearest_other_label,witness_dx,witness_dy,witness_dtheta,"
        "labels_within_radius\n";
  for (std::size_t i = 0; i < q.size(); ++i) {
    query.Query(q.x[i].data(), q.controller[i], o.radius, &r);
    os << tree.label_names()[r.label] << ",";
    if (r.nearest_other_label < 0) {
      os << "inf,,,,";
    } else {
      if (!r.witness_verified)  // cannot happen for a valid partition; never print a false witness
        throw std::logic_error("witness not verified at line " + std::to_string(q.line[i]));
      os << FormatDouble(r.distance) << "," << tree.label_names()[r.nearest_other_label] << ","
         << FormatDouble(r.witness[0]) << "," << FormatDouble(r.witness[1]) << ","
         << FormatDouble(r.witness[2]) << ",";
    }
    os << LabelSet(r.within_radius, tree.label_names()) << "\n";
  }
  if (o.out.empty())
    std::cout << os.str();
  else
    WriteFileAtomically(o.out, os.str());
  return 0;
}

struct KnnCommandOptions {
  std::string samples, queries, out, metric = "l2";
  int neighbors = 10;
  std::vector<double> weights;  // empty: 1 / training std
};

int RunTreeKnn(const KnnCommandOptions& o) {
  if (o.neighbors < 1)
    throw InputError("command line", 0, "--neighbors",
                     "must be >= 1, got " + std::to_string(o.neighbors));
  if (!o.out.empty()) CheckOutputFile(o.out);
  const trees::SampleSet train = trees::ReadSamples(o.samples);
  trees::KnnOptions options;
  options.neighbors = o.neighbors;
  options.metric = ParseMetric(o.metric, o.weights, trees::InverseStdWeights(train));
  trees::SampleReadOptions read;
  read.require_label = false;
  read.controller_names = train.controller_names;
  const trees::SampleSet q = trees::ReadSamples(o.queries, read);
  const trees::KnnPerturbation knn(train, options);
  std::ostringstream os;
  os << "delta,plausible,radius\n";
  trees::KnnResult r;
  for (std::size_t i = 0; i < q.size(); ++i) {
    knn.Query(q.x[i].data(), q.controller[i], &r);
    os << FormatDouble(r.delta) << "," << LabelSet(r.plausible, train.label_names) << ","
       << FormatDouble(r.radius) << "\n";
  }
  if (o.out.empty())
    std::cout << os.str();
  else
    WriteFileAtomically(o.out, os.str());
  return 0;
}

}  // namespace

void AddTreeCommands(CLI::App& app, Context& context) {
  CLI::App* tree = app.add_subcommand("tree", "decision-tree monitor: fit, predict, margin, knn");
  tree->require_subcommand(1);

  auto fit_options = std::make_shared<TreeFitOptions>();
  CLI::App* fit = tree->add_subcommand("fit", "fit a CART tree on samples, write tree.json");
  fit->add_option("--samples", fit_options->samples, "CSV dx,dy,dtheta,controller,failure")
      ->required();
  fit->add_option("--out", fit_options->out, "output tree.json")->required();
  fit->add_option("--max-depth", fit_options->max_depth, "maximum depth (default unlimited: -1)")
      ->check(IntegerIn(-1, 10000));
  fit->add_option("--min-samples-leaf", fit_options->min_samples_leaf, "minimum samples per leaf")
      ->check(IntegerIn(1, 1000000000));
  fit->add_option("--min-samples-split", fit_options->min_samples_split,
                  "minimum samples to split a node")
      ->check(IntegerIn(2, 1000000000));
  fit->add_option("--criterion", fit_options->criterion, "gini or entropy")
      ->check(OneOf({"gini", "entropy"}));
  fit->add_option("--class-weights", fit_options->class_weights,
                  "per-label weights NAME=W,NAME=W (others 1)")
      ->delimiter(',');
  fit->callback([fit_options, &context] { context.exit_code = RunTreeFit(*fit_options); });

  auto predict_options = std::make_shared<std::array<std::string, 3>>();
  CLI::App* predict =
      tree->add_subcommand("predict", "label and explanation per sample (CSV label,explanation)");
  predict->add_option("--tree", (*predict_options)[0], "tree.json")->required();
  predict->add_option("--samples", (*predict_options)[1], "CSV dx,dy,dtheta,controller")
      ->required();
  predict->add_option("--out", (*predict_options)[2], "output CSV (default: stdout)");
  predict->callback([predict_options, &context] {
    context.exit_code =
        RunTreePredict((*predict_options)[0], (*predict_options)[1], (*predict_options)[2]);
  });
  auto margin_options = std::make_shared<MarginOptions>();
  CLI::App* margin = tree->add_subcommand(
      "margin", "exact distance to the decision boundary per sample, with witness and label set");
  margin->add_option("--tree", margin_options->tree, "tree.json")->required();
  margin->add_option("--samples", margin_options->samples, "CSV dx,dy,dtheta,controller")
      ->required();
  margin->add_option("--metric", margin_options->metric, "l2 (default) or linf")
      ->check(OneOf({"l2", "linf"}));
  margin
      ->add_option("--radius", margin_options->radius,
                   "labels within this distance are listed (default 0)")
      ->check(NumberIn(0, std::numeric_limits<double>::infinity()));
  margin
      ->add_option("--weights", margin_options->weights,
                   "per-axis weights WDX,WDY,WDTHETA (default: the tree's metric_weights)")
      ->delimiter(',')
      ->check(NumberIn(0, std::numeric_limits<double>::infinity(), true));
  margin->add_option("--out", margin_options->out, "output CSV (default: stdout)");
  margin->callback(
      [margin_options, &context] { context.exit_code = RunTreeMargin(*margin_options); });
  auto knn_options = std::make_shared<KnnCommandOptions>();
  CLI::App* knn = tree->add_subcommand(
      "knn", "the paper's kNN perturbation scheme: delta* and the plausible set per query");
  knn->add_option("--samples", knn_options->samples, "training CSV dx,dy,dtheta,controller,failure")
      ->required();
  knn->add_option("--queries", knn_options->queries, "CSV dx,dy,dtheta,controller")->required();
  knn->add_option("--neighbors", knn_options->neighbors, "N_s (default 10)")
      ->check(IntegerIn(1, 100000));
  knn->add_option("--metric", knn_options->metric, "l2 (default) or linf")
      ->check(OneOf({"l2", "linf"}));
  knn->add_option("--weights", knn_options->weights,
                  "per-axis weights WDX,WDY,WDTHETA (default: 1 / training std)")
      ->delimiter(',')
      ->check(NumberIn(0, std::numeric_limits<double>::infinity(), true));
  knn->add_option("--out", knn_options->out, "output CSV (default: stdout)");
  knn->callback([knn_options, &context] { context.exit_code = RunTreeKnn(*knn_options); });
}

}  // namespace dtmr::cli
