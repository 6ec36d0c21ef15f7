# Data-parallel hot loops over the structure-of-arrays particle store (no I/O).
add_library(interplay_kernels
  src/action_model.cpp
  src/resample.cpp
  src/weight.cpp
  src/propagate.cpp
  src/rollout.cpp
  src/scene_tables.cpp
)
add_library(interplay::kernels ALIAS interplay_kernels)
target_include_directories(interplay_kernels PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(interplay_kernels PUBLIC Eigen3::Eigen TBB::tbb PRIVATE interplay_warnings)
