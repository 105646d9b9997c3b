# tait_sim: scene parsing, particle storage, kernels, neighbour grid, effects, time stepping.
add_library(tait_sim
  src/scene.cpp
  src/scene_reader.cpp
  src/scene_geometry.cpp
  src/scene_material.cpp
  src/scene_settings.cpp
  src/scene_probes.cpp
  src/probe_csv.cpp
  src/effects.cpp
  src/sampling.cpp
  src/surface_tension_sigma.cpp
  src/wall_law.cpp
  src/checkpoint.cpp
  src/time_step.cpp
  src/solver.cpp
  src/solver_float.cpp
  src/solver_double.cpp
  src/run.cpp
  src/run_report.cpp
  src/checkpoint_file.cpp)
target_include_directories(tait_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(tait_sim PUBLIC tait_core Eigen3::Eigen TBB::tbb nlohmann_json::nlohmann_json
  PRIVATE tait_options)
# The pair loops select between kernel branches (and guard divisions) with ?:. GCC 12
# if-converts and vectorises them only when floating-point operations are assumed not to trap;
# tait never enables FP exceptions, so results are unchanged (IEEE, no fast-math), while the
# density and force loops vectorise (without it they stay scalar: "control flow in loop").
target_compile_options(tait_sim PRIVATE -fno-trapping-math)
# `#pragma omp simd reduction` lets the pair-loop sums vectorise (see src/lane_loop.h); only the
# SIMD subset of OpenMP is enabled, with no runtime library and no OpenMP threads.
target_compile_options(tait_sim PRIVATE -fopenmp-simd)

# The time step is computed without FMA contraction, so it does not depend on what the compiler
# inlines (see src/time_step.cpp).
set_source_files_properties(src/time_step.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

# Mesh colliders (tait_colliders): assimp, CGAL and OpenVDB behind one target; the solver uses
# it only through its standard-library header.
add_subdirectory(colliders)
target_link_libraries(tait_sim PRIVATE tait_colliders)
