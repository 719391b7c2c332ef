# reach/: deviation bounds (doubles, exact text), exact reachable polygons, the closed-set safety
# test, its interval filter and the safe-controller set. CGAL (and its -frounding-math) stays
# inside reachable_set.cpp and safe_set.cpp (CGAL_SOURCES; rational.cpp, deviation_bounds.cpp,
# the interval filter and the prefilter are compiled without it): the public headers (safe_set.hpp,
# deviation_bounds.hpp, rational.hpp, prefilter.hpp, interval_filter.hpp) are CGAL-free;
# reachable_set.hpp is the internal exact interface, included only by reach/ itself and by
# translation units that link dtmr::geometry_exact (the certificate writer, tests, benchmarks).
dtmr_add_library(NAME reach
  SOURCES rational.cpp deviation_bounds.cpp interval_filter.cpp prefilter.cpp
  CGAL_SOURCES reachable_set.cpp safe_set.cpp
  CGAL_DEPS dtmr::geometry_exact
  PUBLIC_DEPS dtmr::common dtmr::geometry dtmr_dep::gmp
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
# The filter's error analysis assumes each operation rounded on its own (no fused multiply-add).
set_source_files_properties(interval_filter.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
