#include "arrays.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

namespace dtmr::python {

namespace {

std::string ShapeText(const py::array& a) {
  std::ostringstream os;
  os << "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) os << (i ? ", " : "") << a.shape(i);
  os << (a.ndim() == 1 ? ",)" : ")");
  return os.str();
}

// np.asarray(object), then a dtype check: booleans, strings, objects and complex numbers are
// refused rather than guessed at.
py::array RealArray(const py::handle& object, const char* name) {
  py::array a;
  try {
    a = py::array::ensure(object);
  } catch (const py::error_already_set&) {
    a = py::array();
  }
  if (!a) {
    throw py::type_error(std::string(name) + " must be an array of real numbers, got " +
                         std::string(py::str(py::type::handle_of(object).attr("__name__"))));
  }
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw py::type_error(std::string(name) + " must hold real numbers (float or int), got dtype " +
                         std::string(py::str(a.dtype())));
  }
  return a;
}

Doubles AsDoubles(const py::array& a) {
  // Returns `a` itself when it is already C-contiguous float64 (no copy).
  return py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
}

}  // namespace

Doubles Rows(const py::handle& object, py::ssize_t cols, const char* name) {
  const py::array a = RealArray(object, name);
  if (a.ndim() != 2 || a.shape(1) != cols) {
    throw py::value_error(std::string(name) + " must have shape (n, " + std::to_string(cols) +
                          "), got " + ShapeText(a));
  }
  return AsDoubles(a);
}

Doubles Vector(const py::handle& object, py::ssize_t n, const char* name) {
  const py::array a = RealArray(object, name);
  if (a.ndim() != 1 || (n >= 0 && a.shape(0) != n)) {
    throw py::value_error(std::string(name) + " must have shape (" +
                          (n >= 0 ? std::to_string(n) : std::string("n")) + ",), got " +
                          ShapeText(a));
  }
  return AsDoubles(a);
}

mpc::State ToState(const py::handle& object, const char* name) {
  const Doubles v = Vector(object, 3, name);
  RequireFinite(v, name);
  return mpc::State(v.at(0), v.at(1), v.at(2));
}

mpc::Input ToInput(const py::handle& object, const char* name) {
  const Doubles v = Vector(object, 2, name);
  RequireFinite(v, name);
  return mpc::Input(v.at(0), v.at(1));
}

Codes ToCodes(const py::handle& object, py::ssize_t n, int count, const char* name) {
  const py::array a = RealArray(object, name);
  if (a.dtype().kind() == 'f') {
    throw py::type_error(std::string(name) + " codes must be integers, got dtype " +
                         std::string(py::str(a.dtype())));
  }
  if (a.ndim() > 1 || (a.ndim() == 1 && a.shape(0) != n && a.shape(0) != 1)) {
    throw py::value_error(std::string(name) + " must be one value or one per row (" +
                          std::to_string(n) + "), got shape " + ShapeText(a));
  }
  const py::array flat = a.ndim() == 0 ? a.attr("reshape")(1).cast<py::array>() : a;
  Codes codes = py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>::ensure(flat);
  const std::int32_t* p = codes.data();
  for (py::ssize_t i = 0; i < codes.size(); ++i) {
    if (p[i] < 0 || p[i] >= count) {
      throw py::value_error(std::string(name) + " code " + std::to_string(p[i]) + " at row " +
                            std::to_string(i) + " is not in [0, " + std::to_string(count) + ")");
    }
  }
  return codes;
}

void RequireFinite(const Doubles& rows, const char* name) {
  const double* p = rows.data();
  const py::ssize_t cols = rows.ndim() == 2 ? rows.shape(1) : 1;
  for (py::ssize_t i = 0; i < rows.size(); ++i) {
    if (!std::isfinite(p[i])) {
      throw py::value_error(
          std::string(name) + " has a non-finite value at row " + std::to_string(i / cols) +
          (rows.ndim() == 2 ? ", column " + std::to_string(i % cols) : std::string()));
    }
  }
}

void RequireAngles(const Doubles& rows, py::ssize_t column, const char* name) {
  const double* p = rows.data();
  const py::ssize_t cols = rows.shape(1);
  for (py::ssize_t i = 0; i < rows.shape(0); ++i) {
    const double a = p[i * cols + column];
    if (!(a > -std::numbers::pi && a <= std::numbers::pi)) {
      std::ostringstream os;
      os.precision(17);
      os << name << " column " << column << " (dtheta) must lie in (-pi, pi], got " << a
         << " at row " << i << " (dtmr.trees.wrap_angle wraps it)";
      throw py::value_error(os.str());
    }
  }
}

py::array AdoptBool(std::vector<std::uint8_t>&& values, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<std::uint8_t>(std::move(values));
  py::capsule owner(owned, [](void* p) { delete static_cast<std::vector<std::uint8_t>*>(p); });
  return py::array(py::dtype("bool"), std::move(shape), {}, owned->data(), owner);
}

py::array_t<double> StateArray(const mpc::State& x) {
  return Adopt(std::vector<double>{x[0], x[1], x[2]}, {3});
}

py::array_t<double> InputArray(const mpc::Input& u) {
  return Adopt(std::vector<double>{u[0], u[1]}, {2});
}

py::array_t<double> StatesArray(const std::vector<mpc::State>& states) {
  std::vector<double> v;
  v.reserve(states.size() * 3);
  for (const auto& x : states) v.insert(v.end(), {x[0], x[1], x[2]});
  return Adopt(std::move(v), {static_cast<py::ssize_t>(states.size()), 3});
}

py::array_t<double> InputsArray(const std::vector<mpc::Input>& inputs) {
  std::vector<double> v;
  v.reserve(inputs.size() * 2);
  for (const auto& u : inputs) v.insert(v.end(), {u[0], u[1]});
  return Adopt(std::move(v), {static_cast<py::ssize_t>(inputs.size()), 2});
}

}  // namespace dtmr::python
