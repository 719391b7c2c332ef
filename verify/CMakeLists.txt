# verify/: the offline certifier (sim episodes -> bounds; reference runs -> exact verdicts and
# certificates). certificate.cpp and certifier.cpp include CGAL through reach/reachable_set.hpp.
dtmr_add_library(NAME verify
  SOURCES certificate.cpp certifier.cpp
  PUBLIC_DEPS dtmr::reach dtmr::sim nlohmann_json::nlohmann_json)
