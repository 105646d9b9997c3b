# tait_colliders: mesh colliders (issue 8). assimp (reading), CGAL (checks, inside test) and
# OpenVDB (signed distance field) appear only in src/*.cpp, never in the public header.
add_library(tait_colliders STATIC
  src/load.cpp
  src/cgal_solid.cpp
  src/sample.cpp
  src/distance_field.cpp)
target_include_directories(tait_colliders PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(tait_colliders
  PUBLIC tait_core
  PRIVATE assimp::assimp CGAL::CGAL OpenVDB::openvdb TBB::tbb tait_options)
