# The stable embedding API on top: the C++ Engine (engine.hpp) in interplay_api, and the C ABI
# (interplay_c.h, src/c_api.cpp), which is compiled only into libinterplay.so (engine/CMakeLists.txt).
interplay_module(api
  SOURCES
    src/engine.cpp
  USES predict)
target_compile_definitions(interplay_api PRIVATE INTERPLAY_VERSION="${PROJECT_VERSION}")
