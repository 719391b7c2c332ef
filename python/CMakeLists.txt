# python/: the pybind11 module `dtmr` (see python/README.md).
#
# Build tree: the package is assembled in ${PROJECT_BINARY_DIR}/python/dtmr (the pure-Python files
# copied, the extension dtmr/_dtmr*.so built there), so that
#     PYTHONPATH=build/python /usr/bin/python3 -c "import dtmr"
# works without installing. Install: ${DTMR_PYTHON_INSTALL_DIR} under the prefix, next to the C++
# package (lib/python3.X/dist-packages: on sys.path of Debian's python3 for the prefix /usr/local).
if(NOT DTMR_PYBIND11_FOUND)
  message(FATAL_ERROR "DTMR_BUILD_PYTHON is ON but pybind11 (pybind11-dev) or the Python headers "
                      "(python3-dev) for ${DTMR_PYTHON_EXECUTABLE} were not found; run "
                      "scripts/install-deps or configure with -DDTMR_BUILD_PYTHON=OFF")
endif()

set(DTMR_PYTHON_BUILD_DIR ${PROJECT_BINARY_DIR}/python)
set(DTMR_PYTHON_INSTALL_DIR
    "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where the package dtmr is installed, relative to the prefix")

# The one translation unit that includes CGAL (reach_bindings.cpp), compiled apart with
# dtmr::geometry_exact's flags (CGAL's definitions, -frounding-math): the same Epeck number type as
# reach/ and verify/, and none of it on the other bindings' compile lines.
add_library(dtmr_python_reach OBJECT src/reach_bindings.cpp)
set_target_properties(dtmr_python_reach PROPERTIES
  POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(dtmr_python_reach PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(dtmr_python_reach PRIVATE pybind11::module dtmr::verify dtmr::recovery
                                                dtmr::geometry_exact)
dtmr_set_warnings(dtmr_python_reach)

# The CGAL-free bindings, and the module.
pybind11_add_module(dtmr_python MODULE NO_EXTRAS
  src/module.cpp src/arrays.cpp src/errors.cpp src/sim_bindings.cpp src/trees_bindings.cpp
  src/recovery_bindings.cpp src/audit_bindings.cpp src/check_bindings.cpp)
set_target_properties(dtmr_python PROPERTIES
  OUTPUT_NAME _dtmr
  LIBRARY_OUTPUT_DIRECTORY ${DTMR_PYTHON_BUILD_DIR}/dtmr)
target_include_directories(dtmr_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(dtmr_python PRIVATE dtmr_python_reach dtmr::recovery dtmr::verify dtmr::proofs dtmr::trees
                                          dtmr::sim nlohmann_json::nlohmann_json)
target_compile_definitions(dtmr_python PRIVATE DTMR_VERSION="${PROJECT_VERSION}")
dtmr_set_warnings(dtmr_python)

# Pure-Python parts of the package. The scikit-learn exporter is scripts/sklearn_to_dtmr.py itself
# (one definition of the float32 threshold conversion), installed as dtmr/_sklearn_export.py.
set(DTMR_PYTHON_SOURCES __init__.py trees.py reach.py)
foreach(f IN LISTS DTMR_PYTHON_SOURCES)
  configure_file(dtmr/${f} ${DTMR_PYTHON_BUILD_DIR}/dtmr/${f} COPYONLY)
endforeach()
configure_file(${PROJECT_SOURCE_DIR}/scripts/sklearn_to_dtmr.py
               ${DTMR_PYTHON_BUILD_DIR}/dtmr/_sklearn_export.py COPYONLY)

install(TARGETS dtmr_python LIBRARY DESTINATION ${DTMR_PYTHON_INSTALL_DIR}/dtmr)
foreach(f IN LISTS DTMR_PYTHON_SOURCES)
  install(FILES ${DTMR_PYTHON_BUILD_DIR}/dtmr/${f} DESTINATION ${DTMR_PYTHON_INSTALL_DIR}/dtmr)
endforeach()
install(FILES ${DTMR_PYTHON_BUILD_DIR}/dtmr/_sklearn_export.py
        DESTINATION ${DTMR_PYTHON_INSTALL_DIR}/dtmr)

if(DTMR_BUILD_TESTS)
  # One ctest entry per pytest file, run with the interpreter the module was built for. The
  # tests find the module through PYTHONPATH, the CLI through DTMR_CLI (for the CSV peers) and
  # the corridor model of the C++ recovery tests' fixture (tests/recovery/CMakeLists.txt) through
  # DTMR_CORRIDOR_MODEL.
  set(env
    PYTHONPATH=${DTMR_PYTHON_BUILD_DIR}
    DTMR_CLI=$<TARGET_FILE:dtmr>
    DTMR_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    DTMR_CORRIDOR_MODEL=${PROJECT_BINARY_DIR}/tests/recovery/corridor_model
    MPLBACKEND=Agg)
  foreach(name api scenario simulate trees sklearn model reach_check recovery_loop audit example)
    add_test(NAME python_${name}_test
             COMMAND ${DTMR_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
                     ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_${name}.py
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(python_${name}_test PROPERTIES
      ENVIRONMENT "${env}" TIMEOUT 600 LABELS python)
  endforeach()
  set_tests_properties(python_recovery_loop_test python_audit_test python_example_test
                       PROPERTIES FIXTURES_REQUIRED corridor_model)
  # Installs into a scratch prefix and imports the package from there (no build tree on the path).
  add_test(NAME python_install_test
    COMMAND ${CMAKE_COMMAND}
      -DDTMR_BINARY_DIR=${PROJECT_BINARY_DIR}
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_test
      -DPYTHON=${DTMR_PYTHON_EXECUTABLE}
      -DPYTHON_DIR=${DTMR_PYTHON_INSTALL_DIR}
      -DSCENARIO=${PROJECT_SOURCE_DIR}/scenarios/paper_sim.yaml
      -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_installed.cmake)
  set_tests_properties(python_install_test PROPERTIES TIMEOUT 600 LABELS "python;install")
endif()
