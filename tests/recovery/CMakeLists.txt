dtmr_add_test(NAME recovery_test
  SOURCES confidence_test.cpp selection_test.cpp
  DEPS dtmr::recovery rapidcheck)
# Trains a small model on paper_sim (a minute on two cores) and runs the loop end to end.
dtmr_add_test(NAME recovery_integration_test
  SOURCES recovery_integration_test.cpp
  DEPS dtmr::recovery LABELS slow)
dtmr_add_test(NAME recovery_lifetime_test SOURCES lifetime_test.cpp DEPS dtmr::recovery)
