#pragma once
// numpy <-> C++ conversions shared by the bindings, with the error messages a Python user expects:
// TypeError for a dtype that is not real-valued, ValueError for a wrong shape or a non-finite
// value.
//
// Zero-copy: an input that is already a C-contiguous float64 array is used in place (the returned
// array is the caller's object); anything else real-valued (float32, integers, lists, a strided
// view) is converted once. Outputs own their data (a std::vector moved into a capsule).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <string>
#include <vector>

#include "mpc/unicycle.hpp"

namespace dtmr::python {

namespace py = pybind11;

using Doubles = py::array_t<double, py::array::c_style>;
using Codes = py::array_t<std::int32_t, py::array::c_style>;

// A real-valued array of shape (n, cols) as C-contiguous float64. `name` appears in messages.
Doubles Rows(const py::handle& object, py::ssize_t cols, const char* name);
// A real-valued vector of shape (n,) (n < 0: any length).
Doubles Vector(const py::handle& object, py::ssize_t n, const char* name);
// A state [x, y, theta] or an input [v, omega].
mpc::State ToState(const py::handle& object, const char* name);
mpc::Input ToInput(const py::handle& object, const char* name);
// Integer codes in [0, count): a scalar (broadcast to every row) or one per row. Returns a
// C-contiguous int32 array of length 1 or n.
Codes ToCodes(const py::handle& object, py::ssize_t n, int count, const char* name);
// ValueError naming the first row with a non-finite value.
void RequireFinite(const Doubles& rows, const char* name);
// ValueError naming the first row whose column `column` is outside (-pi, pi].
void RequireAngles(const Doubles& rows, py::ssize_t column, const char* name);

// An array that owns `values` (moved, not copied); shape must match its size.
template <class T>
py::array_t<T> Adopt(std::vector<T>&& values, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<T>(std::move(values));
  py::capsule owner(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(std::move(shape), owned->data(), owner);
}

// A numpy bool array over bytes that are 0 or 1 (std::vector<bool> has no buffer).
py::array AdoptBool(std::vector<std::uint8_t>&& values, std::vector<py::ssize_t> shape);

// Small fixed-size values.
py::array_t<double> StateArray(const mpc::State& x);
py::array_t<double> InputArray(const mpc::Input& u);
// States (n, 3).
py::array_t<double> StatesArray(const std::vector<mpc::State>& states);
py::array_t<double> InputsArray(const std::vector<mpc::Input>& inputs);

}  // namespace dtmr::python
