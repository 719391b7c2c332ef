# CGAL is confined to map.cpp and exact.cpp and to the stages that include geometry/exact.hpp:
# they link dtmr::geometry_exact, which adds CGAL (and its -frounding-math) to their compile
# lines only. Everything else sees double-precision value types and is compiled without it.
dtmr_add_library(NAME geometry
  SOURCES map.cpp exact.cpp clearance.cpp fcl_bridge.cpp chord_margin.cpp
  PUBLIC_DEPS dtmr::common dtmr_dep::gmp
  PRIVATE_DEPS CGAL::CGAL fcl Eigen3::Eigen)

add_library(dtmr_geometry_exact INTERFACE)
add_library(dtmr::geometry_exact ALIAS dtmr_geometry_exact)
set_target_properties(dtmr_geometry_exact PROPERTIES EXPORT_NAME geometry_exact)
target_link_libraries(dtmr_geometry_exact INTERFACE dtmr_geometry CGAL::CGAL dtmr_dep::gmp)
install(TARGETS dtmr_geometry_exact EXPORT dtmrTargets)
