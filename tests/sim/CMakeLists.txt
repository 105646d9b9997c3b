# tait_sim suites. The fast ones run by default (ctest -LE slow); the long hydrostatic settling
# carries the label slow.
tait_add_test(test_sim_kernels SOURCES test_kernels.cpp LIBS tait_sim)
tait_add_test(test_sim_grid SOURCES test_grid.cpp LIBS tait_sim)
tait_add_test(test_sim_scene SOURCES test_scene.cpp test_helpers.cpp LIBS tait_sim nlohmann_json::nlohmann_json)
tait_add_test(test_sim_solver SOURCES test_solver.cpp test_helpers.cpp LIBS tait_sim)
tait_add_test(test_sim_hydrostatic SOURCES test_hydrostatic.cpp test_helpers.cpp LIBS tait_sim)
tait_add_test(test_sim_hydrostatic_slow SOURCES test_hydrostatic_slow.cpp test_helpers.cpp
  LIBS tait_sim LABEL slow)
# Mesh colliders in the solver: the exact inside test of tait_colliders is the oracle.
tait_add_test(test_sim_mesh_colliders SOURCES test_mesh_colliders.cpp test_helpers.cpp
  LIBS tait_sim tait_colliders)
# Surface tension: the cube that becomes a sphere is measured on the reconstructed surface (the
# frame is handed over as a cache frame, as between the stages); the droplet's calibration
# against Rayleigh's frequency runs in the slow suite.
tait_add_test(test_sim_surface_tension
  SOURCES test_surface_tension.cpp surface_tension_support.cpp test_helpers.cpp
  LIBS tait_sim tait_reconstruct)
tait_add_test(test_sim_surface_tension_slow
  SOURCES test_surface_tension_slow.cpp surface_tension_support.cpp test_helpers.cpp
  LIBS tait_sim LABEL slow)
# DFSPH against the WCSPH oracles (hydrostatic tank, energy, momentum, determinism, scene keys).
tait_add_test(test_sim_dfsph SOURCES test_dfsph.cpp test_helpers.cpp LIBS tait_sim)
tait_add_test(test_sim_dfsph_slow SOURCES test_dfsph_slow.cpp test_helpers.cpp LIBS tait_sim
  LABEL slow)
# The DFSPH neighbour lists against brute force (an internal header of tait_sim).
tait_add_test(test_sim_neighbour_lists SOURCES test_neighbour_lists.cpp LIBS tait_sim)
target_include_directories(test_sim_neighbour_lists PRIVATE ${PROJECT_SOURCE_DIR}/sim/src)
target_compile_options(test_sim_neighbour_lists PRIVATE -fopenmp-simd)
# The law of the wall: Spalding's formula, the slab's floor drag against the law's integral.
tait_add_test(test_sim_wall_law SOURCES test_wall_law.cpp test_helpers.cpp LIBS tait_sim)
# Probes against brute-force oracles and the hydrostatic tank; their scene keys.
tait_add_test(test_sim_probes SOURCES test_probes.cpp test_helpers.cpp LIBS tait_sim)
# Moving colliders: the pose against its keys, a pushed box, a lifted gate, the motion keys.
tait_add_test(test_sim_moving_colliders SOURCES test_moving_colliders.cpp test_helpers.cpp
  LIBS tait_sim)
target_include_directories(test_sim_moving_colliders PRIVATE ${PROJECT_SOURCE_DIR}/sim/src)
