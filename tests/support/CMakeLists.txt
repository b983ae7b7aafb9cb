# Deterministic point distributions shared by the tests and the benchmarks.
add_library(mrfluid_testing STATIC point_sets.cpp)
target_include_directories(mrfluid_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mrfluid_testing PRIVATE mrfluid_settings)
