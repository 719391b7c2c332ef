# Installs dtmr into a scratch prefix, then configures, builds and runs a tiny consumer project
# against the installed package (find_package(dtmr) and the namespaced targets).
add_test(NAME consumer_project
  COMMAND ${CMAKE_COMMAND}
    -DDTMR_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/project
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
    -DSCENARIO=${PROJECT_SOURCE_DIR}/scenarios/paper_sim.yaml
    -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(consumer_project PROPERTIES TIMEOUT 600 LABELS install)
