add_executable(bench_cache bench_cache.cpp)
target_link_libraries(bench_cache PRIVATE tait_core benchmark::benchmark tait_options)
