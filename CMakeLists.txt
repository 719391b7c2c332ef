cmake_minimum_required(VERSION 3.22)
project(dtmr VERSION 0.1.0 LANGUAGES CXX C
        DESCRIPTION "Decision-Tree Monitoring and Recovery for robots with uncertain failure detection")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DTMR_BUILD_TESTS "Build the test suite" ON)
option(DTMR_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(dtmrDependencies)
include(dtmrHelpers)
include(dtmrMpi)
# The Python module (python/), on when pybind11 (Debian's pybind11-dev) and the Python headers
# are found, but in a sanitizer build (python/dtmrPython.cmake sets DTMR_PYTHON_DEFAULT).
include(python/dtmrPython.cmake)
option(DTMR_BUILD_PYTHON "Build the Python module dtmr (pybind11)" ${DTMR_PYTHON_DEFAULT})
if(DTMR_BUILD_PYTHON AND NOT DTMR_PYBIND11_FOUND)
  message(FATAL_ERROR "DTMR_BUILD_PYTHON=ON needs pybind11 (apt-get install pybind11-dev)")
endif()

# One library target per stage; the arrows point only down this list (see docs/architecture.md).
add_subdirectory(common)
add_subdirectory(geometry)
add_subdirectory(mpc)
add_subdirectory(sim)
foreach(stage trees reach recovery verify proofs)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()
add_subdirectory(cli)

if(DTMR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DTMR_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(DTMR_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/CMakeLists.txt)
  add_subdirectory(benchmarks)
endif()

# Installation: namespaced targets dtmr::<stage> with a relocatable dtmrConfig.cmake.
install(EXPORT dtmrTargets NAMESPACE dtmr:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dtmr)
configure_package_config_file(cmake/dtmrConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/dtmrConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dtmr)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/dtmrConfigVersion.cmake
                                 COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/dtmrConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/dtmrConfigVersion.cmake
              cmake/dtmrDependencies.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dtmr)
