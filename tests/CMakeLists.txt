# GoogleTest suites, mirroring the modules. Slow cases carry the ctest label `slow` and are
# excluded from the default run (ctest -LE slow); run them with ctest -L slow.
function(tait_add_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main tait_options)
  target_compile_definitions(${name} PRIVATE
    TAIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}" TAIT_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABEL}"
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
endfunction()

add_subdirectory(core)
add_subdirectory(pipeline)
foreach(suite sim reconstruct colliders bad_input hard_cases)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${suite}/CMakeLists.txt)
    add_subdirectory(${suite})
  endif()
endforeach()
