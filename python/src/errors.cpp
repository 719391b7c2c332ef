// dtmr.InputError: the toolkit's InputError (bad scenario, model directory, CSV, certificate
// input) as a Python exception that carries the file, the line and the key.
#include "bindings.hpp"
#include "common/input_error.hpp"

namespace dtmr::python {

namespace {

constexpr const char* kInputErrorDoc =
    "Bad user input: a scenario, model directory, samples file or trusted file that the strict\n"
    "loaders refuse (the same errors as the command line, which exits with code 2).\n\n"
    "Attributes: file (str), line (int, 1-based; 0 if unknown), key (str; '' if none),\n"
    "reason (str). str(error) is 'FILE:LINE: key 'KEY': REASON'.";

// Owned by the module (one reference, never released: the module is never unloaded).
PyObject* input_error_type = nullptr;

}  // namespace

void RegisterErrors(py::module_& m) {
  input_error_type =
      PyErr_NewExceptionWithDoc("dtmr.InputError", kInputErrorDoc, PyExc_ValueError, nullptr);
  if (!input_error_type) throw py::error_already_set();
  m.attr("InputError") = py::handle(input_error_type);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      py::object error = py::handle(input_error_type)(e.what());
      error.attr("file") = e.file();
      error.attr("line") = e.line();
      error.attr("key") = e.key();
      error.attr("reason") = e.reason();
      PyErr_SetObject(input_error_type, error.ptr());
    }
  });
}

}  // namespace dtmr::python
