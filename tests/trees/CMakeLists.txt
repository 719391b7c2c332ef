# tests for trees
dtmr_add_test(NAME trees_samples_test SOURCES samples_test.cpp DEPS dtmr::trees)
dtmr_add_test(NAME trees_decision_tree_test SOURCES decision_tree_test.cpp DEPS dtmr::trees)
dtmr_add_test(NAME trees_boundary_distance_test SOURCES boundary_distance_test.cpp
              DEPS dtmr::trees rapidcheck rapidcheck_gtest)
dtmr_add_test(NAME trees_tree_command_test SOURCES tree_command_test.cpp DEPS dtmr::trees)
add_dependencies(trees_tree_command_test dtmr)
dtmr_add_test(NAME trees_knn_perturbation_test SOURCES knn_perturbation_test.cpp
              DEPS dtmr::trees rapidcheck rapidcheck_gtest)
dtmr_add_test(NAME trees_query_allocation_test SOURCES query_allocation_test.cpp
  DEPS dtmr::trees dtmr::allocation_counter)
# Peer test against scikit-learn (Debian's python3-sklearn); exit 77 = skipped if it is absent.
add_test(NAME trees_sklearn_peer_test
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sklearn_peer_test.py
                 --dtmr $<TARGET_FILE:dtmr> --exporter ${PROJECT_SOURCE_DIR}/scripts/sklearn_to_dtmr.py)
set_tests_properties(trees_sklearn_peer_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS peer)
