# reach/: deviation bounds (doubles, exact text), exact reachable polygons, the closed-set safety
# test and the safe-controller set. CGAL (and its -frounding-math) stays inside: geometry_exact is
# linked privately and the public headers (safe_set.hpp, deviation_bounds.hpp, rational.hpp,
# prefilter.hpp) are CGAL-free; reachable_set.hpp is the internal exact interface, included only
# by reach/ itself and by translation units that link dtmr::geometry_exact (the certificate
# writer, tests, benchmarks).
dtmr_add_library(NAME reach
  SOURCES rational.cpp deviation_bounds.cpp reachable_set.cpp prefilter.cpp safe_set.cpp
  PUBLIC_DEPS dtmr::common dtmr::geometry dtmr_dep::gmp
  PRIVATE_DEPS dtmr::geometry_exact nlohmann_json::nlohmann_json)
