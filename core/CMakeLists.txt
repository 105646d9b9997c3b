# tait_cache: the particle-cache format (OpenVDB point grids), particle export/import files and
# atomic output. The one library both stages share; it knows nothing of the solver.
add_library(tait_cache
  src/frame.cpp
  src/atomic_file.cpp
  src/point_files.cpp)
target_include_directories(tait_cache PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tait_cache PRIVATE OpenVDB::openvdb TBB::tbb tait_options)
