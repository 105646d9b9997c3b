tait_add_test(test_core SOURCES test_frame.cpp test_point_files.cpp LIBS tait_core
                  TBB::tbb OpenVDB::openvdb)
