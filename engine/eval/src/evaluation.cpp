#include "interplay/eval/evaluation.hpp"

#include "eval_detail.hpp"

#include "interplay/error.hpp"
#include "interplay/eval/interacting.hpp"
#include "interplay/eval/metrics.hpp"
#include "interplay/predict/prediction_io.hpp"
#include "interplay/predict/scene_predictor.hpp"
#include "interplay/routing/lane_matching.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <set>

namespace interplay {

bool eval_detail::isSceneModel(const std::string& name) { return name == "interactive" || name == "map-based"; }

std::string eval_detail::horizonKey(double h) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", h);
  return buf;
}

namespace {

using eval_detail::horizonKey;
using eval_detail::isSceneModel;
using eval_detail::kTimeEps_s;

void checkModelName(const std::string& name) {
  if (isSceneModel(name) || name == "lane-cv" || name == "ctrv" || name == "cv") return;
  throw InputError("eval: unknown model '" + name + "' (the models are: interactive, map-based, lane-cv, ctrv, cv)");
}

std::unique_ptr<Predictor> makeModel(const std::string& name, std::shared_ptr<const Map> map, const EvalOptions& options) {
  checkModelName(name);
  if (isSceneModel(name)) {
    FilterConfig cfg = options.filter;
    cfg.action.interactions = name == "interactive";
    if (name == "map-based") cfg.preset = "map-based";
    return std::make_unique<ScenePredictor>(std::move(map), cfg);
  }
  BaselineConfig b = options.baseline;
  b.dt_s = options.filter.action.dt_s;
  b.agent_timeout_s = options.filter.agent_timeout_s;
  if (name == "lane-cv") {
    LaneCvConfig lc = options.lane_cv;
    lc.route_horizon_m = options.filter.route_horizon_m;
    return makeLaneCv(std::move(map), lc, b);
  }
  return makeBaseline(name == "ctrv" ? BaselineModel::ConstantTurnRateAndVelocity : BaselineModel::ConstantVelocity, b);
}

bool isMultiple(double value, double step) {
  const double k = value / step;
  return k > 0.5 && std::abs(k - std::round(k)) < 1e-6;
}

MetricSet emptySet(std::size_t horizons) {
  MetricSet m;
  for (auto* v : {&m.ml_fde, &m.wrmse, &m.min_ade6, &m.min_fde6, &m.nll, &m.miss}) v->assign(horizons, MeanStat{});
  return m;
}

// One sample's metrics for one model, added to a set.
void addSample(MetricSet& set, const AgentPrediction& pred, std::span<const TrajectoryPoint> truth, double t0,
               const std::vector<double>& horizons) {
  ++set.samples;
  for (std::size_t h = 0; h < horizons.size(); ++h) {
    const double H = horizons[h];
    if (const auto v = mlFde(pred, truth, t0, H)) set.ml_fde[h].add(*v);
    if (const auto v = weightedRmse(pred, truth, t0, H)) set.wrmse[h].add(*v);
    if (const auto v = minAde(pred, truth, t0, H, 6)) set.min_ade6[h].add(*v);
    if (const auto v = minFde(pred, truth, t0, H, 6)) set.min_fde6[h].add(*v);
    if (const auto v = mixtureNll(pred, truth, t0, H)) set.nll[h].add(*v);
    if (const auto v = isMiss(pred, truth, t0, H, 6)) set.miss[h].add(*v ? 1.0 : 0.0);
  }
}


double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Does a hypothesis (lane indices) lie on a true route (lane ids), as a contiguous part of it?
bool onTrueRoute(const Map& map, const Route& hypothesis, const std::vector<LaneId>& truth) {
  if (hypothesis.lanes.empty()) return false;
  const LaneId first = map.lane(hypothesis.lanes.front()).id;
  for (std::size_t start = 0; start < truth.size(); ++start) {
    if (truth[start] != first) continue;
    bool ok = true;
    for (std::size_t k = 0; k < hypothesis.lanes.size() && ok; ++k)
      ok = start + k < truth.size() && truth[start + k] == map.lane(hypothesis.lanes[k]).id;
    if (ok) return true;
  }
  return false;
}

struct Sample {
  const Track* track = nullptr;
  std::size_t track_index = 0;
  bool interacting = false;
};

}  // namespace

// The checks of the options that do not depend on the files.
void checkEvalOptions(const EvalOptions& options) {
  validate(options.filter);
  const double dt = options.filter.action.dt_s;
  if (options.models.empty()) throw InputError("eval: no models given");
  for (const std::string& m : options.models) checkModelName(m);
  if (options.horizons_s.empty()) throw InputError("eval: no horizons given");
  for (double h : options.horizons_s)
    if (!isMultiple(h, dt))
      throw InputError("eval: horizon " + horizonKey(h) + " s is not a positive multiple of the step " + horizonKey(dt) + " s");
  if (!isMultiple(options.sample_period_s, dt))
    throw InputError("eval: the sample period " + horizonKey(options.sample_period_s) +
                     " s is not a positive multiple of the step " + horizonKey(dt) + " s");
  const double max_h = *std::max_element(options.horizons_s.begin(), options.horizons_s.end());
  const std::string interpret_model = options.interpret_model.empty() ? options.models.front() : options.interpret_model;
  if (options.interpret_csv &&
      std::find(options.models.begin(), options.models.end(), interpret_model) == options.models.end())
    throw InputError("eval: the predictions are to come from '" + interpret_model + "', which is not among the models");
  if (options.interpret_csv && max_h < 3.0 - kTimeEps_s)
    throw InputError("eval: the INTERPRET layout needs predictions of 3 s; the longest horizon is " + horizonKey(max_h) + " s");
}

namespace {

std::int64_t stepMs(const EvalOptions& options) { return static_cast<std::int64_t>(std::llround(options.filter.action.dt_s * 1000.0)); }

// The frames of a file (0 without vehicles); throws when its frame period does not divide the step.
std::size_t checkedFrames(const TrackFile& f, std::int64_t step_ms) {
  if (f.vehicles.empty()) return 0;
  if (step_ms % f.frame_period_ms != 0)
    throw InputError(f.path + ": the frame period " + std::to_string(f.frame_period_ms) + " ms does not divide the step " +
                     std::to_string(step_ms) + " ms");
  return static_cast<std::size_t>(f.last_frame - f.first_frame + 1);
}

std::size_t runtimeIndex(const EvalOptions& options) {
  const auto it = std::find(options.models.begin(), options.models.end(), "interactive");
  return it != options.models.end() ? static_cast<std::size_t>(it - options.models.begin()) : 0;
}

// Where a file's replay reports its progress and numbers its INTERPRET cases.
struct FileRun {
  std::size_t frames_done = 0, frames_total = 0, files = 1;
  std::size_t case_id = 0;
};

// Replays one file through fresh models and adds what it finds to `report` (a frame of the
// options' models and horizons).
void evalFile(const std::shared_ptr<const Map>& map, const TrackFile& file, std::size_t fi, const EvalOptions& options,
              EvalReport& report, FileRun& run) {
  const double max_h = *std::max_element(options.horizons_s.begin(), options.horizons_s.end());
  const double min_h = *std::min_element(options.horizons_s.begin(), options.horizons_s.end());
  const std::string interpret_model = options.interpret_model.empty() ? options.models.front() : options.interpret_model;
  const std::size_t runtime_index = runtimeIndex(options);
  // Route match counts come from one scene model (the interactive one when it runs).
  std::size_t route_index = options.models.size();
  if (isSceneModel(options.models[runtime_index])) route_index = runtime_index;
  else
    for (std::size_t m = 0; m < options.models.size() && route_index == options.models.size(); ++m)
      if (isSceneModel(options.models[m])) route_index = m;
  RouteMatchOptions match_options = options.route_match;
  match_options.horizon_m = options.filter.route_horizon_m;
  LaneMatchOptions lane_options;
  lane_options.max_heading_error_rad = options.filter.lane_match_heading_rad;
  lane_options.lateral_margin_m = options.filter.lane_match_margin_m;
  const std::int64_t step_ms = stepMs(options);
  checkedFrames(file, step_ms);
  std::vector<double>& runtime_steps = report.models[runtime_index].update_ms_steps;
  std::size_t& frames_done = run.frames_done;
  const std::size_t frames_total = run.frames_total;
  std::size_t& case_id = run.case_id;

  report.files.push_back(file.path);
  report.vehicle_tracks += file.vehicles.size();
  report.pedestrian_tracks += file.pedestrian_tracks;
  for (const std::string& w : file.warnings) report.warnings.push_back(w);
  if (file.vehicles.empty()) {
    report.warnings.push_back(file.path + ": no vehicle tracks; nothing to evaluate in it");
    return;
  }
  const std::map<AgentId, std::vector<LaneId>>* truth_routes =
      fi >= options.true_routes.size() || options.true_routes[fi].empty() ? nullptr : &options.true_routes[fi];

  // Index: for every timestamp, which (track, point) is there.
  std::map<std::int64_t, std::vector<std::pair<std::size_t, std::size_t>>> at_time;
  std::vector<std::vector<TrajectoryPoint>> truth(file.vehicles.size());
  for (std::size_t t = 0; t < file.vehicles.size(); ++t) {
    truth[t] = file.vehicles[t].trajectory();
    for (std::size_t p = 0; p < file.vehicles[t].points.size(); ++p)
      at_time[file.vehicles[t].points[p].timestamp_ms].emplace_back(t, p);
  }
  const std::int64_t t_first_ms = at_time.begin()->first, t_last_ms = at_time.rbegin()->first;
  // timestamp = frame * period + offset, the same for every row (the reader checks it).
  const TrackPoint& any = file.vehicles.front().points.front();
  const std::int64_t frame_offset_ms = any.timestamp_ms - any.frame_id * file.frame_period_ms;
  const auto sample_ms = static_cast<std::int64_t>(std::llround(options.sample_period_s * 1000.0));

  std::vector<std::unique_ptr<Predictor>> models;
  for (const std::string& m : options.models) models.push_back(makeModel(m, map, options));
  std::vector<const Predictor*> model_views;
  for (const auto& m : models) model_views.push_back(m.get());
  if (options.observer) options.observer->beginFile(fi, file);
  std::set<AgentId> tracked;  // ids the models know

  for (std::int64_t now_ms = t_first_ms; now_ms <= t_last_ms; now_ms += step_ms) {
    const double t = static_cast<double>(now_ms) / 1000.0;
    // Tracks that ended leave every model at once.
    std::vector<Measurement> z;
    std::set<AgentId> present;
    if (const auto it = at_time.find(now_ms); it != at_time.end()) {
      for (const auto& [ti, pi] : it->second) {
        const Track& tr = file.vehicles[ti];
        const TrackPoint& p = tr.points[pi];
        z.push_back({tr.id, p.x, p.y, p.psi_rad, p.speed(), tr.length_m, tr.width_m});
        present.insert(tr.id);
        ++report.measurements;
        if (matchLanes(*map, Vec2(p.x, p.y), p.psi_rad, lane_options).empty()) ++report.measurements_off_map;
      }
    }
    for (auto it = tracked.begin(); it != tracked.end();) {
      const auto tr = std::lower_bound(file.vehicles.begin(), file.vehicles.end(), *it,
                                       [](const Track& a, AgentId id) { return a.id < id; });
      if (tr->points.back().timestamp_ms < now_ms) {
        for (auto& m : models) m->remove(*it);
        it = tracked.erase(it);
      } else {
        ++it;
      }
    }
    if (tracked.empty() && z.empty()) continue;  // nothing in the scene (yet, or any more)
    for (std::size_t m = 0; m < models.size(); ++m) {
      const auto t_update = std::chrono::steady_clock::now();
      models[m]->update(t, z);
      const double ms = msSince(t_update);
      report.models[m].update_ms.add(ms);
      if (const auto* scene = dynamic_cast<const ScenePredictor*>(models[m].get())) {
        const FilterDiagnostics& d = scene->filter().diagnostics();
        if (d.particles > 0 && d.agents > 0) {
          const double n = static_cast<double>(d.particles);
          report.models[m].ess_fraction.add(d.ess / n);
          report.models[m].ess_below_tenth.add(d.ess < 0.1 * n ? 1.0 : 0.0);
          report.models[m].largest_block_agents.add(static_cast<double>(d.largest_block_agents));
        }
      }
      if (m == runtime_index) runtime_steps.push_back(ms);
    }
    if (options.observer) options.observer->updated(t, model_views);
    for (const AgentId id : present) tracked.insert(id);
    report.agents_step_sum += static_cast<double>(tracked.size());
    ++report.steps;

    // Samples: every sample period, vehicles present now and tracked long enough, with truth
    // reaching at least the shortest horizon.
    if ((now_ms - t_first_ms) % sample_ms == 0) {
      std::vector<Sample> samples;
      if (const auto it = at_time.find(now_ms); it != at_time.end())
        for (const auto& [ti, pi] : it->second) {
          const Track& tr = file.vehicles[ti];
          if (t - tr.startS() < options.min_tracked_s - kTimeEps_s) continue;
          if (tr.endS() < t + min_h - kTimeEps_s) continue;
          samples.push_back({&tr, ti, false});
        }
      if (!samples.empty()) {
        // The interacting subset: another vehicle's true future path within the distance of
        // this one's, over (t0, t0 + longest horizon].
        auto futureOf = [&](std::size_t ti) {
          const std::vector<TrajectoryPoint>& tr = truth[ti];
          const auto b = std::lower_bound(tr.begin(), tr.end(), t - kTimeEps_s,
                                          [](const TrajectoryPoint& p, double v) { return p.t_s < v; });
          const auto e = std::upper_bound(tr.begin(), tr.end(), t + max_h + kTimeEps_s,
                                          [](double v, const TrajectoryPoint& p) { return v < p.t_s; });
          return std::span<const TrajectoryPoint>(&*tr.begin() + (b - tr.begin()), static_cast<std::size_t>(e - b));
        };
        for (Sample& s : samples) {
          const auto mine = futureOf(s.track_index);
          for (std::size_t other = 0; other < file.vehicles.size() && !s.interacting; ++other) {
            if (other == s.track_index) continue;
            const Track& o = file.vehicles[other];
            if (o.endS() < t - kTimeEps_s || o.startS() > t + max_h + kTimeEps_s) continue;
            s.interacting = pathDistance(mine, futureOf(other)) <= options.interacting_distance_m;
          }
        }
        report.samples += samples.size();
        for (const Sample& s : samples) report.interacting_samples += s.interacting ? 1 : 0;

        PredictOptions popt;
        popt.horizon_s = max_h;
        popt.max_combinations = options.max_combinations;
        popt.min_probability = options.min_probability;
        for (std::size_t m = 0; m < models.size(); ++m) {
          ModelReport& mr = report.models[m];
          const auto t_predict = std::chrono::steady_clock::now();
          const ScenePrediction prediction = models[m]->predict(popt);
          mr.predict_ms.add(msSince(t_predict));
          if (options.observer) options.observer->predicted(m, *models[m], prediction);
          const auto* scene = dynamic_cast<const ScenePredictor*>(models[m].get());
          if (scene) {
            mr.combinations_rolled_out.add(static_cast<double>(prediction.combinations.size()));
            mr.pruned_probability.add(prediction.pruned_probability);
          }
          std::vector<AgentIntention> intentions;
          if (scene) intentions = scene->filter().intentions();
          for (const Sample& s : samples) {
            const AgentPrediction* pred = prediction.agent(s.track->id);
            if (!pred)
              throw Error("eval: model " + mr.name + " has no prediction for track " + std::to_string(s.track->id) +
                          " at " + horizonKey(t) + " s (internal error)");
            addSample(mr.all, *pred, truth[s.track_index], t, options.horizons_s);
            if (s.interacting) addSample(mr.interacting, *pred, truth[s.track_index], t, options.horizons_s);
            BreakdownRow* row = nullptr;  // this sample's, while it is the last one
            if (options.breakdown) {
              report.breakdown.push_back(breakdownRow(*pred, truth[s.track_index], t, options.horizons_s));
              row = &report.breakdown.back();
              row->file = file.path;
              row->model = mr.name;
              row->interacting = s.interacting;
            }
            if (!scene || pred->fallback) continue;  // a fallback vehicle has no route hypotheses
            // Route KL against the hypotheses the vehicle actually drives through.
            const std::vector<Route>& hyps = scene->filter().routes(s.track->id);
            const auto future = std::span<const TrajectoryPoint>(truth[s.track_index]).subspan(
                static_cast<std::size_t>(futureOf(s.track_index).data() - truth[s.track_index].data()));
            const RouteMatch match = matchTrueRoute(*map, hyps, future, match_options);
            if (m == route_index) {
              switch (match.status) {
                case RouteMatch::Status::Determined: ++report.route_determined; break;
                case RouteMatch::Status::Ambiguous: ++report.route_ambiguous; break;
                case RouteMatch::Status::Unmatched: ++report.route_unmatched; break;
                case RouteMatch::Status::NoHypotheses: ++report.route_no_hypotheses; break;
              }
              if (truth_routes && match.status != RouteMatch::Status::NoHypotheses) {
                if (const auto tr = truth_routes->find(s.track->id); tr != truth_routes->end()) {
                  std::vector<std::size_t> on_truth;
                  for (std::size_t h = 0; h < hyps.size(); ++h)
                    if (onTrueRoute(*map, hyps[h], tr->second)) on_truth.push_back(h);
                  ++report.sidecar_checked;
                  if (on_truth == match.consistent) ++report.sidecar_agree;
                }
              }
            }
            if (match.status != RouteMatch::Status::Determined) continue;
            const auto intent = std::find_if(intentions.begin(), intentions.end(),
                                             [&](const AgentIntention& a) { return a.id == s.track->id; });
            if (intent == intentions.end() || intent->routes.size() != hyps.size())
              throw Error("eval: route hypotheses of track " + std::to_string(s.track->id) + " disagree (internal error)");
            for (std::size_t h = 0; h < hyps.size(); ++h) {
              bool same = intent->routes[h].lanes.size() == hyps[h].lanes.size();
              for (std::size_t k = 0; same && k < hyps[h].lanes.size(); ++k)
                same = intent->routes[h].lanes[k] == map->lane(hyps[h].lanes[k]).id;
              if (!same)
                throw Error("eval: route " + std::to_string(h) + " of track " + std::to_string(s.track->id) +
                            " differs between the intentions and the hypotheses (internal error)");
            }
            double p_true = 0.0;
            for (std::size_t h : match.consistent) p_true += intent->routes[h].probability;
            const double kl = -std::log(std::max(p_true, 1e-3));
            mr.all.route_kl.add(kl);
            if (s.interacting) mr.interacting.route_kl.add(kl);
            const double uniform_kl = uniformRouteKl(match.consistent.size(), hyps.size());
            mr.all.route_kl_uniform.add(uniform_kl);
            if (s.interacting) mr.interacting.route_kl_uniform.add(uniform_kl);
            mr.route_calibration.add(intent->routes, match.consistent);
            if (row) setRouteFields(*row, *pred, intent->routes, match.consistent);
          }
          if (options.interpret_csv && mr.name == interpret_model) {
            ScenePrediction sampled = prediction;
            sampled.agents.clear();
            for (const Sample& s : samples)
              if (const AgentPrediction* p = prediction.agent(s.track->id)) sampled.agents.push_back(*p);
            InterpretCase c;
            c.case_id = static_cast<std::int64_t>(++case_id);
            c.frame_id_t0 = (now_ms - frame_offset_ms) / file.frame_period_ms;
            c.timestamp_ms_t0 = now_ms;
            c.frame_period_s = static_cast<double>(file.frame_period_ms) / 1000.0;
            writeInterpretCsv(*options.interpret_csv, sampled, c);
          }
        }
      }
    }
    frames_done += static_cast<std::size_t>(std::min(step_ms, t_last_ms - now_ms + 1) / file.frame_period_ms);
    if (options.progress) options.progress({std::min(frames_done, frames_total), frames_total, fi, run.files});
  }
  // Busy scenes: vehicles beyond the joint filter's capacity were predicted by lane-cv.
  for (std::size_t m = 0; m < models.size(); ++m)
    if (const auto* scene = dynamic_cast<const ScenePredictor*>(models[m].get()))
      if (const std::size_t n = scene->diagnostics().fallback_total; n > 0)
        report.warnings.push_back(file.path + ": " + report.models[m].name + ": " + std::to_string(n) +
                                  " vehicles came while the joint filter held " +
                                  std::to_string(ScenePredictor::jointCapacity()) +
                                  " and were predicted by lane-cv until a slot freed (fallback; no route KL for them)");
  if (options.observer) options.observer->endFile(fi);
}

}  // namespace

EvalReport evalReportFrame(const EvalOptions& options) {
  EvalReport report;
  report.step_s = options.filter.action.dt_s;
  report.horizons_s = options.horizons_s;
  for (const std::string& m : options.models) {
    ModelReport r;
    r.name = m;
    r.all = emptySet(options.horizons_s.size());
    r.interacting = emptySet(options.horizons_s.size());
    report.models.push_back(std::move(r));
  }
  if (!options.models.empty()) report.runtime_model = options.models[runtimeIndex(options)];
  return report;
}

EvalReport evaluateFile(std::shared_ptr<const Map> map, const TrackFile& file, const EvalOptions& options, std::size_t file_index) {
  const auto wall_start = std::chrono::steady_clock::now();
  checkEvalOptions(options);
  if (options.interpret_csv)
    throw InputError("eval: the INTERPRET predictions number their cases across files; evaluateFile() does not write them");
  EvalReport part = evalReportFrame(options);
  FileRun run;
  run.frames_total = checkedFrames(file, stepMs(options));
  evalFile(map, file, file_index, options, part, run);
  part.wall_s = msSince(wall_start) / 1000.0;
  return part;
}

namespace {

void addStat(MeanStat& a, const MeanStat& b) {
  a.sum += b.sum;
  a.n += b.n;
}

void addStats(std::vector<MeanStat>& a, const std::vector<MeanStat>& b) {
  for (std::size_t i = 0; i < a.size(); ++i) addStat(a[i], b[i]);
}

void addSet(MetricSet& a, const MetricSet& b) {
  a.samples += b.samples;
  addStats(a.ml_fde, b.ml_fde);
  addStats(a.wrmse, b.wrmse);
  addStats(a.min_ade6, b.min_ade6);
  addStats(a.min_fde6, b.min_fde6);
  addStats(a.nll, b.nll);
  addStats(a.miss, b.miss);
  addStat(a.route_kl, b.route_kl);
  addStat(a.route_kl_uniform, b.route_kl_uniform);
}

}  // namespace

void mergeEvalReport(EvalReport& total, const EvalReport& part) {
  bool same = part.models.size() == total.models.size() && part.horizons_s == total.horizons_s && part.step_s == total.step_s;
  for (std::size_t m = 0; same && m < part.models.size(); ++m)
    same = part.models[m].name == total.models[m].name && part.models[m].route_calibration.bins.size() ==
                                                              total.models[m].route_calibration.bins.size();
  if (!same) throw Error("eval: a part of the evaluation has other models, horizons or step than the whole (internal error)");
  for (const std::string& f : part.files) total.files.push_back(f);
  for (std::size_t m = 0; m < part.models.size(); ++m) {
    ModelReport& a = total.models[m];
    const ModelReport& b = part.models[m];
    addSet(a.all, b.all);
    addSet(a.interacting, b.interacting);
    addStat(a.update_ms, b.update_ms);
    addStat(a.predict_ms, b.predict_ms);
    a.update_ms_steps.insert(a.update_ms_steps.end(), b.update_ms_steps.begin(), b.update_ms_steps.end());
    addStat(a.combinations_rolled_out, b.combinations_rolled_out);
    addStat(a.pruned_probability, b.pruned_probability);
    addStat(a.ess_fraction, b.ess_fraction);
    addStat(a.ess_below_tenth, b.ess_below_tenth);
    addStat(a.largest_block_agents, b.largest_block_agents);
    for (std::size_t k = 0; k < a.route_calibration.bins.size(); ++k) {
      a.route_calibration.bins[k].p_sum += b.route_calibration.bins[k].p_sum;
      a.route_calibration.bins[k].pairs += b.route_calibration.bins[k].pairs;
      a.route_calibration.bins[k].driven += b.route_calibration.bins[k].driven;
    }
  }
  total.steps += part.steps;
  total.agents_step_sum += part.agents_step_sum;
  total.samples += part.samples;
  total.interacting_samples += part.interacting_samples;
  total.route_determined += part.route_determined;
  total.route_ambiguous += part.route_ambiguous;
  total.route_unmatched += part.route_unmatched;
  total.route_no_hypotheses += part.route_no_hypotheses;
  total.sidecar_checked += part.sidecar_checked;
  total.sidecar_agree += part.sidecar_agree;
  total.measurements += part.measurements;
  total.measurements_off_map += part.measurements_off_map;
  total.vehicle_tracks += part.vehicle_tracks;
  total.pedestrian_tracks += part.pedestrian_tracks;
  for (const std::string& w : part.warnings) total.warnings.push_back(w);
  total.breakdown.insert(total.breakdown.end(), part.breakdown.begin(), part.breakdown.end());
}

void finishEvalReport(EvalReport& report, const EvalOptions& options) {
  const double min_h = *std::min_element(options.horizons_s.begin(), options.horizons_s.end());
  if (report.samples == 0)
    throw InputError("eval: no samples: no vehicle was tracked for " + horizonKey(options.min_tracked_s) +
                     " s with " + horizonKey(min_h) + " s of truth after it");
  const std::size_t runtime_index = runtimeIndex(options);
  report.ms_per_step_mean = report.models[runtime_index].update_ms.mean().value_or(0.0);
  report.ms_per_step_p99 = quantile(report.models[runtime_index].update_ms_steps, 0.99);
  report.agents_per_step_mean = report.steps ? report.agents_step_sum / static_cast<double>(report.steps) : 0.0;
  if (report.measurements > 0 && 2 * report.measurements_off_map > report.measurements)
    report.warnings.push_back("more than half of the measurements are off the map's lanes: does the map cover the tracks?");
}

EvalReport evaluate(std::shared_ptr<const Map> map, const std::vector<TrackFile>& files, const EvalOptions& options) {
  const auto wall_start = std::chrono::steady_clock::now();
  checkEvalOptions(options);
  if (!options.true_routes.empty() && options.true_routes.size() != files.size())
    throw InputError("eval: true routes given for " + std::to_string(options.true_routes.size()) + " files, but there are " +
                     std::to_string(files.size()));
  const std::int64_t step_ms = stepMs(options);
  FileRun run;
  run.files = files.size();
  for (const TrackFile& f : files) run.frames_total += checkedFrames(f, step_ms);
  if (options.interpret_csv) *options.interpret_csv << interpretCsvHeader() << '\n';
  // File by file, each from zero, added in file order: the same sums as parts computed elsewhere
  // and merged in the same order (evaluateFile, mergeEvalReport).
  EvalReport report = evalReportFrame(options);
  for (std::size_t fi = 0; fi < files.size(); ++fi) {
    EvalReport part = evalReportFrame(options);
    evalFile(map, files[fi], fi, options, part, run);
    mergeEvalReport(report, part);
  }
  if (options.progress)
    options.progress({run.frames_total, run.frames_total, files.empty() ? 0 : files.size() - 1, files.size()});
  finishEvalReport(report, options);
  report.wall_s = msSince(wall_start) / 1000.0;
  return report;
}

}  // namespace interplay
