# All dependencies come from Debian 12 packages (scripts/install-deps installs them).

# Debian ships FindOpenVDB.cmake (and its FindTBB/FindBlosc helpers) in the multiarch cmake
# folder rather than in CMake's module path.
if(CMAKE_LIBRARY_ARCHITECTURE)
  list(APPEND CMAKE_MODULE_PATH /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB)
endif()
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB /usr/lib/aarch64-linux-gnu/cmake/OpenVDB)

find_package(Threads REQUIRED)
# TBB's own config first, so OpenVDB's FindTBB does not shadow it.
find_package(TBB CONFIG REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenVDB REQUIRED COMPONENTS openvdb)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(assimp REQUIRED)
find_package(CGAL REQUIRED)
if(TAIT_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(TAIT_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
