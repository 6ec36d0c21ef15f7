#include "eval_command.hpp"

#include "cli_common.hpp"
#include "view_command.hpp"
#include "interplay/error.hpp"
#include "interplay/eval/evaluation.hpp"
#include "interplay/eval/tracks.hpp"
#include "interplay/filter/config.hpp"
#include "interplay/map/map_io.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

namespace interplay::cli {

namespace fs = std::filesystem;

// The dataset's own layout: ROOT/maps/NAME.osm and ROOT/recorded_trackfiles/NAME/vehicle_tracks_*.csv
// (also accepted: a maps/ subfolder such as maps/original/, and tracks/NAME/ for track files).
std::pair<std::string, std::vector<std::string>> findDataset(const EvalCommand& cmd) {
  const fs::path root(cmd.dataset);
  if (!fs::is_directory(root)) throw InputError("--dataset " + cmd.dataset + ": not a folder");
  if (cmd.scenario.empty()) throw InputError("--dataset needs --scenario NAME (e.g. DR_USA_Intersection_EP0)");
  fs::path map = root / "maps" / (cmd.scenario + ".osm");
  if (!fs::exists(map) && fs::is_directory(root / "maps")) {
    std::vector<fs::path> found;
    for (const auto& sub : fs::directory_iterator(root / "maps"))
      if (sub.is_directory() && fs::exists(sub.path() / (cmd.scenario + ".osm"))) found.push_back(sub.path() / (cmd.scenario + ".osm"));
    std::sort(found.begin(), found.end());
    if (!found.empty()) map = found.front();
  }
  if (!fs::exists(map)) throw InputError("--dataset: no map " + (root / "maps" / (cmd.scenario + ".osm")).string());
  fs::path dir = root / "recorded_trackfiles" / cmd.scenario;
  if (!fs::is_directory(dir)) dir = root / "tracks" / cmd.scenario;
  if (!fs::is_directory(dir))
    throw InputError("--dataset: no track folder " + (root / "recorded_trackfiles" / cmd.scenario).string());
  std::vector<std::string> tracks;
  if (!cmd.files.empty()) {
    for (const std::string& f : cmd.files) {
      const fs::path p = dir / ("vehicle_tracks_" + f + ".csv");
      if (!fs::exists(p)) throw InputError("--files " + f + ": no " + p.string());
      tracks.push_back(p.string());
    }
  } else {
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      if (name.rfind("vehicle_tracks_", 0) == 0 && e.path().extension() == ".csv") tracks.push_back(e.path().string());
    }
    std::sort(tracks.begin(), tracks.end());
    if (tracks.empty()) throw InputError("--dataset: no vehicle_tracks_*.csv in " + dir.string());
  }
  return {map.string(), tracks};
}

namespace {

// Pedestrian files beside the vehicle files (pedestrian_tracks_NNN.csv), counted, not used.
std::size_t countPedestrianFile(const std::string& vehicle_csv) {
  const fs::path p(vehicle_csv);
  std::string name = p.filename().string();
  if (name.rfind("vehicle_tracks_", 0) != 0) return 0;
  const fs::path ped = p.parent_path() / ("pedestrian_tracks_" + name.substr(15));
  if (!fs::exists(ped)) return 0;
  return readTrackCsv(ped.string()).pedestrian_tracks;
}

}  // namespace

void addReplayOptions(CLI::App* sub, EvalCommand& cmd) {
  std::string models;
  for (const std::string& m : cmd.models) models += (models.empty() ? "" : ",") + m;
  sub->add_option("--origin", cmd.origin, "LAT,LON origin of the UTM projection (default 0,0, the INTERACTION convention)");
  sub->add_option("--models", cmd.models, "Comma-separated models of interactive, map-based, lane-cv, ctrv, cv (default " + models + ")")
      ->delimiter(',');
  sub->add_option("--preset", cmd.preset,
                  "Filter preset (default 'fitted': fitted by interplay fit to the shared training recordings; see docs/fit.md)");
  sub->add_option("--config", cmd.config, "Filter configuration JSON (overrides --preset)");
  sub->add_option("--particles", cmd.particles, "Particles N (default: the configuration's)")->check(CLI::PositiveNumber);
  sub->add_option("--threads", cmd.threads, "Worker threads (default: the configuration's; 0 = all cores)")->check(CLI::NonNegativeNumber);
  sub->add_option("--seed", cmd.seed, "Filter seed (default: the configuration's)")->each([&](const std::string&) { cmd.seed_given = true; });
  sub->add_option("--max-combinations", cmd.max_combinations,
                  "Rollouts per prediction of the scene models, most probable first (default 64; 0 = all)");
  sub->add_flag("!--no-progress", cmd.progress, "No progress bar on stderr");
}

EvalOptions replayOptions(const EvalCommand& cmd) {
  EvalOptions options;
  if (!cmd.config.empty() && !cmd.preset.empty()) throw InputError("give --preset or --config, not both");
  options.filter = cmd.config.empty() ? preset(cmd.preset.empty() ? "fitted" : cmd.preset) : loadFilterConfig(cmd.config);
  if (cmd.particles > 0) options.filter.particles = cmd.particles;
  if (cmd.threads >= 0) options.filter.threads = static_cast<unsigned>(cmd.threads);
  if (cmd.seed_given) options.filter.seed = cmd.seed;
  validate(options.filter);
  options.models = cmd.models;
  options.max_combinations = cmd.max_combinations;
  return options;
}

std::shared_ptr<const Map> loadReplayMap(const std::string& path, const EvalCommand& cmd) {
  MapLoadOptions map_options;
  if (!cmd.origin.empty()) std::tie(map_options.origin_lat_deg, map_options.origin_lon_deg) = parseOrigin(cmd.origin);
  return std::make_shared<const Map>(loadMap(path, map_options));
}

LoadedTracks loadTracks(const std::string& csv_path) {
  LoadedTracks out{readTrackCsv(csv_path), {}};
  const fs::path sidecar = fs::path(csv_path).replace_extension(".json");
  if (fs::exists(sidecar)) {
    out.true_routes = readSidecarRoutes(sidecar.string());
    std::cerr << "true routes from " << sidecar.string() << "\n";
  }
  return out;
}

std::function<void(const EvalProgress&)> replayProgressBar() {
  const auto t0 = std::chrono::steady_clock::now();
  auto last = std::make_shared<std::chrono::steady_clock::time_point>(t0 - std::chrono::seconds(1));
  return [t0, last](const EvalProgress& p) {
    const auto now = std::chrono::steady_clock::now();
    if (now - *last < std::chrono::milliseconds(200) && p.frames_done < p.frames_total) return;
    *last = now;
    const double elapsed = std::chrono::duration<double>(now - t0).count();
    const double fps = elapsed > 0 ? static_cast<double>(p.frames_done) / elapsed : 0.0;
    char what[96];
    std::snprintf(what, sizeof what, "file %zu/%zu, %zu/%zu frames, %.0f frames/s", p.file + 1, p.files, p.frames_done,
                  p.frames_total, fps);
    progressBar(what, p.frames_total ? static_cast<double>(p.frames_done) / static_cast<double>(p.frames_total) : 1.0, t0);
  };
}

CLI::App* addEvalCommand(CLI::App& app, EvalCommand& cmd) {
  CLI::App* eval = app.add_subcommand(
      "eval",
      "Evaluate the models on recorded INTERACTION tracks: replay them at the filter step (0.2 s: every second\n"
      "10 Hz frame), predict every 1 s for every vehicle tracked >= 1 s, and compare with what it did (ML-FDE,\n"
      "weighted RMSE, minADE/minFDE@6, INTERPRET miss rate, NLL, route KL against the route actually driven), on\n"
      "all samples and on the interacting subset. Give --map and --tracks, or --dataset and --scenario. See\n"
      "docs/eval.md.");
  eval->add_option("--map", cmd.map, "Lanelet2 OSM map (or .json / builtin:NAME)");
  eval->add_option("--tracks", cmd.tracks, "Track CSV (repeatable); each file is replayed on its own")->take_all();
  eval->add_option("--dataset", cmd.dataset, "Dataset root with maps/NAME.osm and recorded_trackfiles/NAME/");
  eval->add_option("--scenario", cmd.scenario, "Scenario NAME in the dataset, e.g. DR_USA_Intersection_EP0");
  eval->add_option("--files", cmd.files, "With --dataset: which files, e.g. 000,001 (default all)")->delimiter(',');
  eval->add_option("--horizons", cmd.horizons, "Comma-separated horizons in s (default 1,2,3,5)")->delimiter(',');
  addReplayOptions(eval, cmd);
  eval->add_option("--duration", cmd.max_seconds, "Evaluate only the first S seconds of every file (default: all)")
      ->check(CLI::NonNegativeNumber);
  eval->add_option("--json", cmd.json, "Write the report as one JSON object to this file");
  eval->add_option("--predictions", cmd.predictions,
                   "Write the first model's predictions in the INTERPRET submission CSV layout to this file");
  eval->add_option("--view", cmd.view,
                   "Write the replay page of every file (as `interplay view`: DIR/NAME.html for NAME.csv, every model, the\n"
                   "longest horizon) into this folder (created if missing)");
  eval->add_option("--breakdown", cmd.breakdown,
                   "Write one CSV row per sample and model (speed, acceleration, errors along/across the true heading,\n"
                   "route correctness, binding influence) to this file; the JSON report gets its summary");
  eval->add_flag("--force", cmd.force, "Overwrite the --json, --predictions, --breakdown and --view files if they exist");
  return eval;
}

int runEval(const EvalCommand& cmd) {
  std::string map_path = cmd.map;
  std::vector<std::string> track_paths = cmd.tracks;
  if (!cmd.dataset.empty()) {
    if (!cmd.map.empty() || !cmd.tracks.empty()) throw InputError("--dataset replaces --map and --tracks; give one or the other");
    std::tie(map_path, track_paths) = findDataset(cmd);
  } else {
    if (cmd.map.empty() || cmd.tracks.empty()) throw InputError("eval needs --map and --tracks, or --dataset and --scenario");
    if (!cmd.files.empty() || !cmd.scenario.empty()) throw InputError("--scenario and --files need --dataset");
  }
  for (const std::string& out : {cmd.json, cmd.predictions, cmd.breakdown})
    if (!out.empty() && !cmd.force && fs::exists(out))
      throw InputError(out + ": exists; not overwritten (pass --force to replace it)");
  std::vector<std::string> pages;
  if (!cmd.view.empty()) pages = viewPagePaths(cmd.view, track_paths, cmd.force);

  EvalOptions options = replayOptions(cmd);
  options.horizons_s = cmd.horizons;

  auto map = loadReplayMap(map_path, cmd);
  std::vector<TrackFile> files;
  std::size_t pedestrians = 0;
  for (const std::string& p : track_paths) {
    LoadedTracks loaded = loadTracks(p);
    if (cmd.max_seconds > 0.0) loaded.file = sliceTracks(loaded.file, cmd.max_seconds);
    pedestrians += countPedestrianFile(p);
    options.true_routes.push_back(std::move(loaded.true_routes));
    files.push_back(std::move(loaded.file));
  }
  std::ostringstream interpret;
  if (!cmd.predictions.empty()) options.interpret_csv = &interpret;
  options.breakdown = !cmd.breakdown.empty();
  if (cmd.progress) options.progress = replayProgressBar();
  EvalReport report = pages.empty() ? evaluate(map, files, options)
                                    : evaluateWithPages(map, files, options, evalViewOptions(options, map_path), pages);
  report.pedestrian_tracks += pedestrians;
  std::cout << "interplay eval: " << map_path << ", " << files.size() << " track file(s), preset '" << options.filter.preset
            << "', N = " << options.filter.particles << ", step " << options.filter.action.dt_s << " s\n\n"
            << evalReportTable(report);
  for (const std::string& w : report.warnings) std::cerr << "warning: " << w << "\n";
  if (!cmd.json.empty()) {
    writeFileOnce(cmd.json, evalReportToJson(report) + "\n", true);
    std::cout << "wrote " << cmd.json << "\n";
  }
  if (!cmd.predictions.empty()) {
    writeFileOnce(cmd.predictions, interpret.str(), true);
    std::cout << "wrote " << cmd.predictions << "\n";
  }
  if (!cmd.breakdown.empty()) {
    writeFileOnce(cmd.breakdown, breakdownCsv(report.breakdown, report.horizons_s), true);
    std::cout << "wrote " << cmd.breakdown << " (" << report.breakdown.size() << " rows)\n";
  }
  printWrittenPages(pages);
  return 0;
}

}  // namespace interplay::cli
