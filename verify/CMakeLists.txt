# verify/: the offline certifier (sim episodes -> bounds; reference runs -> exact verdicts and
# certificates; replay). certifier.hpp is CGAL-free; certificate.hpp (internal) and the .cpp
# files use reach/reachable_set.hpp, so geometry_exact (CGAL) is linked privately.
dtmr_add_library(NAME verify
  SOURCES certificate.cpp certifier.cpp
  PUBLIC_DEPS dtmr::reach dtmr::sim nlohmann_json::nlohmann_json
  PRIVATE_DEPS dtmr::geometry_exact dtmr::sha256)
