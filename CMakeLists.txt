cmake_minimum_required(VERSION 3.22)
project(tait VERSION 0.1.0 LANGUAGES CXX)

# Release is the default: tait is a batch tool and is only ever judged by its speed in Release.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# -march=native: the solver's pair loops run about 1.8x faster on the development machine (AVX2/
# AVX-512 and FMA against baseline SSE2; see README "Speed"). On by default because tait is built
# from source on the machine that runs it (README, CI), as GROMACS picks its SIMD level for the
# build host; turn it OFF for a binary that must run on other x86-64 CPUs.
option(TAIT_NATIVE "Compile for the build machine's CPU (-march=native); OFF for a portable binary" ON)
option(TAIT_BUILD_TESTS "Build the GoogleTest suites" ON)
option(TAIT_BUILD_BENCH "Build the Google Benchmark targets" ON)
option(TAIT_FUZZ "Build the libFuzzer targets (needs clang; scripts/fuzz)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(TaitDependencies)
# Static project libraries (some dependency configs switch BUILD_SHARED_LIBS on): one
# self-contained `tait` binary, no rpath surprises.
set(BUILD_SHARED_LIBS OFF)

# Flags for our own code live on an interface target, never globally, so third-party headers
# and imported targets are untouched.
add_library(tait_options INTERFACE)
target_compile_options(tait_options INTERFACE
  -Wall -Wextra
  # GCC 12 vectorises the SPH pair loops only without errno semantics for sqrt (about 10x).
  -fno-math-errno)
if(TAIT_FUZZ)
  # Coverage instrumentation and sanitizers on all of our own code; the fuzz targets link
  # libFuzzer's main.
  target_compile_options(tait_options INTERFACE -fsanitize=fuzzer-no-link,address,undefined -g)
  target_link_options(tait_options INTERFACE -fsanitize=address,undefined)
endif()
if(TAIT_NATIVE)
  target_compile_options(tait_options INTERFACE -march=native)
endif()

add_subdirectory(core)
add_subdirectory(sim)
add_subdirectory(reconstruct)
add_subdirectory(pipeline)

if(TAIT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TAIT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(TAIT_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
