#pragma once
// `interplay eval`: the evaluation on recorded INTERACTION tracks (interplay/eval/evaluation.hpp),
// and the parts of it that `interplay view` shares: the model options, the map and track loading,
// the progress bar.
#include "interplay/eval/evaluation.hpp"
#include "interplay/eval/tracks.hpp"
#include "interplay/map/map.hpp"

#include <CLI/CLI.hpp>

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace interplay::cli {

struct EvalCommand {
  std::string map;
  std::string origin;
  std::vector<std::string> tracks;
  std::string dataset, scenario;      // scenario: the one findDataset() looks up
  std::vector<std::string> scenarios;  // eval's --scenario NAME[:000,001] ... (none: every scenario found)
  std::vector<std::string> files;
  std::vector<std::string> models{"interactive", "map-based", "lane-cv", "ctrv", "cv"};
  std::vector<double> horizons{1.0, 2.0, 3.0, 5.0};
  std::size_t particles = 0;  // 0: the configuration's
  int threads = -1;           // -1: the configuration's
  std::uint64_t seed = 0;
  bool seed_given = false;
  std::string config;
  std::string preset;
  std::string json, predictions;
  std::string breakdown;      // CSV of one row per sample and model (empty: none)
  std::string view;           // folder for one replay page per file (empty: none)
  std::size_t max_combinations = 64;
  double max_seconds = 0.0;   // evaluate only the first seconds of every file (0: all)
  bool force = false;
  bool progress = true;
};

/// Adds the subcommand's options to `app` and returns it.
CLI::App* addEvalCommand(CLI::App& app, EvalCommand& cmd);
int runEval(const EvalCommand& cmd);

/// The options of the replay that eval and view share: --origin, --models (default: the current
/// cmd.models), --preset, --config, --particles, --threads, --seed, --max-combinations, --no-progress.
void addReplayOptions(CLI::App* sub, EvalCommand& cmd);
/// The evaluation settings of those options (filter configuration, models, rollouts); throws
/// InputError for a bad choice.
EvalOptions replayOptions(const EvalCommand& cmd);
/// The map of --map (or the dataset's), with --origin.
std::shared_ptr<const Map> loadReplayMap(const std::string& path, const EvalCommand& cmd);

/// A track file and the true routes of its sidecar JSON (FILE.json beside FILE.csv), if any.
struct LoadedTracks {
  TrackFile file;
  std::map<AgentId, std::vector<LaneId>> true_routes;
};
LoadedTracks loadTracks(const std::string& csv_path);

/// The map and track files of --dataset ROOT --scenario NAME [--files ...] (the dataset's layout,
/// or maps/SUB/NAME.osm and tracks/NAME/). Throws InputError naming what is missing.
std::pair<std::string, std::vector<std::string>> findDataset(const EvalCommand& cmd);

/// The scenarios of a dataset root: every folder of recorded_trackfiles/ (or tracks/) with
/// vehicle_tracks_*.csv and a map maps/NAME.osm (or maps/SUB/NAME.osm), sorted; `skipped` gets the
/// folders without a map.
std::vector<std::string> datasetScenarios(const std::string& root, std::vector<std::string>& skipped);

/// What a recording costs, for the assignment of files to ranks (docs/cluster.md): its track rows
/// within the first max_seconds (0: all), and its frames there. A file that cannot be read costs 0
/// (its evaluation says what is wrong with it).
struct FileLength {
  double rows = 0.0;
  std::size_t frames = 0;
};
FileLength trackFileLength(const std::string& path, double max_seconds);

/// A progress bar for evaluate() on stderr (at most 5 updates a second).
std::function<void(const EvalProgress&)> replayProgressBar();

}  // namespace interplay::cli
