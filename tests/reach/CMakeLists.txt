dtmr_add_test(NAME reach_deviation_bounds_test SOURCES deviation_bounds_test.cpp DEPS dtmr::reach)
dtmr_add_test(NAME reach_safe_set_test SOURCES safe_set_test.cpp DEPS dtmr::reach)
dtmr_add_test(NAME reach_reachable_set_test SOURCES reachable_set_test.cpp
  DEPS dtmr::reach dtmr::geometry_exact rapidcheck rapidcheck_gtest)
dtmr_add_test(NAME reach_interval_filter_test SOURCES interval_filter_test.cpp
  DEPS dtmr::reach dtmr::geometry_exact nlohmann_json::nlohmann_json)
# One ctest entry (one TEST), label slow: ~10^6 cases, minutes.
dtmr_add_test(NAME reach_interval_filter_long_test SOURCES interval_filter_long_test.cpp
  DEPS dtmr::reach dtmr::geometry_exact LABELS slow)
dtmr_add_test(NAME reach_certificate_identity_test SOURCES certificate_identity_test.cpp
  DEPS dtmr::verify dtmr::proofs dtmr::reach dtmr::geometry_exact nlohmann_json::nlohmann_json)
