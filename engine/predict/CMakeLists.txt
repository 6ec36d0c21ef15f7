# Predictions: the Predictor interface every model offers, the paper's scene predictor (rollouts
# per route/maneuver combination), the CV, CTRV and lane-cv baselines, trajectory interpolation, and the
# JSON and INTERPRET CSV output.
interplay_module(predict
  SOURCES
    src/trajectory.cpp
    src/scene_predictor.cpp
    src/mode_variants.cpp
    src/baselines.cpp
    src/lane_cv.cpp
    src/prediction_io.cpp
  USES filter
  PRIVATE nlohmann_json::nlohmann_json TBB::tbb)
# As in the kernels: the combination means' cos and sin of one heading become one sincos call.
target_compile_options(interplay_predict PRIVATE -fno-math-errno)
