# Evaluation on recorded traffic: reading INTERACTION track files, the metrics, and the replay of
# track files through every model with the report of `interplay eval`.
interplay_module(eval
  SOURCES
    src/tracks.cpp
    src/metrics.cpp
    src/true_route.cpp
    src/interacting.cpp
    src/evaluation.cpp
    src/eval_report.cpp
    src/eval_parts.cpp
    src/breakdown.cpp
    src/view_data.cpp
    src/fit.cpp
  USES predict
  PRIVATE nlohmann_json::nlohmann_json TBB::tbb)
