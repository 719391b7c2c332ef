dtmr_add_test(NAME recovery_test
  SOURCES confidence_test.cpp selection_test.cpp calibration_test.cpp
  DEPS dtmr::recovery rapidcheck)

# A small model of tests/recovery/data/corridor.yaml, trained once by `dtmr train` (seconds) for
# every test of the loop (a ctest fixture).
add_test(NAME recovery_train_corridor
         COMMAND dtmr train --scenario ${PROJECT_SOURCE_DIR}/tests/recovery/data/corridor.yaml
                 --out ${CMAKE_CURRENT_BINARY_DIR}/corridor_model --seed 3)
set_tests_properties(recovery_train_corridor PROPERTIES FIXTURES_SETUP corridor_model)
dtmr_add_test(NAME recovery_integration_test SOURCES recovery_integration_test.cpp
  DEPS dtmr::recovery
  SLOW AuditCommand.FlagsADeliberatelyShrunkTube RecoveryLoopTest.TheLoopRunsInConstantMemory
  PROPERTIES FIXTURES_REQUIRED corridor_model BUILD_AFTER dtmr)
dtmr_add_test(NAME recovery_lifetime_test SOURCES lifetime_test.cpp DEPS dtmr::recovery)

# The period's candidate MPCs solved at once: the same decisions for every thread count.
dtmr_add_test(NAME recovery_parallel_period_test SOURCES parallel_period_test.cpp
  DEPS dtmr::recovery PROPERTIES FIXTURES_REQUIRED corridor_model BUILD_AFTER dtmr)
dtmr_add_test(NAME recovery_solve_allocation_test SOURCES solve_allocation_test.cpp
  DEPS dtmr::recovery dtmr::allocation_counter)

# The whole recovery period allocates nothing in steady state (its own executable: it replaces
# the global operator new).
dtmr_add_test(NAME recovery_period_allocation_test SOURCES period_allocation_test.cpp
  DEPS dtmr::recovery dtmr::allocation_counter
  PROPERTIES FIXTURES_REQUIRED corridor_model BUILD_AFTER dtmr)
