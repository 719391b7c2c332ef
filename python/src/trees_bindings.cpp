// dtmr._dtmr.trees: the code-level core of dtmr.trees (trees/decision_tree.hpp, samples.hpp,
// boundary_distance.hpp, knn_perturbation.hpp). Labels and controllers are integer codes here;
// dtmr/trees.py maps names and classes (the scikit-learn-shaped API) onto them.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>

#include "arrays.hpp"
#include "bindings.hpp"
#include "trees/boundary_distance.hpp"
#include "trees/knn_perturbation.hpp"

namespace dtmr::python {

trees::MetricKind ParseNorm(const std::string& norm) {
  if (norm == "l2") return trees::MetricKind::kL2;
  if (norm == "linf") return trees::MetricKind::kLinf;
  throw py::value_error("norm must be 'l2' or 'linf', got '" + norm + "'");
}

namespace {

namespace fs = std::filesystem;

const double* Row(const Doubles& x, py::ssize_t i) {
  return x.data() + i * 3;
}

int CodeAt(const Codes& codes, py::ssize_t i) {
  return codes.size() == 1 ? codes.data()[0] : codes.data()[i];
}

trees::Metric MakeMetric(const trees::DecisionTree& tree, const std::string& norm,
                         const py::object& weights) {
  trees::Metric metric;
  metric.kind = ParseNorm(norm);
  metric.weights = tree.metric_weights();
  if (!weights.is_none()) {
    const Doubles w = Vector(weights, trees::kNumAxes, "weights");
    for (int a = 0; a < trees::kNumAxes; ++a) metric.weights[a] = w.at(a);
  }
  std::string why;
  if (!metric.IsValid(&why)) throw py::value_error(why);
  return metric;
}

std::shared_ptr<trees::SampleSet> MakeSamples(py::handle x_obj, py::handle controller_obj,
                                              py::handle label_obj,
                                              std::vector<std::string> controller_names,
                                              std::vector<std::string> label_names) {
  const Doubles x = Rows(x_obj, trees::kNumAxes, "X");
  const py::ssize_t n = x.shape(0);
  if (n == 0) throw py::value_error("X has no rows");
  RequireFinite(x, "X");
  RequireAngles(x, 2, "X");
  if (controller_names.empty() || controller_names.size() > trees::kMaxControllers) {
    throw py::value_error("between 1 and 64 controllers are needed, got " +
                          std::to_string(controller_names.size()));
  }
  if (label_names.empty() || label_names.size() > trees::kMaxLabels) {
    throw py::value_error("between 1 and 64 labels are needed, got " +
                          std::to_string(label_names.size()));
  }
  const Codes c =
      ToCodes(controller_obj, n, static_cast<int>(controller_names.size()), "controller");
  const Codes y = ToCodes(label_obj, n, static_cast<int>(label_names.size()), "y");
  if (y.size() != n) throw py::value_error("y must have one label per row of X");
  auto s = std::make_shared<trees::SampleSet>();
  s->controller_names = std::move(controller_names);
  s->label_names = std::move(label_names);
  s->file = "<arrays>";
  for (py::ssize_t i = 0; i < n; ++i) {
    const double* r = Row(x, i);
    s->Add({r[0], r[1], r[2]}, CodeAt(c, i), y.data()[i]);
  }
  return s;
}

py::dict ExplanationDict(const trees::DecisionTree& tree, const trees::Explanation& e) {
  py::dict d;
  d["leaf"] = e.leaf;
  d["label"] = e.label;
  d["text"] = tree.ExplanationText(e);
  d["lower"] = Adopt(std::vector<double>(e.lower.begin(), e.lower.end()), {3});
  d["upper"] = Adopt(std::vector<double>(e.upper.begin(), e.upper.end()), {3});
  if (e.constrains_controller) {
    std::vector<int> codes;
    for (int c = 0; c < tree.num_controllers(); ++c)
      if ((e.controllers >> c) & 1u) codes.push_back(c);
    d["controllers"] = codes;
  } else {
    d["controllers"] = py::none();
  }
  return d;
}

// The checks every query does: X is (n, 3), finite, dtheta in (-pi, pi]; codes fit the tree.
struct Queries {
  Doubles x;
  Codes codes;
};
Queries PrepareQueries(const trees::DecisionTree& tree, py::handle x_obj, py::handle c_obj,
                       bool angles) {
  Queries q{Rows(x_obj, trees::kNumAxes, "X"), Codes()};
  RequireFinite(q.x, "X");
  if (angles) RequireAngles(q.x, 2, "X");
  q.codes = ToCodes(c_obj, q.x.shape(0), tree.num_controllers(), "controller");
  return q;
}

// An int32 per row of X from f(row, controller code), without the GIL.
template <class F>
py::array_t<std::int32_t> PerRow(const trees::DecisionTree& tree, py::handle x_obj,
                                 py::handle c_obj, F f) {
  const Queries q = PrepareQueries(tree, x_obj, c_obj, false);
  const py::ssize_t n = q.x.shape(0);
  std::vector<std::int32_t> out(n);
  {
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < n; ++i) out[i] = f(Row(q.x, i), CodeAt(q.codes, i));
  }
  return Adopt(std::move(out), {n});
}

void BindTree(py::module_& t) {
  py::class_<trees::SampleSet, std::shared_ptr<trees::SampleSet>> samples(t, "Samples",
                                                                          R"doc(
Monitor samples alpha = [dx, dy, dtheta, controller] with failure labels (trees::SampleSet).)doc");
  samples.def_static("from_arrays", &MakeSamples, py::arg("X"), py::arg("controller"), py::arg("y"),
                     py::arg("controller_names"), py::arg("label_names"));
  samples.def_property_readonly("X", [](const trees::SampleSet& s) {
    std::vector<double> v;
    v.reserve(s.size() * 3);
    for (const auto& x : s.x) v.insert(v.end(), x.begin(), x.end());
    return Adopt(std::move(v), {static_cast<py::ssize_t>(s.size()), 3});
  });
  samples.def_property_readonly("controller", [](const trees::SampleSet& s) {
    return Adopt(std::vector<std::int32_t>(s.controller.begin(), s.controller.end()),
                 {static_cast<py::ssize_t>(s.size())});
  });
  samples.def_property_readonly("y", [](const trees::SampleSet& s) {
    return Adopt(std::vector<std::int32_t>(s.label.begin(), s.label.end()),
                 {static_cast<py::ssize_t>(s.label.size())});
  });
  samples.def_readonly("controller_names", &trees::SampleSet::controller_names);
  samples.def_readonly("label_names", &trees::SampleSet::label_names);
  samples.def("__len__", &trees::SampleSet::size);

  py::class_<TreeHandle> c(t, "Tree", R"doc(
A dtmr decision tree (trees::DecisionTree) on integer codes. Use dtmr.trees.DecisionTree.)doc");
  c.def_static(
      "fit",
      [](std::shared_ptr<trees::SampleSet> samples, const std::string& criterion, int max_depth,
         int min_samples_leaf, int min_samples_split, std::vector<double> class_weights) {
        trees::TreeOptions o;
        if (criterion == "gini") {
          o.criterion = trees::Criterion::kGini;
        } else if (criterion == "entropy") {
          o.criterion = trees::Criterion::kEntropy;
        } else {
          throw py::value_error("criterion must be 'gini' or 'entropy', got '" + criterion + "'");
        }
        o.max_depth = max_depth;
        o.min_samples_leaf = min_samples_leaf;
        o.min_samples_split = min_samples_split;
        o.class_weights = std::move(class_weights);
        std::string why;
        if (!o.IsValid(&why)) throw py::value_error(why);
        if (!o.class_weights.empty() && o.class_weights.size() != samples->label_names.size()) {
          throw py::value_error("class_weights has " + std::to_string(o.class_weights.size()) +
                                " entries for " + std::to_string(samples->label_names.size()) +
                                " labels");
        }
        TreeHandle h;
        h.samples = samples;
        py::gil_scoped_release release;
        h.tree = std::make_shared<trees::DecisionTree>(trees::DecisionTree::Fit(*samples, o));
        return h;
      },
      py::arg("samples").none(false), py::arg("criterion") = "gini", py::arg("max_depth") = -1,
      py::arg("min_samples_leaf") = 1, py::arg("min_samples_split") = 2,
      py::arg("class_weights") = std::vector<double>{});
  c.def_static(
      "from_json",
      [](const std::string& text, const std::string& file) {
        nlohmann::json j;
        try {
          j = nlohmann::json::parse(text);
        } catch (const nlohmann::json::exception& e) {
          throw py::value_error(file + ": not valid JSON: " + e.what());
        }
        return TreeHandle{
            std::make_shared<trees::DecisionTree>(trees::DecisionTree::FromJson(j, file)), {}};
      },
      py::arg("text"), py::arg("file") = "<json>",
      "Builds a tree from tree.json text (validated; dtmr.InputError names the key).");
  c.def_static(
      "load",
      [](const fs::path& path) {
        return TreeHandle{std::make_shared<trees::DecisionTree>(trees::DecisionTree::Load(path)),
                          {}};
      },
      py::arg("path"));
  c.def(
      "save", [](const TreeHandle& h, const fs::path& path) { h.tree->Save(path); },
      py::arg("path"), "Writes tree.json (atomically).");
  c.def("to_json", [](const TreeHandle& h) { return h.tree->ToJson().dump(); });
  c.def_property_readonly("samples", [](const TreeHandle& h) { return h.samples; });
  c.def_property_readonly("label_names", [](const TreeHandle& h) { return h.tree->label_names(); });
  c.def_property_readonly("controller_names",
                          [](const TreeHandle& h) { return h.tree->controller_names(); });
  c.def_property_readonly("metric_weights", [](const TreeHandle& h) {
    const auto& w = h.tree->metric_weights();
    return Adopt(std::vector<double>(w.begin(), w.end()), {3});
  });
  c.def_property_readonly("depth", [](const TreeHandle& h) { return h.tree->depth(); });
  c.def_property_readonly("num_leaves", [](const TreeHandle& h) { return h.tree->num_leaves(); });
  c.def_property_readonly(
      "nodes",
      [](const TreeHandle& h) {
        const auto& nodes = h.tree->nodes();
        const py::ssize_t n = static_cast<py::ssize_t>(nodes.size());
        const py::ssize_t labels = h.tree->num_labels();
        std::vector<std::int32_t> feature, left, right, label;
        std::vector<double> threshold;
        std::vector<std::uint64_t> left_controllers;
        std::vector<std::int64_t> counts;
        for (std::size_t i = 0; i < nodes.size(); ++i) {
          const auto& node = nodes[i];
          feature.push_back(node.feature);
          threshold.push_back(node.feature >= 0 && node.feature < trees::kNumAxes
                                  ? node.threshold
                                  : std::numeric_limits<double>::quiet_NaN());
          left_controllers.push_back(node.left_controllers);
          left.push_back(node.left);
          right.push_back(node.right);
          label.push_back(node.label);
          const std::int64_t* cc = h.tree->ClassCounts(static_cast<int>(i));
          counts.insert(counts.end(), cc, cc + labels);
        }
        py::dict d;
        d["feature"] = Adopt(std::move(feature), {n});
        d["threshold"] = Adopt(std::move(threshold), {n});
        d["left_controllers"] = Adopt(std::move(left_controllers), {n});
        d["left"] = Adopt(std::move(left), {n});
        d["right"] = Adopt(std::move(right), {n});
        d["label"] = Adopt(std::move(label), {n});
        d["class_counts"] = Adopt(std::move(counts), {n, labels});
        return d;
      },
      "The nodes as arrays: feature (-1 leaf; 0 dx, 1 dy, 2 dtheta, 3 controller), threshold "
      "(x <= threshold goes left), left_controllers (bit c set: controller c goes left), left, "
      "right, label, class_counts (nodes, labels).");
  c.def(
      "predict",
      [](const TreeHandle& h, py::handle x_obj, py::handle c_obj) {
        return PerRow(*h.tree, x_obj, c_obj,
                      [&](const double* x, int c) { return h.tree->Predict(x, c); });
      },
      py::arg("X"), py::arg("controller"), "Label codes, (n,) int32.");
  c.def(
      "apply",
      [](const TreeHandle& h, py::handle x_obj, py::handle c_obj) {
        return PerRow(*h.tree, x_obj, c_obj,
                      [&](const double* x, int c) { return h.tree->Leaf(x, c); });
      },
      py::arg("X"), py::arg("controller"), "Leaf node ids, (n,) int32.");
  c.def(
      "explain",
      [](const TreeHandle& h, py::handle x_obj, int code) {
        const Doubles x = Vector(x_obj, 3, "x");
        RequireFinite(x, "x");
        if (code < 0 || code >= h.tree->num_controllers()) {
          throw py::value_error("controller code " + std::to_string(code) + " is not in [0, " +
                                std::to_string(h.tree->num_controllers()) + ")");
        }
        return ExplanationDict(*h.tree, h.tree->Explain(x.data(), code));
      },
      py::arg("x"), py::arg("controller"));
}

struct BoundaryHandle {
  std::shared_ptr<const trees::DecisionTree> tree;
  std::unique_ptr<trees::BoundaryDistanceQuery> query;
};

void BindBoundary(py::module_& t) {
  py::class_<BoundaryHandle> c(t, "BoundaryQuery", R"doc(
Exact boundary distance on a tree's box partition (trees::BoundaryDistanceQuery). support_share
(None: the decision regions) makes all_labels measure to each label's support regions, the leaves
where it is at least that share of the training samples (trees::LabelRegions).)doc");
  c.def(py::init([](const TreeHandle& tree, const std::string& norm, const py::object& weights,
                    std::optional<double> support_share) {
          BoundaryHandle h;
          h.tree = tree.tree;
          const trees::Metric metric = MakeMetric(*tree.tree, norm, weights);
          trees::LabelRegions regions;
          regions.support_share = support_share;
          std::string why;
          if (!regions.IsValid(&why)) throw py::value_error(why);
          py::gil_scoped_release release;
          h.query = std::make_unique<trees::BoundaryDistanceQuery>(*h.tree, metric, regions);
          return h;
        }),
        py::arg("tree"), py::arg("norm") = "l2", py::arg("weights") = py::none(),
        py::arg("support_share") = py::none());
  c.def_property_readonly("weights", [](const BoundaryHandle& h) {
    const auto& w = h.query->metric().weights;
    return Adopt(std::vector<double>(w.begin(), w.end()), {3});
  });
  c.def(
      "query",
      [](const BoundaryHandle& h, py::handle x_obj, py::handle c_obj, double radius) {
        const Queries q = PrepareQueries(*h.tree, x_obj, c_obj, true);
        const py::ssize_t n = q.x.shape(0), labels = h.tree->num_labels();
        std::vector<double> distance(n), witness(n * 3);
        std::vector<std::int32_t> label(n), nearest(n);
        std::vector<std::uint8_t> verified(n), within(n * labels);
        {
          py::gil_scoped_release release;
          trees::BoundaryResult r;
          for (py::ssize_t i = 0; i < n; ++i) {
            h.query->Query(Row(q.x, i), CodeAt(q.codes, i), radius, &r);
            distance[i] = r.distance;
            label[i] = r.label;
            nearest[i] = r.nearest_other_label;
            verified[i] = r.witness_verified;
            for (int a = 0; a < 3; ++a) {
              witness[i * 3 + a] = r.nearest_other_label >= 0
                                       ? r.witness[a]
                                       : std::numeric_limits<double>::quiet_NaN();
            }
            for (py::ssize_t l = 0; l < labels; ++l)
              within[i * labels + l] = (r.within_radius >> l) & 1u;
          }
        }
        py::dict d;
        d["distance"] = Adopt(std::move(distance), {n});
        d["witness"] = Adopt(std::move(witness), {n, 3});
        d["label"] = Adopt(std::move(label), {n});
        d["nearest_label"] = Adopt(std::move(nearest), {n});
        d["witness_verified"] = AdoptBool(std::move(verified), {n});
        d["within"] = AdoptBool(std::move(within), {n, labels});
        return d;
      },
      py::arg("X"), py::arg("controller"), py::arg("radius") = 0.0);
  c.def(
      "all_labels",
      [](const BoundaryHandle& h, py::handle x_obj, py::handle c_obj) {
        const Queries q = PrepareQueries(*h.tree, x_obj, c_obj, true);
        const py::ssize_t n = q.x.shape(0), labels = h.tree->num_labels();
        std::vector<double> out(n * labels);
        {
          py::gil_scoped_release release;
          trees::BoundaryResult r;
          for (py::ssize_t i = 0; i < n; ++i) {
            h.query->QueryAllLabels(Row(q.x, i), CodeAt(q.codes, i), &r);
            std::copy(r.label_distance.begin(), r.label_distance.end(), out.begin() + i * labels);
          }
        }
        return Adopt(std::move(out), {n, labels});
      },
      py::arg("X"), py::arg("controller"));
}

struct KnnHandle {
  std::shared_ptr<const trees::SampleSet> samples;
  std::unique_ptr<trees::KnnPerturbation> knn;
};

void BindKnn(py::module_& t) {
  py::class_<KnnHandle> c(t, "KnnPerturbation", R"doc(
The paper's kNN perturbation scheme on a labelled sample set (trees::KnnPerturbation).)doc");
  c.def(py::init([](std::shared_ptr<const trees::SampleSet> samples, int neighbors,
                    const std::string& norm, const py::object& weights) {
          trees::KnnOptions o;
          o.neighbors = neighbors;
          o.metric.kind = ParseNorm(norm);
          o.metric.weights = trees::InverseStdWeights(*samples);
          if (!weights.is_none()) {
            const Doubles w = Vector(weights, trees::kNumAxes, "weights");
            for (int a = 0; a < trees::kNumAxes; ++a) o.metric.weights[a] = w.at(a);
          }
          std::string why;
          if (!o.IsValid(&why)) throw py::value_error(why);
          KnnHandle h;
          h.samples = samples;
          py::gil_scoped_release release;
          h.knn = std::make_unique<trees::KnnPerturbation>(*samples, o);
          return h;
        }),
        py::arg("samples").none(false), py::arg("neighbors") = 10, py::arg("norm") = "l2",
        py::arg("weights") = py::none());
  c.def_property_readonly("deltas", [](const KnnHandle& h) {
    const auto& d = h.knn->deltas();
    return Adopt(std::vector<double>(d.begin(), d.end()), {static_cast<py::ssize_t>(d.size())});
  });
  c.def(
      "query",
      [](const KnnHandle& h, py::handle x_obj, py::handle c_obj) {
        const Doubles x = Rows(x_obj, trees::kNumAxes, "X");
        RequireFinite(x, "X");
        RequireAngles(x, 2, "X");
        const py::ssize_t n = x.shape(0), labels = h.knn->num_labels();
        const Codes codes =
            ToCodes(c_obj, n, static_cast<int>(h.samples->controller_names.size()), "controller");
        for (py::ssize_t i = 0; i < codes.size(); ++i) {
          if (!h.knn->HasController(codes.data()[i])) {
            throw py::value_error("no training samples for controller '" +
                                  h.samples->controller_names[codes.data()[i]] + "'");
          }
        }
        std::vector<double> delta(n), radius(n), nearest_distance(n);
        std::vector<std::int32_t> nearest(n), within_count(n);
        std::vector<std::uint8_t> plausible(n * labels);
        {
          py::gil_scoped_release release;
          trees::KnnResult r;
          for (py::ssize_t i = 0; i < n; ++i) {
            h.knn->Query(Row(x, i), CodeAt(codes, i), &r);
            delta[i] = r.delta;
            radius[i] = r.radius;
            nearest[i] = r.nearest_sample;
            nearest_distance[i] = r.nearest_distance;
            within_count[i] = r.samples_within;
            for (py::ssize_t l = 0; l < labels; ++l)
              plausible[i * labels + l] = (r.plausible >> l) & 1u;
          }
        }
        py::dict d;
        d["plausible"] = AdoptBool(std::move(plausible), {n, labels});
        d["delta"] = Adopt(std::move(delta), {n});
        d["radius"] = Adopt(std::move(radius), {n});
        d["nearest_sample"] = Adopt(std::move(nearest), {n});
        d["nearest_distance"] = Adopt(std::move(nearest_distance), {n});
        d["samples_within"] = Adopt(std::move(within_count), {n});
        return d;
      },
      py::arg("X"), py::arg("controller"));
}

}  // namespace

void BindTrees(py::module_& m) {
  py::module_ t = m.def_submodule("trees", "Code-level core of dtmr.trees (use dtmr.trees).");
  BindTree(t);
  BindBoundary(t);
  BindKnn(t);
  t.def(
      "wrap_angle",
      [](py::handle a_obj) {
        const py::array a = py::array::ensure(a_obj);
        Doubles flat = Vector(a.attr("reshape")(-1), -1, "angle");
        std::vector<double> out(flat.size());
        for (py::ssize_t i = 0; i < flat.size(); ++i) out[i] = trees::WrapAngle(flat.data()[i]);
        std::vector<py::ssize_t> shape(a.shape(), a.shape() + a.ndim());
        return Adopt(std::move(out), shape);
      },
      py::arg("angle"));
}

}  // namespace dtmr::python
