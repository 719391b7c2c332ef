# Finds dtmr's dependencies (all from Debian packages). Shared by the build and by the installed
# dtmrConfig.cmake, so that a consumer gets the same imported targets.
include(CMakeFindDependencyMacro)
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)

# GMP: used by the exact kernel and, alone, by the certificate checker.
if(NOT TARGET dtmr_dep::gmp)
  find_path(DTMR_GMP_INCLUDE_DIR gmp.h REQUIRED)
  find_library(DTMR_GMP_LIBRARY gmp REQUIRED)
  find_library(DTMR_GMPXX_LIBRARY gmpxx REQUIRED)
  add_library(dtmr_dep::gmp INTERFACE IMPORTED)
  set_target_properties(dtmr_dep::gmp PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${DTMR_GMP_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "${DTMR_GMPXX_LIBRARY};${DTMR_GMP_LIBRARY}")
endif()

# CGAL 5.5 is header-only; only the geometry/reach translation units include it.
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
find_package(CGAL REQUIRED)
find_package(fcl REQUIRED)

# Ipopt: pkg-config only (headers under coin/).
if(NOT TARGET dtmr_dep::ipopt)
  pkg_check_modules(DTMR_IPOPT REQUIRED IMPORTED_TARGET ipopt)
  add_library(dtmr_dep::ipopt INTERFACE IMPORTED)
  set_target_properties(dtmr_dep::ipopt PROPERTIES INTERFACE_LINK_LIBRARIES PkgConfig::DTMR_IPOPT)
endif()

# SuiteSparse 5.12 ships no CMake config: find the headers and libraries by name.
if(NOT TARGET dtmr_dep::suitesparse)
  find_path(DTMR_SUITESPARSE_INCLUDE_DIR ldl.h PATH_SUFFIXES suitesparse REQUIRED)
  foreach(lib ldl cholmod amd camd colamd ccolamd suitesparseconfig)
    find_library(DTMR_SS_${lib} ${lib} REQUIRED)
    list(APPEND DTMR_SUITESPARSE_LIBRARIES ${DTMR_SS_${lib}})
  endforeach()
  add_library(dtmr_dep::suitesparse INTERFACE IMPORTED)
  set_target_properties(dtmr_dep::suitesparse PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${DTMR_SUITESPARSE_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "${DTMR_SUITESPARSE_LIBRARIES}")
endif()

# nanoflann (header-only kd-tree); Debian ships a CMake config with target nanoflann::nanoflann.
find_package(nanoflann REQUIRED)
