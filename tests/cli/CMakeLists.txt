dtmr_add_test(NAME cli_test SOURCES cli_test.cpp DEPS dtmr::common nlohmann_json::nlohmann_json)
target_compile_definitions(cli_test PRIVATE DTMR_EXE="$<TARGET_FILE:dtmr>")
add_dependencies(cli_test dtmr)
# The reproducers of issue 12, each now exit 2 with a clear message (or working).
dtmr_add_test(NAME cli_reproducers_test SOURCES reproducers_test.cpp
              DEPS dtmr::common dtmr::sha256 nlohmann_json::nlohmann_json
              SLOW Issue12MessagesTest.ProgressIsLinesOffATerminalAndQuietSilencesIt)
target_compile_definitions(cli_reproducers_test PRIVATE DTMR_EXE="$<TARGET_FILE:dtmr>"
                                                        DTMR_VERSION="${PROJECT_VERSION}")
add_dependencies(cli_reproducers_test dtmr)
# Trains a model on the tiny scenario and runs a small campaign (some seconds).
dtmr_add_test(NAME cli_campaign_test SOURCES campaign_test.cpp DEPS dtmr::common)
target_compile_definitions(cli_campaign_test PRIVATE DTMR_EXE="$<TARGET_FILE:dtmr>")
add_dependencies(cli_campaign_test dtmr)
# The campaign report (a pure formatter) from hand-made episodes.
dtmr_add_test(NAME cli_campaign_report_test
              SOURCES campaign_report_test.cpp ${PROJECT_SOURCE_DIR}/cli/campaign_report.cpp
              DEPS dtmr::sim dtmr::common)
