# Finds what the Python module needs, for the top-level option DTMR_BUILD_PYTHON: the interpreter
# (Debian's /usr/bin/python3 by default: the python3 first on PATH may be another one, without
# numpy) and pybind11 through its CMake config (Debian's pybind11-dev 2.10). Sets
# DTMR_PYBIND11_FOUND. Quiet when something is missing: the option then defaults to OFF.
if(EXISTS /usr/bin/python3)
  set(_dtmr_default_python /usr/bin/python3)
else()
  set(_dtmr_default_python "")
endif()
set(DTMR_PYTHON_EXECUTABLE "${_dtmr_default_python}"
    CACHE FILEPATH "Interpreter the Python module is built for and tested with")
set(DTMR_PYBIND11_FOUND OFF)
if(DTMR_PYTHON_EXECUTABLE)
  # pybind11 uses CMake's FindPython (not the deprecated FindPythonInterp) once Python is found.
  set(Python_EXECUTABLE "${DTMR_PYTHON_EXECUTABLE}")
  find_package(Python 3.8 QUIET COMPONENTS Interpreter Development.Module)
  if(Python_FOUND)
    find_package(pybind11 2.10 CONFIG QUIET)
    if(pybind11_FOUND)
      set(DTMR_PYBIND11_FOUND ON)
    endif()
  endif()
endif()
