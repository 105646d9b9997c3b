# Solver throughput: fluid particle-steps per second on the corner dam break.
add_executable(bench_sim bench_sim.cpp)
target_link_libraries(bench_sim PRIVATE tait_sim benchmark::benchmark tait_options)
target_compile_definitions(bench_sim PRIVATE TAIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
