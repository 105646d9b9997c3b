tait_add_test(test_cache SOURCES test_frame.cpp test_point_files.cpp LIBS tait_cache
                  TBB::tbb OpenVDB::openvdb)
