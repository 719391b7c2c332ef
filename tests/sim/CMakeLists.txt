dtmr_add_test(NAME sim_test
  SOURCES dynamics_test.cpp scenario_test.cpp runner_test.cpp
  DEPS dtmr::sim)
