# CGAL is confined to map.cpp and exact.cpp (CGAL_SOURCES: their own object library) and to the
# translation units of other stages that include geometry/exact.hpp: they link
# dtmr::geometry_exact, which adds CGAL (and its -frounding-math) to their compile lines only.
# Everything else, clearance.cpp, fcl_bridge.cpp and chord_margin.cpp included, sees
# double-precision value types and GMP and is compiled without it (none of them changes the
# rounding mode; they assume round-to-nearest, which CGAL's interval code restores).
dtmr_add_library(NAME geometry
  SOURCES clearance.cpp fcl_bridge.cpp chord_margin.cpp
  CGAL_SOURCES map.cpp exact.cpp
  CGAL_DEPS CGAL::CGAL
  PUBLIC_DEPS dtmr::common dtmr_dep::gmp
  PRIVATE_DEPS fcl Eigen3::Eigen)

add_library(dtmr_geometry_exact INTERFACE)
add_library(dtmr::geometry_exact ALIAS dtmr_geometry_exact)
set_target_properties(dtmr_geometry_exact PROPERTIES EXPORT_NAME geometry_exact)
target_link_libraries(dtmr_geometry_exact INTERFACE dtmr_geometry CGAL::CGAL dtmr_dep::gmp)
install(TARGETS dtmr_geometry_exact EXPORT dtmrTargets)
