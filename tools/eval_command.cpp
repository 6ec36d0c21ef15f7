#include "eval_command.hpp"

#include "cli_common.hpp"
#include "view_command.hpp"
#include "interplay/cluster/cluster.hpp"
#include "interplay/error.hpp"
#include "interplay/eval/evaluation.hpp"
#include "interplay/eval/tracks.hpp"
#include "interplay/filter/config.hpp"
#include "interplay/map/map_io.hpp"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdlib>
#include <optional>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <nlohmann/json.hpp>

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

std::vector<std::string> datasetScenarios(const std::string& root_text, std::vector<std::string>& skipped) {
  const fs::path root(root_text);
  if (!fs::is_directory(root)) throw InputError("--dataset " + root_text + ": not a folder");
  std::vector<std::string> out;
  for (const char* tracks : {"recorded_trackfiles", "tracks"}) {
    if (!fs::is_directory(root / tracks)) continue;
    std::vector<fs::path> dirs;
    for (const auto& e : fs::directory_iterator(root / tracks))
      if (e.is_directory()) dirs.push_back(e.path());
    std::sort(dirs.begin(), dirs.end());
    for (const fs::path& d : dirs) {
      const std::string name = d.filename().string();
      if (std::find(out.begin(), out.end(), name) != out.end()) continue;
      bool has_tracks = false;
      for (const auto& e : fs::directory_iterator(d))
        has_tracks = has_tracks || (e.path().filename().string().rfind("vehicle_tracks_", 0) == 0 && e.path().extension() == ".csv");
      if (!has_tracks) continue;
      bool has_map = fs::exists(root / "maps" / (name + ".osm"));
      if (!has_map && fs::is_directory(root / "maps"))
        for (const auto& sub : fs::directory_iterator(root / "maps"))
          has_map = has_map || (sub.is_directory() && fs::exists(sub.path() / (name + ".osm")));
      (has_map ? out : skipped).push_back(name);
    }
  }
  std::sort(out.begin(), out.end());
  if (out.empty()) throw InputError("--dataset " + root_text + ": no scenario (a folder of vehicle_tracks_*.csv under recorded_trackfiles/ or tracks/ with a map maps/NAME.osm)");
  return out;
}

// What a recording costs: its track rows within the first max_seconds (0: all), which the
// assignment to ranks balances, and its frames there, which the progress bar counts. A file that
// cannot be read costs 0 (its evaluation says what is wrong with it).
FileLength trackFileLength(const std::string& path, double max_seconds) {
  std::ifstream in(path);
  FileLength out;
  std::string line;
  if (!in || !std::getline(in, line)) return out;
  std::vector<std::pair<long long, long long>> rows;  // (frame, timestamp)
  while (std::getline(in, line)) {
    const char* p = line.c_str();
    char* end = nullptr;
    std::strtoll(p, &end, 10);
    if (*end != ',') continue;
    const long long frame = std::strtoll(end + 1, &end, 10);
    if (*end != ',') continue;
    const long long ts = std::strtoll(end + 1, &end, 10);
    rows.emplace_back(frame, ts);
  }
  if (rows.empty()) return out;
  long long t0 = rows.front().second, f0 = rows.front().first, f1 = f0;
  for (const auto& r : rows) t0 = std::min(t0, r.second);
  bool any = false;
  for (const auto& [frame, ts] : rows) {
    if (max_seconds > 0.0 && static_cast<double>(ts - t0) > max_seconds * 1000.0) continue;
    out.rows += 1.0;
    f0 = any ? std::min(f0, frame) : frame;
    f1 = any ? std::max(f1, frame) : frame;
    any = true;
  }
  out.frames = any ? static_cast<std::size_t>(f1 - f0 + 1) : 0;
  return out;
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
  eval->add_option("--scenario", cmd.scenarios,
                   "Scenario NAME or NAME:000,001 in the dataset, e.g. DR_USA_Intersection_EP0 (repeatable; default: every\n"
                   "scenario of the dataset with a map)")
      ->take_all();
  eval->add_option("--files", cmd.files, "With --dataset: which files of every scenario, e.g. 000,001 (default all)")->delimiter(',');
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

namespace {

// One recording of the run and its map.
struct Job {
  std::string map, tracks;
};

// The jobs of --dataset ROOT [--scenario NAME[:000,001] ...] [--files ...].
std::vector<Job> datasetJobs(const EvalCommand& cmd, std::vector<std::string>& warnings) {
  std::vector<std::string> scenarios = cmd.scenarios;
  if (scenarios.empty()) {
    std::vector<std::string> skipped;
    scenarios = datasetScenarios(cmd.dataset, skipped);
    for (const std::string& s : skipped) warnings.push_back("--dataset: scenario " + s + " has no map in maps/; left out");
  }
  std::vector<Job> jobs;
  for (const std::string& sc : scenarios) {
    EvalCommand one = cmd;
    const std::size_t colon = sc.find(':');
    one.scenario = sc.substr(0, colon);
    if (colon != std::string::npos) {
      if (!cmd.files.empty()) throw InputError("--scenario " + sc + ": give the files after ':' or with --files, not both");
      one.files.clear();
      std::stringstream list(sc.substr(colon + 1));
      for (std::string f; std::getline(list, f, ',');)
        if (!f.empty()) one.files.push_back(f);
      if (one.files.empty()) throw InputError("--scenario " + sc + ": no files after ':'");
    }
    const auto [map, tracks] = findDataset(one);
    for (const std::string& t : tracks) jobs.push_back({map, t});
  }
  return jobs;
}

// What one rank sends to rank 0: per file its part (serialised) or its error.
std::string rankBundle(int rank, double busy_s, double cost, const std::vector<std::size_t>& items,
                       const std::vector<std::string>& parts, const std::vector<std::string>& errors) {
  nlohmann::json j = {{"rank", rank}, {"busy_s", busy_s}, {"cost", cost}, {"items", nlohmann::json::array()}};
  for (std::size_t k = 0; k < items.size(); ++k) {
    if (errors[k].empty())
      j["items"].push_back({{"i", items[k]}, {"part", nlohmann::json::binary({parts[k].begin(), parts[k].end()})}});
    else
      j["items"].push_back({{"i", items[k]}, {"error", errors[k]}});
  }
  const std::vector<std::uint8_t> bytes = nlohmann::json::to_cbor(j);
  return {bytes.begin(), bytes.end()};
}

// Rank 0: the bundles of every rank put together in file order; the report printed and written,
// unless a file failed: then the report says which, nothing is written, and the status is 1.
int reportDistributed(const EvalCommand& cmd, const std::vector<Job>& jobs, const EvalOptions& options,
                      const std::vector<std::string>& bundles, const std::vector<std::string>& warnings,
                      std::chrono::steady_clock::time_point wall_start) {
  std::vector<std::optional<EvalReport>> parts(jobs.size());
  std::vector<std::string> errors(jobs.size());
  std::vector<EvalReport::RankRuntime> ranks;
  for (std::size_t r = 0; r < bundles.size(); ++r) {
    const std::string what = "the results of rank " + std::to_string(r);
    nlohmann::json j;
    try {
      j = nlohmann::json::from_cbor(bundles[r].begin(), bundles[r].end());
    } catch (const nlohmann::json::exception& e) {
      throw Error(what + ": not readable (" + e.what() + ")");
    }
    EvalReport::RankRuntime rt;
    rt.rank = static_cast<int>(r);
    rt.busy_s = j.at("busy_s").get<double>();
    rt.cost = j.at("cost").get<double>();
    rt.message_bytes = bundles[r].size();
    for (const nlohmann::json& item : j.at("items")) {
      const auto i = item.at("i").get<std::size_t>();
      if (i >= jobs.size()) throw Error(what + ": file " + std::to_string(i) + " of " + std::to_string(jobs.size()));
      ++rt.files;
      if (item.contains("error")) {
        errors[i] = item.at("error").get<std::string>();
        ++rt.failed;
      } else {
        const auto& bin = item.at("part").get_binary();
        parts[i] = parseEvalPart(std::string_view(reinterpret_cast<const char*>(bin.data()), bin.size()), what);
      }
    }
    ranks.push_back(rt);
  }
  EvalReport report = evalReportFrame(options);
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    if (parts[i]) mergeEvalReport(report, *parts[i]);
    else if (!errors[i].empty()) report.failed.push_back(errors[i]);
    else throw Error("eval: no rank sent the result of " + jobs[i].tracks + " (internal error)");
  }
  for (const std::string& f : report.failed) std::cerr << "interplay eval: " << f << "\n";
  if (report.samples == 0 && !report.failed.empty()) return 1;  // nothing to report but the errors above
  finishEvalReport(report, options);
  for (const std::string& w : warnings) report.warnings.insert(report.warnings.begin(), w);
  if (cluster::size() > 1) report.ranks = ranks;
  report.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  std::vector<std::string> maps;
  for (const Job& j : jobs)
    if (std::find(maps.begin(), maps.end(), j.map) == maps.end()) maps.push_back(j.map);
  std::cout << "interplay eval: " << (maps.size() == 1 ? maps.front() : std::to_string(maps.size()) + " maps") << ", "
            << jobs.size() << " track file(s)";
  if (cluster::size() > 1) std::cout << ", " << cluster::size() << " ranks";
  std::cout << ", preset '" << options.filter.preset << "', N = " << options.filter.particles << ", step "
            << options.filter.action.dt_s << " s\n\n"
            << evalReportTable(report);
  for (const std::string& w : report.warnings) std::cerr << "warning: " << w << "\n";
  if (!report.failed.empty()) {
    std::cerr << "interplay eval: " << report.failed.size() << " of " << jobs.size()
              << " file(s) failed; the report is incomplete, so nothing was written\n";
    return 1;
  }
  if (!cmd.json.empty()) {
    writeFileOnce(cmd.json, evalReportToJson(report) + "\n", true);
    std::cout << "wrote " << cmd.json << "\n";
  }
  if (!cmd.breakdown.empty()) {
    writeFileOnce(cmd.breakdown, breakdownCsv(report.breakdown, report.horizons_s), true);
    std::cout << "wrote " << cmd.breakdown << " (" << report.breakdown.size() << " rows)\n";
  }
  return 0;
}

// Every file replayed on the rank it is assigned to, the parts merged on rank 0 in file order
// (the metrics bit-identical to one process's), one report. Returns the exit status.
int runDistributed(const EvalCommand& cmd, const std::vector<Job>& jobs, EvalOptions options, std::vector<std::string> warnings) {
  const auto wall_start = std::chrono::steady_clock::now();
  const int rank = cluster::rank(), ranks = cluster::size();
  std::vector<FileLength> lengths;
  std::vector<double> costs;
  std::size_t frames_total = 0;
  for (const Job& j : jobs) {
    lengths.push_back(trackFileLength(j.tracks, cmd.max_seconds));
    costs.push_back(lengths.back().rows);
    frames_total += lengths.back().frames;
  }
  const std::vector<int> assignment = cluster::assignByCost(costs, ranks);
  const std::vector<std::size_t> mine = cluster::itemsOf(assignment, rank);

  // One bar on rank 0 for the frames of every rank.
  const auto t0 = std::chrono::steady_clock::now();
  auto last_draw = t0 - std::chrono::seconds(1);
  bool drawn = false;
  const auto draw = [&](std::uint64_t done, bool force) {
    if (!cmd.progress || rank != 0) return;
    const auto now = std::chrono::steady_clock::now();
    if (!force && now - last_draw < std::chrono::milliseconds(200)) return;
    last_draw = now;
    drawn = true;
    const double elapsed = std::chrono::duration<double>(now - t0).count();
    char what[96];
    std::snprintf(what, sizeof what, "%llu/%zu frames, %.0f frames/s, %d rank%s", static_cast<unsigned long long>(done), frames_total,
                  elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0, ranks, ranks == 1 ? "" : "s");
    progressBar(what, frames_total ? std::min(1.0, static_cast<double>(done) / static_cast<double>(frames_total)) : 1.0, t0);
  };

  std::vector<std::string> parts(mine.size()), errors(mine.size());
  std::map<std::string, std::shared_ptr<const Map>> maps;
  options.true_routes.assign(jobs.size(), {});
  std::uint64_t own_done = 0;
  const auto busy_start = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < mine.size(); ++k) {
    const std::size_t i = mine[k];
    const Job& job = jobs[i];
    try {
      auto& map = maps[job.map];
      if (!map) map = loadReplayMap(job.map, cmd);
      LoadedTracks loaded = loadTracks(job.tracks);
      if (cmd.max_seconds > 0.0) loaded.file = sliceTracks(loaded.file, cmd.max_seconds);
      options.true_routes[i] = std::move(loaded.true_routes);
      const std::uint64_t before = own_done;
      options.progress = [&, before](const EvalProgress& p) {
        cluster::reportProgress(before + p.frames_done);
        draw(cluster::progressDone(), false);
      };
      EvalReport part = evaluateFile(map, loaded.file, options, i);
      part.pedestrian_tracks += countPedestrianFile(job.tracks);
      parts[k] = serialiseEvalPart(part);
      options.true_routes[i].clear();
    } catch (const Error& e) {
      errors[k] = e.what();
      if (errors[k].find(job.tracks) == std::string::npos && errors[k].find(job.map) == std::string::npos)
        errors[k] = job.tracks + ": " + errors[k];
      if (ranks > 1) errors[k] += " (rank " + std::to_string(rank) + ")";
      if (rank != 0) std::cerr << "interplay eval: " << errors[k] << "\n";
    }
    own_done += lengths[i].frames;
    cluster::reportProgress(own_done);
    if (errors[k].empty()) draw(cluster::progressDone(), false);
  }
  double own_cost = 0.0;
  for (const std::size_t i : mine) own_cost += costs[i];
  const double busy_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - busy_start).count();
  const std::vector<std::string> bundles =
      cluster::gatherOnRoot(rankBundle(rank, busy_s, own_cost, mine, parts, errors), [&](std::uint64_t done) { draw(done, false); });
  if (rank == 0 && drawn) draw(frames_total, true);
  int status = 0;
  if (rank == 0) status = reportDistributed(cmd, jobs, options, bundles, warnings, wall_start);
  std::cout.flush();
  std::cerr.flush();
  // The ranks end together; the status is rank 0's (mpirun ends the job early when a rank exits
  // non-zero, which could cut rank 0's report short).
  status = std::stoi(cluster::broadcast(std::to_string(status)));
  return rank == 0 ? status : 0;
}

}  // namespace

int runEval(const EvalCommand& cmd) {
  std::vector<Job> jobs;
  std::vector<std::string> warnings;
  if (!cmd.dataset.empty()) {
    if (!cmd.map.empty() || !cmd.tracks.empty()) throw InputError("--dataset replaces --map and --tracks; give one or the other");
    jobs = datasetJobs(cmd, warnings);
  } else {
    if (cmd.map.empty() || cmd.tracks.empty()) throw InputError("eval needs --map and --tracks, or --dataset [--scenario NAME ...]");
    if (!cmd.files.empty() || !cmd.scenarios.empty()) throw InputError("--scenario and --files need --dataset");
    for (const std::string& t : cmd.tracks) jobs.push_back({cmd.map, t});
  }
  for (const std::string& out : {cmd.json, cmd.predictions, cmd.breakdown})
    if (!out.empty() && !cmd.force && fs::exists(out))
      throw InputError(out + ": exists; not overwritten (pass --force to replace it)");
  EvalOptions options = replayOptions(cmd);
  options.horizons_s = cmd.horizons;
  options.breakdown = !cmd.breakdown.empty();
  if (cmd.predictions.empty() && cmd.view.empty()) return runDistributed(cmd, jobs, options, warnings);

  // The INTERPRET predictions (case ids run across files) and the replay pages: one process,
  // one map, the files in order (the metrics are the same as above).
  if (cluster::size() > 1)
    throw InputError("--predictions and --view are written by one process: run them without mpirun (or with -np 1)");
  const std::string map_path = jobs.front().map;
  std::vector<std::string> track_paths;
  for (const Job& j : jobs) {
    if (j.map != map_path) throw InputError("--predictions and --view take the files of one map; give one --scenario");
    track_paths.push_back(j.tracks);
  }
  std::vector<std::string> pages;
  if (!cmd.view.empty()) pages = viewPagePaths(cmd.view, track_paths, cmd.force);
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
  if (cmd.progress) options.progress = replayProgressBar();
  EvalReport report = pages.empty() ? evaluate(map, files, options)
                                    : evaluateWithPages(map, files, options, evalViewOptions(options, map_path), pages);
  report.pedestrian_tracks += pedestrians;
  for (const std::string& w : warnings) report.warnings.insert(report.warnings.begin(), w);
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
