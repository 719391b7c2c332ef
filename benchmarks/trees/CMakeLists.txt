# trees/ benchmarks: Google Benchmark micro-benchmarks and the coverage study program.
dtmr_add_benchmark(trees_benchmark trees_benchmark.cpp)
target_link_libraries(trees_benchmark PRIVATE dtmr::trees)
target_include_directories(trees_benchmark PRIVATE ${PROJECT_SOURCE_DIR})
add_executable(trees_coverage_study coverage_study.cpp)
target_link_libraries(trees_coverage_study PRIVATE dtmr::trees)
target_include_directories(trees_coverage_study PRIVATE ${PROJECT_SOURCE_DIR})
dtmr_set_warnings(trees_coverage_study)
