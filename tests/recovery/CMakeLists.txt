dtmr_add_test(NAME recovery_test
  SOURCES confidence_test.cpp selection_test.cpp calibration_test.cpp
  DEPS dtmr::recovery rapidcheck)

# A small model of tests/recovery/data/corridor.yaml, trained once by `dtmr train` (seconds) for
# every test of the loop (a ctest fixture).
add_test(NAME recovery_train_corridor
         COMMAND dtmr train --scenario ${PROJECT_SOURCE_DIR}/tests/recovery/data/corridor.yaml
                 --out ${CMAKE_CURRENT_BINARY_DIR}/corridor_model --seed 3)
set_tests_properties(recovery_train_corridor PROPERTIES FIXTURES_SETUP corridor_model)
add_executable(recovery_integration_test recovery_integration_test.cpp)
target_link_libraries(recovery_integration_test PRIVATE dtmr::recovery GTest::gtest GTest::gtest_main)
target_compile_definitions(recovery_integration_test PRIVATE DTMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                             DTMR_BINARY_DIR="${PROJECT_BINARY_DIR}")
dtmr_set_warnings(recovery_integration_test)
dtmr_discover_tests(recovery_integration_test
                    SLOW AuditCommand.FlagsADeliberatelyShrunkTube
                         RecoveryLoopTest.TheLoopRunsInConstantMemory
                    PROPERTIES FIXTURES_REQUIRED corridor_model)
add_dependencies(recovery_integration_test dtmr)
dtmr_add_test(NAME recovery_lifetime_test SOURCES lifetime_test.cpp DEPS dtmr::recovery)

# The period's candidate MPCs solved at once: the same decisions for every thread count.
add_executable(recovery_parallel_period_test parallel_period_test.cpp)
target_link_libraries(recovery_parallel_period_test PRIVATE dtmr::recovery GTest::gtest
                                                            GTest::gtest_main)
target_compile_definitions(recovery_parallel_period_test
                           PRIVATE DTMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                   DTMR_BINARY_DIR="${PROJECT_BINARY_DIR}")
dtmr_set_warnings(recovery_parallel_period_test)
dtmr_discover_tests(recovery_parallel_period_test PROPERTIES FIXTURES_REQUIRED corridor_model)
add_dependencies(recovery_parallel_period_test dtmr)
dtmr_add_test(NAME recovery_solve_allocation_test SOURCES solve_allocation_test.cpp
  DEPS dtmr::recovery dtmr::allocation_counter)

# The whole recovery period allocates nothing in steady state (its own executable: it replaces
# the global operator new).
add_executable(recovery_period_allocation_test period_allocation_test.cpp)
target_link_libraries(recovery_period_allocation_test PRIVATE dtmr::recovery dtmr::allocation_counter
                                                              GTest::gtest GTest::gtest_main)
target_compile_definitions(recovery_period_allocation_test
                           PRIVATE DTMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                   DTMR_BINARY_DIR="${PROJECT_BINARY_DIR}")
dtmr_set_warnings(recovery_period_allocation_test)
dtmr_discover_tests(recovery_period_allocation_test PROPERTIES FIXTURES_REQUIRED corridor_model)
add_dependencies(recovery_period_allocation_test dtmr)
