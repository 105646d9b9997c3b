tait_add_test(test_cli SOURCES test_cli.cpp LIBS tait_core)
add_dependencies(test_cli tait)
target_include_directories(test_cli PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)

tait_add_test(test_preview SOURCES test_preview.cpp LIBS tait_pipeline ZLIB::ZLIB)
target_include_directories(test_preview PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)

tait_add_test(test_batch SOURCES test_batch.cpp LIBS tait_pipeline util)

tait_add_test(test_end_to_end SOURCES test_end_to_end.cpp LIBS tait_core tait_reconstruct)
# The shipped crown splash meshed with its own settings: the rim sheet in one piece (~30 s).
tait_add_test(test_crown_splash SOURCES test_crown_splash.cpp
  LIBS tait_core tait_reconstruct nlohmann_json::nlohmann_json)
add_dependencies(test_crown_splash tait)
add_dependencies(test_end_to_end tait)
target_include_directories(test_end_to_end PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
# Probes through the command line: probes.csv across kills and resumes, tait probes (~10 s).
tait_add_test(test_probes_cli SOURCES test_probes_cli.cpp LIBS tait_core)
add_dependencies(test_probes_cli tait)
target_include_directories(test_probes_cli PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)

# The quick accuracy study (tait study --quick, about a minute on 2 cores): every CSV has its
# rows and errors fall with resolution where theory says they must.
tait_add_test(test_study SOURCES test_study.cpp LIBS tait_pipeline LABEL slow)
add_dependencies(test_study tait)

# The Blender import (scripts/blender/tait_blender.py, tait blender) end to end, in a headless
# Blender; skipped with one line (exit 77) where Blender is not installed. About a minute.
add_test(NAME blender.sequence
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_blender.py --tait $<TARGET_FILE:tait>
    --source-dir ${PROJECT_SOURCE_DIR} --work ${PROJECT_BINARY_DIR}/tests/blender_sequence)
set_tests_properties(blender.sequence PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)

tait_add_test(test_cluster SOURCES test_cluster.cpp LIBS tait_core)
add_dependencies(test_cluster tait)
target_include_directories(test_cluster PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)

# tait submit on a real single-node Slurm the test starts itself (label slurm; in the default
# run and CI, skipped with one line (exit 77) where the daemons cannot start). About 1.5 minutes.
add_test(NAME slurm.submit
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_slurm.py --tait $<TARGET_FILE:tait>
    --source-dir ${PROJECT_SOURCE_DIR} --work ${PROJECT_BINARY_DIR}/tests/slurm_submit)
set_tests_properties(slurm.submit PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 900
  RUN_SERIAL TRUE)
