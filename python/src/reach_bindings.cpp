// dtmr.reach: exact reachable sets and the closed-set safety test (reach/reachable_set.hpp). The
// only translation unit of the module that includes CGAL. Exact values come out as
// fractions.Fraction (from the exact "p/q" text of verify::ExactString); the float arrays are for
// drawing only (rounded to the nearest double).
#include <pybind11/stl.h>

#include <sstream>

#include "arrays.hpp"
#include "bindings.hpp"
#include "reach/reachable_set.hpp"
#include "verify/certificate.hpp"

namespace dtmr::python {

namespace {

py::object Fraction(const reach::FT& value) {
  return py::module_::import("fractions").attr("Fraction")(verify::ExactString(value));
}

// A float (exact: a double is a dyadic rational), an int, or a fractions.Fraction / "p/q" text.
reach::FT ToExact(const py::handle& value, const char* name) {
  if (py::isinstance<py::float_>(value) || py::isinstance<py::int_>(value)) {
    const double d = value.cast<double>();
    if (!std::isfinite(d)) throw py::value_error(std::string(name) + " must be finite");
    if (py::isinstance<py::float_>(value)) return reach::FT(d);
  }
  const std::string text = py::str(value);
  std::istringstream is(text);
  reach::FT::ET exact;
  if (!(is >> exact) || !is.eof()) {
    throw py::value_error(std::string(name) + " must be a float, an int or a Fraction, got '" +
                          text + "'");
  }
  return reach::FT(exact);
}

std::vector<geometry::Point2> Prediction(const py::handle& object) {
  const py::array a = py::array::ensure(object);
  const py::ssize_t cols = a && a.ndim() == 2 && a.shape(1) == 3 ? 3 : 2;
  const Doubles x = Rows(object, cols, "prediction");
  RequireFinite(x, "prediction");
  std::vector<geometry::Point2> out;
  for (py::ssize_t i = 0; i < x.shape(0); ++i) out.push_back({x.at(i, 0), x.at(i, 1)});
  return out;
}

std::vector<double> Sigma(const py::handle& object, const char* name) {
  const Doubles v = Vector(object, -1, name);
  return std::vector<double>(v.data(), v.data() + v.size());
}

struct FreeSpaceHandle {
  std::shared_ptr<const reach::ExactFreeSpace> free_space;
};

py::array_t<double> PolygonToDouble(const reach::ExactPolygon& polygon) {
  std::vector<double> v;
  for (auto it = polygon.vertices_begin(); it != polygon.vertices_end(); ++it) {
    v.insert(v.end(), {CGAL::to_double(it->x()), CGAL::to_double(it->y())});
  }
  return Adopt(std::move(v), {static_cast<py::ssize_t>(polygon.size()), 2});
}

py::dict SafetyDict(const reach::SafetyResult& r) {
  py::dict d;
  d["verdict"] = reach::ToString(r.verdict);
  d["summary"] = r.summary;
  py::list separations;
  for (const auto& s : r.separations) {
    py::dict w;
    w["piece"] = s.piece;
    w["part"] = s.part;
    w["a"] = Fraction(s.a);
    w["b"] = Fraction(s.b);
    w["c"] = Fraction(s.c);
    separations.append(w);
  }
  d["separations"] = separations;
  if (r.collision) {
    py::dict w;
    w["piece"] = r.collision->piece;
    w["part"] = r.collision->part;
    w["point"] = py::make_tuple(Fraction(r.collision->point.x()), Fraction(r.collision->point.y()));
    w["lambda"] = Fraction(r.collision->lambda);
    d["collision"] = w;
  } else {
    d["collision"] = py::none();
  }
  d["box_rejections"] = r.box_rejections;
  d["exact_tests"] = r.exact_tests;
  return d;
}

const reach::ExactFreeSpace& FreeSpaceOf(const py::handle& object,
                                         std::shared_ptr<const reach::ExactFreeSpace>* keep) {
  if (py::isinstance<FreeSpaceHandle>(object)) {
    *keep = object.cast<const FreeSpaceHandle&>().free_space;
  } else {
    const ScenarioPtr s = object.cast<ScenarioPtr>();
    *keep = std::make_shared<reach::ExactFreeSpace>(s->scenario.map);
  }
  return **keep;
}

}  // namespace

void BindReach(py::module_& m) {
  py::module_ r = m.def_submodule("reach", "Exact reachable sets and the closed-set safety test.");

  py::class_<reach::ReachableSet> set(r, "ReachableSet", R"doc(
The exact reachable set of a plan (reach::ReachableSet): box k is centred on the predicted
position k with half-widths sigma_x[k] + s, sigma_y[k] + s (s = robot radius + chord margin);
piece k is the convex hull of boxes k and k + 1. Every coordinate is exact.)doc");
  set.def(
      "__len__", [](const reach::ReachableSet& s) { return s.pieces().size(); },
      "Number of pieces (N).");
  set.def_property_readonly(
      "pieces",
      [](const reach::ReachableSet& s) {
        py::list l;
        for (const auto& p : s.pieces()) l.append(PolygonToDouble(p.hull));
        return l;
      },
      "The pieces as (k, 2) float arrays, counter-clockwise (rounded: for drawing).");
  set.def(
      "piece_exact",
      [](const reach::ReachableSet& s, int k) {
        if (k < 0 || k >= static_cast<int>(s.pieces().size())) {
          throw py::index_error("piece " + std::to_string(k) + " of " +
                                std::to_string(s.pieces().size()));
        }
        py::list l;
        const auto& hull = s.pieces()[k].hull;
        for (auto it = hull.vertices_begin(); it != hull.vertices_end(); ++it) {
          l.append(py::make_tuple(Fraction(it->x()), Fraction(it->y())));
        }
        return l;
      },
      py::arg("k"), "Vertices of piece k as exact (Fraction, Fraction) pairs.");
  set.def_property_readonly(
      "boxes",
      [](const reach::ReachableSet& s) {
        const py::ssize_t n = static_cast<py::ssize_t>(s.boxes().size());
        std::vector<double> center, half_x, half_y;
        for (const auto& b : s.boxes()) {
          center.insert(center.end(),
                        {CGAL::to_double(b.center.x()), CGAL::to_double(b.center.y())});
          half_x.push_back(CGAL::to_double(b.half_x));
          half_y.push_back(CGAL::to_double(b.half_y));
        }
        py::dict d;
        d["center"] = Adopt(std::move(center), {n, 2});
        d["half_x"] = Adopt(std::move(half_x), {n});
        d["half_y"] = Adopt(std::move(half_y), {n});
        return d;
      },
      "Box centres (N+1, 2) and half-widths (rounded: for drawing).");

  py::class_<FreeSpaceHandle>(r, "FreeSpace", R"doc(
A scenario's free space converted once to exact convex parts (reach::ExactFreeSpace); pass it to
decide() for many sets on the same map.)doc")
      .def(py::init([](ScenarioPtr s) {
             return FreeSpaceHandle{std::make_shared<reach::ExactFreeSpace>(s->scenario.map)};
           }),
           py::arg("scenario"))
      .def_property_readonly("parts", [](const FreeSpaceHandle& h) {
        py::list l;
        for (const auto& p : h.free_space->parts()) l.append(PolygonToDouble(p.polygon));
        return l;
      });

  r.def(
      "reachable_set",
      [](py::handle prediction, py::handle sigma_x, py::handle sigma_y, double robot_radius,
         py::handle chord_margin) {
        const auto points = Prediction(prediction);
        const auto sx = Sigma(sigma_x, "sigma_x"), sy = Sigma(sigma_y, "sigma_y");
        const reach::FT margin = ToExact(chord_margin, "chord_margin");
        py::gil_scoped_release release;
        return reach::ReachableSet::Build(points, sx, sy, robot_radius, margin);
      },
      py::arg("prediction"), py::arg("sigma_x"), py::arg("sigma_y"), py::arg("robot_radius"),
      py::arg("chord_margin") = 0.0,
      R"doc(Builds the exact reachable set of a plan: prediction (N+1, 2) or (N+1, 3) positions
(a plan's states), sigma_x and sigma_y (N+1,) deviation bounds [m], the robot radius and the
chord margin (a float, exact, or a fractions.Fraction such as motion_bounds(...)['chord_margin']).
Raises ValueError for mismatched lengths or negative / non-finite values.)doc");
  r.def(
      "decide",
      [](const reach::ReachableSet& set, py::handle free_space, bool witnesses,
         bool stop_at_first_collision) {
        std::shared_ptr<const reach::ExactFreeSpace> keep;
        const reach::ExactFreeSpace& fs = FreeSpaceOf(free_space, &keep);
        reach::SafetyOptions o;
        o.collect_witnesses = witnesses;
        o.stop_at_first_collision = stop_at_first_collision;
        reach::SafetyResult result;
        {
          py::gil_scoped_release release;
          result = reach::CheckReachableSet(set, fs, o);
        }
        return SafetyDict(result);
      },
      py::arg("reachable_set"), py::arg("free_space"), py::kw_only(), py::arg("witnesses") = true,
      py::arg("stop_at_first_collision") = true,
      R"doc(Decides a reachable set against a map (a dtmr.Scenario or a dtmr.reach.FreeSpace),
exactly, with touching counted as a collision. Returns a dict: verdict ('safe', 'unsafe',
'unknown', 'numerical_failure'), summary, separations (with witnesses=True: for every piece-part
pair whose boxes meet, a line a x + b y = c separating them, exact Fractions), collision (piece,
part (-1: outside the workspace), point and lambda, exact; or None), box_rejections, exact_tests.
Releases the GIL.)doc");
  r.def(
      "motion_bounds",
      [](ScenarioPtr s, const std::string& failure) {
        const auto& sc = s->scenario;
        const mpc::FailureModel f = sc.ModelOf(failure);
        const reach::MotionBounds b =
            reach::ComputeMotionBounds(sc.dt, sc.robot.v_max, sc.robot.omega_max, f.traction(),
                                       f.steering(), f.speed_loss(), f.yaw_drift());
        py::dict d;
        d["dt"] = Fraction(b.dt);
        d["speed"] = Fraction(b.speed);
        d["turn_rate"] = Fraction(b.turn_rate);
        d["chord_margin"] = Fraction(b.chord_margin);
        return d;
      },
      py::arg("scenario"), py::arg("failure"),
      "The exact motion bounds of a failure's effective model over one period and its chord "
      "margin dt^2 v w / 8 (Fractions), as the loop and the certifier use them.");
}

}  // namespace dtmr::python
