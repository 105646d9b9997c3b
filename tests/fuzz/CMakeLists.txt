# libFuzzer targets (configure with clang and -DTAIT_FUZZ=ON; scripts/fuzz does it all).
foreach(target fuzz_cache_reader fuzz_point_files)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE tait_core tait_options)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
add_executable(fuzz_scene fuzz_scene.cpp)
target_link_libraries(fuzz_scene PRIVATE tait_sim tait_options)
target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer,address,undefined)
