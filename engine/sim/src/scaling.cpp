#include "interplay/sim/scaling.hpp"

#include "interplay/error.hpp"
#include "interplay/eval/metrics.hpp"
#include "interplay/filter/config.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/predict/scene_predictor.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <thread>

namespace interplay {

namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }


constexpr double kSlotSpacing_m = 20.0;   // vehicles on one approach lane are this far apart
constexpr double kFirstSlot_m = 12.0;     // the first one this far before the lane's end
constexpr std::size_t kSlotsPerLane = 4;

}  // namespace

ScaleScene::ScaleScene(std::shared_ptr<const Map> map, std::size_t agents) : map_(std::move(map)) {
  if (!map_) throw InputError("ScaleScene: no map");
  // Approach lanes (several successors), nearest to the centre of the map's extent first.
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const Lane& l : map_->lanes())
    for (const Vec2& p : l.centerline.points()) {
      x0 = std::min(x0, p.x());
      x1 = std::max(x1, p.x());
      y0 = std::min(y0, p.y());
      y1 = std::max(y1, p.y());
    }
  const Vec2 centre(0.5 * (x0 + x1), 0.5 * (y0 + y1));
  std::vector<LaneIndex> approaches;
  for (LaneIndex l = 0; l < map_->lanes().size(); ++l)
    if (map_->lane(l).successors.size() >= 2) approaches.push_back(l);
  std::stable_sort(approaches.begin(), approaches.end(), [&](LaneIndex a, LaneIndex b) {
    const double da = (map_->lane(a).centerline.back() - centre).norm(), db = (map_->lane(b).centerline.back() - centre).norm();
    if (std::abs(da - db) > 1e-6) return da < db;
    return map_->lane(a).id < map_->lane(b).id;
  });
  for (std::size_t slot = 0; slot < kSlotsPerLane && vehicles_.size() < agents; ++slot)
    for (LaneIndex l : approaches) {
      if (vehicles_.size() >= agents) break;
      const Lane& lane = map_->lane(l);
      const double s0 = lane.length() - kFirstSlot_m - kSlotSpacing_m * static_cast<double>(slot);
      if (s0 < 3.0) continue;
      const std::size_t q = vehicles_.size();
      // The route: this lane, then successors chosen by the vehicle's index, 250 m on.
      std::vector<LaneIndex> lanes{l};
      double length = lane.length();
      for (std::size_t hop = 0; length < s0 + 250.0 && hop < 32; ++hop) {
        const auto& succ = map_->lane(lanes.back()).successors;
        if (succ.empty()) break;
        const LaneIndex next = succ[(q + hop) % succ.size()];
        lanes.push_back(next);
        length += map_->lane(next).length();
      }
      Vehicle v;
      v.route = makeRoute(*map_, std::move(lanes), s0);
      v.s0 = s0;
      v.v = 7.0 + static_cast<double>(q % 5);  // 7 .. 11 m/s
      vehicles_.push_back(std::move(v));
    }
  if (vehicles_.size() < agents)
    throw InputError("ScaleScene: map '" + map_->source() + "' has room for " + std::to_string(vehicles_.size()) +
                     " vehicles, " + std::to_string(agents) + " asked for");
}

std::vector<Measurement> ScaleScene::measurements(double t_s) const {
  std::vector<Measurement> out;
  out.reserve(vehicles_.size());
  for (std::size_t q = 0; q < vehicles_.size(); ++q) {
    const Vehicle& v = vehicles_[q];
    const double s = std::min(v.s0 + v.v * t_s, v.route.length());
    const Vec2 p = v.route.path.pointAt(s);
    out.push_back({static_cast<AgentId>(q + 1), p.x(), p.y(), v.route.path.headingAt(s), v.v});
  }
  return out;
}

ScaleResult runScaleConfig(const ScaleOptions& o, std::size_t agents, std::size_t particles, unsigned threads) {
  const auto t_start = Clock::now();
  ScaleResult r;
  r.agents = agents;
  r.particles = particles;
  r.threads = threads;
  auto map = std::make_shared<const Map>(loadBuiltinMap(o.map));
  const ScaleScene scene(map, agents);
  FilterConfig cfg = preset(o.preset);
  cfg.particles = particles;
  cfg.threads = threads;
  cfg.seed = o.seed;
  ScenePredictor predictor(map, cfg);
  const double dt = cfg.action.dt_s;
  predictor.update(0.0, scene.measurements(0.0));  // initialisation, not timed
  std::vector<double> filter_ms, ess, predict_ms, hyp, prop, wei, res, other;
  for (std::size_t k = 1; k <= o.steps; ++k) {
    const double t = dt * static_cast<double>(k);
    const auto t0 = Clock::now();
    predictor.update(t, scene.measurements(t));
    filter_ms.push_back(msSince(t0));
    const FilterDiagnostics& d = predictor.filter().diagnostics();
    ess.push_back(d.ess);
    hyp.push_back(d.ms_hypotheses);
    prop.push_back(d.ms_propagate);
    wei.push_back(d.ms_weight);
    res.push_back(d.ms_resample);
    other.push_back(std::max(0.0, d.ms_total - d.ms_hypotheses - d.ms_propagate - d.ms_weight - d.ms_resample));
  }
  PredictOptions po;
  po.horizon_s = o.horizon_s;
  po.max_combinations = o.max_combinations;
  po.min_probability = o.min_probability;
  for (std::size_t k = 0; k < o.predictions; ++k) {
    const auto t0 = Clock::now();
    const ScenePrediction p = predictor.predict(po);
    predict_ms.push_back(msSince(t0));
    r.combinations_total = p.combinations_total;
    r.combinations_rolled = p.combinations.size();
    r.pruned_probability = p.pruned_probability;
  }
  r.filter_ms_median = quantile(filter_ms, 0.5);
  r.filter_ms_p90 = quantile(filter_ms, 0.9);
  r.predict_ms_median = quantile(predict_ms, 0.5);
  r.predict_ms_p90 = quantile(predict_ms, 0.9);
  r.ess_median = quantile(ess, 0.5);
  r.ms_hypotheses = quantile(hyp, 0.5);
  r.ms_propagate = quantile(prop, 0.5);
  r.ms_weight = quantile(wei, 0.5);
  r.ms_resample = quantile(res, 0.5);
  r.ms_other = quantile(other, 0.5);
  r.updates_per_s = r.filter_ms_median > 0.0
                        ? static_cast<double>(agents * particles) / (r.filter_ms_median * 1e-3)
                        : 0.0;
  const kernels::SceneTables& t = predictor.filter().tables();
  std::size_t routes = 0, related = 0;
  if (t.related_begin.size() == t.routes.size() + 1)
    for (std::size_t q = 0; q < t.routes.size(); ++q) {
      ++routes;
      related += t.related_begin[q + 1] - t.related_begin[q];
    }
  r.related_mean = routes > 0 ? static_cast<double>(related) / static_cast<double>(routes) : 0.0;
  r.fits_budget = r.filter_ms_median + r.predict_ms_median <= dt * 1e3;
  r.wall_s = msSince(t_start) * 1e-3;
  return r;
}

namespace {

void checkScaleOptions(const ScaleOptions& o) {
  if (o.agents.empty() || o.particles.empty() || o.threads.empty())
    throw InputError("scale: the agent, particle and thread lists must not be empty");
  for (std::size_t k : o.agents)
    if (k == 0 || k > kernels::kMaxAgents)
      throw InputError("scale: agents must be in 1.." + std::to_string(kernels::kMaxAgents) + ", got " + std::to_string(k));
  for (std::size_t n : o.particles)
    if (n == 0) throw InputError("scale: particles must be positive");
  for (unsigned t : o.threads)
    if (t == 0) throw InputError("scale: threads must be positive");
  if (o.steps == 0) throw InputError("scale: steps must be positive");
  if (!(o.horizon_s > 0.0)) throw InputError("scale: the prediction horizon must be positive");
  (void)loadBuiltinMap(o.map);  // unknown names fail here, before any work
  (void)preset(o.preset);
}

// Speed-ups against the 1-thread run of the same (K, N).
void addSpeedups(std::vector<ScaleResult>& results) {
  for (ScaleResult& r : results) {
    if (r.skipped) continue;
    for (const ScaleResult& one : results)
      if (!one.skipped && one.threads == 1 && one.agents == r.agents && one.particles == r.particles) {
        r.speedup_filter = r.filter_ms_median > 0.0 ? one.filter_ms_median / r.filter_ms_median : 0.0;
        const double a = one.filter_ms_median + one.predict_ms_median, b = r.filter_ms_median + r.predict_ms_median;
        r.speedup_total = b > 0.0 ? a / b : 0.0;
      }
  }
}

}  // namespace

std::vector<ScaleConfig> scaleConfigurations(const ScaleOptions& o) {
  checkScaleOptions(o);
  auto agents = o.agents, particles = o.particles;
  auto threads = o.threads;
  std::sort(agents.begin(), agents.end());
  std::sort(particles.begin(), particles.end());
  std::sort(threads.begin(), threads.end());
  std::vector<ScaleConfig> out;
  for (std::size_t K : agents)
    for (std::size_t N : particles)
      for (unsigned T : threads) out.push_back({K, N, T});
  return out;
}

ScaleReport assembleScaleReport(const ScaleOptions& o, std::vector<ScaleResult> results, double wall_s) {
  if (o.cap_ms > 0.0)
    throw InputError("scale: a study put together from parts runs every configuration: the cap (--cap-ms) needs the timings in order");
  const std::vector<ScaleConfig> configs = scaleConfigurations(o);
  if (results.size() != configs.size())
    throw InputError("scale: " + std::to_string(results.size()) + " results for " + std::to_string(configs.size()) + " configurations");
  for (std::size_t i = 0; i < configs.size(); ++i)
    if (results[i].agents != configs[i].agents || results[i].particles != configs[i].particles || results[i].threads != configs[i].threads)
      throw InputError("scale: result " + std::to_string(i) + " is not of configuration K=" + std::to_string(configs[i].agents) +
                       " N=" + std::to_string(configs[i].particles) + " threads=" + std::to_string(configs[i].threads));
  ScaleReport rep;
  rep.options = o;
  rep.dt_s = preset(o.preset).action.dt_s;
  rep.hardware_threads = std::thread::hardware_concurrency();
  rep.results = std::move(results);
  addSpeedups(rep.results);
  rep.wall_s = wall_s;
  return rep;
}

std::string scaleResultBytes(const ScaleResult& r) {
  const json j = {{"k", r.agents}, {"n", r.particles}, {"t", r.threads}, {"skipped", r.skipped}, {"why", r.skip_reason},
                  {"v", {r.filter_ms_median, r.filter_ms_p90, r.ms_hypotheses, r.ms_propagate, r.ms_weight, r.ms_resample, r.ms_other,
                         r.predict_ms_median, r.predict_ms_p90, r.updates_per_s, r.ess_median, r.pruned_probability, r.related_mean,
                         r.speedup_filter, r.speedup_total, r.wall_s}},
                  {"c", {r.combinations_total, r.combinations_rolled}}, {"budget", r.fits_budget}};
  const std::vector<std::uint8_t> b = json::to_cbor(j);
  return {b.begin(), b.end()};
}

ScaleResult parseScaleResult(std::string_view bytes, const std::string& what) {
  try {
    const json j = json::from_cbor(bytes.begin(), bytes.end());
    ScaleResult r;
    r.agents = j.at("k").get<std::size_t>();
    r.particles = j.at("n").get<std::size_t>();
    r.threads = j.at("t").get<unsigned>();
    r.skipped = j.at("skipped").get<bool>();
    r.skip_reason = j.at("why").get<std::string>();
    const json& v = j.at("v");
    double* d[] = {&r.filter_ms_median, &r.filter_ms_p90, &r.ms_hypotheses, &r.ms_propagate, &r.ms_weight, &r.ms_resample,
                   &r.ms_other, &r.predict_ms_median, &r.predict_ms_p90, &r.updates_per_s, &r.ess_median, &r.pruned_probability,
                   &r.related_mean, &r.speedup_filter, &r.speedup_total, &r.wall_s};
    if (v.size() != std::size(d)) throw InputError(what + ": a scaling result of " + std::to_string(v.size()) + " values");
    for (std::size_t i = 0; i < std::size(d); ++i) *d[i] = v.at(i).get<double>();
    r.combinations_total = j.at("c").at(0).get<std::size_t>();
    r.combinations_rolled = j.at("c").at(1).get<std::size_t>();
    r.fits_budget = j.at("budget").get<bool>();
    return r;
  } catch (const json::exception& e) {
    throw InputError(what + ": not a readable scaling result (" + e.what() + ")");
  }
}

ScaleReport runScaleStudy(const ScaleOptions& o, const ScaleProgress& progress) {
  checkScaleOptions(o);
  const FilterConfig cfg = preset(o.preset);

  const auto t_start = Clock::now();
  ScaleReport rep;
  rep.options = o;
  rep.dt_s = cfg.action.dt_s;
  rep.hardware_threads = std::thread::hardware_concurrency();
  auto agents = o.agents, particles = o.particles;
  auto threads = o.threads;
  std::sort(agents.begin(), agents.end());
  std::sort(particles.begin(), particles.end());
  std::sort(threads.begin(), threads.end());
  const std::size_t total = agents.size() * particles.size() * threads.size();
  struct Cost {
    std::size_t agents, particles;
    unsigned threads;
    double filter_ms, predict_ms;
  };
  std::vector<Cost> costs;
  for (std::size_t K : agents)
    for (std::size_t N : particles)
      for (unsigned T : threads) {
        ScaleResult next;
        next.agents = K;
        next.particles = N;
        next.threads = T;
        if (progress) progress(rep.results.size(), total, next);
        // Estimate this configuration's step from the nearest measured one with the same threads: the
        // same K at the largest smaller N (the filter scales with N, the pruned prediction does not),
        // else the same N at the largest smaller K (both scale about with K); skip it above the cap.
        // (Skipped configurations count with their estimates, so the estimates chain.)
        const Cost* same_k = nullptr;
        const Cost* same_n = nullptr;
        for (const Cost& m : costs) {
          if (m.threads != T) continue;
          if (m.agents == K && m.particles < N && (!same_k || m.particles > same_k->particles)) same_k = &m;
          if (m.particles == N && m.agents < K && (!same_n || m.agents > same_n->agents)) same_n = &m;
        }
        Cost est{K, N, T, 0.0, 0.0};
        if (same_k != nullptr) {
          est.filter_ms = same_k->filter_ms * static_cast<double>(N) / static_cast<double>(same_k->particles);
          est.predict_ms = same_k->predict_ms;
        } else if (same_n != nullptr) {
          const double f = static_cast<double>(K) / static_cast<double>(same_n->agents);
          est.filter_ms = same_n->filter_ms * f;
          est.predict_ms = same_n->predict_ms * f;
        }
        const double estimate = est.filter_ms + est.predict_ms;
        if (o.cap_ms > 0.0 && estimate > o.cap_ms) {
          next.skipped = true;
          std::ostringstream why;
          why << "estimated " << std::fixed << std::setprecision(0) << estimate << " ms per step > cap " << o.cap_ms << " ms";
          next.skip_reason = why.str();
          rep.results.push_back(next);
          costs.push_back(est);
          continue;
        }
        rep.results.push_back(runScaleConfig(o, K, N, T));
        const ScaleResult& done = rep.results.back();
        costs.push_back({K, N, T, done.filter_ms_median, done.predict_ms_median});
      }
  addSpeedups(rep.results);
  if (progress) progress(total, total, ScaleResult{});
  rep.wall_s = msSince(t_start) * 1e-3;
  return rep;
}

std::string toJson(const ScaleReport& rep) {
  json j;
  const ScaleOptions& o = rep.options;
  j["options"] = {{"agents", o.agents},       {"particles", o.particles},
                  {"threads", o.threads},     {"steps", o.steps},
                  {"map", o.map},             {"preset", o.preset},
                  {"horizon_s", o.horizon_s}, {"predictions", o.predictions},
                  {"max_combinations", o.max_combinations}, {"min_probability", o.min_probability},
                  {"cap_ms", o.cap_ms},       {"seed", o.seed}};
  j["dt_s"] = rep.dt_s;
  j["budget_ms"] = rep.dt_s * 1e3;
  j["hardware_threads"] = rep.hardware_threads;
  j["wall_s"] = rep.wall_s;
  j["results"] = json::array();
  for (const ScaleResult& r : rep.results) {
    json e = {{"agents", r.agents}, {"particles", r.particles}, {"threads", r.threads}, {"skipped", r.skipped}};
    if (r.skipped) {
      e["skip_reason"] = r.skip_reason;
    } else {
      e.update({{"filter_ms_median", r.filter_ms_median},
                {"filter_ms_p90", r.filter_ms_p90},
                {"filter_phases_ms_median", {{"hypotheses", r.ms_hypotheses}, {"propagate", r.ms_propagate},
                                             {"weight", r.ms_weight}, {"resample", r.ms_resample},
                                             {"other", r.ms_other}}},
                {"predict_ms_median", r.predict_ms_median},
                {"predict_ms_p90", r.predict_ms_p90},
                {"agent_particle_updates_per_s", r.updates_per_s},
                {"ess_median", r.ess_median},
                {"combinations_total", r.combinations_total},
                {"combinations_rolled_out", r.combinations_rolled},
                {"pruned_probability", r.pruned_probability},
                {"related_agents_mean", r.related_mean},
                {"speedup_filter", r.speedup_filter},
                {"speedup_total", r.speedup_total},
                {"fits_budget", r.fits_budget},
                {"wall_s", r.wall_s}});
    }
    j["results"].push_back(std::move(e));
  }
  return j.dump(2);
}

std::string toCsv(const ScaleReport& rep) {
  std::ostringstream os;
  os << "agents,particles,threads,skipped,filter_ms_median,filter_ms_p90,predict_ms_median,predict_ms_p90,"
        "agent_particle_updates_per_s,ess_median,combinations_total,combinations_rolled_out,pruned_probability,"
        "related_agents_mean,speedup_filter,speedup_total,fits_budget,wall_s,ms_hypotheses,ms_propagate,ms_weight,"
        "ms_resample,ms_other\n";
  os << std::setprecision(6);
  for (const ScaleResult& r : rep.results) {
    os << r.agents << ',' << r.particles << ',' << r.threads << ',' << (r.skipped ? 1 : 0);
    if (r.skipped) {
      os << std::string(19, ',') << '\n';
      continue;
    }
    os << ',' << r.filter_ms_median << ',' << r.filter_ms_p90 << ',' << r.predict_ms_median << ',' << r.predict_ms_p90
       << ',' << r.updates_per_s << ',' << r.ess_median << ',' << r.combinations_total << ',' << r.combinations_rolled
       << ',' << r.pruned_probability << ',' << r.related_mean << ',' << r.speedup_filter << ',' << r.speedup_total
       << ',' << (r.fits_budget ? 1 : 0) << ',' << r.wall_s << ',' << r.ms_hypotheses << ',' << r.ms_propagate << ','
       << r.ms_weight << ',' << r.ms_resample << ',' << r.ms_other << '\n';
  }
  return os.str();
}

std::string toMarkdown(const ScaleReport& rep) {
  std::ostringstream os;
  os << "| K | N | threads | filter ms (median / p90) | prediction ms (median / p90) | updates/s | ESS | "
        "combinations (rolled / present) | related c | speed-up 1→2 | fits 0.2 s |\n";
  os << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  os << std::fixed;
  for (const ScaleResult& r : rep.results) {
    os << "| " << r.agents << " | " << r.particles << " | " << r.threads << " | ";
    if (r.skipped) {
      os << "skipped (" << r.skip_reason << ") | | | | | | | |\n";
      continue;
    }
    os << std::setprecision(2) << r.filter_ms_median << " / " << r.filter_ms_p90 << " | " << r.predict_ms_median << " / "
       << r.predict_ms_p90 << " | " << std::setprecision(1) << r.updates_per_s / 1e6 << " M | " << std::setprecision(0)
       << r.ess_median << " | " << r.combinations_rolled << " / " << r.combinations_total << " | " << std::setprecision(1)
       << r.related_mean << " | ";
    if (r.threads > 1 && r.speedup_total > 0.0) os << std::setprecision(2) << r.speedup_filter << " / " << r.speedup_total;
    else os << "–";
    os << " | " << (r.fits_budget ? "yes" : "no") << " |\n";
  }
  return os.str();
}

}  // namespace interplay
