# What every module uses: the value types of the public API (types.hpp), the errors (error.hpp),
# planar geometry.
interplay_module(core
  SOURCES
    src/types.cpp
    src/geometry.cpp
  PUBLIC Eigen3::Eigen)
