add_library(tait_reconstruct src/placeholder.cpp)
target_include_directories(tait_reconstruct PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tait_reconstruct PUBLIC tait_cache)
