dtmr_add_benchmark(reach_benchmark reach_benchmark.cpp)
target_link_libraries(reach_benchmark PRIVATE dtmr::verify dtmr::proofs dtmr::geometry_exact)
