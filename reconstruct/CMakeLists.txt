# tait_reconstruct: particles -> colour field (iso / Yu-Turk aniso) -> c = 1/2 mesh -> export.
# Links the cache, never the solver. CGAL is compiled only in tait_reconstruct_cgal (mesh
# repair and surface distances); assimp only in src/export.cpp (OBJ, STL and reading meshes;
# PLY and GLB are written by tait's own code there).

add_library(tait_reconstruct_cgal STATIC src/cgal_mesh.cpp src/cgal_compare.cpp)
target_include_directories(tait_reconstruct_cgal PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tait_reconstruct_cgal PRIVATE CGAL::CGAL Eigen3::Eigen TBB::tbb tait_options)
set_target_properties(tait_reconstruct_cgal PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(tait_reconstruct
  src/settings.cpp
  src/particles.cpp
  src/deep_cells.cpp
  src/anisotropy.cpp
  src/thin_features.cpp
  src/surface.cpp
  src/attributes.cpp
  src/field_file.cpp
  src/reconstruct.cpp
  src/field.cpp
  src/metrics.cpp
  src/export.cpp
  src/frame_job.cpp
  src/smoothness.cpp
  src/openvdb_surfacer.cpp)
target_include_directories(tait_reconstruct PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# `#pragma omp simd` reductions in the neighbour loops (vectorised in a fixed lane order, so
# results stay identical for any thread count); no OpenMP runtime is used.
# -fno-trapping-math lets the branch-free selects in those loops be if-converted.
target_compile_options(tait_reconstruct PRIVATE -fopenmp-simd -fno-trapping-math)
target_link_libraries(tait_reconstruct
  PUBLIC tait_core
  PRIVATE tait_reconstruct_cgal OpenVDB::openvdb TBB::tbb Eigen3::Eigen assimp::assimp
          nlohmann_json::nlohmann_json tait_options)
