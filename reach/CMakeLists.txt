# reach/: deviation bounds (doubles, exact text), exact reachable polygons and the closed-set
# safety test and the safe-controller set (CGAL Epeck: reachable_set.cpp, safe_set.cpp), and the
# FCL pre-filter.
dtmr_add_library(NAME reach
  SOURCES rational.cpp deviation_bounds.cpp reachable_set.cpp prefilter.cpp safe_set.cpp
  PUBLIC_DEPS dtmr::common dtmr::geometry dtmr::geometry_exact dtmr_dep::gmp
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
