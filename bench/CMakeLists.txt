add_executable(interplay_bench bench_map.cpp bench_filter.cpp)
target_link_libraries(interplay_bench PRIVATE interplay::engine benchmark::benchmark TBB::tbb interplay_warnings)
target_compile_definitions(interplay_bench PRIVATE
  INTERPLAY_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data")
