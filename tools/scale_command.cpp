#include "scale_command.hpp"

#include "cli_common.hpp"
#include "interplay/error.hpp"
#include "interplay/sim/scaling.hpp"

#include <cstdio>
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

int run(const ScaleCommand& cmd) {
  refuseExistingOutputs(cmd);
  const ScaleReport rep = runScaleStudy(cmd.options, cmd.progress ? ScaleProgress(progressBar) : ScaleProgress{});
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
  sc->add_option("--cap-ms", o.cap_ms, "Skip configurations estimated above this many ms per step (default 4000; 0 = never)");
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
