# Data-parallel hot loops over the structure-of-arrays particle store (no I/O).
interplay_module(kernels
  SOURCES
    src/action_model.cpp
    src/resample.cpp
    src/weight.cpp
    src/action_bounds.cpp
    src/propagate.cpp
    src/rollout.cpp
    src/scene_tables.cpp
  PUBLIC Eigen3::Eigen TBB::tbb)
