# Reconstruction tests: analytic shapes generated in the tests (no solver).
tait_add_test(test_reconstruct
  SOURCES test_accuracy.cpp test_robustness.cpp test_export.cpp test_thin_features.cpp
          test_settings.cpp
  LIBS tait_reconstruct tait_core TBB::tbb nlohmann_json::nlohmann_json)
tait_add_test(test_reconstruct_slow
  SOURCES test_slow.cpp
  LIBS tait_reconstruct tait_core TBB::tbb
  LABEL slow)

# Surface comparison (tait compare): distances, smoothness, the OpenVDB baseline.
tait_add_test(test_compare
  SOURCES test_compare.cpp test_openvdb_surfacer.cpp
  LIBS tait_reconstruct tait_core)
