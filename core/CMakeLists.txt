# tait_core: what both stages share: the particle-cache format (OpenVDB point grids), particle
# export/import files, lattice shapes, atomic output, errors, timing and constants. It knows
# nothing of the solver or the reconstruction.
add_library(tait_core
  src/frame.cpp
  src/atomic_file.cpp
  src/point_files.cpp
  src/lattice.cpp
  src/names.cpp)
target_include_directories(tait_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tait_core PRIVATE OpenVDB::openvdb TBB::tbb tait_options)
