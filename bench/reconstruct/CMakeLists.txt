# Reconstruction throughput: particles per second, end to end (cache file -> mesh file).
add_executable(bench_reconstruct bench_reconstruct.cpp)
target_link_libraries(bench_reconstruct PRIVATE tait_reconstruct tait_core TBB::tbb
  benchmark::benchmark tait_options)
