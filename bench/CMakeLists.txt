add_executable(interplay_bench bench_map.cpp)
target_link_libraries(interplay_bench PRIVATE interplay::engine benchmark::benchmark interplay_warnings)
target_compile_definitions(interplay_bench PRIVATE
  INTERPLAY_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data")
