// interplay: command-line front end of the interaction-aware prediction engine.

#include "cli_common.hpp"
#include "eval_command.hpp"
#include "fit_command.hpp"
#include "interplay/cluster/cluster.hpp"
#include "interplay/error.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/map/map_io.hpp"
#include "interplay/map/svg.hpp"
#include "interplay/routing/map_report.hpp"
#include "interplay/sim/paper_scenes.hpp"
#include "interplay/sim/reproduce.hpp"
#include "interplay/sim/simulator.hpp"
#include "scale_command.hpp"
#include "view_command.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

namespace {

using interplay::cli::parseOrigin;
using interplay::cli::progressBar;
using interplay::cli::writeFileOnce;

struct MapCommand {
  std::string map;
  std::string origin;
  bool json = false;
  std::string svg;
  bool force = false;
  double horizon_m = 30.0;
};

struct ReproduceCommand {
  std::string out;
  int seeds = 20;
  std::vector<std::string> scenes;
  std::size_t particles = 1000;
  unsigned threads = 0;
  std::string config;
  bool force = false;
  bool plots = true;
};

interplay::FilterConfig filterConfig(const std::string& file, std::size_t particles, unsigned threads) {
  interplay::FilterConfig cfg = file.empty() ? interplay::preset("paper") : interplay::loadFilterConfig(file);
  if (file.empty()) cfg.measurement_noise = {0.5, 0.5, 0.1, 0.5};  // the simulated sensor is precise
  cfg.particles = particles;
  cfg.threads = threads;
  interplay::validate(cfg);
  return cfg;
}

// Plots with Debian's matplotlib; a missing interpreter or module is reported, not fatal.
void plot(const std::string& json_path, const std::string& out_dir) {
  const std::string script = INTERPLAY_PLOT_SCRIPT;
  if (std::system("/usr/bin/python3 -c 'import matplotlib' > /dev/null 2>&1") != 0) {
    std::cout << "plots skipped: /usr/bin/python3 with matplotlib not found (apt-get install python3-matplotlib)\n";
    return;
  }
  const std::string cmd = "/usr/bin/python3 '" + script + "' '" + json_path + "' --out '" + out_dir + "' --force";
  if (std::system(cmd.c_str()) != 0) std::cout << "plots failed: " << cmd << "\n";
}

int runReproduce(const ReproduceCommand& cmd) {
  namespace fs = std::filesystem;
  fs::create_directories(cmd.out);
  const std::string json_path = (fs::path(cmd.out) / "reproduce.json").string();
  const std::string md_path = (fs::path(cmd.out) / "summary.md").string();
  for (const auto& p : {json_path, md_path})
    if (!cmd.force && fs::exists(p)) throw interplay::InputError(p + ": exists; not overwritten (pass --force to replace it)");
  interplay::ReproduceOptions options;
  if (!cmd.scenes.empty()) options.scenes = cmd.scenes;
  options.seeds = cmd.seeds;
  options.experiment.filter = filterConfig(cmd.config, cmd.particles, cmd.threads);
  const auto t0 = std::chrono::steady_clock::now();
  options.progress = [&](const std::string& what, double f) { progressBar(what, f, t0); };
  const interplay::ReproduceResult r = interplay::reproduce(options);
  writeFileOnce(json_path, r.json, true);
  writeFileOnce(md_path, r.summary_md, true);
  std::cout << r.summary_md << "\nwrote " << json_path << "\nwrote " << md_path << "\n";
  if (cmd.plots) plot(json_path, cmd.out);
  return 0;
}

struct DemoCommand {
  std::string out = "out/demo";
  bool out_given = false;
  std::uint64_t seed = 1;
  bool force = false;
};

int runDemo(const DemoCommand& cmd) {
  namespace fs = std::filesystem;
  const std::string json_path = (fs::path(cmd.out) / "reproduce.json").string();
  const std::string csv_path = (fs::path(cmd.out) / "scene1_tracks.csv").string();
  const std::string sidecar_path = (fs::path(cmd.out) / "scene1_tracks.json").string();
  const std::string page_path = (fs::path(cmd.out) / "scene1.html").string();
  for (const auto& p : {json_path, csv_path, sidecar_path, page_path})
    if (cmd.out_given && !cmd.force && fs::exists(p))
      throw interplay::InputError(p + ": exists; not overwritten (pass --force to replace it)");
  fs::create_directories(cmd.out);
  const interplay::SimScene scene = interplay::paperScene("scene1", cmd.seed);
  std::cout << "interplay demo: the paper's scene 1 on the built-in 4-way intersection (seed " << cmd.seed << ")\n"
            << scene.description << "\n\n";
  const interplay::Map map = interplay::loadBuiltinMap(scene.map);
  const interplay::SimResult sim = interplay::simulate(map, scene);
  interplay::ExperimentOptions eo;
  eo.filter = filterConfig("", 1000, 0);
  eo.filter.seed = cmd.seed;
  std::map<std::string, interplay::ExperimentRun> runs;
  const std::vector<std::string> models{"interactive", "map-based", "ctrv", "cv"};
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t m = 0; m < models.size(); ++m) {
    progressBar(models[m], static_cast<double>(m) / static_cast<double>(models.size()), t0);
    runs.emplace(models[m], interplay::runExperiment(map, sim, models[m], eo));
  }
  progressBar("done", 1.0, t0);
  std::printf("\nV0's route probabilities (left / straight / right), every second:\n  t [s]   interactive            map-based\n");
  const auto& ri = runs.at("interactive");
  const auto& rm = runs.at("map-based");
  for (std::size_t i = 0; i < ri.times_s.size(); i += 5) {
    auto triple = [&](const interplay::ExperimentRun& r) {
      char buf[64];
      if (r.route_count[i] == 0) return std::string("   (not measured)    ");
      std::snprintf(buf, sizeof buf, "%.2f / %.2f / %.2f", r.route_probability.at("left")[i], r.route_probability.at("straight")[i],
                    r.route_probability.at("right")[i]);
      return std::string(buf);
    };
    std::printf("  %5.1f   %s     %s\n", ri.times_s[i], triple(ri).c_str(), triple(rm).c_str());
  }
  std::printf("\nV0's weighted prediction error (eq. 8), mean over predictions every 1 s:\n  model          3 s      5 s      10 s\n");
  for (const auto& model : models) {
    std::printf("  %-12s", model.c_str());
    for (int h : {3, 5, 10}) {
      const auto& e = runs.at(model).weighted_error_m;
      const auto it = e.find(h);
      double s = 0.0;
      if (it != e.end() && !it->second.empty()) {
        for (double x : it->second) s += x;
        std::printf(" %6.2f m", s / static_cast<double>(it->second.size()));
      } else {
        std::printf("      –  ");
      }
    }
    std::printf("\n");
  }
  std::printf("\nThe paper's claims on this seed:\n");
  for (const auto& c : interplay::paperCriteria(map, sim, runs))
    std::printf("  [%s] %s (%s)\n", c.passed ? "yes" : " no", c.name.c_str(), c.detail.c_str());
  interplay::ReproduceOptions ro;
  ro.scenes = {"scene1"};
  ro.seeds = 1;
  ro.experiment = eo;
  const interplay::ReproduceResult r = interplay::reproduce(ro);
  writeFileOnce(json_path, r.json, true);
  std::cout << "\nwrote " << json_path << "\n";
  plot(json_path, cmd.out);
  // The replay page, from the recording as any user would make it: `interplay view --map
  // builtin:intersection4 --tracks scene1_tracks.csv --every 0.2 --out scene1.html`.
  interplay::writeInteractionCsv(sim, csv_path);
  interplay::writeSidecarJson(sim, sidecar_path);
  interplay::EvalOptions view_options;
  view_options.filter = eo.filter;
  view_options.models = {"interactive", "map-based", "ctrv"};
  view_options.progress = interplay::cli::replayProgressBar();
  interplay::cli::writeViewPage(std::make_shared<const interplay::Map>(map), "builtin:" + scene.map,
                                interplay::cli::loadTracks(csv_path), view_options, 3.0, 0.2, page_path);
  std::cout << "wrote " << csv_path << " (and its true routes, " << sidecar_path << ")\n";
  interplay::cli::printWrittenPages({page_path});
  return 0;
}

int runMap(const MapCommand& cmd) {
  interplay::MapLoadOptions options;
  if (!cmd.origin.empty()) std::tie(options.origin_lat_deg, options.origin_lon_deg) = parseOrigin(cmd.origin);
  if (!(cmd.horizon_m > 0.0) || !std::isfinite(cmd.horizon_m))
    throw interplay::InputError("--horizon must be a positive number of metres");
  const std::string spec = cmd.map.empty() ? "builtin:" + interplay::builtinMapNames().front() : cmd.map;
  const auto t0 = std::chrono::steady_clock::now();
  const interplay::Map map = interplay::loadMap(spec, options);
  const auto t1 = std::chrono::steady_clock::now();
  interplay::RouteSearchOptions routes;
  routes.horizon_m = cmd.horizon_m;
  interplay::MapSummary summary = interplay::summarizeMap(map, routes);
  summary.load_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  if (!cmd.svg.empty()) writeFileOnce(cmd.svg, interplay::mapToSvg(map), cmd.force);
  if (cmd.json) {
    std::cout << interplay::toJson(summary) << "\n";
  } else {
    std::cout << interplay::toText(summary);
    if (!cmd.svg.empty()) std::cout << "  drawing          " << cmd.svg << "\n";
  }
  return 0;
}

// " (rank R)" under mpirun with more than one rank.
std::string rankSuffix() {
  return interplay::cluster::size() > 1 ? " (rank " + std::to_string(interplay::cluster::rank()) + ")" : std::string();
}

// An error that ends this rank ends every rank: the others would wait for it forever.
int failed() {
  if (interplay::cluster::size() > 1) {
    std::cerr.flush();
    interplay::cluster::abortRun(1);
  }
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  // MPI ranks under mpirun/srun (docs/cluster.md); one process otherwise.
  const interplay::cluster::Session cluster_session(argc, argv);
  CLI::App app{
      "interplay: interaction-aware probabilistic behaviour prediction for urban intersections and\n"
      "roundabouts (after Schulz et al., IROS 2018)."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "interplay 0.1.0");

  MapCommand map_cmd;
  CLI::App* map = app.add_subcommand(
      "map", "Load a map (Lanelet2 OSM, interplay JSON or built-in), check it and summarise lanes, conflicts,\n"
             "routes and rules; optionally draw it as SVG.");
  std::string builtin_list;
  for (const auto& n : interplay::builtinMapNames()) builtin_list += (builtin_list.empty() ? "" : ", ") + n;
  map->add_option("--map", map_cmd.map,
                  "Map file (.osm or .json) or builtin:NAME (" + builtin_list + "); default builtin:" +
                      interplay::builtinMapNames().front());
  map->add_option("--origin", map_cmd.origin,
                  "LAT,LON origin of the UTM projection for OSM maps (default 0,0, the INTERACTION convention)");
  map->add_option("--horizon", map_cmd.horizon_m, "Route search horizon l_H in metres (default 30)");
  map->add_flag("--json", map_cmd.json, "Print one JSON object instead of text");
  map->add_option("--svg", map_cmd.svg, "Draw lanes, conflict areas and stop/yield lines to this SVG file");
  map->add_flag("--force", map_cmd.force, "Overwrite the --svg file if it exists");

  ReproduceCommand rep_cmd;
  CLI::App* rep = app.add_subcommand(
      "reproduce", "Run the paper's experiments on simulated scenes (scene1, scene1b, scene2, tjunction, roundabout) with\n"
                   "the interactive, map-based, lane-cv, CTRV and CV models over N seeds; write reproduce.json, summary.md and plots.");
  rep->add_option("--out", rep_cmd.out, "Output folder (created if missing)")->required();
  rep->add_option("--seeds", rep_cmd.seeds, "Seeds per scene (default 20)")->check(CLI::PositiveNumber);
  rep->add_option("--scenes", rep_cmd.scenes, "Comma-separated subset of the scenes")->delimiter(',');
  rep->add_option("--particles", rep_cmd.particles, "Particles N (default 1000)")->check(CLI::PositiveNumber);
  rep->add_option("--threads", rep_cmd.threads, "Worker threads (default: all cores)");
  rep->add_option("--config", rep_cmd.config,
                  "Filter configuration JSON (default: the paper preset with R = 0.5 m, 0.1 rad, 0.5 m/s for the precise simulated sensor)");
  rep->add_flag("--force", rep_cmd.force, "Overwrite reproduce.json and summary.md in the output folder");
  rep->add_flag("!--no-plots", rep_cmd.plots, "Do not draw the PNG plots");

  DemoCommand demo_cmd;
  CLI::App* demo = app.add_subcommand(
      "demo", "Scene 1 of the paper end to end: V0's route probabilities for the interactive and map-based models, the\n"
              "prediction errors of all models, the paper's claims, plots, the scene's tracks and its replay page\n"
              "(scene1.html, see `interplay view`). Needs nothing outside the repository.");
  demo->add_option("--out", demo_cmd.out, "Output folder (default out/demo, overwritten on every run)")
      ->each([&](const std::string&) { demo_cmd.out_given = true; });
  demo->add_option("--seed", demo_cmd.seed, "Scene and filter seed (default 1)");
  demo->add_flag("--force", demo_cmd.force, "Overwrite the files in a given --out folder");

  interplay::cli::EvalCommand eval_cmd;
  CLI::App* eval = interplay::cli::addEvalCommand(app, eval_cmd);
  interplay::cli::FitCommand fit_cmd;
  CLI::App* fit = interplay::cli::addFitCommand(app, fit_cmd);
  fit_cmd.groups = interplay::cli::fitGroupsFromArgs(argc, argv, fit_cmd.map_pending);
  const auto scale = interplay::cli::addScaleCommand(app);
  const auto view = interplay::cli::addViewCommand(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (*map) return runMap(map_cmd);
    if (*rep) return runReproduce(rep_cmd);
    if (*demo) return runDemo(demo_cmd);
    if (*eval) return interplay::cli::runEval(eval_cmd);
    if (*fit) return interplay::cli::runFit(fit_cmd);
    if (const int rc = scale(); rc >= 0) return rc;
    if (const int rc = view(); rc >= 0) return rc;
  } catch (const interplay::Error& e) {
    std::cerr << "interplay: " << e.what() << rankSuffix() << "\n";
    return failed();
  } catch (const std::exception& e) {
    std::cerr << "interplay: unexpected error: " << e.what() << rankSuffix() << "\n";
    return failed();
  }
  return 0;
}
