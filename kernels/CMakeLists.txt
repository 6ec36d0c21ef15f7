# Data-parallel hot loops over the structure-of-arrays particle store (no I/O).
interplay_module(kernels
  SOURCES
    src/action_model.cpp
    src/resample.cpp
    src/weight.cpp
    src/action_bounds.cpp
    src/propagate.cpp
    src/random_batch.cpp
    src/rollout.cpp
    src/scene_tables.cpp
  PUBLIC Eigen3::Eigen TBB::tbb)
# The batched normals must round alike in vector lanes and scalar remainders (no FMA contraction),
# and sqrt must vectorise (no errno); see random_batch.cpp.
set_source_files_properties(src/random_batch.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno")
# No errno from libm in the kernels (nothing reads it): sqrt is one instruction, and a cos and sin
# of the same angle are one sincos call.
target_compile_options(interplay_kernels PRIVATE -fno-math-errno)
