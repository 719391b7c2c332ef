# Finds what the Python module needs, for the top-level option DTMR_BUILD_PYTHON: the interpreter
# (Debian's /usr/bin/python3 by default: the python3 first on PATH may be another one, without
# numpy) and pybind11 through its CMake config (Debian's pybind11-dev 2.10). Sets
# DTMR_PYBIND11_FOUND, and DTMR_PYTHON_DEFAULT, the option's default: on when pybind11 is found,
# except in a sanitizer build (scripts/test --sanitize), whose instrumented module the
# uninstrumented interpreter cannot load. Quiet when something is missing: the option is then off.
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
set(DTMR_PYTHON_DEFAULT ${DTMR_PYBIND11_FOUND})
if(DTMR_PYBIND11_FOUND AND "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${CMAKE_BUILD_TYPE}}" MATCHES
                           "-fsanitize=")
  set(DTMR_PYTHON_DEFAULT OFF)
  message(STATUS "dtmr: the Python module is off by default in a sanitizer build "
                 "(-DDTMR_BUILD_PYTHON=ON to build it anyway)")
endif()
