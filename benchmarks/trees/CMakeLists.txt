# trees/ benchmarks: Google Benchmark micro-benchmarks and the coverage study program.
dtmr_add_benchmark(trees_benchmark trees_benchmark.cpp)
target_link_libraries(trees_benchmark PRIVATE dtmr::trees)
target_include_directories(trees_benchmark PRIVATE ${PROJECT_SOURCE_DIR})
