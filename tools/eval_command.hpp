#pragma once
// `interplay eval`: the evaluation on recorded INTERACTION tracks (engine/include/interplay/evaluation.hpp).
#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace interplay::cli {

struct EvalCommand {
  std::string map;
  std::string origin;
  std::vector<std::string> tracks;
  std::string dataset, scenario;
  std::vector<std::string> files;
  std::vector<std::string> models{"interactive", "map-based", "ctrv", "cv"};
  std::vector<double> horizons{1.0, 2.0, 3.0, 5.0};
  std::size_t particles = 0;  // 0: the configuration's
  int threads = -1;           // -1: the configuration's
  std::uint64_t seed = 0;
  bool seed_given = false;
  std::string config;
  std::string preset;
  std::string json, predictions;
  std::size_t max_combinations = 64;
  double max_seconds = 0.0;   // evaluate only the first seconds of every file (0: all)
  bool force = false;
  bool progress = true;
};

/// Adds the subcommand's options to `app` and returns it.
CLI::App* addEvalCommand(CLI::App& app, EvalCommand& cmd);
int runEval(const EvalCommand& cmd);

}  // namespace interplay::cli
