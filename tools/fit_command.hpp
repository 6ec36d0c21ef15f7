#pragma once
// `interplay fit`: the model's parameters estimated from recordings (interplay/eval/fit.hpp).
#include "interplay/eval/fit.hpp"

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace interplay::cli {

struct FitCommand {
  /// Groups in the order given: each --map starts one, each --tracks adds to the last one; each
  /// --scenario NAME[:000,001] (with --dataset) is one.
  struct Group {
    std::string map;
    std::vector<std::string> tracks;
  };
  std::vector<Group> groups;
  std::string dataset;
  std::vector<std::string> scenarios;
  std::string origin;
  std::string preset, config;
  std::string out, report;
  double filter_duration_s = 60.0;
  std::vector<double> powers{1.0, 0.3, 0.1, 0.03, 0.01};
  bool no_tempering = false;
  std::vector<std::string> replay_grids;  // KEY=V1,V2,... (stage 6), in order
  std::size_t max_evaluations = 400;
  int threads = 0;
  bool force = false;
  bool progress = true;
  bool map_pending = false;  // a --tracks before any --map
  std::vector<std::string> maps_seen, tracks_seen;  // as CLI11 parsed them (no order across options)
};

/// The --map/--tracks groups of a `fit` command line, in order: each --map starts a group, the
/// values after each --tracks (up to the next option) join the last group. tracks_before_map is
/// set when a --tracks comes before any --map.
std::vector<FitCommand::Group> fitGroupsFromArgs(int argc, const char* const* argv, bool& tracks_before_map);

CLI::App* addFitCommand(CLI::App& app, FitCommand& cmd);
int runFit(const FitCommand& cmd);

/// Parses one --replay-grid value, KEY=V1,V2,...; InputError naming the value when it is not that.
ReplayGrid parseReplayGrid(const std::string& text);

}  // namespace interplay::cli
