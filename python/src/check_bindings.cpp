// dtmr.check: the independent certificate checker through its public entry points
// (proofs/checker.hpp: ParseTrustedInputs, ParseTrustedBounds, CheckCertificate). The trusted
// inputs of a scenario are converted outside the checker, as `dtmr check --scenario` does
// (verify::TrustedInputsJson).
#include <pybind11/stl/filesystem.h>

#include <filesystem>

#include "bindings.hpp"
#include "common/atomic_file.hpp"
#include "common/input_error.hpp"
#include "proofs/checker.hpp"
#include "verify/certifier.hpp"

namespace dtmr::python {

namespace {

namespace fs = std::filesystem;

struct Text {
  std::string text, name;
};

// A dict (JSON), or a path to a file.
Text JsonText(const py::handle& object, const char* what) {
  if (py::isinstance<py::dict>(object)) {
    return {py::module_::import("json").attr("dumps")(object).cast<std::string>(),
            std::string("<") + what + " dict>"};
  }
  const py::object os_path = py::module_::import("os").attr("PathLike");
  if (!py::isinstance<py::str>(object) && !py::isinstance(object, os_path)) {
    throw py::type_error(std::string(what) + " must be a path or a dict, got " +
                         std::string(py::str(object.get_type().attr("__name__"))));
  }
  const fs::path path = object.cast<fs::path>();
  return {ReadFileToString(path), path.string()};
}

const char* StatusName(proofs::CheckStatus s) {
  switch (s) {
    case proofs::CheckStatus::kValid:
      return "valid";
    case proofs::CheckStatus::kInvalid:
      return "invalid";
    case proofs::CheckStatus::kUnreadable:
      return "unreadable";
  }
  return "unreadable";
}

py::dict Check(const py::handle& certificate, const py::handle& trusted, const py::handle& bounds) {
  const Text cert = JsonText(certificate, "certificate");
  proofs::TrustedInputs trusted_inputs;
  proofs::TrustedBounds trusted_bounds;
  const proofs::TrustedInputs* tp = nullptr;
  const proofs::TrustedBounds* bp = nullptr;
  std::string error;
  Text b;
  if (!bounds.is_none()) {
    if (py::isinstance<ModelHandle>(bounds)) {
      b = {bounds.cast<const ModelHandle&>().model->bounds().ToJson(), "<model bounds>"};
    } else {
      b = JsonText(bounds, "bounds");
    }
    if (!proofs::ParseTrustedBounds(b.text, &trusted_bounds, &error)) {
      throw InputError(b.name, 0, "", "trusted bounds: " + error);
    }
    bp = &trusted_bounds;
  }
  if (!trusted.is_none()) {
    Text t;
    if (py::isinstance<ScenarioHandle>(trusted)) {
      // The trusted inputs pin the bounds file's digest, so they are derived from both.
      if (!bp)
        throw py::value_error(
            "trusted inputs need trusted bounds (a scenario's trusted inputs pin their digest)");
      const auto& s = trusted.cast<const ScenarioHandle&>();
      t = {verify::TrustedInputsJson(s.scenario, b.text), s.scenario.file};
    } else {
      t = JsonText(trusted, "trusted inputs");
    }
    if (!proofs::ParseTrustedInputs(t.text, &trusted_inputs, &error)) {
      throw InputError(t.name, 0, "", "trusted inputs: " + error);
    }
    // As `dtmr check --trusted` needs --bounds: trusted inputs without bounds prove nothing.
    if (!bp) throw py::value_error("trusted inputs need trusted bounds");
    tp = &trusted_inputs;
  }
  proofs::CheckResult r;
  {
    py::gil_scoped_release release;
    r = proofs::CheckCertificate(cert.text, tp, bp);
  }
  py::dict d;
  d["status"] = StatusName(r.status);
  d["valid"] = r.status == proofs::CheckStatus::kValid;
  d["verdict"] = r.statement.verdict;
  d["reason"] = r.reason;
  d["file"] = cert.name;
  return d;
}

}  // namespace

void BindCheck(py::module_& m) {
  m.def("check", &Check, py::arg("certificate"), py::kw_only(), py::arg("trusted") = py::none(),
        py::arg("bounds") = py::none(),
        R"doc(Re-validates a certificate with the independent checker (GMP rationals only; the
same code as dtmr-check).

certificate: a path or the certificate as a dict. trusted: the map, robot and failures to hold
it against: a dtmr.Scenario (converted as `dtmr check --scenario` does), a trusted_inputs.json
path or dict, or None (the certificate then proves its own statement about the map it contains).
bounds: the trusted deviation bounds: a dtmr.Model, a bounds.json path or dict, or None.

Returns a dict: status ('valid', 'invalid', 'unreadable'), valid (bool), verdict ('safe' or
'unsafe' when readable), reason (the first reason for invalid / unreadable, the statement for
valid), file. An unreadable trusted or bounds file raises dtmr.InputError. Releases the GIL.)doc");
}

}  // namespace dtmr::python
