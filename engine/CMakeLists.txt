add_library(interplay_engine
  src/geometry.cpp
  src/map.cpp
  src/map_builder.cpp
)
add_library(interplay::engine ALIAS interplay_engine)
target_include_directories(interplay_engine PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(interplay_engine PRIVATE ${GeographicLib_INCLUDE_DIRS})
target_link_libraries(interplay_engine
  PUBLIC Eigen3::Eigen interplay::kernels
  PRIVATE interplay_warnings)
