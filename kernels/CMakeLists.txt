# Data-parallel hot loops over the structure-of-arrays particle store (no I/O). Header-only until
# the scene filter lands; the target exists so that dependencies already point tools -> engine -> kernels.
add_library(interplay_kernels INTERFACE)
add_library(interplay::kernels ALIAS interplay_kernels)
target_include_directories(interplay_kernels INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(interplay_kernels INTERFACE Eigen3::Eigen TBB::tbb)
