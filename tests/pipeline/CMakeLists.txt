tait_add_test(test_cli SOURCES test_cli.cpp LIBS tait_core)
add_dependencies(test_cli tait)
target_include_directories(test_cli PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)

tait_add_test(test_preview SOURCES test_preview.cpp LIBS tait_pipeline ZLIB::ZLIB)
target_include_directories(test_preview PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)

tait_add_test(test_batch SOURCES test_batch.cpp LIBS tait_pipeline util)

tait_add_test(test_end_to_end SOURCES test_end_to_end.cpp LIBS tait_core tait_reconstruct)
add_dependencies(test_end_to_end tait)
target_include_directories(test_end_to_end PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)

# The quick accuracy study (tait study --quick, about a minute on 2 cores): every CSV has its
# rows and errors fall with resolution where theory says they must.
tait_add_test(test_study SOURCES test_study.cpp LIBS tait_pipeline LABEL slow)
add_dependencies(test_study tait)
