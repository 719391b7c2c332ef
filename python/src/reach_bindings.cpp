// dtmr.reach: exact reachable sets of a plan (v2 tubes: axes or plan-chord frame, the robot's
// disc as an exact circumscribed polygon grown by the chord margin), decided against a map with
// the closed-set safety test, with their witnesses (reach/reachable_set.hpp). The only translation
// unit of the module that includes CGAL. Exact values come out as fractions.Fraction (from the
// exact "p/q" text of the rationals); the float arrays are for drawing only (rounded to the
// nearest double).
#include <pybind11/stl.h>

#include <cmath>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "arrays.hpp"
#include "bindings.hpp"
#include "reach/rational.hpp"
#include "reach/reachable_set.hpp"
#include "verify/certificate.hpp"

namespace dtmr::python {

namespace {

py::object FractionOfText(const std::string& exact) {
  return py::module_::import("fractions").attr("Fraction")(exact);
}
py::object Fraction(const reach::FT& value) {
  return FractionOfText(verify::ExactString(value));
}
py::object Fraction(const mpq_class& value) {
  return FractionOfText(reach::RationalString(value));
}
py::tuple FractionPoint(const reach::ExactPoint& p) {
  return py::make_tuple(Fraction(p.x()), Fraction(p.y()));
}

// A real number, taken exactly: an int or a fractions.Fraction (any numbers.Rational, numpy's
// integers included) as its numerator / denominator, a float (any numbers.Real: a double is a
// dyadic rational) at its exact value, or "p/q" text.
mpq_class ToRational(const py::handle& value, const char* name) {
  const py::module_ numbers = py::module_::import("numbers");
  if (py::isinstance<py::bool_>(value)) {
    throw py::type_error(std::string(name) + " must be a number, got a bool");
  }
  std::string text;
  if (py::isinstance(value, numbers.attr("Rational"))) {
    text = std::string(py::str(value.attr("numerator"))) + "/" +
           std::string(py::str(value.attr("denominator")));
  } else if (py::isinstance(value, numbers.attr("Real"))) {
    const double d = py::float_(py::reinterpret_borrow<py::object>(value)).cast<double>();
    if (!std::isfinite(d)) throw py::value_error(std::string(name) + " must be finite");
    return mpq_class(d);
  } else if (py::isinstance<py::str>(value)) {
    text = value.cast<std::string>();
  } else {
    throw py::type_error(std::string(name) + " must be a float, an int or a Fraction, got " +
                         std::string(py::str(value.get_type().attr("__name__"))));
  }
  mpq_class q;
  if (!reach::ParseRational(text, &q)) {
    throw py::value_error(std::string(name) + " must be a float, an int or a Fraction, got '" +
                          text + "'");
  }
  return q;
}

reach::TubeFrame ParseFrame(const std::string& frame) {
  if (frame == "axes") return reach::TubeFrame::kAxes;
  if (frame == "plan-chord") return reach::TubeFrame::kPlanChord;
  throw py::value_error("frame must be 'axes' or 'plan-chord', got '" + frame + "'");
}

// "disc16", "disc12", "disc8", "disc" (16 sides) or "square".
reach::FootprintOptions ParseFootprint(const std::string& name) {
  reach::FootprintOptions o;
  std::string why;
  if (name == "square") {
    o.shape = reach::FootprintShape::kSquare;
  } else if (name == "disc") {
    o.shape = reach::FootprintShape::kDisc;
  } else if (name.rfind("disc", 0) == 0 && name.size() <= 6 &&
             name.find_first_not_of("0123456789", 4) == std::string::npos) {
    o.sides = std::stoi(name.substr(4));
  } else {
    throw py::value_error("footprint must be 'disc16', 'disc12', 'disc8' or 'square', got '" +
                          name + "'");
  }
  if (!o.IsValid(&why)) throw py::value_error("footprint '" + name + "': " + why);
  return o;
}

reach::Footprint MakeFootprint(double radius, const py::handle& chord_margin,
                               const std::string& shape) {
  if (!std::isfinite(radius) || radius < 0) {
    throw py::value_error("robot_radius must be finite and >= 0, got " + std::to_string(radius));
  }
  const mpq_class margin = ToRational(chord_margin, "chord_margin");
  if (margin < 0) throw py::value_error("chord_margin must be >= 0, got " + margin.get_str());
  const reach::FootprintOptions options = ParseFootprint(shape);
  if (options.shape == reach::FootprintShape::kDisc && radius == 0 && margin == 0) {
    throw py::value_error("a disc footprint needs robot_radius + chord_margin > 0");
  }
  return reach::Footprint(radius, margin, options);
}

std::vector<geometry::Point2> Prediction(const py::handle& object) {
  const py::array a = py::array::ensure(object);
  const py::ssize_t cols = a && a.ndim() == 2 && a.shape(1) == 3 ? 3 : 2;
  const Doubles x = Rows(object, cols, "prediction");
  RequireFinite(x, "prediction");
  if (x.shape(0) < 2) {
    throw py::value_error("prediction needs at least 2 rows (N >= 1), got " +
                          std::to_string(x.shape(0)));
  }
  std::vector<geometry::Point2> out;
  for (py::ssize_t i = 0; i < x.shape(0); ++i) out.push_back({x.at(i, 0), x.at(i, 1)});
  return out;
}

// One half-width per step; the first `used` finite and >= 0 (the later ones build no box).
std::vector<double> Sigma(const py::handle& object, py::ssize_t n, py::ssize_t used,
                          const char* name) {
  const Doubles v = Vector(object, n, name);
  for (py::ssize_t i = 0; i < used; ++i) {
    if (!std::isfinite(v.at(i)) || v.at(i) < 0) {
      throw py::value_error(std::string(name) + "[" + std::to_string(i) +
                            "] must be finite and >= 0, got " + std::to_string(v.at(i)));
    }
  }
  return std::vector<double>(v.data(), v.data() + v.size());
}

py::array_t<double> PointsToDouble(const std::vector<reach::ExactPoint>& points) {
  std::vector<double> v;
  for (const auto& p : points) v.insert(v.end(), {CGAL::to_double(p.x()), CGAL::to_double(p.y())});
  return Adopt(std::move(v), {static_cast<py::ssize_t>(points.size()), 2});
}
py::array_t<double> PolygonToDouble(const reach::ExactPolygon& polygon) {
  return PointsToDouble({polygon.vertices_begin(), polygon.vertices_end()});
}
py::list PolygonToFractions(const reach::ExactPolygon& polygon) {
  py::list l;
  for (auto it = polygon.vertices_begin(); it != polygon.vertices_end(); ++it) {
    l.append(FractionPoint(*it));
  }
  return l;
}

// A reachable set and the lock that guards it: its hulls are built lazily (ReachableSet is not
// for concurrent use), and decide() works on it with the GIL released.
struct ReachableSetHandle {
  explicit ReachableSetHandle(reach::ReachableSet s) : set(std::move(s)) {}
  ReachableSetHandle(const ReachableSetHandle&) = delete;
  ReachableSetHandle& operator=(const ReachableSetHandle&) = delete;
  reach::ReachableSet set;
  std::mutex mutex;
  // Every hull built; called without the GIL.
  const std::vector<reach::ReachablePiece>& Pieces() {
    std::lock_guard<std::mutex> lock(mutex);
    return set.pieces();
  }
};
using ReachableSetPtr = std::shared_ptr<ReachableSetHandle>;

const std::vector<reach::ReachablePiece>& BuiltPieces(ReachableSetHandle& h) {
  py::gil_scoped_release release;
  return h.Pieces();
}

int CheckedPiece(const ReachableSetHandle& h, int k) {
  const int n = static_cast<int>(h.set.bounds().size());
  if (k < 0 || k >= n) {
    throw py::index_error("piece " + std::to_string(k) + " of " + std::to_string(n));
  }
  return k;
}

// The map of decide(): a FreeSpace, or a Scenario converted on the spot.
reach::FreeSpace FreeSpaceOf(const py::handle& object) {
  if (py::isinstance<reach::FreeSpace>(object)) return object.cast<reach::FreeSpace>();
  if (py::isinstance<ScenarioHandle>(object)) {
    return reach::FreeSpace(object.cast<ScenarioPtr>()->scenario.map);
  }
  throw py::type_error("free_space must be a dtmr.reach.FreeSpace or a dtmr.Scenario");
}

py::dict PartDict(const reach::ExactFreeSpace::Part& part) {
  py::dict d;
  d["obstacle"] = part.obstacle;
  d["part"] = part.index;
  d["polygon"] = PolygonToDouble(part.polygon);
  return d;
}

py::list PartList(const std::vector<reach::ExactFreeSpace::Part>& parts) {
  py::list l;
  for (const auto& p : parts) l.append(PartDict(p));
  return l;
}

const reach::ExactFreeSpace::Part& FindPart(const reach::ExactFreeSpace& fs, int obstacle,
                                            int index) {
  const auto& parts = obstacle < 0 ? fs.walls() : fs.parts();
  for (const auto& p : parts) {
    if (p.obstacle == obstacle && p.index == index) return p;
  }
  throw py::index_error(
      "no part " + std::to_string(index) + " of " +
      (obstacle < 0 ? std::string("the walls") : "obstacle " + std::to_string(obstacle)));
}

py::dict CoordinatesDict(const reach::PieceCoordinates& c) {
  py::dict d;
  d["lambda"] = Fraction(c.lambda);
  d["from"] = FractionPoint(c.from);
  d["to"] = FractionPoint(c.to);
  d["offset"] = FractionPoint(c.offset);
  return d;
}

py::dict SafetyDict(const reach::SafetyResult& r, const reach::ExactFreeSpace& fs) {
  py::dict d;
  d["verdict"] = reach::ToString(r.verdict);
  d["summary"] = r.summary;
  py::list separations;
  for (const auto& s : r.separations) {
    py::dict w;
    w["piece"] = s.piece;
    w["obstacle"] = s.obstacle;
    w["part"] = s.part;
    w["a"] = Fraction(s.a);
    w["b"] = Fraction(s.b);
    w["c"] = Fraction(s.c);
    separations.append(w);
  }
  d["separations"] = separations;
  if (r.collision) {
    const auto& c = *r.collision;
    py::dict w = CoordinatesDict(c.where);
    w["piece"] = c.piece;
    w["obstacle"] = c.obstacle;
    // The toolkit names an obstacle part of a collision by its index among all parts; here, as in
    // the separations, by its index among its obstacle's parts (-1: outside the workspace).
    w["part"] = c.obstacle < 0 ? -1 : fs.parts()[c.part].index;
    w["point"] = FractionPoint(c.point);
    d["collision"] = w;
  } else {
    d["collision"] = py::none();
  }
  d["box_rejections"] = r.box_rejections;
  d["exact_tests"] = r.exact_tests;
  return d;
}

void BindFootprint(py::module_& r) {
  py::class_<reach::Footprint>(r, "Footprint", R"doc(
The robot's disc of radius r grown by a chord margin m, replaced by an exact convex polygon around
the origin that contains the disc of radius r + m (reach::Footprint): 'disc16' (default; also
'disc12', 'disc8': a regular polygon circumscribed about the disc, 2% out at its vertices for 16
sides) or 'square' (the disc's bounding box).)doc")
      .def(py::init(&MakeFootprint), py::arg("robot_radius"), py::arg("chord_margin") = 0.0,
           py::arg("shape") = "disc16",
           "robot_radius [m] (float), chord_margin (float, int, Fraction or 'p/q': exact), shape.")
      .def_property_readonly("radius", &reach::Footprint::radius)
      .def_property_readonly(
          "chord_margin", [](const reach::Footprint& f) { return Fraction(f.chord_margin()); },
          "The chord margin (Fraction).")
      .def_property_readonly("name", &reach::Footprint::Name, "'disc16', 'square', ...")
      .def_property_readonly(
          "vertices", [](const reach::Footprint& f) { return PolygonToDouble(f.exact().polygon); },
          "(k, 2) floats, counter-clockwise (rounded: for drawing).")
      .def(
          "vertices_exact",
          [](const reach::Footprint& f) { return PolygonToFractions(f.exact().polygon); },
          "The vertices as exact (Fraction, Fraction) pairs, counter-clockwise.")
      .def("__repr__", [](const reach::Footprint& f) {
        return "<dtmr.reach.Footprint " + f.Name() + " radius " + std::to_string(f.radius()) + ">";
      });
}

void BindFreeSpace(py::module_& r) {
  py::class_<reach::FreeSpace>(r, "FreeSpace", R"doc(
A scenario's free space converted once to exact form (reach::FreeSpace): the workspace and the
obstacles' convex parts (and, for a non-convex workspace, the convex 'walls' of its pockets). Pass
it to decide() for many sets on the same map.)doc")
      .def(py::init([](ScenarioPtr s) { return reach::FreeSpace(s->scenario.map); }),
           py::arg("scenario").none(false))
      .def_property_readonly(
          "workspace",
          [](const reach::FreeSpace& f) { return PolygonToDouble(f.exact().workspace()); },
          "The workspace polygon, (k, 2) floats (rounded).")
      .def_property_readonly(
          "workspace_convex",
          [](const reach::FreeSpace& f) { return f.exact().workspace_convex(); },
          "Whether the workspace is convex (else its pockets' walls are separated too).")
      .def_property_readonly(
          "parts", [](const reach::FreeSpace& f) { return PartList(f.exact().parts()); },
          "The obstacles' convex parts: [{'obstacle', 'part', 'polygon'}] (polygon (k, 2) floats, "
          "rounded: for drawing).")
      .def_property_readonly(
          "walls", [](const reach::FreeSpace& f) { return PartList(f.exact().walls()); },
          "For a non-convex workspace, the convex parts of its pockets (obstacle -1).")
      .def(
          "part",
          [](const reach::FreeSpace& f, int obstacle, int part) {
            return PolygonToFractions(FindPart(f.exact(), obstacle, part).polygon);
          },
          py::arg("obstacle"), py::arg("part"),
          "The exact vertices (Fraction pairs, counter-clockwise) of part `part` of obstacle "
          "`obstacle` (-1: of the walls), as the witnesses of decide() name them.");
}

void BindReachableSet(py::module_& r) {
  py::class_<ReachableSetHandle, ReachableSetPtr> set(r, "ReachableSet", R"doc(
The exact reachable set of a plan (reach::ReachableSet). Box k is the tube around the plan's
position k: {p_k + s d_k + t perp(d_k) : |s| <= a_k, |t| <= b_k}, d_k = (1, 0) in the frame 'axes'
and the plan's exact chord in 'plan-chord'. Piece k is hull(box k u box k+1) + the footprint; the
set is the union of the pieces. Every coordinate is exact.)doc");
  set.def(
      "__len__", [](const ReachableSetHandle& h) { return h.set.bounds().size(); },
      "Number of pieces.");
  set.def_property_readonly("frame", [](const ReachableSetHandle& h) {
    return std::string(reach::ToString(h.set.frame()));
  });
  set.def_property_readonly("footprint",
                            [](const ReachableSetHandle& h) { return h.set.footprint(); });
  set.def_property_readonly(
      "pieces",
      [](ReachableSetHandle& h) {
        py::list l;
        for (const auto& p : BuiltPieces(h)) l.append(PolygonToDouble(p.hull));
        return l;
      },
      "The pieces as (k, 2) float arrays, counter-clockwise (rounded: for drawing).");
  set.def(
      "piece_exact",
      [](ReachableSetHandle& h, int k) {
        return PolygonToFractions(BuiltPieces(h)[CheckedPiece(h, k)].hull);
      },
      py::arg("k"), "Vertices of piece k as exact (Fraction, Fraction) pairs, counter-clockwise.");
  set.def_property_readonly(
      "boxes",
      [](const ReachableSetHandle& h) {
        const auto& boxes = h.set.boxes();
        const py::ssize_t n = static_cast<py::ssize_t>(boxes.size());
        std::vector<double> center, direction, a, b;
        std::vector<reach::ExactPoint> corners;
        for (std::size_t k = 0; k < boxes.size(); ++k) {
          const auto& box = boxes[k];
          center.insert(center.end(),
                        {CGAL::to_double(box.center.x()), CGAL::to_double(box.center.y())});
          direction.insert(direction.end(), {CGAL::to_double(box.dx), CGAL::to_double(box.dy)});
          a.push_back(CGAL::to_double(box.a));
          b.push_back(CGAL::to_double(box.b));
          for (int c = 0; c < 4; ++c) corners.push_back(h.set.Corner(static_cast<int>(k), c));
        }
        std::vector<double> corner_values;
        for (const auto& p : corners) {
          corner_values.insert(corner_values.end(),
                               {CGAL::to_double(p.x()), CGAL::to_double(p.y())});
        }
        py::dict d;
        d["center"] = Adopt(std::move(center), {n, 2});
        d["direction"] = Adopt(std::move(direction), {n, 2});
        d["a"] = Adopt(std::move(a), {n});
        d["b"] = Adopt(std::move(b), {n});
        d["corners"] = Adopt(std::move(corner_values), {n, 4, 2});
        return d;
      },
      "The tube's boxes (rounded: for drawing): center (n, 2), direction d_k (n, 2), half-widths "
      "a (along d_k) and b (across) (n,), corners (n, 4, 2) in the order (-a, -b), (+a, -b), "
      "(+a, +b), (-a, +b).");
  set.def(
      "box_exact",
      [](const ReachableSetHandle& h, int k) {
        const int n = static_cast<int>(h.set.boxes().size());
        if (k < 0 || k >= n) {
          throw py::index_error("box " + std::to_string(k) + " of " + std::to_string(n));
        }
        const auto& box = h.set.boxes()[k];
        py::dict d;
        d["center"] = FractionPoint(box.center);
        d["direction"] = py::make_tuple(Fraction(box.dx), Fraction(box.dy));
        d["a"] = Fraction(box.a);
        d["b"] = Fraction(box.b);
        py::list corners;
        for (int c = 0; c < 4; ++c) corners.append(FractionPoint(h.set.Corner(k, c)));
        d["corners"] = corners;
        return d;
      },
      py::arg("k"), "Box k exactly: center, direction, a, b and corners (Fractions).");
  set.def(
      "coordinates",
      [](ReachableSetHandle& h, int k, const py::handle& x, const py::handle& y) -> py::object {
        CheckedPiece(h, k);
        const reach::ExactPoint q(reach::ToFt(ToRational(x, "x")), reach::ToFt(ToRational(y, "y")));
        std::optional<reach::PieceCoordinates> c;
        {
          py::gil_scoped_release release;
          std::lock_guard<std::mutex> lock(h.mutex);
          c = h.set.Coordinates(k, q);
        }
        if (!c) return py::none();
        return CoordinatesDict(*c);
      },
      py::arg("k"), py::arg("x"), py::arg("y"),
      "Writes the point (x, y) (floats or Fractions, exact) of piece k as (1 - lambda) from + "
      "lambda to + offset with `from` in box k, `to` in box k+1 and `offset` in the footprint: a "
      "dict of Fractions, or None if the point is not in the piece.");
}

}  // namespace

void BindReach(py::module_& m) {
  py::module_ r = m.def_submodule("reach", "Exact reachable sets and the closed-set safety test.");
  BindFootprint(r);
  BindFreeSpace(r);
  BindReachableSet(r);

  r.def(
      "reachable_set",
      [](py::handle prediction, py::handle sigma_a, py::handle sigma_b, double robot_radius,
         py::handle chord_margin, const std::string& frame, const std::string& footprint,
         std::optional<int> pieces) {
        const auto points = Prediction(prediction);
        const auto n = static_cast<py::ssize_t>(points.size());
        if (pieces && (*pieces < 1 || *pieces > n - 1)) {
          throw py::value_error("pieces must be in 1.." + std::to_string(n - 1) + ", got " +
                                std::to_string(*pieces));
        }
        const py::ssize_t boxes = pieces ? *pieces + 1 : n;
        const auto a = Sigma(sigma_a, n, boxes, "sigma_a");
        const auto b = Sigma(sigma_b, n, boxes, "sigma_b");
        const reach::TubeFrame tube = ParseFrame(frame);
        const reach::Footprint shape = MakeFootprint(robot_radius, chord_margin, footprint);
        py::gil_scoped_release release;
        return std::make_shared<ReachableSetHandle>(
            reach::ReachableSet::Build(points, a, b, tube, shape, pieces.value_or(-1)));
      },
      py::arg("prediction"), py::arg("sigma_a"), py::arg("sigma_b"), py::arg("robot_radius"),
      py::arg("chord_margin") = 0.0, py::kw_only(), py::arg("frame") = "axes",
      py::arg("footprint") = "disc16", py::arg("pieces") = py::none(),
      R"doc(Builds the exact reachable set of a plan.

prediction: (N+1, 2) or (N+1, 3) positions (a plan's states); sigma_a, sigma_b: (N+1,) tube
half-widths [m] in `frame` ('axes': sigma_x, sigma_y; 'plan-chord': along and across the plan's
chord); robot_radius [m]; chord_margin: a float, int or fractions.Fraction (exact; e.g.
motion_bounds(...)['chord_margin']); footprint: 'disc16' (the loop's and the certifier's
default), 'disc12', 'disc8' or 'square'; pieces: build only pieces 0..pieces-1 (the loop's safety
horizon; default all N; the sigmas of the later steps are not used and may be inf). Raises
ValueError for mismatched lengths, fewer than 2 rows, negative or non-finite values, TypeError for
a non-numeric dtype. Releases the GIL.)doc");
  r.def(
      "decide",
      [](const ReachableSetPtr& set, py::handle free_space, bool witnesses,
         bool stop_at_first_collision) {
        const reach::FreeSpace fs = FreeSpaceOf(free_space);
        reach::SafetyOptions o;
        o.collect_witnesses = witnesses;
        o.stop_at_first_collision = stop_at_first_collision;
        reach::SafetyResult result;
        {
          py::gil_scoped_release release;
          std::lock_guard<std::mutex> lock(set->mutex);
          result = reach::CheckReachableSet(set->set, fs.exact(), o);
        }
        return SafetyDict(result, fs.exact());
      },
      py::arg("reachable_set").none(false), py::arg("free_space"), py::kw_only(),
      py::arg("witnesses") = true, py::arg("stop_at_first_collision") = true,
      R"doc(Decides a reachable set against a map (a dtmr.Scenario or a dtmr.reach.FreeSpace),
exactly, with touching counted as a collision.

Returns a dict: verdict ('safe' or 'unsafe'), summary, separations (with witnesses=True: for every
piece-part pair whose exact bounding boxes meet, a line a x + b y = c with the piece in
a x + b y <= c and the part in a x + b y >= c, strictly on one side for an obstacle part; keys
piece, obstacle (-1: a wall of a non-convex workspace), part, a, b, c as Fractions; the part is
FreeSpace.part(obstacle, part)), collision (None, or for an unsafe set a common point: piece,
obstacle (-1: outside the workspace), part, point, and the point written as
(1 - lambda) from + lambda to + offset: lambda, from, to, offset, all Fractions), box_rejections
and exact_tests (piece-part pairs decided by their boxes / by the separating-axis test).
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
      py::arg("scenario").none(false), py::arg("failure"),
      "The exact motion bounds of a failure's effective model over one period and its chord "
      "margin dt^2 v w / 8 (Fractions), as the loop and the certifier use them.");
}

}  // namespace dtmr::python
