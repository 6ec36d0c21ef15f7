#include "scale_command.hpp"

#include "cli_common.hpp"
#include "interplay/cluster/cluster.hpp"
#include "interplay/error.hpp"
#include "interplay/sim/scaling.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <optional>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace interplay::cli {

namespace {

struct ScaleCommand {
  ScaleOptions options;
  std::string json, csv, plot, markdown;
  bool progress = true;
  bool force = false;
  bool cap_given = false;
};

// The JSON the plot script reads: --json, or one next to the plot when --json was not given.
std::string plotJsonPath(const ScaleCommand& cmd) { return cmd.json.empty() ? cmd.plot + ".json" : cmd.json; }

// Every file the run would write, checked before the study so that a refusal costs nothing.
void refuseExistingOutputs(const ScaleCommand& cmd) {
  if (cmd.force) return;
  std::vector<std::string> outputs{cmd.json, cmd.csv, cmd.markdown, cmd.plot};
  if (!cmd.plot.empty()) outputs.push_back(plotJsonPath(cmd));
  for (const std::string& p : outputs)
    if (!p.empty() && std::filesystem::exists(p))
      throw InputError(p + ": exists; not overwritten (pass --force to replace it)");
}

void writeFile(const std::string& path, const std::string& content) { writeFileOnce(path, content, true); }

void progressBar(std::size_t done, std::size_t total, const ScaleResult& next) {
  constexpr std::size_t kWidth = 30;
  const std::size_t filled = total > 0 ? done * kWidth / total : kWidth;
  std::ostringstream os;
  os << "\r[" << std::string(filled, '=') << std::string(kWidth - filled, ' ') << "] " << done << "/" << total;
  if (done < total) os << "  K=" << next.agents << " N=" << next.particles << " threads=" << next.threads << "     ";
  else os << "  done" << std::string(30, ' ') << "\n";
  std::cerr << os.str() << std::flush;
}

// Under mpirun: every rank runs whole configurations (balanced by K x N), rank 0 puts the study
// together in its order (docs/cluster.md). Every configuration runs: the cap skips by the timings
// in order. The report is rank 0's; the other ranks get an empty one.
ScaleReport runSpread(const ScaleCommand& cmd) {
  const auto t0 = std::chrono::steady_clock::now();
  ScaleOptions o = cmd.options;
  if (cmd.cap_given && o.cap_ms > 0.0)
    throw InputError("scale: under mpirun every configuration runs; --cap-ms needs the timings in order (give --cap-ms 0 or run alone)");
  o.cap_ms = 0.0;
  const std::vector<ScaleConfig> configs = scaleConfigurations(o);
  std::vector<double> costs;
  for (const ScaleConfig& c : configs) costs.push_back(static_cast<double>(c.agents) * static_cast<double>(c.particles));
  const std::vector<std::size_t> mine = cluster::itemsOf(cluster::assignByCost(costs, cluster::size()), cluster::rank());
  const bool bar = cmd.progress && cluster::isRoot();
  if (cluster::isRoot())
    std::cerr << "interplay scale: " << configs.size() << " configurations on " << cluster::size()
              << " ranks; every one runs (no --cap-ms skips under mpirun)\n";
  nlohmann::json bundle = nlohmann::json::array();
  for (std::size_t k = 0; k < mine.size(); ++k) {
    const ScaleConfig& c = configs[mine[k]];
    cluster::reportProgress(k);
    ScaleResult next;
    next.agents = c.agents;
    next.particles = c.particles;
    next.threads = c.threads;
    if (bar) progressBar(static_cast<std::size_t>(cluster::progressDone()), configs.size(), next);
    const std::string bytes = scaleResultBytes(runScaleConfig(o, c.agents, c.particles, c.threads));
    bundle.push_back({{"i", mine[k]}, {"result", nlohmann::json::binary({bytes.begin(), bytes.end()})}});
  }
  cluster::reportProgress(mine.size());
  const std::vector<std::uint8_t> mine_bytes = nlohmann::json::to_cbor(bundle);
  std::uint64_t shown = 0;
  const std::vector<std::string> all = cluster::gatherOnRoot({mine_bytes.begin(), mine_bytes.end()}, [&](std::uint64_t done) {
    if (bar && done != shown && done < configs.size()) progressBar(static_cast<std::size_t>(done), configs.size(), ScaleResult{});
    shown = done;
  });
  if (!cluster::isRoot()) return {};
  if (bar) progressBar(configs.size(), configs.size(), ScaleResult{});
  std::vector<std::optional<ScaleResult>> results(configs.size());
  for (std::size_t r = 0; r < all.size(); ++r) {
    const std::string what = "the results of rank " + std::to_string(r);
    nlohmann::json j;
    try {
      j = nlohmann::json::from_cbor(all[r].begin(), all[r].end());
    } catch (const nlohmann::json::exception& e) {
      throw Error(what + ": not readable (" + e.what() + ")");
    }
    for (const nlohmann::json& item : j) {
      const auto i = item.at("i").get<std::size_t>();
      const auto& b = item.at("result").get_binary();
      if (i >= results.size()) throw Error(what + ": configuration " + std::to_string(i) + " of " + std::to_string(results.size()));
      results[i] = parseScaleResult(std::string_view(reinterpret_cast<const char*>(b.data()), b.size()), what);
    }
  }
  std::vector<ScaleResult> ordered;
  for (std::size_t i = 0; i < results.size(); ++i) {
    if (!results[i]) throw Error("scale: no rank sent configuration " + std::to_string(i) + " (internal error)");
    ordered.push_back(std::move(*results[i]));
  }
  return assembleScaleReport(o, std::move(ordered), std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

int run(const ScaleCommand& cmd) {
  refuseExistingOutputs(cmd);
  const bool spread = cluster::size() > 1;
  const ScaleReport rep = spread ? runSpread(cmd) : runScaleStudy(cmd.options, cmd.progress ? ScaleProgress(progressBar) : ScaleProgress{});
  if (!cluster::isRoot()) return 0;
  std::cout << toMarkdown(rep);
  std::cout << "wall time " << rep.wall_s << " s, " << rep.hardware_threads << " hardware threads, budget "
            << rep.dt_s * 1e3 << " ms per step\n";
  if (!cmd.json.empty()) writeFile(cmd.json, toJson(rep) + "\n");
  if (!cmd.csv.empty()) writeFile(cmd.csv, toCsv(rep));
  if (!cmd.markdown.empty()) writeFile(cmd.markdown, toMarkdown(rep));
  if (!cmd.plot.empty()) {
    // The plot reads the JSON; write it next to the plot when --json was not given.
    const std::string json_path = plotJsonPath(cmd);
    if (cmd.json.empty()) writeFile(json_path, toJson(rep) + "\n");
    if (std::system("/usr/bin/python3 -c 'import matplotlib' > /dev/null 2>&1") != 0) {
      std::cerr << "interplay scale: warning: plot skipped: /usr/bin/python3 with matplotlib not found "
                   "(apt-get install python3-matplotlib)\n";
    } else {
      const std::string c = "/usr/bin/python3 '" INTERPLAY_PLOT_SCALE_SCRIPT "' '" + json_path + "' --out '" + cmd.plot + "'";
      if (std::system(c.c_str()) != 0) std::cerr << "interplay scale: warning: plot failed: " << c << "\n";
    }
  }
  return 0;
}

}  // namespace

std::function<int()> addScaleCommand(CLI::App& app) {
  auto cmd = std::make_shared<ScaleCommand>();
  CLI::App* sc = app.add_subcommand(
      "scale", "Scaling study: for each (K agents, N particles, threads) run S filter steps and predictions on a built-in\n"
               "map and report ms per step (median, p90), updates/s, ESS, combinations, speed-up and the 0.2 s budget.");
  ScaleOptions& o = cmd->options;
  sc->add_option("--agents", o.agents, "Comma-separated K values (default 1,2,4,8,16,32,64)")->delimiter(',');
  sc->add_option("--particles", o.particles, "Comma-separated N values (default 100,1000,10000,100000)")->delimiter(',');
  sc->add_option("--threads", o.threads, "Comma-separated thread counts (default 1,2)")->delimiter(',');
  sc->add_option("--steps", o.steps, "Timed filter steps S per configuration (default 10)")->check(CLI::PositiveNumber);
  sc->add_option("--map", o.map, "Built-in map (default grid: 3 x 3 intersections)");
  sc->add_option("--preset", o.preset, "Filter preset (default paper)");
  sc->add_option("--horizon", o.horizon_s, "Prediction horizon T in s (default 10)");
  sc->add_option("--predictions", o.predictions, "Timed predictions per configuration (default 3)");
  sc->add_option("--max-combinations", o.max_combinations, "Roll out at most this many combinations (default 32; 0 = all)");
  sc->add_option("--min-probability", o.min_probability, "Do not roll out combinations below this (default 0)");
  sc->add_option("--cap-ms", o.cap_ms,
                 "Skip configurations estimated above this many ms per step (default 4000; 0 = never; under mpirun: 0)")
      ->each([cmd](const std::string&) { cmd->cap_given = true; });
  sc->add_option("--seed", o.seed, "Filter seed (default 1)");
  sc->add_option("--json", cmd->json, "Write the results as JSON");
  sc->add_option("--csv", cmd->csv, "Write the results as CSV");
  sc->add_option("--markdown", cmd->markdown, "Write the results table as Markdown");
  sc->add_option("--plot", cmd->plot, "Draw ms per step against N for each K (PNG; needs /usr/bin/python3 with matplotlib)");
  sc->add_flag("--force", cmd->force, "Overwrite the --json, --csv, --markdown and --plot files (and the plot's JSON) if they exist");
  sc->add_flag("!--no-progress", cmd->progress, "No progress bar on stderr");
  return [sc, cmd]() -> int { return *sc ? run(*cmd) : -1; };
}

}  // namespace interplay::cli
