# tests for trees
dtmr_add_test(NAME trees_samples_test SOURCES samples_test.cpp DEPS dtmr::trees)
dtmr_add_test(NAME trees_decision_tree_test SOURCES decision_tree_test.cpp DEPS dtmr::trees)
dtmr_add_test(NAME trees_boundary_distance_test SOURCES boundary_distance_test.cpp
              DEPS dtmr::trees rapidcheck rapidcheck_gtest)
dtmr_add_test(NAME trees_tree_command_test SOURCES tree_command_test.cpp DEPS dtmr::trees)
add_dependencies(trees_tree_command_test dtmr)
dtmr_add_test(NAME trees_knn_perturbation_test SOURCES knn_perturbation_test.cpp
              DEPS dtmr::trees rapidcheck rapidcheck_gtest)
