#include "interplay/sim/reproduce.hpp"

#include "interplay/error.hpp"
#include "interplay/map/json_map.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

namespace interplay {

namespace {

using nlohmann::json;

json numbers(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) {
    if (std::isfinite(x)) a.push_back(x);
    else a.push_back(nullptr);
  }
  return a;
}

json meanStd(const Aggregate& a) { return {{"mean", numbers(a.mean)}, {"std", numbers(a.std)}}; }

std::string fmt(double v, int digits = 2) {
  if (!std::isfinite(v)) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

double mean(const std::vector<double>& v) {
  if (v.empty()) return std::nan("");
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

}  // namespace

std::vector<std::string> modelsForScene(const std::string& scene) {
  std::vector<std::string> m{"interactive", "map-based", "lane-cv", "ctrv", "cv"};
  if (scene == "scene1b") m.insert(m.begin() + 1, "interactive-no-maneuvers");
  return m;
}

ReproduceResult reproduce(const ReproduceOptions& options) {
  if (options.seeds < 1) throw InputError("reproduce: --seeds must be at least 1");
  const auto known = paperSceneNames();
  for (const std::string& s : options.scenes)
    if (std::find(known.begin(), known.end(), s) == known.end()) throw InputError("reproduce: unknown scene '" + s + "'");
  const auto t_start = std::chrono::steady_clock::now();
  ReproduceResult result;
  json root;
  root["seeds"] = options.seeds;
  root["dt_s"] = options.experiment.filter.action.dt_s;
  root["horizons_s"] = options.experiment.horizons_s;
  root["particles"] = options.experiment.filter.particles;
  root["sensor_noise"] = {{"x_m", options.experiment.sensor_noise.x_m}, {"y_m", options.experiment.sensor_noise.y_m},
                          {"theta_rad", options.experiment.sensor_noise.theta_rad}, {"v_mps", options.experiment.sensor_noise.v_mps}};
  root["scenes"] = json::object();
  std::ostringstream md;
  md << "# interplay reproduce\n\n" << options.seeds << " seeds per scene, N = " << options.experiment.filter.particles
     << " particles, dt = " << options.experiment.filter.action.dt_s << " s.\n\n"
     << "## Weighted prediction error of the subject V0 (paper eq. 8), m, mean ± std over seeds\n\n"
     << "| scene | model | 1 s | 3 s | 5 s | 10 s |\n|---|---|---|---|---|---|\n";
  std::ostringstream crit_md;
  crit_md << "\n## The paper's qualitative results (seeds passing)\n\n| scene | claim | seeds | seed 1 |\n|---|---|---|---|\n";

  std::size_t total_runs = 0, done = 0;
  for (const std::string& s : options.scenes) total_runs += modelsForScene(s).size() * static_cast<std::size_t>(options.seeds);
  for (const std::string& scene_name : options.scenes) {
    const auto models = modelsForScene(scene_name);
    std::map<std::string, std::map<std::string, std::vector<std::vector<double>>>> route_series;  // model -> label -> seeds
    std::map<std::string, std::vector<std::vector<double>>> kl_series;
    std::map<std::string, std::map<int, std::vector<double>>> error_per_seed;  // model -> horizon -> seed means
    std::map<std::string, std::vector<double>> times;
    std::map<std::string, std::pair<int, std::string>> crit_counts;  // name -> (passed, seed-1 detail)
    std::vector<std::string> crit_order;
    SimScene first_scene = paperScene(scene_name, 1);
    const Map map = loadBuiltinMap(first_scene.map);
    for (int seed = 1; seed <= options.seeds; ++seed) {
      const SimScene scene = paperScene(scene_name, static_cast<std::uint64_t>(seed));
      const SimResult sim = simulate(map, scene);
      std::map<std::string, ExperimentRun> runs;
      for (const std::string& model : models) {
        ExperimentOptions eo = options.experiment;
        eo.filter.seed = static_cast<std::uint64_t>(seed);
        ExperimentRun run = runExperiment(map, sim, model, eo);
        for (const auto& [label, v] : run.route_probability) route_series[model][label].push_back(v);
        kl_series[model].push_back(run.route_kl);
        for (const auto& [h, v] : run.weighted_error_m) error_per_seed[model][h].push_back(mean(v));
        if (times[model].size() < run.times_s.size()) times[model] = run.times_s;
        ++done;
        if (options.progress)
          options.progress(scene_name + " seed " + std::to_string(seed) + " " + model, static_cast<double>(done) / static_cast<double>(total_runs));
        runs.emplace(model, std::move(run));
      }
      for (CriterionResult& c : paperCriteria(map, sim, runs)) {
        if (!crit_counts.count(c.name)) crit_order.push_back(c.name);
        auto& cc = crit_counts[c.name];
        cc.first += c.passed ? 1 : 0;
        if (seed == 1) cc.second = (c.passed ? "yes: " : "no: ") + c.detail;
        result.criteria.push_back(std::move(c));
      }
    }
    json js;
    js["description"] = first_scene.description;
    js["subject"] = first_scene.subject;
    js["routes"] = {"left", "straight", "right"};
    js["models"] = json::object();
    for (const std::string& model : models) {
      json jm;
      jm["times_s"] = times[model];
      if (model != "ctrv" && model != "cv") {
        jm["route_probability"] = json::object();
        for (const auto& [label, v] : route_series[model]) jm["route_probability"][label] = meanStd(aggregate(v));
        jm["route_kl"] = meanStd(aggregate(kl_series[model]));
      }
      jm["weighted_error_m"] = json::object();
      md << "| " << scene_name << " | " << model;
      std::map<int, std::pair<double, double>> stats;
      for (const auto& [h, seeds] : error_per_seed[model]) {
        std::vector<std::vector<double>> cols;
        for (double x : seeds) cols.push_back({x});
        const Aggregate a = aggregate(cols);
        stats[h] = {a.mean.empty() ? std::nan("") : a.mean[0], a.std.empty() ? std::nan("") : a.std[0]};
        jm["weighted_error_m"][std::to_string(h)] = {{"mean", std::isfinite(stats[h].first) ? json(stats[h].first) : json(nullptr)},
                                                     {"std", std::isfinite(stats[h].second) ? json(stats[h].second) : json(nullptr)}};
      }
      for (int h : {1, 3, 5, 10}) {
        const auto it = stats.find(h);
        md << " | " << (it == stats.end() ? "–" : fmt(it->second.first) + " ± " + fmt(it->second.second));
      }
      md << " |\n";
      js["models"][model] = std::move(jm);
    }
    json jc = json::array();
    for (const std::string& name : crit_order) {
      const auto& cc = crit_counts[name];
      jc.push_back({{"claim", name}, {"seeds_passed", cc.first}, {"seeds", options.seeds}, {"seed1", cc.second}});
      crit_md << "| " << scene_name << " | " << name << " | " << cc.first << " / " << options.seeds << " | " << cc.second << " |\n";
    }
    js["criteria"] = std::move(jc);
    root["scenes"][scene_name] = std::move(js);
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  root["runtime_s"] = result.seconds;
  md << crit_md.str() << "\nWhole run: " << fmt(result.seconds, 1) << " s.\n";
  result.json = root.dump(1);
  result.summary_md = md.str();
  return result;
}

}  // namespace interplay
