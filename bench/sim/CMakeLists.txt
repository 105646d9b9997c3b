# Solver throughput: fluid particle-steps per second on the corner dam break.
add_executable(bench_sim bench_sim.cpp)
target_link_libraries(bench_sim PRIVATE tait_sim benchmark::benchmark tait_options)
target_compile_definitions(bench_sim PRIVATE TAIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The refactoring check: a digest of the state after a few steps for every composition of
# effects (scripts/check-same-physics compares two builds' outputs).
add_executable(sim_fingerprint sim_fingerprint.cpp)
target_link_libraries(sim_fingerprint PRIVATE tait_sim TBB::tbb tait_options)
target_compile_definitions(sim_fingerprint PRIVATE TAIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
