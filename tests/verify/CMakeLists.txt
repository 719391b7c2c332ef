dtmr_add_test(NAME verify_certifier_test SOURCES certifier_test.cpp DEPS dtmr::verify LABELS slow)
add_test(NAME verify_cli_end_to_end
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_end_to_end.sh $<TARGET_FILE:dtmr>
                 $<TARGET_FILE:dtmr-check> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/cli_end_to_end)
set_tests_properties(verify_cli_end_to_end PROPERTIES LABELS slow)
