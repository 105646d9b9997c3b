# Bad input and output faults (issue 7): each case runs the real `tait` binary and checks the
# exit status, the one-line message and that no output was created, changed or left partial.
tait_add_test(test_bad_input
  SOURCES test_bad_scene.cpp test_bad_files.cpp test_bad_output.cpp
  LIBS tait_core OpenVDB::openvdb TBB::tbb)
add_dependencies(test_bad_input tait)
target_include_directories(test_bad_input PRIVATE
  ${PROJECT_SOURCE_DIR}/tests/core ${PROJECT_SOURCE_DIR}/tests/pipeline)

# A short libFuzzer run of every fuzz target (scene parser, cache reader, point-file readers):
# scripts/fuzz configures and builds them with clang in build/fuzz (sanitizers on) and runs each
# for 20 s; seeds are made with this build's tait. Skipped (exit 77) without clang/libFuzzer.
# A crash fails the test and leaves its input in build/fuzz/crashes/<target>/: add it to
# tests/data/fuzz/ with a regular test.
add_test(NAME fuzz_smoke
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/fuzz 20 --build ${PROJECT_BINARY_DIR}/fuzz
          --tait $<TARGET_FILE:tait>)
set_tests_properties(fuzz_smoke PROPERTIES LABELS slow SKIP_RETURN_CODE 77 TIMEOUT 3600)
