dtmr_add_test(NAME mpc_tracking_problem_test SOURCES tracking_problem_test.cpp DEPS dtmr::mpc)
dtmr_add_test(NAME mpc_interior_point_qp_test SOURCES interior_point_qp_test.cpp
  DEPS dtmr::mpc dtmr::allocation_counter)
dtmr_add_test(NAME mpc_controller_test SOURCES mpc_controller_test.cpp DEPS dtmr::mpc
  SLOW MpcControllerTest.WarmStartReducesIterations
       MpcControllerTest.StructuredSqpReachesIpoptsOptimumOnManyProblems)
dtmr_add_test(NAME mpc_closed_loop_test SOURCES closed_loop_test.cpp DEPS dtmr::sim
  SLOW ClosedLoopTest.BackEndsGiveTheSameClosedLoop)
dtmr_add_test(NAME mpc_brake_controller_test SOURCES brake_controller_test.cpp DEPS dtmr::mpc)
dtmr_add_test(NAME mpc_acceleration_limits_test SOURCES acceleration_limits_test.cpp DEPS dtmr::mpc)
dtmr_add_test(NAME mpc_solve_pool_test SOURCES solve_pool_test.cpp DEPS dtmr::mpc)
