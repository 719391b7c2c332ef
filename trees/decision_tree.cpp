#include "trees/decision_tree.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/exact_double.hpp"
#include "common/input_error.hpp"
#include "common/json.hpp"
#include "common/throw.hpp"

namespace dtmr::trees {

const char* CriterionName(Criterion c) {
  return c == Criterion::kGini ? "gini" : "entropy";
}

bool TreeOptions::IsValid(std::string* why) const {
  std::ostringstream reason;
  if (min_samples_leaf < 1)
    reason << "min_samples_leaf must be >= 1, got " << min_samples_leaf;
  else if (min_samples_split < 2)
    reason << "min_samples_split must be >= 2, got " << min_samples_split;
  else if (max_depth == 0)
    reason << "max_depth must be positive or negative (unlimited), got 0";
  else
    for (double w : class_weights)
      if (!(std::isfinite(w) && w > 0)) {
        reason << "class weight " << w << " is not positive and finite";
        break;
      }
  if (reason.str().empty()) {
    for (double w : controller_weights)
      if (!(std::isfinite(w) && w > 0)) {
        reason << "controller weight " << w << " is not positive and finite";
        break;
      }
  }
  if (why) *why = reason.str();
  return reason.str().empty();
}

namespace internal {
namespace {

// One sample in a feature's presorted order; the label travels along so that the split scan
// reads memory sequentially.
struct Entry {
  double value;
  std::int32_t index;
  std::int32_t label;
};

// Weighted impurity times the node weight W (so that children add up): Gini W - sum c^2 / W,
// entropy W log W - sum c log c. Smaller is better.
double WeightedImpurity(const double* c, int k, double total, Criterion criterion) {
  if (total <= 0) return 0.0;
  if (criterion == Criterion::kGini) {
    double s = 0;
    for (int i = 0; i < k; ++i) s += c[i] * c[i];
    return total - s / total;
  }
  double s = 0;
  for (int i = 0; i < k; ++i)
    if (c[i] > 0) s += c[i] * std::log(c[i]);
  return total * std::log(total) - s;
}

double Midpoint(double lo, double hi) {
  double t = lo / 2 + hi / 2;
  if (!(t < hi) || !std::isfinite(t)) t = lo;  // as scikit-learn: never equal to the upper value
  if (t < lo) t = lo;
  return t;
}

}  // namespace
}  // namespace internal

DecisionTree DecisionTree::Fit(const SampleSet& s, const TreeOptions& options) {
  using internal::Entry;
  DTMR_THROW_UNLESS(s.labelled() && s.size() > 0, "Fit needs labelled, non-empty samples");
  const int k = static_cast<int>(s.label_names.size());
  const int num_controllers = static_cast<int>(s.controller_names.size());
  std::string why;
  DTMR_THROW_UNLESS(options.IsValid(&why), why);
  DTMR_THROW_UNLESS(
      options.class_weights.empty() || static_cast<int>(options.class_weights.size()) == k,
      "class_weights has " << options.class_weights.size() << " entries for " << k << " labels");
  DTMR_THROW_UNLESS(num_controllers <= TreeOptions::kMaxControllersForSubsetSearch,
                    "at most " << TreeOptions::kMaxControllersForSubsetSearch
                               << " controllers for the exhaustive subset search, got "
                               << num_controllers);
  DTMR_THROW_UNLESS(k <= kMaxLabels, "at most " << kMaxLabels << " labels, got " << k);
  const std::size_t n = s.size();
  DTMR_THROW_UNLESS(n < static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()),
                    "too many samples: " << n);
  std::vector<double> class_weight(k, 1.0);
  if (!options.class_weights.empty()) class_weight = options.class_weights;
  DTMR_THROW_UNLESS(options.controller_weights.empty() ||
                        static_cast<int>(options.controller_weights.size()) == num_controllers,
                    "controller_weights has " << options.controller_weights.size()
                                              << " entries for " << num_controllers
                                              << " controllers");
  std::vector<double> weight(n);  // per sample: its class's weight times its controller's
  for (std::size_t i = 0; i < n; ++i) {
    weight[i] =
        class_weight[s.label[i]] *
        (options.controller_weights.empty() ? 1.0 : options.controller_weights[s.controller[i]]);
  }

  DecisionTree tree;
  tree.label_names_ = s.label_names;
  tree.controller_names_ = s.controller_names;

  // Presort once per axis (ties by sample index, so the order is a function of the input).
  std::array<std::vector<Entry>, kNumAxes> sorted;
  for (int a = 0; a < kNumAxes; ++a) {
    auto& v = sorted[a];
    v.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      v[i] = Entry{s.x[i][a], static_cast<std::int32_t>(i), s.label[i]};
    std::sort(v.begin(), v.end(), [](const Entry& p, const Entry& q) {
      return p.value < q.value || (p.value == q.value && p.index < q.index);
    });
  }
  std::vector<Entry> buffer(n);
  std::vector<std::uint8_t> goes_left(n);

  struct Task {
    std::size_t begin, end;
    int depth, parent;
    bool is_left;
  };
  std::vector<Task> stack{{0, n, 0, -1, false}};
  std::vector<double> wc(k), uc_d(k), lw(k), rw(k);
  std::vector<std::int64_t> uc(k);
  std::vector<double> cw(static_cast<std::size_t>(num_controllers) * k);
  std::vector<std::int64_t> cn(num_controllers);
  const double kInf = std::numeric_limits<double>::infinity();

  while (!stack.empty()) {
    const Task task = stack.back();
    stack.pop_back();
    const int id = static_cast<int>(tree.nodes_.size());
    tree.nodes_.emplace_back();
    if (task.parent >= 0)
      (task.is_left ? tree.nodes_[task.parent].left : tree.nodes_[task.parent].right) = id;

    const std::size_t b = task.begin, e = task.end, count = e - b;
    std::fill(wc.begin(), wc.end(), 0.0);
    std::fill(uc.begin(), uc.end(), 0);
    for (std::size_t j = b; j < e; ++j) {
      const int y = sorted[0][j].label;
      wc[y] += weight[sorted[0][j].index];
      ++uc[y];
    }
    double total = 0;
    int classes_present = 0, label = 0;
    for (int y = 0; y < k; ++y) {
      total += wc[y];
      classes_present += uc[y] > 0;
      if (wc[y] > wc[label]) label = y;
    }
    tree.nodes_[id].label = label;
    tree.class_counts_.insert(tree.class_counts_.end(), uc.begin(), uc.end());

    const std::size_t msl = static_cast<std::size_t>(options.min_samples_leaf);
    if (classes_present <= 1 || count < static_cast<std::size_t>(options.min_samples_split) ||
        count < 2 * msl || (options.max_depth > 0 && task.depth >= options.max_depth))
      continue;  // leaf

    double best = kInf;
    int best_feature = -1;
    double best_threshold = 0;
    std::uint64_t best_mask = 0;

    for (int a = 0; a < kNumAxes; ++a) {
      const Entry* v = sorted[a].data();
      std::fill(lw.begin(), lw.end(), 0.0);
      double left_total = 0;
      for (std::size_t j = b; j + 1 < e; ++j) {
        const int y = v[j].label;
        lw[y] += weight[v[j].index];
        left_total += weight[v[j].index];
        const std::size_t left_count = j - b + 1;
        if (left_count < msl) continue;
        if (count - left_count < msl) break;
        if (!(v[j].value < v[j + 1].value)) continue;
        for (int c = 0; c < k; ++c) rw[c] = wc[c] - lw[c];
        const double proxy =
            internal::WeightedImpurity(lw.data(), k, left_total, options.criterion) +
            internal::WeightedImpurity(rw.data(), k, total - left_total, options.criterion);
        if (proxy < best) {
          best = proxy;
          best_feature = a;
          best_threshold = internal::Midpoint(v[j].value, v[j + 1].value);
        }
      }
    }

    // Controller subsets, in Gray-code order so that each step moves one controller.
    std::fill(cw.begin(), cw.end(), 0.0);
    std::fill(cn.begin(), cn.end(), 0);
    for (std::size_t j = b; j < e; ++j) {
      const int i = sorted[0][j].index;
      const int c = s.controller[i];
      cw[static_cast<std::size_t>(c) * k + s.label[i]] += weight[i];
      ++cn[c];
    }
    std::vector<int> present;
    for (int c = 0; c < num_controllers; ++c)
      if (cn[c] > 0) present.push_back(c);
    const int m = static_cast<int>(present.size());
    if (m >= 2) {
      // Left always holds present[0]; bits of g choose present[1..m-1].
      std::fill(lw.begin(), lw.end(), 0.0);
      std::int64_t left_count = cn[present[0]];
      for (int y = 0; y < k; ++y) lw[y] = cw[static_cast<std::size_t>(present[0]) * k + y];
      const std::uint64_t subsets = std::uint64_t{1} << (m - 1);
      std::uint64_t g_prev = 0;
      for (std::uint64_t step = 0; step < subsets; ++step) {
        const std::uint64_t g = step ^ (step >> 1);
        if (step > 0) {
          const std::uint64_t flip = g ^ g_prev;
          const int bit = __builtin_ctzll(flip);
          const int c = present[bit + 1];
          const double sign = (g & flip) ? 1.0 : -1.0;
          for (int y = 0; y < k; ++y) lw[y] += sign * cw[static_cast<std::size_t>(c) * k + y];
          left_count += (g & flip) ? cn[c] : -cn[c];
        }
        g_prev = g;
        if (g == subsets - 1) continue;  // everything left: not a split
        const std::size_t lc = static_cast<std::size_t>(left_count);
        if (lc < msl || count - lc < msl) continue;
        double left_total = 0;
        for (int y = 0; y < k; ++y) {
          if (lw[y] < 0) lw[y] = 0;  // cancellation guard
          left_total += lw[y];
          rw[y] = std::max(0.0, wc[y] - lw[y]);
        }
        const double proxy =
            internal::WeightedImpurity(lw.data(), k, left_total, options.criterion) +
            internal::WeightedImpurity(rw.data(), k, total - left_total, options.criterion);
        if (proxy < best) {
          best = proxy;
          best_feature = kControllerFeature;
          std::uint64_t mask = std::uint64_t{1} << present[0];
          for (int q = 1; q < m; ++q)
            if ((g >> (q - 1)) & 1u) mask |= std::uint64_t{1} << present[q];
          best_mask = mask;
        }
      }
    }
    if (best_feature < 0) continue;  // no admissible split: leaf

    std::size_t left_count = 0;
    for (std::size_t j = b; j < e; ++j) {
      const int i = sorted[0][j].index;
      const bool left = best_feature == kControllerFeature
                            ? ((best_mask >> s.controller[i]) & 1u) != 0
                            : s.x[i][best_feature] <= best_threshold;
      goes_left[i] = left;
      left_count += left;
    }
    if (best_feature == kControllerFeature && 2 * left_count >= count) {
      // Controllers never seen at this node follow the larger side (ties left).
      for (int c = 0; c < num_controllers; ++c)
        if (cn[c] == 0) best_mask |= std::uint64_t{1} << c;
    }
    for (int a = 0; a < kNumAxes; ++a) {
      Entry* v = sorted[a].data();
      std::size_t l = b, r = b + left_count;
      for (std::size_t j = b; j < e; ++j)
        (goes_left[v[j].index] ? buffer[l++] : buffer[r++]) = v[j];
      std::copy(buffer.begin() + b, buffer.begin() + e, v + b);
    }
    TreeNode& node = tree.nodes_[id];
    node.feature = best_feature;
    node.threshold = best_feature == kControllerFeature ? 0.0 : best_threshold;
    node.left_controllers = best_feature == kControllerFeature ? best_mask : 0;
    stack.push_back({b + left_count, e, task.depth + 1, id, false});
    stack.push_back({b, b + left_count, task.depth + 1, id, true});
  }

  // Metric weights: inverse standard deviation per axis.
  for (int a = 0; a < kNumAxes; ++a) {
    double mean = 0;
    for (std::size_t i = 0; i < n; ++i) mean += s.x[i][a];
    mean /= static_cast<double>(n);
    double var = 0;
    for (std::size_t i = 0; i < n; ++i) var += (s.x[i][a] - mean) * (s.x[i][a] - mean);
    const double sd = std::sqrt(var / static_cast<double>(n));
    tree.metric_weights_[a] = sd > 0 && std::isfinite(1 / sd) ? 1 / sd : 1.0;
  }
  tree.training_ = {{"criterion", CriterionName(options.criterion)},
                    {"max_depth", options.max_depth},
                    {"min_samples_leaf", options.min_samples_leaf},
                    {"min_samples_split", options.min_samples_split},
                    {"class_weights", options.class_weights},
                    {"controller_weights", options.controller_weights},
                    {"samples", n}};
  return tree;
}

Explanation DecisionTree::Explain(const double* x, int controller) const {
  Explanation e;
  int n = 0;
  while (nodes_[n].feature >= 0) {
    const TreeNode& node = nodes_[n];
    if (node.feature == kControllerFeature) {
      const bool left = ((node.left_controllers >> controller) & 1u) != 0;
      e.controllers &= left ? node.left_controllers : ~node.left_controllers;
      e.constrains_controller = true;
      n = left ? node.left : node.right;
    } else if (x[node.feature] <= node.threshold) {
      e.upper[node.feature] = std::min(e.upper[node.feature], node.threshold);
      n = node.left;
    } else {
      e.lower[node.feature] = std::max(e.lower[node.feature], node.threshold);
      n = node.right;
    }
  }
  if (num_controllers() < 64) e.controllers &= (std::uint64_t{1} << num_controllers()) - 1;
  e.leaf = n;
  e.label = nodes_[n].label;
  return e;
}

std::string DecisionTree::ExplanationText(const Explanation& e) const {
  std::vector<std::string> parts;
  for (int a = 0; a < kNumAxes; ++a) {
    if (std::isfinite(e.lower[a]))
      parts.push_back(std::string(FeatureName(a)) + " > " + FormatDouble(e.lower[a]));
    if (std::isfinite(e.upper[a]))
      parts.push_back(std::string(FeatureName(a)) + " <= " + FormatDouble(e.upper[a]));
  }
  if (e.constrains_controller) {
    std::vector<std::string> names;
    for (int c = 0; c < num_controllers(); ++c)
      if ((e.controllers >> c) & 1u) names.push_back(controller_names_[c]);
    if (names.size() == 1) {
      parts.push_back("controller = " + names[0]);
    } else {
      std::string set;
      for (const auto& nm : names) set += (set.empty() ? "" : "; ") + nm;
      parts.push_back("controller in {" + set + "}");
    }
  }
  if (parts.empty()) return "true";
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : " and ") + p;
  return out;
}

void DecisionTree::set_metric_weights(const std::array<double, kNumAxes>& w) {
  for (double v : w) DTMR_THROW_UNLESS(std::isfinite(v) && v > 0, "metric weight " << v);
  metric_weights_ = w;
}

int DecisionTree::depth() const {
  int best = 0;
  std::vector<std::pair<int, int>> stack{{0, 0}};  // (node, depth); ids need not be preorder
  while (!stack.empty()) {
    const auto [n, d] = stack.back();
    stack.pop_back();
    best = std::max(best, d);
    if (!nodes_[n].is_leaf()) {
      stack.push_back({nodes_[n].left, d + 1});
      stack.push_back({nodes_[n].right, d + 1});
    }
  }
  return best;
}

int DecisionTree::num_leaves() const {
  int c = 0;
  for (const auto& n : nodes_) c += n.is_leaf();
  return c;
}

// ---------------------------------------------------------------- tree.json

nlohmann::json DecisionTree::ToJson() const {
  using nlohmann::json;
  json nodes = json::array();
  for (std::size_t n = 0; n < nodes_.size(); ++n) {
    const TreeNode& node = nodes_[n];
    json j;
    j["id"] = n;
    if (node.is_leaf()) {
      j["leaf"] = true;
    } else {
      j["feature"] = FeatureName(node.feature);
      if (node.feature == kControllerFeature) {
        json left = json::array();
        for (int c = 0; c < num_controllers(); ++c)
          if ((node.left_controllers >> c) & 1u) left.push_back(controller_names_[c]);
        j["left_controllers"] = left;
      } else {
        j["threshold"] = node.threshold;
      }
      j["left"] = node.left;
      j["right"] = node.right;
    }
    j["label"] = label_names_[node.label];
    j["class_counts"] = std::vector<std::int64_t>(ClassCounts(static_cast<int>(n)),
                                                  ClassCounts(static_cast<int>(n)) + num_labels());
    nodes.push_back(j);
  }
  json out;
  out["format"] = "dtmr-tree";
  out["version"] = 1;
  out["features"] = {"dx", "dy", "dtheta", "controller"};
  out["labels"] = label_names_;
  out["controllers"] = controller_names_;
  out["metric_weights"] = {
      {"dx", metric_weights_[0]}, {"dy", metric_weights_[1]}, {"dtheta", metric_weights_[2]}};
  if (!training_.is_null()) out["training"] = training_;
  out["nodes"] = nodes;
  return out;
}

namespace {

[[noreturn]] void Bad(const std::string& file, const std::string& key, const std::string& why) {
  throw InputError(file, 0, key, why);
}

void CheckKeys(const nlohmann::json& j, const std::set<std::string>& allowed,
               const std::string& file, const std::string& where) {
  if (!j.is_object()) Bad(file, where, "must be an object");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!allowed.count(it.key()))
      Bad(file, (where.empty() ? "" : where + ".") + it.key(), "unknown key");
}

const nlohmann::json& Need(const nlohmann::json& j, const std::string& key, const std::string& file,
                           const std::string& where) {
  auto it = j.find(key);
  if (it == j.end()) Bad(file, (where.empty() ? "" : where + ".") + key, "missing");
  return *it;
}

std::vector<std::string> Names(const nlohmann::json& j, const std::string& file,
                               const std::string& key) {
  if (!j.is_array()) Bad(file, key, "must be an array of names");
  std::vector<std::string> names;
  std::set<std::string> seen;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string k = key + "[" + std::to_string(i) + "]";
    if (!j[i].is_string() || j[i].get<std::string>().empty()) Bad(file, k, "must be a name");
    if (j[i].get<std::string>().find(';') != std::string::npos) Bad(file, k, "name contains ';'");
    if (!seen.insert(j[i].get<std::string>()).second) Bad(file, k, "duplicate name");
    names.push_back(j[i].get<std::string>());
  }
  return names;
}

double Number(const nlohmann::json& j, const std::string& file, const std::string& key) {
  if (!j.is_number()) Bad(file, key, "must be a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) Bad(file, key, "must be finite");
  return v;
}

int Index(const nlohmann::json& j, const std::string& file, const std::string& key) {
  if (!j.is_number_integer()) Bad(file, key, "must be an integer node id");
  return j.get<int>();
}

}  // namespace

DecisionTree DecisionTree::FromParts(std::vector<TreeNode> nodes, std::vector<std::int64_t> counts,
                                     std::vector<std::string> labels,
                                     std::vector<std::string> controllers,
                                     std::array<double, kNumAxes> weights,
                                     const std::string& file) {
  const int num_nodes = static_cast<int>(nodes.size());
  if (num_nodes == 0) Bad(file, "nodes", "no nodes");
  if (labels.empty()) Bad(file, "labels", "no labels");
  if (controllers.empty()) Bad(file, "controllers", "no controllers");
  if (static_cast<int>(labels.size()) > kMaxLabels) Bad(file, "labels", "more than 64 labels");
  if (static_cast<int>(controllers.size()) > kMaxControllers)
    Bad(file, "controllers", "more than 64 controllers");
  if (counts.size() != nodes.size() * labels.size())
    Bad(file, "nodes", "class_counts size does not match the labels");
  const std::uint64_t all_controllers =
      controllers.size() == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << controllers.size()) - 1;
  std::vector<int> parents(num_nodes, 0);
  for (int n = 0; n < num_nodes; ++n) {
    const std::string key = "nodes[" + std::to_string(n) + "]";
    const TreeNode& node = nodes[n];
    if (node.label < 0 || node.label >= static_cast<int>(labels.size()))
      Bad(file, key + ".label", "unknown label");
    for (std::size_t y = 0; y < labels.size(); ++y)
      if (counts[n * labels.size() + y] < 0) Bad(file, key + ".class_counts", "negative count");
    if (node.is_leaf()) continue;
    if (node.feature > kControllerFeature) Bad(file, key + ".feature", "unknown feature");
    if (node.feature < kControllerFeature && !std::isfinite(node.threshold))
      Bad(file, key + ".threshold", "must be finite");
    if (node.feature == kControllerFeature && (node.left_controllers & ~all_controllers))
      Bad(file, key + ".left_controllers", "unknown controller");
    for (int child : {node.left, node.right}) {
      if (child <= 0 || child >= num_nodes || child == n)
        Bad(file, key + (child == node.left ? ".left" : ".right"),
            "child id " + std::to_string(child) + " is not a node other than the root");
      ++parents[child];
    }
  }
  for (int n = 1; n < num_nodes; ++n)
    if (parents[n] != 1)
      Bad(file, "nodes[" + std::to_string(n) + "]",
          "has " + std::to_string(parents[n]) + " parents (a tree needs exactly one)");
  // Reachability from the root (rules out cycles among non-root nodes).
  std::vector<int> todo{0};
  int seen = 0;
  std::vector<char> visited(num_nodes, 0);
  while (!todo.empty()) {
    const int n = todo.back();
    todo.pop_back();
    if (visited[n]) Bad(file, "nodes", "cycle through node " + std::to_string(n));
    visited[n] = 1;
    ++seen;
    if (!nodes[n].is_leaf()) {
      todo.push_back(nodes[n].left);
      todo.push_back(nodes[n].right);
    }
  }
  if (seen != num_nodes) Bad(file, "nodes", "some nodes are not reachable from the root");
  for (int a = 0; a < kNumAxes; ++a)
    if (!(std::isfinite(weights[a]) && weights[a] > 0))
      Bad(file, std::string("metric_weights.") + FeatureName(a), "must be positive and finite");
  DecisionTree tree;
  tree.nodes_ = std::move(nodes);
  tree.class_counts_ = std::move(counts);
  tree.label_names_ = std::move(labels);
  tree.controller_names_ = std::move(controllers);
  tree.metric_weights_ = weights;
  return tree;
}

DecisionTree DecisionTree::FromJson(const nlohmann::json& j, const std::string& file) {
  CheckKeys(j,
            {"format", "version", "features", "labels", "controllers", "metric_weights", "training",
             "nodes"},
            file, "");
  if (Need(j, "format", file, "") != "dtmr-tree") Bad(file, "format", "must be \"dtmr-tree\"");
  if (Need(j, "version", file, "") != 1) Bad(file, "version", "only version 1 is known");
  if (Need(j, "features", file, "") != nlohmann::json{"dx", "dy", "dtheta", "controller"})
    Bad(file, "features", "must be [\"dx\", \"dy\", \"dtheta\", \"controller\"]");
  std::vector<std::string> labels = Names(Need(j, "labels", file, ""), file, "labels");
  std::vector<std::string> controllers =
      Names(Need(j, "controllers", file, ""), file, "controllers");
  std::map<std::string, int> label_code, controller_code;
  for (std::size_t i = 0; i < labels.size(); ++i) label_code[labels[i]] = static_cast<int>(i);
  for (std::size_t i = 0; i < controllers.size(); ++i)
    controller_code[controllers[i]] = static_cast<int>(i);
  if (controllers.size() > static_cast<std::size_t>(kMaxControllers))
    Bad(file, "controllers", "more than 64 controllers");
  const auto& mw = Need(j, "metric_weights", file, "");
  CheckKeys(mw, {"dx", "dy", "dtheta"}, file, "metric_weights");
  std::array<double, kNumAxes> weights{};
  for (int a = 0; a < kNumAxes; ++a)
    weights[a] = Number(Need(mw, FeatureName(a), file, "metric_weights"), file,
                        std::string("metric_weights.") + FeatureName(a));
  const auto& jn = Need(j, "nodes", file, "");
  if (!jn.is_array() || jn.empty()) Bad(file, "nodes", "must be a non-empty array");
  std::vector<TreeNode> nodes(jn.size());
  std::vector<std::int64_t> counts;
  for (std::size_t n = 0; n < jn.size(); ++n) {
    const std::string key = "nodes[" + std::to_string(n) + "]";
    const auto& x = jn[n];
    CheckKeys(x,
              {"id", "leaf", "feature", "threshold", "left_controllers", "left", "right", "label",
               "class_counts"},
              file, key);
    if (Index(Need(x, "id", file, key), file, key + ".id") != static_cast<int>(n))
      Bad(file, key + ".id", "ids must be 0, 1, 2, ... in order");
    TreeNode& node = nodes[n];
    const auto& lab = Need(x, "label", file, key);
    if (!lab.is_string() || !label_code.count(lab.get<std::string>()))
      Bad(file, key + ".label", "unknown label");
    node.label = label_code[lab.get<std::string>()];
    const auto& cc = Need(x, "class_counts", file, key);
    if (!cc.is_array() || cc.size() != labels.size())
      Bad(file, key + ".class_counts", "must hold one count per label");
    for (std::size_t y = 0; y < cc.size(); ++y) {
      if (!cc[y].is_number_integer() || cc[y].get<std::int64_t>() < 0)
        Bad(file, key + ".class_counts[" + std::to_string(y) + "]",
            "must be a non-negative integer");
      counts.push_back(cc[y].get<std::int64_t>());
    }
    const bool leaf = x.contains("leaf");
    if (leaf) {
      if (x["leaf"] != true) Bad(file, key + ".leaf", "must be true when present");
      for (const char* k : {"feature", "threshold", "left_controllers", "left", "right"})
        if (x.contains(k)) Bad(file, key + "." + k, "not allowed on a leaf");
      continue;
    }
    const auto& f = Need(x, "feature", file, key);
    node.feature = f.is_string() ? FeatureIndex(f.get<std::string>()) : -1;
    if (node.feature < 0) Bad(file, key + ".feature", "must be dx, dy, dtheta or controller");
    if (node.feature == kControllerFeature) {
      if (x.contains("threshold"))
        Bad(file, key + ".threshold", "not allowed on a controller split");
      const auto& lc = Need(x, "left_controllers", file, key);
      if (!lc.is_array()) Bad(file, key + ".left_controllers", "must be an array of names");
      for (std::size_t i = 0; i < lc.size(); ++i) {
        if (!lc[i].is_string() || !controller_code.count(lc[i].get<std::string>()))
          Bad(file, key + ".left_controllers[" + std::to_string(i) + "]", "unknown controller");
        node.left_controllers |= std::uint64_t{1} << controller_code[lc[i].get<std::string>()];
      }
    } else {
      if (x.contains("left_controllers"))
        Bad(file, key + ".left_controllers", "only allowed on a controller split");
      node.threshold = Number(Need(x, "threshold", file, key), file, key + ".threshold");
    }
    node.left = Index(Need(x, "left", file, key), file, key + ".left");
    node.right = Index(Need(x, "right", file, key), file, key + ".right");
  }
  DecisionTree tree = FromParts(std::move(nodes), std::move(counts), std::move(labels),
                                std::move(controllers), weights, file);
  if (j.contains("training")) tree.training_ = j["training"];
  return tree;
}

void DecisionTree::Save(const std::filesystem::path& path) const {
  WriteFileAtomically(path, ToJson().dump(1) + "\n");
}

DecisionTree DecisionTree::Load(const std::filesystem::path& path) {
  return FromJson(ReadJsonFile(path), path.string());
}

}  // namespace dtmr::trees
