add_library(tait_sim src/placeholder.cpp)
target_include_directories(tait_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tait_sim PUBLIC tait_cache)
