dtmr_add_test(NAME verify_certifier_test SOURCES certifier_test.cpp
  DEPS dtmr::verify dtmr::proofs nlohmann_json::nlohmann_json LABELS slow)
# The tube gain on the shipped scenario (docs/certificates.md): four footprint x frame kinds along
# the same reference runs with bounds from the same episodes. About a minute: labelled long.
dtmr_add_test(NAME verify_tube_gain_test SOURCES tube_gain_test.cpp DEPS dtmr::verify
  LABELS "long;slow")
add_test(NAME verify_cli_end_to_end
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_end_to_end.sh $<TARGET_FILE:dtmr>
                 $<TARGET_FILE:dtmr-check> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/cli_end_to_end)
set_tests_properties(verify_cli_end_to_end PROPERTIES LABELS slow)
