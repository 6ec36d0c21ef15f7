# The scene filter (paper Sec. IV): its configuration and presets, the scene tables built from the
# agents' routes for the kernels, and the SIR loop over whole-scene particles.
interplay_module(filter
  SOURCES
    src/config.cpp
    src/scene_tables_build.cpp
    src/scene_filter.cpp
    src/route_hypotheses.cpp
    src/maneuvers.cpp
    src/initialisation.cpp
    src/intentions.cpp
  USES routing kernels
  PRIVATE nlohmann_json::nlohmann_json TBB::tbb)
# As in the kernels: no libm errno (nothing reads it), so cos and sin of one angle are one sincos.
target_compile_options(interplay_filter PRIVATE -fno-math-errno)
