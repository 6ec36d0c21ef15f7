// Rollouts and the interactive / map-based predictor on the built-in 4-way intersection (drawing
// in test_routes.cpp).

#include "interplay/error.hpp"
#include "interplay/filter/scene_tables_build.hpp"
#include "interplay/kernels/action_bounds.hpp"
#include "interplay/kernels/rollout.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/predict/mode_variants.hpp"
#include "interplay/predict/scene_predictor.hpp"
#include "support/all_way_stop_map.hpp"
#include "support/scene_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <utility>

using namespace interplay;
using namespace interplay::kernels;

namespace {

Route routeOf(const Map& map, std::vector<LaneId> ids, double start_s = 0.0) {
  std::vector<LaneIndex> lanes;
  for (LaneId id : ids) lanes.push_back(*map.find(id));
  return makeRoute(map, lanes, start_s);
}

// A one-particle start state on the given routes (one route per agent), exactly on the centreline.
struct RolloutScene {
  Map map = loadBuiltinMap("intersection4");
  std::vector<std::vector<Route>> routes;
  SceneTables tables;
  ParticleStore start;
  PropagateParams params;

  RolloutScene(const std::vector<std::vector<LaneId>>& route_ids, const std::vector<double>& s0,
               const std::vector<double>& v0, Map on = loadBuiltinMap("intersection4"))
      : map(std::move(on)) {
    std::vector<detail::SlotRoutes> slots;
    for (const auto& ids : route_ids) routes.push_back({routeOf(map, ids)});
    for (auto& r : routes) slots.push_back({true, 4.5, &r});
    tables = buildSceneTablesFor(slots);
    start.resize(routes.size(), 1);
    for (std::size_t i = 0; i < routes.size(); ++i) {
      const Route& r = routes[i][0];
      const Vec2 p = r.path.pointAt(s0[i]);
      start.x[i] = p.x();
      start.y[i] = p.y();
      start.theta[i] = r.path.headingAt(s0[i]);
      start.v[i] = v0[i];
      start.route[i] = 0;
      start.route_s[i] = s0[i];
    }
  }
  SceneTables buildSceneTablesFor(const std::vector<detail::SlotRoutes>& slots) {
    return detail::buildSceneTables(map, slots, params.action);
  }
  RolloutResult run(std::size_t steps, std::span<const FixedPlan> fixed = {}) {
    ParticleStore scratch(start.agents(), 1);
    return rollout(start, scratch, tables, params, steps, fixed);
  }
  double sOf(std::size_t agent, const Kinematics& k) const { return routes[agent][0].path.project({k.x, k.y}).s_m; }
};

}  // namespace

TEST(Rollout, SingleAgentOnAStraightLaneFollowsTheIdmRecurrence) {
  RolloutScene sc({{41, 142, 22}}, {20.0}, {6.0});
  const RolloutResult r = sc.run(50);
  const ActionParams& ap = sc.params.action;
  Kinematics k{sc.start.x[0], sc.start.y[0], 0.0, 6.0};
  for (std::size_t step = 0; step < 50; ++step) {
    const double v_lim = sc.map.lane(*sc.map.find(41)).speed_limit_mps;
    const double a = std::min(ap.accel_max_mps2, idmAcceleration(k.v, v_lim, kInf, 0.0, ap));
    k = integrate(k, a, 0.0, ap.dt_s);
    EXPECT_NEAR(r.states[step].x, k.x, 1e-9) << step;
    EXPECT_NEAR(r.states[step].y, -1.75, 1e-9) << step;
    EXPECT_NEAR(r.states[step].v, k.v, 1e-9) << step;
  }
  EXPECT_EQ(r.left_route[0], 0);
}

namespace {

// V0 turns left from the south (minor road, 8 m before the box at 5 m/s), V1 crosses from the west
// (main road, 80 m before the box at 10 m/s): V0 can make it first, or wait. (Closer, the left
// turn's curve speed makes passing first impossible, and V0 then passes after anyway.)
RolloutScene crossingScene(bool v0_before) {
  RolloutScene sc({{11, 114, 42}, {41, 142, 22}}, {92.0, 20.0}, {5.0, 10.0});
  sc.start.maneuver[0] = v0_before ? 0b10u : 0u;
  return sc;
}

}  // namespace

TEST(Rollout, CarriedHeadingAgreesWithAStepByStepReferenceThroughATurn) {
  // The rollout carries cos and sin of each heading from step to step; the reference recomputes
  // them from the heading with libm (actionBounds without them, integrate): a left turn at 5 m/s.
  RolloutScene sc({{11, 114, 42}}, {85.0}, {5.0});
  const std::size_t steps = 60;
  const RolloutResult r = sc.run(steps);
  ParticleStore cur = sc.start, next = sc.start;
  const ActionParams& ap = sc.params.action;
  const double offset = ap.rollout_sigma_factor * ap.sigma_accel_mps2;
  double max_turn = 0.0;
  for (std::size_t k = 0; k < steps; ++k) {
    const ActionBounds b = actionBounds(cur, sc.tables, sc.params, 0, 0);
    const double a = meanAccelerationWithOffset(b.range, offset, ap);
    const Kinematics k1 = integrate({cur.x[0], cur.y[0], cur.theta[0], cur.v[0]}, a, b.lane_keeping_yaw_rate, ap.dt_s);
    max_turn = std::max(max_turn, std::abs(b.lane_keeping_yaw_rate));
    next.x[0] = k1.x;
    next.y[0] = k1.y;
    next.theta[0] = std::abs(k1.theta) < std::numbers::pi ? k1.theta : std::remainder(k1.theta, 2.0 * std::numbers::pi);
    next.v[0] = std::max(0.0, k1.v);
    const double moved = std::hypot(k1.x - cur.x[0], k1.y - cur.y[0]);
    next.route_s[0] = profileProject(sc.tables.route(0, 0), k1.x, k1.y, cur.route_s[0] - moved - 2.0, cur.route_s[0] + moved + 2.0);
    std::swap(cur, next);
    EXPECT_NEAR(r.states[k].x, cur.x[0], 1e-9) << k;
    EXPECT_NEAR(r.states[k].y, cur.y[0], 1e-9) << k;
    EXPECT_NEAR(r.states[k].theta, cur.theta[0], 1e-12) << k;
    EXPECT_NEAR(r.states[k].v, cur.v[0], 1e-12) << k;
  }
  EXPECT_GT(max_turn, 0.3) << "the scene must turn";
}

TEST(ActionBounds, AllWayStopTurnsLetTheAgentPastItsLineGoBeforeOneThatMustStillStop) {
  // The all-way-stop crossing: the lines are at route s = 75 on both approaches, the area about
  // 3 m beyond. V0 creeps past its line at 1.5 m/s (2 s to the area); V1 comes at 10 m/s, 12.75 m
  // before its line (1.6 s to the area, were it not to stop). No passing order is negotiated.
  const auto scene = [](bool turns, double v1_s0) {
    RolloutScene sc({{1, 2, 3}, {4, 5, 6}}, {73.0, v1_s0}, {1.5, 10.0}, test::allWayStopCrossing());
    sc.params.maneuvers = false;
    sc.params.action.all_way_stop_turns = turns;
    return sc;
  };
  const auto yields = [](const RolloutScene& sc, std::size_t agent) {
    return actionBounds(sc.start, sc.tables, sc.params, agent, 0).conflict_max < kInf;
  };
  {
    RolloutScene sc = scene(false, 60.0);
    const ConflictEntry& c = sc.tables.conflicts[sc.tables.pair(0, 0, 1, 0).conflict_begin];
    ASSERT_EQ(sc.tables.pair(0, 0, 1, 0).conflict_count, 1u);
    EXPECT_FALSE(c.own_priority || c.other_priority) << "an all-way stop: negotiated";
    const auto lineOf = [&](std::size_t agent) {
      for (const RouteStop& st : sc.routes[agent][0].stops)
        if (st.must_stop) return st.s_m;
      return -kInf;
    };
    EXPECT_EQ(c.own_line, lineOf(0));
    EXPECT_EQ(c.other_line, lineOf(1));
    EXPECT_GT(c.own_line, 73.0 + 2.25 - sc.params.action.stopped_distance_m) << "V0 has stopped or passed";
    EXPECT_GT(c.other_line - (60.0 + 2.25), sc.params.action.stopped_distance_m) << "V1 has not";
    EXPECT_TRUE(yields(sc, 0)) << "first come, first served: V1 would be there first";
    EXPECT_FALSE(yields(sc, 1));
  }
  {
    RolloutScene sc = scene(true, 60.0);
    EXPECT_FALSE(yields(sc, 0)) << "V0 has passed its line, V1 must still stop at its own";
    EXPECT_TRUE(yields(sc, 1));
  }
  {
    // V1 within stopped_distance of its line, at 1 m/s: both have had their stop, first come, first
    // served (V0 2 s from the area, V1 5 s; V0 at 0.5 m/s 6 s).
    RolloutScene sc = scene(true, 71.0);
    sc.start.v[1] = 1.0;
    EXPECT_FALSE(yields(sc, 0)) << "V0 is closer to the area in time";
    EXPECT_TRUE(yields(sc, 1));
    sc.start.v[0] = 0.5;
    EXPECT_TRUE(yields(sc, 0)) << "slower, V0 comes second";
    EXPECT_FALSE(yields(sc, 1));
  }
}

TEST(Rollout, AgentPassingAfterKeepsTheTimeGapAtTheConflictArea) {
  RolloutScene sc = crossingScene(false);
  const PairSlice& slice = sc.tables.pair(0, 0, 1, 0);
  ASSERT_EQ(slice.conflict_count, 1u);
  const ConflictEntry& c = sc.tables.conflicts[slice.conflict_begin];
  ASSERT_FALSE(c.own_priority);
  const std::size_t steps = 60;
  const RolloutResult r = sc.run(steps);
  double t_v0_enters = kInf, t_v1_leaves = kInf;
  for (std::size_t k = 0; k < steps; ++k) {
    const double t = 0.2 * static_cast<double>(k + 1);
    if (t_v0_enters == kInf && sc.sOf(0, r.states[k]) + 2.25 >= c.own_entry) t_v0_enters = t;
    if (t_v1_leaves == kInf && sc.sOf(1, r.states[steps + k]) - 2.25 >= c.other_exit) t_v1_leaves = t;
  }
  ASSERT_LT(t_v1_leaves, kInf);
  ASSERT_LT(t_v0_enters, kInf) << "V0 goes once V1 has passed";
  EXPECT_GE(t_v0_enters, t_v1_leaves + sc.params.action.conflict_time_gap_s - 0.2 - 1e-9);
}

TEST(Rollout, AgentPassingBeforeLeavesTheAreaFirst) {
  RolloutScene sc = crossingScene(true);
  const ConflictEntry& c = sc.tables.conflicts[sc.tables.pair(0, 0, 1, 0).conflict_begin];
  const std::size_t steps = 60;
  const RolloutResult r = sc.run(steps);
  double t_v0_leaves = kInf, t_v1_enters = kInf;
  for (std::size_t k = 0; k < steps; ++k) {
    const double t = 0.2 * static_cast<double>(k + 1);
    if (t_v0_leaves == kInf && sc.sOf(0, r.states[k]) - 2.25 >= c.own_exit) t_v0_leaves = t;
    if (t_v1_enters == kInf && sc.sOf(1, r.states[steps + k]) + 2.25 >= c.other_entry) t_v1_enters = t;
  }
  ASSERT_LT(t_v0_leaves, kInf);
  EXPECT_LT(t_v0_leaves, t_v1_enters);
  // V1 has right of way and is not slowed by V0.
  const RolloutResult alone = RolloutScene({{41, 142, 22}}, {20.0}, {10.0}).run(steps);
  for (std::size_t k = 0; k < steps; ++k) EXPECT_NEAR(r.states[steps + k].x, alone.states[k].x, 1e-9);
}

TEST(Rollout, AgentRunningPastItsRouteContinuesMapFreeAndIsFlagged) {
  RolloutScene sc({{22}}, {90.0}, {10.0});  // 18 m before the end of the map
  const RolloutResult r = sc.run(20);
  EXPECT_EQ(r.left_route[0], 1);
  const Kinematics& last = r.states.back();
  EXPECT_GT(last.x, 108.0);
  EXPECT_NEAR(last.y, -1.75, 1e-6);
  EXPECT_TRUE(std::isfinite(last.v));
}

namespace {

std::shared_ptr<const Map> intersection() { return std::make_shared<const Map>(loadBuiltinMap("intersection4")); }

FilterConfig precise(unsigned threads = 0) {
  FilterConfig c = preset("paper");
  c.measurement_noise = {0.5, 0.5, 0.1, 0.5};
  c.threads = threads;
  return c;
}

std::vector<test::ScriptedAgent> leftTurnScene(const Map& map) {
  test::ScriptedAgent v0{1, routeOf(map, {11, 114, 42}), test::driveStopGo(60.0, 8.0, 97.0, 7.0, 1.5)};
  test::ScriptedAgent v1{2, routeOf(map, {41, 142, 22}), [](double t) { return 40.0 + 10.0 * t; }};
  return {v0, v1};
}

void feed(Predictor& p, const std::vector<test::ScriptedAgent>& script, double t_end) {
  for (int k = 0; 0.2 * k <= t_end + 1e-9; ++k) p.update(0.2 * k, test::measure(script, 0.2 * k));
}

// Whether V0 passes after V1 in the left-turn scene at t = 5 s, and whether that binds it within
// the horizon, depends on the particles: the mechanisms below show on about half of the seeds (5 of
// 8 with the Philox-4x64 streams, 4-5 of 8 with the batched Philox-4x32 normals). The tests check
// them on the seeds where they show and require that some seed of this set shows them: a broken
// mechanism shows on none.
constexpr std::uint64_t kYieldSeeds[] = {1, 2, 3, 4, 5, 6};

// The left-turn scene fed to 5 s and predicted 4 s ahead by two predictors of one seed: with
// `base` and with `base` changed by `change` (the rest of the configuration the same).
std::pair<ScenePrediction, ScenePrediction> leftTurnWithAndWithout(const std::shared_ptr<const Map>& map,
                                                                   FilterConfig base,
                                                                   const std::function<void(FilterConfig&)>& change) {
  ScenePredictor plain(map, base);
  change(base);
  ScenePredictor changed(map, base);
  const auto scene = leftTurnScene(*map);
  feed(plain, scene, 5.0);
  feed(changed, scene, 5.0);
  PredictOptions o;
  o.horizon_s = 4.0;
  return {plain.predict(o), changed.predict(o)};
}

}  // namespace

TEST(ScenePredictor, CombinationProbabilitiesSumToOneMinusThePrunedMass) {
  const auto map = intersection();
  ScenePredictor p(map, precise());
  feed(p, leftTurnScene(*map), 5.0);
  PredictOptions all;
  const ScenePrediction full = p.predict(all);
  EXPECT_EQ(full.model, "interactive");
  EXPECT_GT(full.combinations.size(), 3u);
  double sum = 0.0;
  for (const SceneMode& m : full.combinations) sum += m.probability;
  EXPECT_NEAR(sum, 1.0, 1e-9);
  EXPECT_EQ(full.pruned_probability, 0.0);
  for (const AgentPrediction& a : full.agents) {
    double s = 0.0;
    for (const AgentMode& m : a.modes) {
      s += m.probability;
      ASSERT_EQ(m.points.size(), 50u);
      ASSERT_EQ(m.sigma_m.size(), 50u);
      EXPECT_NEAR(m.points.back().t_s, full.t0_s + 10.0, 1e-9);
      for (std::size_t k = 1; k < m.sigma_m.size(); ++k) EXPECT_GE(m.sigma_m[k], m.sigma_m[k - 1] - 1e-9);
    }
    EXPECT_NEAR(s, 1.0, 1e-9);
  }
  PredictOptions top;
  top.max_combinations = 3;
  top.min_probability = 0.05;
  const ScenePrediction pruned = p.predict(top);
  EXPECT_LE(pruned.combinations.size(), 3u);
  double kept = 0.0;
  for (const SceneMode& m : pruned.combinations) kept += m.probability;
  EXPECT_GT(pruned.pruned_probability, 0.0);
  EXPECT_NEAR(kept + pruned.pruned_probability, 1.0, 1e-9);
  EXPECT_EQ(pruned.combinations_total, full.combinations.size());
}

TEST(ScenePredictor, IdenticalForOneAndTwoThreads) {
  const auto map = intersection();
  ScenePredictor one(map, precise(1)), two(map, precise(2));
  feed(one, leftTurnScene(*map), 5.0);
  feed(two, leftTurnScene(*map), 5.0);
  const ScenePrediction a = one.predict({}), b = two.predict({});
  ASSERT_EQ(a.combinations.size(), b.combinations.size());
  for (std::size_t c = 0; c < a.combinations.size(); ++c) {
    EXPECT_EQ(a.combinations[c].probability, b.combinations[c].probability);
    for (std::size_t q = 0; q < a.combinations[c].trajectories.size(); ++q)
      for (std::size_t k = 0; k < a.combinations[c].trajectories[q].size(); ++k) {
        EXPECT_EQ(a.combinations[c].trajectories[q][k].x, b.combinations[c].trajectories[q][k].x);
        EXPECT_EQ(a.combinations[c].trajectories[q][k].y, b.combinations[c].trajectories[q][k].y);
      }
  }
}

TEST(ScenePredictor, MapBasedModelIgnoresTheOtherAgent) {
  const auto map = intersection();
  FilterConfig cfg = preset("map-based");
  cfg.measurement_noise = precise().measurement_noise;
  ScenePredictor p(map, cfg);
  feed(p, leftTurnScene(*map), 5.0);
  const ScenePrediction pr = p.predict({});
  EXPECT_EQ(pr.model, "map-based");
  for (const AgentPrediction& a : pr.agents)
    for (const AgentMode& m : a.modes) EXPECT_TRUE(m.orders.empty());
}

TEST(ScenePredictor, EgoConditioningFixesThePlanAndTheOthersReact) {
  // V0 reacts to V1's plan in a mode in which it passes after V1 (see kYieldSeeds).
  const auto map = intersection();
  std::size_t seeds_reacting = 0;
  for (const std::uint64_t seed : kYieldSeeds) {
    FilterConfig cfg = precise();
    cfg.seed = seed;
    ScenePredictor p(map, cfg);
    feed(p, leftTurnScene(*map), 5.0);
    const double t0 = 5.0;
    auto plan = [&](double v) {
      std::vector<TrajectoryPoint> pts;
      const Route r = routeOf(*map, {41, 142, 22});
      for (int k = 0; k <= 50; ++k) {
        const double s = 90.0 + v * 0.2 * k;
        const Vec2 q = r.path.pointAt(s);
        pts.push_back({t0 + 0.2 * k, q.x(), q.y(), 0.0, v});
      }
      return pts;
    };
    PredictOptions go, stop;
    go.ego = stop.ego = 2;
    go.ego_plan = plan(10.0);
    stop.ego_plan = plan(0.0);  // V1 stands 10 m before the junction
    const ScenePrediction a = p.predict(go), b = p.predict(stop);
    for (const SceneMode& m : a.combinations) {
      EXPECT_NEAR(m.trajectories[1].back().x, go.ego_plan.back().x, 1e-9) << "seed " << seed;
    }
    // V0 reacts: in the mode where it passes after V1, it waits for a V1 that never comes.
    double diff = 0.0;
    for (const AgentMode& ma : a.agent(1)->modes)
      for (const AgentMode& mb : b.agent(1)->modes) {
        if (ma.route != mb.route || ma.orders.size() != mb.orders.size()) continue;
        bool same_orders = true;
        for (std::size_t q = 0; q < ma.orders.size(); ++q)
          same_orders = same_orders && ma.orders[q].other == mb.orders[q].other && ma.orders[q].before == mb.orders[q].before;
        if (!same_orders) continue;
        for (std::size_t k = 0; k < ma.points.size(); ++k)
          diff = std::max(diff, std::hypot(ma.points[k].x - mb.points[k].x, ma.points[k].y - mb.points[k].y));
      }
    if (diff > 1.0) ++seeds_reacting;
  }
  EXPECT_GT(seeds_reacting, 0u) << "V0's modes never react to V1's plan";
}

TEST(ScenePredictor, RejectsBadRequests) {
  const auto map = intersection();
  ScenePredictor p(map, precise());
  EXPECT_THROW(p.predict({}), InputError) << "before any update";
  feed(p, leftTurnScene(*map), 1.0);
  PredictOptions o;
  o.horizon_s = 0.0;
  EXPECT_THROW(p.predict(o), InputError);
  o.horizon_s = -1.0;
  EXPECT_THROW(p.predict(o), InputError);
  o.horizon_s = 1.3;
  EXPECT_THROW(p.predict(o), InputError);
  o.horizon_s = 2.0;
  o.ego = 99;
  o.ego_plan = {{1.0, 0, 0, 0, 0}};
  EXPECT_THROW(p.predict(o), InputError);
  o.ego = 1;
  o.ego_plan.clear();
  EXPECT_THROW(p.predict(o), InputError);
}

TEST(ScenePredictor, RolloutsFromTheMeasurementStartAtTheMeasuredState) {
  const auto map = intersection();
  FilterConfig cfg = precise();
  cfg.rollout_from_measurement = true;
  ScenePredictor p(map, cfg);
  const auto scene = leftTurnScene(*map);
  feed(p, scene, 5.0);
  PredictOptions o;
  o.horizon_s = 2.0;
  const ScenePrediction pred = p.predict(o);
  for (const AgentPrediction& a : pred.agents) {
    const auto z = p.filter().lastMeasurement(a.id);
    ASSERT_TRUE(z.has_value());
    for (const AgentMode& m : a.modes) {
      // One step of 0.2 s from the measured pose: about v dt along the measured heading.
      const TrajectoryPoint& q = m.points.front();
      const double along = (q.x - z->x) * std::cos(z->theta) + (q.y - z->y) * std::sin(z->theta);
      const double across = -(q.x - z->x) * std::sin(z->theta) + (q.y - z->y) * std::cos(z->theta);
      EXPECT_NEAR(along, z->v * 0.2, 0.1 + 0.5 * 0.2 * 0.2 * 8.0) << "agent " << a.id;
      EXPECT_NEAR(across, 0.0, 0.1) << "agent " << a.id;
    }
  }
  EXPECT_THROW(p.filter().lastMeasurement(987654), InputError);
}

TEST(SceneFilter, RouteRejuvenationKeepsEveryRouteAlive) {
  // Without rejuvenation the particles may lose a route for good; with it every hypothesis keeps
  // about p / routes of the particles at least, and results stay a pure function of the seed.
  const auto map = intersection();
  FilterConfig cfg = precise();
  cfg.route_switch_probability = 0.05;
  cfg.threads = 1;
  ScenePredictor one(map, cfg);
  cfg.threads = 2;
  ScenePredictor two(map, cfg);
  const auto scene = leftTurnScene(*map);
  feed(one, scene, 8.0);
  feed(two, scene, 8.0);
  for (const AgentIntention& a : one.filter().intentions()) {
    if (a.routes.size() < 2) continue;
    for (const RouteBelief& r : a.routes) EXPECT_GT(r.probability, 0.0) << "agent " << a.id;
  }
  const auto ia = one.filter().intentions(), ib = two.filter().intentions();
  ASSERT_EQ(ia.size(), ib.size());
  for (std::size_t i = 0; i < ia.size(); ++i)
    for (std::size_t r = 0; r < ia[i].routes.size(); ++r) EXPECT_EQ(ia[i].routes[r].probability, ib[i].routes[r].probability);
}

TEST(ScenePredictor, ModesExplainEveryStepAndSpanTheSpeedWithVariants) {
  // V0 on the minor road brakes for the stop / V1 (left-turn scene at t = 5 s): every mode of the
  // interactive model explains each point; with a speed spread every mode splits into nominal,
  // slow and fast, the variants of one route/maneuver sum to its mass, and the ML mode is nominal.
  // Some explanation names another agent as what binds (see kYieldSeeds).
  const auto map = intersection();
  std::size_t seeds_bound_by_other = 0;
  for (const std::uint64_t seed : kYieldSeeds) {
    FilterConfig cfg = precise();
    cfg.seed = seed;
    cfg.rollout_from_measurement = true;
    const auto [a, b] = leftTurnWithAndWithout(map, cfg, [](FilterConfig& c) { c.mode_speed_spread_mps2 = 0.4; });
    std::size_t bound_by_other = 0;
    for (const AgentPrediction& ap : a.agents) {
      const AgentPrediction* bp = b.agent(ap.id);
      ASSERT_NE(bp, nullptr);
      EXPECT_EQ(bp->modes.size(), 3 * ap.modes.size());
      double sum = 0.0;
      for (const AgentMode& m : bp->modes) sum += m.probability;
      EXPECT_NEAR(sum, 1.0, 1e-9);
      EXPECT_EQ(bp->modes.front().variant, "nominal");
      for (const AgentMode& m : ap.modes) {
        ASSERT_EQ(m.explanation.size(), m.points.size());
        EXPECT_TRUE(m.variant.empty());
        for (const ActionExplanation& e : m.explanation) {
          if (e.other) {
            EXPECT_NE(*e.other, ap.id);
            ++bound_by_other;
          }
          EXPECT_TRUE(std::isfinite(e.accel_mps2));
        }
      }
    }
    if (bound_by_other > 0) ++seeds_bound_by_other;
  }
  EXPECT_GT(seeds_bound_by_other, 0u) << "no explanation names another agent: someone yields to or follows someone";
}

TEST(ScenePredictor, ModesOfOneRouteThatStayTogetherAreJoined) {
  // The left-turn scene at t = 5 s: with a merge distance the predictor's modes are the modes
  // without it joined by mergeCloseModes (same filter, same rollouts), every agent keeps its
  // probability mass, and in some seed some agent has modes joined (else the test says nothing).
  const auto map = intersection();
  std::size_t joined = 0;
  for (const std::uint64_t seed : kYieldSeeds) {
    FilterConfig cfg = precise();
    cfg.seed = seed;
    const auto [a, b] = leftTurnWithAndWithout(map, cfg, [](FilterConfig& c) { c.mode_merge_distance_m = 1.0; });
    for (const AgentPrediction& ap : a.agents) {
      const AgentPrediction* bp = b.agent(ap.id);
      ASSERT_NE(bp, nullptr);
      const std::vector<AgentMode> expected = mergeCloseModes(ap.modes, 1.0);
      ASSERT_EQ(bp->modes.size(), expected.size()) << "seed " << seed << " agent " << ap.id;
      std::vector<double> pe, pb;
      for (const AgentMode& m : expected) pe.push_back(m.probability);
      for (const AgentMode& m : bp->modes) pb.push_back(m.probability);
      std::sort(pe.begin(), pe.end());
      std::sort(pb.begin(), pb.end());
      double sum = 0.0;
      for (std::size_t i = 0; i < pb.size(); ++i) {
        EXPECT_NEAR(pb[i], pe[i], 1e-12);
        sum += pb[i];
      }
      EXPECT_NEAR(sum, 1.0, 1e-9);
      if (bp->modes.size() < ap.modes.size()) ++joined;
    }
  }
  EXPECT_GT(joined, 0u) << "no modes joined in any seed";
}

TEST(ScenePredictor, RolloutsStartWithTheMeasuredAcceleration) {
  // A vehicle that has been accelerating at 1.5 m/s^2: with continuity the first predicted step
  // keeps accelerating that way (the model alone would take its IDM action).
  const auto map = intersection();
  FilterConfig cfg = precise();
  cfg.rollout_from_measurement = true;
  cfg.action.rollout_accel_relax_s = 1.0;
  ScenePredictor p(map, cfg);
  test::ScriptedAgent v{1, routeOf(*map, {41, 142, 22}), [](double t) { return 10.0 + 5.0 * t + 0.75 * t * t; }};
  feed(p, {v}, 2.0);
  const MeasuredRates rates = p.filter().measuredRates(1);
  ASSERT_TRUE(rates.valid);
  EXPECT_NEAR(rates.accel_mps2, 1.5, 0.05);
  EXPECT_NEAR(rates.yaw_rate_rps, 0.0, 1e-6);
  PredictOptions o;
  o.horizon_s = 1.0;
  const ScenePrediction pred = p.predict(o);
  const AgentMode& m = pred.agents.front().modes.front();
  const auto z = p.filter().lastMeasurement(1);
  EXPECT_NEAR(m.points[0].v, z->v + rates.accel_mps2 * 0.2, 1e-6);
  EXPECT_NEAR(m.explanation[0].accel_mps2, rates.accel_mps2, 1e-5);
  EXPECT_THROW(p.filter().measuredRates(42), InputError);
}
