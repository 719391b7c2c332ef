dtmr_add_test(NAME cli_test SOURCES cli_test.cpp DEPS dtmr::common nlohmann_json::nlohmann_json)
target_compile_definitions(cli_test PRIVATE DTMR_EXE="$<TARGET_FILE:dtmr>")
add_dependencies(cli_test dtmr)
