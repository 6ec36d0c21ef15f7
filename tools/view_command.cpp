#include "view_command.hpp"

#include "cli_common.hpp"
#include "interplay/error.hpp"
#include "view_page.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <set>

namespace interplay::cli {

namespace fs = std::filesystem;

namespace {

constexpr double kEps = 1e-6;

struct ViewCommand {
  EvalCommand replay;  // --map, --origin, the models and the filter
  std::string tracks;
  std::string out;
  double from_s = -std::numeric_limits<double>::infinity();
  double to_s = std::numeric_limits<double>::infinity();
  double horizon_s = 3.0;
  double every_s = 1.0;
  bool force = false;
};

std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", s);
  return buf;
}

bool isMultiple(double value, double step) {
  const double k = value / step;
  return k > 0.5 && std::abs(k - std::round(k)) < kEps;
}

int runView(const ViewCommand& cmd) {
  if (cmd.replay.map.empty() || cmd.tracks.empty() || cmd.out.empty())
    throw InputError("view needs --map, --tracks and --out");
  if (!cmd.force && fs::exists(cmd.out)) throw InputError(cmd.out + ": exists; not overwritten (pass --force to replace it)");
  if (!(cmd.from_s < cmd.to_s)) throw InputError("--from " + seconds(cmd.from_s) + " is not before --to " + seconds(cmd.to_s));
  EvalOptions options = replayOptions(cmd.replay);
  auto map = loadReplayMap(cmd.replay.map, cmd.replay);
  LoadedTracks tracks = loadTracks(cmd.tracks);
  if (std::isfinite(cmd.from_s) || std::isfinite(cmd.to_s)) {
    tracks.file = windowTracks(tracks.file, cmd.from_s, cmd.to_s);
    if (tracks.file.vehicles.empty())
      throw InputError(cmd.tracks + ": no vehicle is recorded between --from " + seconds(cmd.from_s) + " s and --to " +
                       seconds(cmd.to_s) + " s");
  }
  if (cmd.replay.progress) options.progress = replayProgressBar();
  writeViewPage(map, cmd.replay.map, std::move(tracks), std::move(options), cmd.horizon_s, cmd.every_s, cmd.out);
  printWrittenPages({cmd.out});
  return 0;
}

}  // namespace

std::function<int()> addViewCommand(CLI::App& app) {
  auto cmd = std::make_shared<ViewCommand>();
  cmd->replay.models = {"interactive", "map-based", "ctrv"};
  CLI::App* view = app.add_subcommand(
      "view",
      "Replay one recorded or simulated track file through the models and write one self-contained HTML page (no\n"
      "network, works offline from file://): the map, the vehicles over time, every vehicle's predicted modes\n"
      "with their spread and its true future, and per vehicle its route probabilities over time, maneuvers,\n"
      "speed and errors per model. See docs/view.md.");
  view->add_option("--map", cmd->replay.map, "Lanelet2 OSM map (or .json / builtin:NAME)");
  view->add_option("--tracks", cmd->tracks, "Track CSV (INTERACTION layout); a sidecar NAME.json gives true routes");
  view->add_option("--out", cmd->out, "The page to write, e.g. replay.html");
  view->add_option("--from", cmd->from_s, "Replay from this time of the recording (s; default: its start)");
  view->add_option("--to", cmd->to_s, "Replay to this time of the recording (s; default: its end)");
  view->add_option("--horizon", cmd->horizon_s, "Prediction horizon in s (default 3; a multiple of the 0.2 s step)");
  view->add_option("--every", cmd->every_s, "Predict every S seconds: 0.2 (every step) or 1 (default), any multiple of the step");
  addReplayOptions(view, cmd->replay);
  view->add_flag("--force", cmd->force, "Overwrite --out if it exists");
  return [cmd, view]() { return *view ? runView(*cmd) : -1; };
}

std::string mapDisplayName(const std::string& map_spec) {
  if (map_spec.rfind("builtin:", 0) == 0) return map_spec;
  return fs::path(map_spec).filename().string();
}

std::vector<std::string> viewPagePaths(const std::string& dir, const std::vector<std::string>& track_paths, bool force) {
  if (fs::exists(dir) && !fs::is_directory(dir)) throw InputError("--view " + dir + ": exists and is not a folder");
  std::vector<std::string> pages;
  std::set<std::string> seen;
  for (const std::string& t : track_paths) {
    const std::string page = (fs::path(dir) / fs::path(t).filename().replace_extension(".html")).string();
    if (!seen.insert(page).second)
      throw InputError("--view: two track files would both write " + page + " (give them different names)");
    if (!force && fs::exists(page)) throw InputError(page + ": exists; not overwritten (pass --force to replace it)");
    pages.push_back(page);
  }
  fs::create_directories(dir);
  return pages;
}

ViewOptions evalViewOptions(const EvalOptions& options, const std::string& map_spec) {
  ViewOptions view;
  view.models = options.models;
  view.step_s = options.filter.action.dt_s;
  view.every_s = options.sample_period_s;
  view.horizon_s = options.horizons_s.empty() ? 0.0 : *std::max_element(options.horizons_s.begin(), options.horizons_s.end());
  view.error_horizons_s = options.horizons_s;
  view.map_name = mapDisplayName(map_spec);
  return view;
}

EvalReport evaluateWithPages(std::shared_ptr<const Map> map, const std::vector<TrackFile>& files, EvalOptions options,
                             const ViewOptions& view, const std::vector<std::string>& pages) {
  if (pages.size() != files.size()) throw Error("view: " + std::to_string(pages.size()) + " pages for " +
                                                std::to_string(files.size()) + " files (internal error)");
  std::vector<bool> written(files.size(), false);
  ViewRecorder recorder(map, view, [&](std::size_t file, const std::string& page_json) {
    writeFileOnce(pages[file], viewPageHtml(page_json, fs::path(files[file].path).filename().string() + " — interplay view"), true);
    written[file] = true;
  });
  options.observer = &recorder;
  EvalReport report = evaluate(std::move(map), files, options);
  for (std::size_t i = 0; i < files.size(); ++i)
    if (!written[i]) std::cerr << "warning: " << files[i].path << ": no vehicles; no page written to " << pages[i] << "\n";
  return report;
}

void writeViewPage(std::shared_ptr<const Map> map, const std::string& map_spec, LoadedTracks tracks, EvalOptions options,
                   double horizon_s, double every_s, const std::string& out) {
  const double dt = options.filter.action.dt_s;
  if (!std::isfinite(horizon_s) || !isMultiple(horizon_s, dt))
    throw InputError("--horizon " + seconds(horizon_s) + ": not a positive multiple of the step " + seconds(dt) + " s");
  if (!std::isfinite(every_s) || !isMultiple(every_s, dt))
    throw InputError("--every " + seconds(every_s) + ": not a positive multiple of the step " + seconds(dt) + " s");
  ViewOptions view;
  view.models = options.models;
  view.step_s = dt;
  view.every_s = every_s;
  view.horizon_s = horizon_s;
  view.map_name = mapDisplayName(map_spec);
  view.error_horizons_s.clear();
  for (double h = 1.0; h < horizon_s - kEps; h += 1.0) view.error_horizons_s.push_back(h);
  view.error_horizons_s.push_back(horizon_s);
  // A prediction at every period for every vehicle in the scene: the shortest horizon is one step,
  // and a vehicle counts from its first measurement.
  options.horizons_s = view.error_horizons_s;
  if (horizon_s > dt + kEps) options.horizons_s.insert(options.horizons_s.begin(), dt);
  options.sample_period_s = every_s;
  options.min_tracked_s = 0.0;
  options.true_routes = {std::move(tracks.true_routes)};
  evaluateWithPages(std::move(map), {tracks.file}, std::move(options), view, {out});
}

void printWrittenPages(const std::vector<std::string>& pages) {
  for (const std::string& p : pages) {
    if (!fs::exists(p)) continue;
    std::printf("wrote %s (%.1f MB)\n", p.c_str(), static_cast<double>(fs::file_size(p)) / 1e6);
  }
}

}  // namespace interplay::cli
