dtmr_add_benchmark(reach_benchmark reach_benchmark.cpp)
target_link_libraries(reach_benchmark PRIVATE dtmr::verify dtmr::proofs dtmr::geometry_exact)
# The loop's own sets (loop_sets.json, recorded by reach_record_loop_sets from a paper_sim run).
dtmr_add_benchmark(reach_loop_sets_benchmark loop_sets_benchmark.cpp)
target_link_libraries(reach_loop_sets_benchmark PRIVATE dtmr::reach dtmr::geometry_exact
                                                        nlohmann_json::nlohmann_json)
add_executable(reach_record_loop_sets record_loop_sets.cpp)
target_link_libraries(reach_record_loop_sets PRIVATE dtmr::recovery nlohmann_json::nlohmann_json)
target_compile_definitions(reach_record_loop_sets PRIVATE DTMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
dtmr_set_warnings(reach_record_loop_sets)
