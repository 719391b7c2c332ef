// The extension module dtmr._dtmr; the package dtmr (python/dtmr/__init__.py) re-exports it.
#include "bindings.hpp"

PYBIND11_MODULE(_dtmr, m) {
  m.doc() = "dtmr's C++ core (use the package dtmr).";
  m.attr("__version__") = DTMR_VERSION;
  dtmr::python::RegisterErrors(m);
  dtmr::python::BindSim(m);
  dtmr::python::BindTrees(m);
  dtmr::python::BindRecovery(m);
  dtmr::python::BindReach(m);
  dtmr::python::BindCheck(m);
}
