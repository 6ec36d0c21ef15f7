add_executable(interplay_bench bench_map.cpp bench_filter.cpp bench_memory.cpp)
target_link_libraries(interplay_bench PRIVATE interplay::engine benchmark::benchmark TBB::tbb interplay_warnings)
target_compile_definitions(interplay_bench PRIVATE
  INTERPLAY_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data")

# The embedding interfaces (C++ Engine and C ABI) through the shared library only.
add_executable(interplay_bench_api bench_api.cpp)
target_link_libraries(interplay_bench_api PRIVATE interplay::interplay benchmark::benchmark interplay_warnings)
