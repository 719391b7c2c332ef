dtmr_add_test(NAME geometry_test
  SOURCES map_test.cpp exact_test.cpp fcl_bridge_test.cpp
  DEPS dtmr::geometry_exact rapidcheck)
