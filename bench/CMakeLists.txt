# Google Benchmark targets (Release). Each subsystem adds its own bench_* executable here.
file(GLOB bench_lists ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
foreach(list ${bench_lists})
  get_filename_component(dir ${list} DIRECTORY)
  add_subdirectory(${dir})
endforeach()
