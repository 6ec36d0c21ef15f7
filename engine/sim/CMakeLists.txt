# Synthetic scenes: the traffic simulator and the paper's scripted scenes, the experiments on them
# and `interplay reproduce`, and the scaling study's scenes and sweep. It scores its runs with the
# evaluation's metrics, so it sits above eval.
interplay_module(sim
  SOURCES
    src/simulator.cpp
    src/sim_output.cpp
    src/paper_scenes.cpp
    src/experiments.cpp
    src/reproduce.cpp
    src/scaling.cpp
  USES eval
  PRIVATE nlohmann_json::nlohmann_json)
