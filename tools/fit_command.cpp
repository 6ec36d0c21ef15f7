#include "fit_command.hpp"

#include "cli_common.hpp"
#include "eval_command.hpp"
#include "interplay/cluster/cluster.hpp"
#include "interplay/error.hpp"
#include "interplay/eval/fit.hpp"
#include "interplay/filter/config.hpp"

#include <oneapi/tbb/global_control.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

namespace interplay::cli {

namespace fs = std::filesystem;

CLI::App* addFitCommand(CLI::App& app, FitCommand& cmd) {
  CLI::App* fit = app.add_subcommand(
      "fit",
      "Fit the model's parameters to recorded INTERACTION tracks and write a configuration JSON for eval --config\n"
      "and the Engine: the action model and lane keeping by maximum likelihood of the recorded accelerations and\n"
      "yaw rates (each vehicle's route and passing orders taken in hindsight), the rollouts' continuity from the\n"
      "residuals' autocorrelation, the start rate of standing vehicles, Q from the kinematic residuals, any\n"
      "--replay-grid keys by the ML-FDE at 3 s of filter replays, and the likelihood tempering by the route log\n"
      "score of filter replays. Several maps at once: --map A --tracks a1 a2\n"
      "--map B --tracks b1, or --dataset ROOT --scenario NAME:000,001 --scenario OTHER. See docs/fit.md.");
  // The groups come from the command line in order (fitGroupsFromArgs): CLI11 keeps no order across
  // options, so these two only document and check the options.
  fit->add_option("--map", cmd.maps_seen, "Lanelet2 OSM map (or .json / builtin:NAME); starts a group (repeatable)")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  fit->add_option("--tracks", cmd.tracks_seen, "Track CSVs of the last --map (repeatable)")
      ->take_all()
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  fit->add_option("--dataset", cmd.dataset, "Dataset root with maps/NAME.osm and recorded_trackfiles/NAME/");
  fit->add_option("--scenario", cmd.scenarios, "NAME or NAME:000,001 in the dataset (repeatable)")->take_all();
  fit->add_option("--origin", cmd.origin, "LAT,LON origin of the UTM projection (default 0,0)");
  fit->add_option("--preset", cmd.preset, "Starting preset (default 'interaction'); what is not fitted is kept");
  fit->add_option("--config", cmd.config, "Starting configuration JSON (instead of --preset)");
  fit->add_option("--out", cmd.out, "Write the fitted configuration JSON here")->required();
  fit->add_option("--report", cmd.report, "Write the fit report (values, standard errors, log-likelihoods, influences) as JSON");
  fit->add_option("--filter-duration", cmd.filter_duration_s,
                  "Seconds of each file replayed per likelihood power or grid value (default 60; 0 = all)")
      ->check(CLI::NonNegativeNumber);
  fit->add_option("--likelihood-powers", cmd.powers, "Tempering grid (default 1,0.3,0.1,0.03,0.01)")->delimiter(',');
  fit->add_flag("--no-tempering", cmd.no_tempering, "Keep the starting likelihood power (no tempering replays)");
  fit->add_option("--replay-grid", cmd.replay_grids,
                  "KEY=V1,V2,...: after the likelihood stages, set the configuration key (a JSON pointer such as\n"
                  "/action/idm_time_headway_s) to the value among the one it has by then and V1, V2, ... whose filter\n"
                  "replays (--filter-duration of every file) have the lowest mean ML-FDE at 3 s; ties keep it\n"
                  "(repeatable: one key after the other, before the tempering)")
      ->take_all()
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  fit->add_option("--max-evaluations", cmd.max_evaluations, "Objective evaluations per Nelder-Mead stage (default 400)")
      ->check(CLI::PositiveNumber);
  fit->add_option("--threads", cmd.threads, "Worker threads (default 0 = all cores); the result does not depend on it")
      ->check(CLI::NonNegativeNumber);
  fit->add_flag("--force", cmd.force, "Overwrite --out and --report if they exist");
  fit->add_flag("!--no-progress", cmd.progress, "No progress bar on stderr");
  return fit;
}

std::vector<FitCommand::Group> fitGroupsFromArgs(int argc, const char* const* argv, bool& tracks_before_map) {
  std::vector<FitCommand::Group> groups;
  tracks_before_map = false;
  bool in_fit = false, in_tracks = false;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (!in_fit) {
      in_fit = a == "fit";
      continue;
    }
    const bool option = a.size() > 1 && a[0] == '-';
    if (a == "--map" || a.rfind("--map=", 0) == 0) {
      in_tracks = false;
      if (a == "--map") {
        if (k + 1 < argc) groups.push_back({argv[++k], {}});
      } else {
        groups.push_back({a.substr(6), {}});
      }
    } else if (a == "--tracks" || a.rfind("--tracks=", 0) == 0) {
      in_tracks = true;
      if (groups.empty()) tracks_before_map = true;
      else if (a != "--tracks") groups.back().tracks.push_back(a.substr(9));
    } else if (option) {
      in_tracks = false;
    } else if (in_tracks && !groups.empty()) {
      groups.back().tracks.push_back(a);
    }
  }
  return groups;
}

ReplayGrid parseReplayGrid(const std::string& text) {
  const std::string what = "--replay-grid " + text + ": ";
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) throw InputError(what + "expected KEY=V1,V2,... (e.g. /action/idm_time_headway_s=0.5,1,2)");
  ReplayGrid g;
  g.key = text.substr(0, eq);
  std::stringstream list(text.substr(eq + 1));
  for (std::string v; std::getline(list, v, ',');) {
    std::size_t used = 0;
    double x = 0.0;
    try {
      x = std::stod(v, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (v.empty() || used != v.size() || !std::isfinite(x)) throw InputError(what + "'" + v + "' is not a number");
    g.values.push_back(x);
  }
  if (g.values.empty()) throw InputError(what + "no values after '='");
  return g;
}

int runFit(const FitCommand& cmd) {
  if (cmd.map_pending) throw InputError("fit: --tracks before any --map (give --map first; each --map starts a group)");
  std::vector<FitCommand::Group> groups = cmd.groups;
  for (const FitCommand::Group& g : groups)
    if (g.tracks.empty()) throw InputError("fit: --map " + g.map + " has no --tracks after it");
  if (!cmd.scenarios.empty() && cmd.dataset.empty()) throw InputError("fit: --scenario needs --dataset");
  if (!cmd.dataset.empty() && cmd.scenarios.empty()) throw InputError("fit: --dataset needs --scenario NAME[:000,001]");
  for (const std::string& sc : cmd.scenarios) {
    EvalCommand ec;
    ec.dataset = cmd.dataset;
    const auto colon = sc.find(':');
    ec.scenario = sc.substr(0, colon);
    if (colon != std::string::npos) {
      std::stringstream list(sc.substr(colon + 1));
      for (std::string f; std::getline(list, f, ',');)
        if (!f.empty()) ec.files.push_back(f);
      if (ec.files.empty()) throw InputError("fit: --scenario " + sc + ": no files after ':'");
    }
    auto [map, tracks] = findDataset(ec);
    groups.push_back({map, tracks});
  }
  if (groups.empty()) throw InputError("fit needs --map/--tracks or --dataset/--scenario");
  for (const std::string& out : {cmd.out, cmd.report})
    if (!out.empty() && !cmd.force && fs::exists(out))
      throw InputError(out + ": exists; not overwritten (pass --force to replace it)");
  if (!cmd.config.empty() && !cmd.preset.empty()) throw InputError("give --preset or --config, not both");

  FitOptions options;
  options.start = cmd.config.empty() ? preset(cmd.preset.empty() ? "interaction" : cmd.preset) : loadFilterConfig(cmd.config);
  options.max_evaluations = cmd.max_evaluations;
  options.filter_duration_s = cmd.filter_duration_s;
  options.likelihood_powers = cmd.no_tempering ? std::vector<double>{} : cmd.powers;
  for (double p : options.likelihood_powers)
    if (!(p > 0.0 && p <= 1.0)) throw InputError("--likelihood-powers: " + std::to_string(p) + " is not in (0, 1]");
  for (const std::string& g : cmd.replay_grids) options.replay_grids.push_back(parseReplayGrid(g));
  checkReplayGrids(options);  // before the files are read
  std::optional<tbb::global_control> limit;
  if (cmd.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(cmd.threads));
  options.start.threads = static_cast<unsigned>(cmd.threads);

  // Under mpirun every rank reads and fits the files assigned to it (balanced by length) and the
  // ranks add up every sum of the fit in file order (docs/cluster.md); alone, all files.
  std::vector<std::pair<std::string, std::string>> all;  // (map, tracks) in file order
  for (const FitCommand::Group& g : groups)
    for (const std::string& t : g.tracks) all.emplace_back(g.map, t);
  std::vector<double> costs;
  for (const auto& f : all) costs.push_back(trackFileLength(f.second, 0.0).rows);
  const std::vector<std::size_t> mine = cluster::itemsOf(cluster::assignByCost(costs, cluster::size()), cluster::rank());
  EvalCommand ec;
  ec.origin = cmd.origin;
  std::vector<FitFile> files;
  std::map<std::string, std::shared_ptr<const Map>> maps;
  for (const std::size_t i : mine) {
    auto& map = maps[all[i].first];
    if (!map) map = loadReplayMap(all[i].first, ec);
    files.push_back({map, readTrackCsv(all[i].second)});
  }
  options.file_indices = mine;
  options.combine = [](const std::vector<double>& rows, std::size_t width) {
    return fit_detail::sumRowsInFileOrder(cluster::allGather(rows), width);
  };
  const auto t0 = std::chrono::steady_clock::now();
  const bool bar = cmd.progress && cluster::isRoot();
  if (bar) options.progress = [t0](const std::string& stage, double f) { progressBar(stage, f, t0); };
  FitReport report = fitModel(files, options);
  report.files.clear();
  for (const auto& f : all) report.files.push_back(f.second);
  if (bar) std::cerr << "\n";
  if (!cluster::isRoot()) return 0;
  std::cout << "interplay fit: " << all.size() << " file(s) on " << groups.size() << " map(s), starting from '"
            << options.start.preset << "'";
  if (cluster::size() > 1) std::cout << ", " << cluster::size() << " ranks";
  std::cout << "\n\n" << fitReportText(report);
  writeFileOnce(cmd.out, toJson(report.config) + "\n", true);
  std::cout << "\nwrote " << cmd.out << "\n";
  if (!cmd.report.empty()) {
    writeFileOnce(cmd.report, fitReportJson(report) + "\n", true);
    std::cout << "wrote " << cmd.report << "\n";
  }
  return 0;
}

}  // namespace interplay::cli
