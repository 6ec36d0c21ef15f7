#include "interplay/predict/scene_predictor.hpp"

#include "interplay/error.hpp"
#include "interplay/filter/scene_tables_build.hpp"
#include "interplay/kernels/action_bounds.hpp"
#include "interplay/kernels/rollout.hpp"
#include "interplay/predict/baselines.hpp"
#include "interplay/predict/mode_variants.hpp"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <unordered_map>
#include <unordered_set>

namespace interplay {

namespace {

std::vector<PassingOrder> ordersOf(const std::vector<CombinationState::Agent>& agents, kernels::ManeuverBits mask,
                                   kernels::ManeuverBits bits) {
  std::vector<PassingOrder> out;
  for (const auto& b : agents)
    if ((mask >> b.slot) & 1u) out.push_back({b.id, ((bits >> b.slot) & 1u) != 0});
  return out;
}

kernels::Kinematics planAt(const std::vector<TrajectoryPoint>& plan, double t) {
  if (t <= plan.front().t_s) return {plan.front().x, plan.front().y, plan.front().theta, plan.front().v};
  for (std::size_t i = 1; i < plan.size(); ++i)
    if (t <= plan[i].t_s) {
      const TrajectoryPoint& a = plan[i - 1];
      const TrajectoryPoint& b = plan[i];
      const double u = (t - a.t_s) / (b.t_s - a.t_s);
      return {a.x + u * (b.x - a.x), a.y + u * (b.y - a.y), a.theta + u * wrapAngle(b.theta - a.theta), a.v + u * (b.v - a.v)};
    }
  return {plan.back().x, plan.back().y, plan.back().theta, plan.back().v};
}

static_assert(kernels::kBoundKinds == kInfluenceCount &&
                  static_cast<int>(kernels::BoundKind::conflict_before) == static_cast<int>(Influence::conflict_before) &&
                  static_cast<int>(kernels::BoundKind::stop_line) == static_cast<int>(Influence::stop_line),
              "kernels::BoundKind mirrors interplay::Influence");

ActionExplanation explanationOf(const kernels::Explanation& e, const std::vector<AgentId>& slot_id) {
  ActionExplanation out;
  out.influence = static_cast<Influence>(e.kind);
  out.accel_mps2 = e.accel;
  out.bound_mps2 = e.bound;
  if (e.other >= 0 && static_cast<std::size_t>(e.other) < slot_id.size() && slot_id[static_cast<std::size_t>(e.other)] >= 0)
    out.other = slot_id[static_cast<std::size_t>(e.other)];
  out.at_route_s_m = e.at_s;
  return out;
}

}  // namespace

void loadRolloutStart(const CombinationState& cs, kernels::ParticleStore& start, std::vector<kernels::ManeuverBits>& known) {
  for (const auto& a : cs.agents) {
    const std::size_t q = start.at(a.slot, 0);
    start.x[q] = a.x;
    start.y[q] = a.y;
    start.theta[q] = a.theta;
    start.v[q] = a.v;
    start.route[q] = a.route < 0 ? kernels::ParticleStore::kNoRoute : static_cast<std::uint16_t>(a.route);
    start.route_s[q] = a.route_s;
    start.maneuver[q] = a.bits;
    known[a.slot] = a.mask;
  }
}

ScenePredictor::ScenePredictor(std::shared_ptr<const Map> map, FilterConfig config)
    : map_(map), filter_(std::move(map), std::move(config)) {}

std::string ScenePredictor::name() const { return filter_.config().action.interactions ? "interactive" : "map-based"; }

std::size_t ScenePredictor::jointCapacity() { return kernels::kMaxAgents; }

namespace {

constexpr double kTimeoutSlack_s = 1e-9;  // the filter's and lane-cv's
constexpr double kResumeMemory_s = 60.0;  // how long a timed-out id is remembered

bool sameMeasurement(const Measurement& a, const Measurement& b) {
  return a.id == b.id && a.x == b.x && a.y == b.y && a.theta == b.theta && a.v == b.v && a.length_m == b.length_m &&
         a.width_m == b.width_m;
}

std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", s);
  return buf;
}

}  // namespace

// Who goes into the joint filter: first come, first served. Agents keep their place; an agent
// that appears while the filter is full waits in the lane-cv fallback and moves into the filter at
// its first measurement after a slot freed, the earliest waiting first; agents new in the same
// update come in the order of the measurements. The timeout rule is the filter's (and lane-cv's),
// so the three agree on who is still there.
void ScenePredictor::update(double t_s, std::span<const Measurement> raw) {
  // Exact copies of a measurement (a duplicated row) are dropped and counted; two different
  // measurements of one id stay an error (checkMeasurements), as nothing says which is right.
  std::vector<Measurement> measurements;
  measurements.reserve(raw.size());
  std::unordered_map<AgentId, std::size_t> first;
  std::vector<std::string> notes;
  std::size_t duplicates = 0;
  for (const Measurement& m : raw) {
    const auto it = first.find(m.id);
    if (it != first.end() && sameMeasurement(measurements[it->second], m)) {
      ++duplicates;
      notes.push_back("agent " + std::to_string(m.id) + " at t = " + seconds(t_s) +
                      " s: duplicate measurement dropped (an exact copy of the first)");
      continue;
    }
    first.emplace(m.id, measurements.size());
    measurements.push_back(m);
  }
  checkMeasurements(measurements, t_s, "update: ");  // every one, before anything changes
  const double timeout = filter_.config().agent_timeout_s;
  std::vector<Tracked> next, lost = lost_;
  next.reserve(tracked_.size() + measurements.size());
  for (const Tracked& a : tracked_) {
    if (!(t_s - a.last_s > timeout + kTimeoutSlack_s))
      next.push_back(a);
    else
      lost.push_back(a);
  }
  std::erase_if(lost, [&](const Tracked& a) { return t_s - a.last_s > kResumeMemory_s; });
  std::size_t joint = static_cast<std::size_t>(std::count_if(next.begin(), next.end(), [](const Tracked& a) { return a.joint; }));
  std::unordered_set<AgentId> measured;
  for (const Measurement& m : measurements) measured.insert(m.id);
  std::vector<AgentId> promoted;
  for (Tracked& a : next) {
    if (!measured.contains(a.id)) continue;
    a.last_s = t_s;
    if (!a.joint && joint < jointCapacity()) {
      a.joint = true;
      ++joint;
      promoted.push_back(a.id);
    }
  }
  std::unordered_map<AgentId, bool> in_joint;
  for (const Tracked& a : next) in_joint[a.id] = a.joint;
  std::vector<AgentId> entered_fallback;
  std::size_t resumed = 0;
  for (const Measurement& m : measurements) {
    if (in_joint.contains(m.id)) continue;
    const bool j = joint < jointCapacity();
    joint += j ? 1 : 0;
    next.push_back({m.id, t_s, j});
    in_joint[m.id] = j;
    if (!j) entered_fallback.push_back(m.id);
    const auto back = std::find_if(lost.begin(), lost.end(), [&](const Tracked& a) { return a.id == m.id; });
    if (back != lost.end()) {
      ++resumed;
      notes.push_back("agent " + std::to_string(m.id) + ": track resumed after " + seconds(t_s - back->last_s) +
                      " s without measurement (drawn anew from its measurement)");
      lost.erase(back);
    }
  }
  std::vector<Measurement> to_filter, to_fallback;
  for (const Measurement& m : measurements) (in_joint[m.id] ? to_filter : to_fallback).push_back(m);

  filter_.update(t_s, to_filter);  // throws for a time that does not fit: nothing changed then
  const double dt = filter_.config().action.dt_s;
  if (t_last_) {
    const auto steps = static_cast<std::size_t>(std::llround((t_s - *t_last_) / dt));
    if (steps > 1) {
      steps_without_update_ += steps - 1;
      notes.push_back("t = " + seconds(t_s) + " s: " + std::to_string(steps - 1) + " step(s) of " + seconds(dt) +
                      " s without an update since t = " + seconds(*t_last_) + " s were predicted through");
    }
  }
  t_last_ = t_s;
  if (!fallback_ && !to_fallback.empty()) {
    BaselineConfig b;
    b.dt_s = dt;
    b.agent_timeout_s = timeout;
    LaneCvConfig lc;
    lc.route_horizon_m = filter_.config().route_horizon_m;
    fallback_ = makeLaneCv(map_, lc, b);
  }
  if (fallback_) {
    for (AgentId id : promoted) {
      fallback_->remove(id);
      notes.push_back("agent " + std::to_string(id) + " moved from the lane-cv fallback into the joint filter (a slot freed)");
    }
    fallback_->update(t_s, to_fallback);
  }
  if (!entered_fallback.empty() && !warned_) {
    warned_ = true;
    notes.push_back("more than " + std::to_string(jointCapacity()) + " agents at once: agent " +
                    std::to_string(entered_fallback.front()) +
                    " and every later agent beyond the joint filter's capacity are predicted by lane-cv (fallback)");
  }
  fallback_total_ += entered_fallback.size();
  fallback_promotions_ += promoted.size();
  duplicates_dropped_ += duplicates;
  tracks_resumed_ += resumed;
  notes_ = std::move(notes);
  tracked_ = std::move(next);
  lost_ = std::move(lost);
}

void ScenePredictor::remove(AgentId id) {
  const auto it = std::find_if(tracked_.begin(), tracked_.end(), [&](const Tracked& a) { return a.id == id; });
  if (it == tracked_.end() || it->joint) {
    filter_.remove(id);  // throws for an unknown id
  } else {
    fallback_->remove(id);
  }
  if (it != tracked_.end()) tracked_.erase(it);
}

bool ScenePredictor::isFallback(AgentId id) const {
  return std::any_of(tracked_.begin(), tracked_.end(), [&](const Tracked& a) { return a.id == id && !a.joint; });
}

FilterDiagnostics ScenePredictor::diagnostics() const {
  FilterDiagnostics d = filter_.diagnostics();
  d.fallback_agents = static_cast<std::size_t>(std::count_if(tracked_.begin(), tracked_.end(), [](const Tracked& a) { return !a.joint; }));
  d.fallback_total = fallback_total_;
  d.fallback_promotions = fallback_promotions_;
  d.steps_without_update = steps_without_update_;
  d.tracks_resumed = tracks_resumed_;
  d.duplicates_dropped = duplicates_dropped_;
  d.notes.insert(d.notes.end(), notes_.begin(), notes_.end());
  return d;
}

ScenePrediction ScenePredictor::predict(const PredictOptions& options) const {
  if (options.ego && isFallback(*options.ego))
    throw InputError("predict: ego agent " + std::to_string(*options.ego) +
                     " is predicted by the lane-cv fallback (the joint filter was full when it appeared); it cannot "
                     "condition the others' predictions");
  ScenePrediction out = predictJoint(options);
  if (fallback_ && std::any_of(tracked_.begin(), tracked_.end(), [](const Tracked& a) { return !a.joint; })) {
    PredictOptions o;
    o.horizon_s = out.horizon_s;
    ScenePrediction extra = fallback_->predict(o);
    for (AgentPrediction& a : extra.agents) {
      a.fallback = true;
      out.agents.push_back(std::move(a));
    }
  }
  return out;
}

ScenePrediction ScenePredictor::predictJoint(const PredictOptions& options) const {
  const FilterConfig& cfg = filter_.config();
  const double dt = cfg.action.dt_s;
  const double t0 = filter_.time();
  const double steps_f = options.horizon_s / dt;
  if (!(options.horizon_s > 0.0) || !std::isfinite(options.horizon_s) || std::abs(steps_f - std::round(steps_f)) > 1e-6)
    throw InputError("predict: horizon " + std::to_string(options.horizon_s) + " s must be a positive whole multiple of dt_s = " +
                     std::to_string(dt) + " s");
  const auto steps = static_cast<std::size_t>(std::round(steps_f));
  // Only the combinations that are rolled out are built (with many agents there are as many
  // combinations as particles).
  const CombinationSelection selection = filter_.selectCombinations(options.min_probability, options.max_combinations);
  const auto& states = selection.states;
  const auto intentions = filter_.intentions();

  std::vector<kernels::FixedPlan> fixed;
  std::optional<std::size_t> ego_slot;
  if (options.ego) {
    ego_slot = filter_.slot(*options.ego);  // throws for an unknown id
    if (options.ego_plan.empty()) throw InputError("predict: ego agent " + std::to_string(*options.ego) + " given without a plan");
    kernels::FixedPlan plan;
    plan.slot = *ego_slot;
    for (std::size_t k = 1; k <= steps; ++k) plan.states.push_back(planAt(options.ego_plan, t0 + static_cast<double>(k) * dt));
    fixed.push_back(std::move(plan));
  }

  ScenePrediction out;
  out.model = name();
  out.t0_s = t0;
  out.dt_s = dt;
  out.horizon_s = static_cast<double>(steps) * dt;
  out.combinations_total = selection.total;
  out.pruned_probability = selection.pruned_probability;
  std::vector<std::size_t> chosen(states.size());
  for (std::size_t c = 0; c < states.size(); ++c) chosen[c] = c;

  // Rollout tables: every route hypothesis extended far enough for the horizon.
  const kernels::ParticleStore& particles = filter_.particles();
  const std::size_t K = particles.agents();
  // The extension lengths are rounded up to 10 m so that the tables can be reused from one
  // prediction to the next while the route sets stay the same (they only change at new lanes).
  std::vector<double> key{static_cast<double>(K)};
  std::vector<double> min_length(K, 0.0);
  for (const AgentIntention& it : intentions) {
    const std::size_t slot = filter_.slot(it.id);
    double v_max = it.mean_v;
    for (const Route& r : filter_.routes(it.id)) {
      for (LaneIndex l : r.lanes) v_max = std::max(v_max, map_->lane(l).speed_limit_mps);
    }
    min_length[slot] = 10.0 * std::ceil((80.0 + 1.2 * v_max * out.horizon_s) / 10.0);
    key.insert(key.end(), {-1.0, static_cast<double>(slot), min_length[slot], filter_.tables().length_m[slot]});
    for (const Route& r : filter_.routes(it.id)) {
      key.push_back(-2.0);
      key.push_back(r.start_s_m);
      for (LaneIndex l : r.lanes) key.push_back(static_cast<double>(l));
    }
  }
  if (!rollout_tables_ || key != rollout_key_) {
    std::vector<std::vector<Route>> extended(K);
    std::vector<detail::SlotRoutes> slots(K);
    for (const AgentIntention& it : intentions) {
      const std::size_t slot = filter_.slot(it.id);
      for (const Route& r : filter_.routes(it.id))
        extended[slot].push_back(extendRoute(*map_, r, r.start_s_m + min_length[slot]));
      slots[slot] = {true, filter_.tables().length_m[slot], &extended[slot]};
    }
    if (!rollout_cache_) rollout_cache_ = std::make_shared<detail::SceneTablesCache>();
    rollout_tables_ =
        std::make_shared<const kernels::SceneTables>(detail::buildSceneTables(*map_, slots, cfg.action, rollout_cache_.get()));
    rollout_key_ = std::move(key);
  }
  const kernels::SceneTables& tables = *rollout_tables_;

  // Rollouts from the measurements: each agent's last measurement, with its arc length on every
  // route hypothesis.
  // With them, each agent's measured action (the finite differences of its last two measurements)
  // is where the rollout's action starts (kinematic continuity, rollout_*_relax_s).
  std::vector<std::optional<Measurement>> measured(K);
  std::vector<std::vector<double>> measured_s(K);
  std::vector<MeasuredRates> rates(K);
  std::vector<AgentId> slot_id(K, -1);
  for (const AgentIntention& it : intentions) slot_id[filter_.slot(it.id)] = it.id;
  if (cfg.rollout_from_measurement)
    for (const AgentIntention& it : intentions) {
      const std::size_t slot = filter_.slot(it.id);
      measured[slot] = filter_.lastMeasurement(it.id);
      rates[slot] = filter_.measuredRates(it.id);
      if (!measured[slot]) continue;
      for (const Route& r : filter_.routes(it.id))
        measured_s[slot].push_back(r.path.project(Vec2(measured[slot]->x, measured[slot]->y)).s_m);
    }

  kernels::PropagateParams pp;
  pp.action = cfg.action;
  pp.maneuvers = cfg.maneuvers;
  std::vector<kernels::RolloutResult> results(chosen.size());
  tbb::task_arena arena(cfg.threads == 0 ? tbb::task_arena::automatic : static_cast<int>(cfg.threads));
  // Every rollout starts from a blank one-particle store; a range of combinations copies it into
  // the same two stores (a copy of equal size allocates nothing) instead of allocating their
  // fields per combination.
  const kernels::ParticleStore blank(K, 1);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chosen.size()),
                      [&](const tbb::blocked_range<std::size_t>& range) {
      kernels::ParticleStore start = blank, scratch = blank;
      std::vector<kernels::ManeuverBits> known(K, 0);
      for (std::size_t c = range.begin(); c != range.end(); ++c) {
        const CombinationState& cs = states[chosen[c]];
        start = blank;
        scratch = blank;
        std::fill(known.begin(), known.end(), kernels::ManeuverBits{0});
        loadRolloutStart(cs, start, known);
        for (const auto& a : cs.agents) {
          const auto& z = measured[a.slot];
          if (!z) continue;
          const std::size_t q = start.at(a.slot, 0);
          start.x[q] = z->x;
          start.y[q] = z->y;
          start.theta[q] = z->theta;
          start.v[q] = z->v;
          start.accel[q] = rates[a.slot].valid ? rates[a.slot].accel_mps2 : 0.0;
          start.yaw_rate[q] = rates[a.slot].valid ? rates[a.slot].yaw_rate_rps : 0.0;
          if (a.route >= 0) start.route_s[q] = measured_s[a.slot][static_cast<std::size_t>(a.route)];
        }
        kernels::PropagateParams p = pp;
        p.maneuver_known = known.data();
        results[c] = kernels::rolloutFrom(start, scratch, tables, p, steps, fixed);
      }
    });
  });

  // Scene modes, then every agent's modes: the combinations in which the agent has the same route
  // and passing orders are one mode of that agent (probabilities add; the trajectory is their
  // probability-weighted mean and the spread includes the spread of the merged means).
  const double q_var = 0.5 * (cfg.process_noise.x_m * cfg.process_noise.x_m + cfg.process_noise.y_m * cfg.process_noise.y_m);
  struct Acc {
    AgentMode mode;
    double best_w = -1.0;  // the explanation is the most probable merged combination's
    std::vector<double> sx, sy, sc, ss, sv, s2;  // weighted sums per step
  };
  std::vector<std::vector<Acc>> acc(intentions.size());
  for (std::size_t c = 0; c < chosen.size(); ++c) {
    const CombinationState& cs = states[chosen[c]];
    const kernels::RolloutResult& r = results[c];
    SceneMode sm;
    sm.probability = cs.probability;
    for (std::size_t q = 0; q < cs.agents.size(); ++q) {
      const auto& a = cs.agents[q];
      std::vector<TrajectoryPoint> traj;
      traj.reserve(steps);
      for (std::size_t k = 1; k <= steps; ++k) {
        const kernels::Kinematics& st = r.states[a.slot * steps + k - 1];
        traj.push_back({t0 + static_cast<double>(k) * dt, st.x, st.y, st.theta, st.v});
      }
      std::vector<LaneId> route;
      if (a.route >= 0) route = intentions[q].routes[static_cast<std::size_t>(a.route)].lanes;
      std::vector<PassingOrder> orders = ordersOf(cs.agents, a.mask, a.bits);
      const bool left = r.left_route[a.slot] != 0;
      auto it = std::find_if(acc[q].begin(), acc[q].end(), [&](const Acc& x) {
        if (x.mode.route != route || x.mode.orders.size() != orders.size()) return false;
        for (std::size_t m = 0; m < orders.size(); ++m)
          if (x.mode.orders[m].other != orders[m].other || x.mode.orders[m].before != orders[m].before) return false;
        return true;
      });
      if (it == acc[q].end()) {
        Acc fresh;
        fresh.mode.route = route;
        fresh.mode.orders = orders;
        for (auto* v : {&fresh.sx, &fresh.sy, &fresh.sc, &fresh.ss, &fresh.sv, &fresh.s2}) v->assign(steps, 0.0);
        acc[q].push_back(std::move(fresh));
        it = acc[q].end() - 1;
      }
      const double w = cs.probability;
      if (w > it->best_w) {
        it->best_w = w;
        it->mode.explanation.clear();
        it->mode.explanation.reserve(steps);
        for (std::size_t k = 0; k < steps; ++k)
          it->mode.explanation.push_back(explanationOf(r.explanation[a.slot * steps + k], slot_id));
      }
      it->mode.probability += w;
      it->mode.left_map = it->mode.left_map || left;
      for (std::size_t k = 0; k < steps; ++k) {
        const double t = static_cast<double>(k + 1) * dt;
        const double var = a.var_pos_m2 + a.var_v_m2ps2 * t * t + static_cast<double>(k + 1) * q_var;
        it->sx[k] += w * traj[k].x;
        it->sy[k] += w * traj[k].y;
        // One local heading: the store to sc could alias traj (both doubles), and a reloaded
        // angle keeps the compiler from making cos and sin one sincos call.
        const double theta = traj[k].theta;
        it->sc[k] += w * std::cos(theta);
        it->ss[k] += w * std::sin(theta);
        it->sv[k] += w * traj[k].v;
        it->s2[k] += w * (var + 0.5 * (traj[k].x * traj[k].x + traj[k].y * traj[k].y));
      }
      sm.agents.push_back(a.id);
      sm.trajectories.push_back(std::move(traj));
      sm.left_map.push_back(left ? 1 : 0);
    }
    out.combinations.push_back(std::move(sm));
  }
  std::vector<AgentPrediction> per_agent(intentions.size());
  for (std::size_t q = 0; q < intentions.size(); ++q) {
    per_agent[q].id = intentions[q].id;
    for (Acc& x : acc[q]) {
      const double W = x.mode.probability > 0.0 ? x.mode.probability : 1.0;
      for (std::size_t k = 0; k < steps; ++k) {
        const double mx = x.sx[k] / W, my = x.sy[k] / W;
        x.mode.points.push_back({t0 + static_cast<double>(k + 1) * dt, mx, my, std::atan2(x.ss[k], x.sc[k]), x.sv[k] / W});
        // E[var + |p|^2 / 2] - |mean|^2 / 2: the spread within and between the merged futures.
        x.mode.sigma_m.push_back(std::sqrt(std::max(0.0, x.s2[k] / W - 0.5 * (mx * mx + my * my))));
      }
      per_agent[q].modes.push_back(std::move(x.mode));
    }
    // Modes that differ only in orders that leave the path as it is are one (mode_variants.hpp).
    per_agent[q].modes = mergeCloseModes(per_agent[q].modes, cfg.mode_merge_distance_m);
    // Longitudinal variants of every mode (mode_variants.hpp).
    if (cfg.standing_start_rate_per_s > 0.0 || cfg.mode_speed_spread_mps2 > 0.0) {
      const std::size_t slot = filter_.slot(intentions[q].id);
      const auto& z = measured[slot];
      VariantStart st{z ? z->x : intentions[q].mean_x, z ? z->y : intentions[q].mean_y,
                      z ? z->theta : intentions[q].mean_theta, z ? z->v : intentions[q].mean_v, t0};
      per_agent[q].modes = longitudinalVariants(per_agent[q].modes, st, cfg.standing_start_rate_per_s,
                                                cfg.mode_speed_spread_mps2, cfg.mode_speed_variants);
    }
    std::stable_sort(per_agent[q].modes.begin(), per_agent[q].modes.end(),
                     [](const AgentMode& x, const AgentMode& y) { return x.probability > y.probability; });
  }
  out.agents = std::move(per_agent);
  return out;
}

}  // namespace interplay
