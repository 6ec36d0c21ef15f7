#include "interplay/sim/experiments.hpp"

#include "interplay/error.hpp"
#include "interplay/eval/metrics.hpp"
#include "interplay/predict/baselines.hpp"
#include "interplay/predict/scene_predictor.hpp"
#include "interplay/routing/lane_matching.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <limits>
#include <numbers>

namespace interplay {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const SimTrack* subjectTrack(const SimResult& sim) {
  for (const SimTrack& t : sim.tracks)
    if (t.id == sim.scene.subject) return &t;
  return nullptr;
}

// A route hypothesis agrees with the true route when its lanes appear in the true route in order,
// consecutively.
bool followsTruth(const std::vector<LaneId>& hypothesis, const std::vector<LaneId>& truth) {
  if (hypothesis.empty()) return false;
  const auto it = std::find(truth.begin(), truth.end(), hypothesis.front());
  if (it == truth.end()) return false;
  auto k = static_cast<std::size_t>(it - truth.begin());
  for (std::size_t i = 0; i < hypothesis.size() && k + i < truth.size(); ++i)
    if (truth[k + i] != hypothesis[i]) return false;
  return true;
}

}  // namespace

std::vector<std::string> experimentModelNames() {
  return {"interactive", "map-based", "interactive-no-maneuvers", "lane-cv", "ctrv", "cv"};
}

std::string turnLabel(const Map& map, const std::vector<LaneId>& lanes) {
  double turn = 0.0;
  for (std::size_t k = 1; k < lanes.size(); ++k) {
    const auto idx = map.find(lanes[k]);
    if (!idx) continue;
    const Polyline& c = map.lane(*idx).centerline;
    turn += wrapAngle(c.headingAt(c.length()) - c.headingAt(0.0));
  }
  if (turn > std::numbers::pi / 6.0) return "left";
  if (turn < -std::numbers::pi / 6.0) return "right";
  return "straight";
}

ExperimentRun runExperiment(const Map& map, const SimResult& sim, const std::string& model,
                            const ExperimentOptions& options) {
  const auto names = experimentModelNames();
  if (std::find(names.begin(), names.end(), model) == names.end())
    throw InputError("experiment: unknown model '" + model + "'");
  const SimTrack* subject = subjectTrack(sim);
  if (subject == nullptr) throw InputError("experiment: scene " + sim.scene.name + " has no track of its subject");

  auto shared_map = std::make_shared<const Map>(map);
  std::unique_ptr<Predictor> predictor;
  FilterConfig cfg = options.filter;
  if (model == "ctrv" || model == "cv" || model == "lane-cv") {
    BaselineConfig bc;
    bc.dt_s = cfg.action.dt_s;
    bc.meas_sigma_xy_m = std::max(options.sensor_noise.x_m, 0.05);
    bc.meas_sigma_theta_rad = std::max(options.sensor_noise.theta_rad, 0.01);
    bc.meas_sigma_v_mps = std::max(options.sensor_noise.v_mps, 0.05);
    if (model == "lane-cv") {
      LaneCvConfig lc;
      lc.route_horizon_m = cfg.route_horizon_m;
      predictor = makeLaneCv(shared_map, lc, bc);
    } else {
      predictor = makeBaseline(model == "cv" ? BaselineModel::ConstantVelocity : BaselineModel::ConstantTurnRateAndVelocity, bc);
    }
  } else {
    cfg.action.interactions = model != "map-based";
    cfg.maneuvers = model != "interactive-no-maneuvers";
    predictor = std::make_unique<ScenePredictor>(shared_map, cfg);
  }
  const auto* scene_predictor = dynamic_cast<const ScenePredictor*>(predictor.get());

  ExperimentRun run;
  run.model = model;
  const double dt = cfg.action.dt_s;
  double t_end = 0.0;
  for (const SimTrack& t : sim.tracks)
    if (!t.points.empty()) t_end = std::max(t_end, t.points.back().t_s);
  const int max_h = options.horizons_s.empty() ? 0 : *std::max_element(options.horizons_s.begin(), options.horizons_s.end());
  const auto t0 = std::chrono::steady_clock::now();
  const auto steps_per_prediction = static_cast<long>(std::llround(options.prediction_period_s / dt));
  for (long k = 0; static_cast<double>(k) * dt <= t_end + 1e-9; ++k) {
    const double t = static_cast<double>(k) * dt;
    const auto z = measurementsAt(sim, t, options.sensor_noise);
    predictor->update(t, z);
    run.times_s.push_back(t);
    const bool present = std::any_of(z.begin(), z.end(), [&](const Measurement& m) { return m.id == subject->id; });
    // Route estimates of the subject, by turn label, and the KL divergence to its true route.
    std::map<std::string, double> by_label{{"left", kNaN}, {"straight", kNaN}, {"right", kNaN}};
    double kl = kNaN;
    int count = 0;
    if (scene_predictor == nullptr && present && model == "lane-cv") {
      // lane-cv's route probabilities are those of its modes (one per route hypothesis).
      PredictOptions po;
      po.horizon_s = dt;
      const ScenePrediction pr = predictor->predict(po);
      const AgentPrediction* ap = pr.agent(subject->id);
      if (ap != nullptr && !ap->modes.front().route.empty()) {
        count = static_cast<int>(ap->modes.size());
        for (auto& [label, p] : by_label) p = 0.0;
        std::vector<double> probs;
        std::size_t truth = ap->modes.size();
        for (std::size_t r = 0; r < ap->modes.size(); ++r) {
          by_label[turnLabel(map, ap->modes[r].route)] += ap->modes[r].probability;
          probs.push_back(ap->modes[r].probability);
          if (truth == ap->modes.size() && followsTruth(ap->modes[r].route, subject->route)) truth = r;
        }
        if (truth < ap->modes.size()) kl = routeKl(probs, truth);
      }
    }
    if (scene_predictor != nullptr && present) {
      for (const AgentIntention& it : scene_predictor->filter().intentions()) {
        if (it.id != subject->id || !it.on_map) continue;
        count = static_cast<int>(it.routes.size());
        for (auto& [label, p] : by_label) p = 0.0;
        std::vector<double> probs;
        std::size_t truth = it.routes.size();
        for (std::size_t r = 0; r < it.routes.size(); ++r) {
          by_label[turnLabel(map, it.routes[r].lanes)] += it.routes[r].probability;
          probs.push_back(it.routes[r].probability);
          if (truth == it.routes.size() && followsTruth(it.routes[r].lanes, subject->route)) truth = r;
        }
        if (truth < it.routes.size()) kl = routeKl(probs, truth);
      }
    }
    for (const auto& [label, p] : by_label) run.route_probability[label].push_back(p);
    run.route_kl.push_back(kl);
    run.route_count.push_back(count);
    // Predictions of the subject, compared with what it did.
    if (present && max_h > 0 && k % steps_per_prediction == 0) {
      PredictOptions po;
      po.horizon_s = static_cast<double>(max_h);
      const ScenePrediction pr = predictor->predict(po);
      if (const AgentPrediction* ap = pr.agent(subject->id))
        for (int h : options.horizons_s)
          if (const auto e = weightedRmse(*ap, subject->points, t, static_cast<double>(h))) run.weighted_error_m[h].push_back(*e);
    }
  }
  run.ms_total = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return run;
}

Aggregate aggregate(const std::vector<std::vector<double>>& series) {
  Aggregate a;
  std::size_t n = 0;
  for (const auto& s : series) n = std::max(n, s.size());
  a.mean.assign(n, kNaN);
  a.std.assign(n, kNaN);
  for (std::size_t i = 0; i < n; ++i) {
    double sum = 0.0, sum2 = 0.0;
    std::size_t count = 0;
    for (const auto& s : series)
      if (i < s.size() && std::isfinite(s[i])) {
        sum += s[i];
        sum2 += s[i] * s[i];
        ++count;
      }
    if (count == 0) continue;
    a.mean[i] = sum / static_cast<double>(count);
    a.std[i] = std::sqrt(std::max(0.0, sum2 / static_cast<double>(count) - a.mean[i] * a.mean[i]));
  }
  return a;
}

}  // namespace interplay

namespace interplay {

namespace {

std::string fmt2(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

// Interval [begin, end) of the subject's first stand-still of at least 1 s (v < 0.3 m/s).
std::pair<double, double> standStill(const SimTrack& track) {
  double begin = -1.0;
  for (const TrajectoryPoint& p : track.points) {
    if (p.v < 0.3) {
      if (begin < 0.0) begin = p.t_s;
    } else if (begin >= 0.0) {
      if (p.t_s - begin >= 1.0) return {begin, p.t_s};
      begin = -1.0;
    }
  }
  return {-1.0, -1.0};
}

// First time the subject is on a lane that turns (its junction connector), and the time it leaves it.
std::pair<double, double> turnInterval(const Map& map, const SimTrack& track) {
  double enter = -1.0, leave = -1.0;
  for (const TrajectoryPoint& p : track.points) {
    const auto m = matchLanes(map, {p.x, p.y}, p.theta);
    bool on_connector = false;
    for (const LaneMatch& lm : m)
      for (std::size_t k = 1; k + 1 < track.route.size(); ++k)
        if (map.lane(lm.lane).id == track.route[k]) on_connector = true;
    if (on_connector && enter < 0.0) enter = p.t_s;
    if (!on_connector && enter >= 0.0 && leave < 0.0) leave = p.t_s;
  }
  return {enter, leave};
}

struct Window {
  double max = -1.0, min = 2.0;
  bool any = false;
};

}  // namespace

std::vector<CriterionResult> paperCriteria(const Map& map, const SimResult& sim,
                                           const std::map<std::string, ExperimentRun>& runs) {
  std::vector<CriterionResult> out;
  const SimTrack* subject = subjectTrack(sim);
  if (subject == nullptr) return out;
  const std::string& scene = sim.scene.name;
  auto series = [&](const std::string& model, const std::string& label) -> const std::vector<double>* {
    const auto it = runs.find(model);
    if (it == runs.end()) return nullptr;
    const auto s = it->second.route_probability.find(label);
    return s == it->second.route_probability.end() ? nullptr : &s->second;
  };
  auto times = [&](const std::string& model) -> const std::vector<double>& { return runs.at(model).times_s; };
  // Over a time window: max and min of a series, and whether `label` was the most probable route at some time.
  auto mostProbableAt = [&](const std::string& model, const std::string& label, double t0, double t1) {
    const auto* l = series(model, "left");
    const auto* s = series(model, "straight");
    const auto* r = series(model, "right");
    if (!l || !s || !r) return false;
    const auto& ts = times(model);
    for (std::size_t i = 0; i < ts.size(); ++i) {
      if (ts[i] < t0 || ts[i] > t1 || !std::isfinite((*l)[i])) continue;
      const double best = std::max({(*l)[i], (*s)[i], (*r)[i]});
      const double mine = label == "left" ? (*l)[i] : label == "right" ? (*r)[i] : (*s)[i];
      if (mine >= best - 1e-12 && best > 0.0) return true;
    }
    return false;
  };
  auto window = [&](const std::string& model, const std::string& label, double t0, double t1, bool need_choice = true) {
    Window w;
    const auto* x = series(model, label);
    if (!x) return w;
    const auto& ts = times(model);
    const auto& n = runs.at(model).route_count;
    // Only where there is a choice: a single route hypothesis says nothing about the inference.
    for (std::size_t i = 0; i < ts.size(); ++i)
      if (ts[i] >= t0 && ts[i] <= t1 && std::isfinite((*x)[i]) && (n[i] >= 2 || !need_choice)) {
        w.max = std::max(w.max, (*x)[i]);
        w.min = std::min(w.min, (*x)[i]);
        w.any = true;
      }
    return w;
  };

  if (scene == "scene1") {
    const auto [stop_begin, stop_end] = standStill(*subject);
    if (stop_begin < 0.0) {
      out.push_back({scene, "V0 waits", false, "V0 never stood still for 1 s"});
      return out;
    }
    const double w0 = stop_begin + 2.0, w1 = stop_end;
    if (runs.count("interactive")) {
      const Window right = window("interactive", "right", w0, w1);
      out.push_back({scene, "interactive: P(right) < 0.15 while V0 waits", right.any && right.max < 0.15,
                     "max P(right) " + fmt2(right.max) + " over t = " + fmt2(w0) + ".." + fmt2(w1) + " s"});
      double worst = 0.0;
      const auto* l = series("interactive", "left");
      const auto* s = series("interactive", "straight");
      const auto& ts = times("interactive");
      for (std::size_t i = 0; i < ts.size(); ++i)
        if (ts[i] >= w0 && ts[i] <= w1 && std::isfinite((*l)[i])) worst = std::max(worst, std::abs((*l)[i] - (*s)[i]));
      out.push_back({scene, "interactive: left and straight within 0.25 while V0 waits", right.any && worst <= 0.25,
                     "max |P(left) - P(straight)| " + fmt2(worst)});
      const auto [turn_in, turn_out] = turnInterval(map, *subject);
      const double after = turn_out > 0.0 ? turn_out : turn_in + 3.0;
      const Window left = window("interactive", "left", after, after + 2.0, false);
      out.push_back({scene, "interactive: P(left) > 0.9 after V0 has turned", left.any && left.min > 0.9,
                     "min P(left) " + fmt2(left.min) + " over t = " + fmt2(after) + ".." + fmt2(after + 2.0) + " s"});
    }
    if (runs.count("map-based")) {
      const bool right_top = mostProbableAt("map-based", "right", w0, w1);
      out.push_back({scene, "map-based: right is the most probable route at some time during the wait", right_top,
                     right_top ? "yes" : "no: max P(right) " + fmt2(window("map-based", "right", w0, w1).max)});
    }
    const auto e = [&](const std::string& m) {
      const auto it = runs.find(m);
      if (it == runs.end()) return kNaN;
      const auto h = it->second.weighted_error_m.find(5);
      if (h == it->second.weighted_error_m.end() || h->second.empty()) return kNaN;
      double sum = 0.0;
      for (double x : h->second) sum += x;
      return sum / static_cast<double>(h->second.size());
    };
    const double ei = e("interactive"), ec = e("ctrv"), em = e("map-based");
    if (std::isfinite(ei) && std::isfinite(ec))
      out.push_back({scene, "interactive weighted error at 5 s below 0.6 x CTRV", ei < 0.6 * ec,
                     "interactive " + fmt2(ei) + " m, CTRV " + fmt2(ec) + " m"});
    if (std::isfinite(ei) && std::isfinite(em))
      out.push_back({scene, "interactive weighted error at 5 s below 0.6 x map-based", ei < 0.6 * em,
                     "interactive " + fmt2(ei) + " m, map-based " + fmt2(em) + " m"});
  } else if (scene == "scene1b") {
    const auto [turn_in, turn_out] = turnInterval(map, *subject);
    (void)turn_out;
    if (runs.count("interactive") && turn_in > 0.0) {
      // The last filter update before V0's front enters its connector.
      const Window left = window("interactive", "left", turn_in - 0.5, turn_in - 0.01);
      out.push_back({scene, "with maneuvers: P(left) > 0.8 before V0 enters the intersection", left.any && left.max > 0.8,
                     "P(left) " + fmt2(left.max) + " in the last 0.5 s before t = " + fmt2(turn_in) + " s"});
    }
    if (runs.count("interactive-no-maneuvers")) {
      const bool right_top = mostProbableAt("interactive-no-maneuvers", "right", 0.0, turn_in > 0.0 ? turn_in : 1e9);
      out.push_back({scene, "without maneuver distinction: right is the most probable route at some time", right_top,
                     right_top ? "yes" : "no"});
    }
  } else if (scene == "scene2") {
    // Until V1 (id 1) has crossed: the situation is open until V1 moves off its yield line.
    double v1_crossed = -1.0;
    for (const SimTrack& t : sim.tracks)
      if (t.id == 1) v1_crossed = standStill(t).second;
    if (v1_crossed > 0.0) {
      auto maxRoute = [&](const std::string& model) {
        double m = -1.0;
        for (const char* label : {"left", "straight", "right"}) m = std::max(m, window(model, label, 0.0, v1_crossed).max);
        return m;
      };
      if (runs.count("interactive")) {
        const double m = maxRoute("interactive");
        out.push_back({scene, "interactive: V0's largest route probability below 0.5 until V1 has crossed", m < 0.5,
                       "max " + fmt2(m) + " until t = " + fmt2(v1_crossed) + " s"});
      }
      if (runs.count("map-based")) {
        const double m = maxRoute("map-based");
        out.push_back({scene, "map-based: some route above 0.6 before V1 has crossed", m > 0.6,
                       "max " + fmt2(m) + " until t = " + fmt2(v1_crossed) + " s"});
      }
    }
  }
  return out;
}

}  // namespace interplay
