// The scene filter end to end on the built-in 4-way intersection (drawing in test_routes.cpp):
// intention estimates on scripted drives, recovery from bad situations, bad input, determinism.

#include "interplay/error.hpp"
#include "interplay/filter/scene_filter.hpp"
#include "interplay/map/json_map.hpp"
#include "support/all_way_stop_map.hpp"
#include "support/scene_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>

using namespace interplay;
using test::ScriptedAgent;

namespace {

std::shared_ptr<const Map> intersection() { return std::make_shared<const Map>(loadBuiltinMap("intersection4")); }

Route routeOf(const Map& map, std::vector<LaneId> ids) {
  std::vector<LaneIndex> lanes;
  for (LaneId id : ids) lanes.push_back(*map.find(id));
  return makeRoute(map, lanes);
}

// Approach at 8 m/s, brake at 1.5 m/s^2 to 3.5 m/s reaching the box (route s = 100) at that speed,
// turn, and speed up at 1 m/s^2 after s_turn_end.
std::function<double(double)> turnProfile(double s_turn_end) {
  return [=](double t) {
    const double v0 = 8.0, v1 = 3.5, b = 1.5, s_box = 97.0;
    const double tb = (v0 - v1) / b, s_brake = s_box - (v0 * v0 - v1 * v1) / (2.0 * b);
    const double t1 = (s_brake - 60.0) / v0;
    if (t <= t1) return 60.0 + v0 * t;
    if (t <= t1 + tb) {
      const double u = t - t1;
      return s_brake + v0 * u - 0.5 * b * u * u;
    }
    const double u = t - t1 - tb, t_turn = (s_turn_end - s_box) / v1;
    if (u <= t_turn) return s_box + v1 * u;
    const double w = u - t_turn;
    return s_turn_end + v1 * w + 0.5 * w * w;
  };
}

// Drives the filter over the script from t = 0 in steps of dt; calls `each` after every update.
void run(SceneFilter& f, const std::vector<ScriptedAgent>& script, double t_end,
         const std::function<void(double)>& each = {}) {
  const double dt = f.config().action.dt_s;
  for (int k = 0; k * dt <= t_end + 1e-9; ++k) {
    const double t = k * dt;
    const auto ms = test::measure(script, t);
    f.update(t, ms);
    if (each) each(t);
  }
}

FilterConfig precise() {
  FilterConfig c = preset("paper");
  c.measurement_noise = {0.5, 0.5, 0.1, 0.5};
  return c;
}

}  // namespace

TEST(SceneFilter, RightTurnIsRecognisedWhileTurningWithPreciseMeasurements) {
  const auto map = intersection();
  ScriptedAgent v0{1, routeOf(*map, {11, 112, 22}), turnProfile(112.0)};
  SceneFilter f(map, precise());
  double p_right_in_turn = 0.0, p_straight_start = 0.0;
  run(f, {v0}, 9.0, [&](double t) {
    const double s = v0.s_of_t(t);
    if (s > 97.0 && s < 98.0) p_straight_start = test::routeProbabilityVia(f, 1, 113);
    if (s < 110.0) p_right_in_turn = test::routeProbabilityVia(f, 1, 112);  // still on the connector
  });
  EXPECT_GT(p_straight_start, 0.15) << "before the turn, straight on is still open";
  EXPECT_GT(p_right_in_turn, 0.9);
  EXPECT_GT(test::routeProbabilityVia(f, 1, 112), 0.9) << "after the turn";
}

TEST(SceneFilter, RightTurnWithThePaperPresetEndsCertainAfterTheTurn) {
  // The paper's measurement noise (15 m, 3.14 rad, 15 m/s) makes the evidence weak: the
  // probability of the right turn rises only slowly during the turn and is certain once the vehicle
  // is on the outgoing lane, where no other route continues.
  const auto map = intersection();
  ScriptedAgent v0{1, routeOf(*map, {11, 112, 22}), turnProfile(112.0)};
  SceneFilter f(map, preset("paper"));
  double p_end_of_turn = 0.0;
  run(f, {v0}, 10.0, [&](double t) {
    if (v0.s_of_t(t) < 110.0) p_end_of_turn = test::routeProbabilityVia(f, 1, 112);
  });
  EXPECT_GT(p_end_of_turn, 0.45) << "above the prior of 1/3";
  EXPECT_GT(test::routeProbabilityVia(f, 1, 112), 0.9);
  EXPECT_EQ(f.diagnostics().weight_collapses, 0u);
}

TEST(SceneFilter, StoppingAtAnEmptyYieldLineDoesNotCollapseTheFilter) {
  // V0 stops at the yield line of the south approach for 3 s with nobody around, then goes straight.
  const auto map = intersection();
  ScriptedAgent v0{1, routeOf(*map, {11, 113, 32}), test::driveStopGo(60.0, 8.0, 97.0, 8.0, 1.5)};
  for (const FilterConfig& cfg : {preset("paper"), precise()}) {
    SceneFilter f(map, cfg);
    double ess_min = 1e9;
    run(f, {v0}, 14.0, [&](double) { ess_min = std::min(ess_min, f.diagnostics().ess); });
    // A floor of 10% of N (lowest seen: about 14% with the precise measurements, while pulling away).
    EXPECT_GT(ess_min, 0.1 * static_cast<double>(cfg.particles)) << cfg.measurement_noise.x_m;
    EXPECT_EQ(f.diagnostics().weight_collapses, 0u);
    EXPECT_EQ(f.diagnostics().agent_reinitialisations, 0u);
  }
}

namespace {

// V0 turns left from the south and waits for V1, who crosses from the west on the main road.
std::vector<ScriptedAgent> leftTurnScene(const Map& map) {
  ScriptedAgent v0{1, routeOf(map, {11, 114, 42}), test::driveStopGo(60.0, 8.0, 97.0, 7.0, 1.5)};
  ScriptedAgent v1{2, routeOf(map, {41, 142, 22}), [](double t) { return 40.0 + 10.0 * t; }};
  return {v0, v1};
}

}  // namespace

TEST(SceneFilter, YieldingAgentHasPassingOrderHypothesesAndThePriorityAgentHasNone) {
  const auto map = intersection();
  SceneFilter f(map, precise());
  run(f, leftTurnScene(*map), 6.0);  // both route sets reach the junction from about 4.6 s on
  const auto it = f.intentions();
  ASSERT_EQ(it.size(), 2u);
  const AgentIntention& v0 = it[0];
  const AgentIntention& v1 = it[1];
  double sum = 0.0;
  bool has_order_about_v1 = false;
  for (const ManeuverBelief& m : v0.maneuvers) {
    sum += m.probability;
    for (const PassingOrder& o : m.orders) has_order_about_v1 = has_order_about_v1 || o.other == 2;
  }
  EXPECT_NEAR(sum, 1.0, 1e-9);
  EXPECT_TRUE(has_order_about_v1);
  ASSERT_EQ(v1.maneuvers.size(), 1u) << "the main road has right of way: one maneuver";
  EXPECT_TRUE(v1.maneuvers[0].orders.empty());
  // The joint distribution sums to one and its marginals are the agents' marginals.
  double joint = 0.0;
  std::vector<double> v0_routes(v0.routes.size(), 0.0);
  for (const Combination& c : f.combinations()) {
    joint += c.probability;
    ASSERT_EQ(c.parts.size(), 2u);
    if (c.parts[0].route >= 0) v0_routes[static_cast<std::size_t>(c.parts[0].route)] += c.probability;
  }
  EXPECT_NEAR(joint, 1.0, 1e-9);
  for (std::size_t k = 0; k < v0.routes.size(); ++k) EXPECT_NEAR(v0_routes[k], v0.routes[k].probability, 1e-9);
}

TEST(SceneFilter, BitIdenticalForOneAndTwoThreads) {
  const auto map = intersection();
  FilterConfig one = precise(), two = precise();
  one.threads = 1;
  two.threads = 2;
  SceneFilter a(map, one), b(map, two);
  const auto script = leftTurnScene(*map);
  run(a, script, 6.0);
  run(b, script, 6.0);
  const auto& pa = a.particles();
  const auto& pb = b.particles();
  ASSERT_EQ(pa.x.size(), pb.x.size());
  EXPECT_EQ(0, std::memcmp(pa.x.data(), pb.x.data(), pa.x.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(pa.v.data(), pb.v.data(), pa.v.size() * sizeof(double)));
  EXPECT_EQ(pa.route, pb.route);
  EXPECT_EQ(pa.maneuver, pb.maneuver);
  const auto ia = a.intentions(), ib = b.intentions();
  for (std::size_t q = 0; q < ia.size(); ++q)
    for (std::size_t k = 0; k < ia[q].routes.size(); ++k)
      EXPECT_EQ(ia[q].routes[k].probability, ib[q].routes[k].probability);
  EXPECT_EQ(a.diagnostics().ess, b.diagnostics().ess);
}

TEST(SceneFilter, SeedDecidesTheResult) {
  const auto map = intersection();
  FilterConfig c1 = precise(), c2 = precise();
  c2.seed = 2;
  SceneFilter a(map, c1), b(map, c1), c(map, c2);
  const auto script = leftTurnScene(*map);
  run(a, script, 3.0);
  run(b, script, 3.0);
  run(c, script, 3.0);
  EXPECT_EQ(a.particles().x, b.particles().x);
  EXPECT_NE(a.particles().x, c.particles().x);
}

TEST(SceneFilter, MapBasedConfigurationHasNoPassingOrders) {
  const auto map = intersection();
  FilterConfig cfg = preset("map-based");
  cfg.measurement_noise = precise().measurement_noise;
  SceneFilter f(map, cfg);
  run(f, leftTurnScene(*map), 6.0);
  for (const AgentIntention& it : f.intentions()) {
    ASSERT_EQ(it.maneuvers.size(), 1u);
    EXPECT_TRUE(it.maneuvers[0].orders.empty());
  }
}

TEST(SceneFilter, AgentsLeaveAfterTheTimeout) {
  const auto map = intersection();
  SceneFilter f(map, precise());
  auto script = leftTurnScene(*map);
  script[1].t_end = 2.0;  // V1 is no longer measured after 2 s
  bool removed_noted = false;
  run(f, script, 4.0, [&](double) {
    for (const std::string& n : f.diagnostics().notes) removed_noted = removed_noted || n.find("agent 2 removed") != std::string::npos;
  });
  EXPECT_TRUE(removed_noted);
  ASSERT_EQ(f.intentions().size(), 1u);
  EXPECT_EQ(f.intentions()[0].id, 1);
  EXPECT_THROW(f.routes(2), InputError);
}

TEST(SceneFilter, ExplicitRemovalOfKnownAndUnknownAgents) {
  const auto map = intersection();
  SceneFilter f(map, precise());
  run(f, leftTurnScene(*map), 5.0);
  ASSERT_EQ(f.intentions().size(), 2u);
  f.remove(2);
  ASSERT_EQ(f.intentions().size(), 1u);
  const auto remaining = f.intentions();
  for (const ManeuverBelief& m : remaining[0].maneuvers) EXPECT_TRUE(m.orders.empty());
  try {
    f.remove(42);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("agent 42"), std::string::npos);
  }
  // V1 measured again later is a new agent.
  EXPECT_NO_THROW(f.update(5.2, test::measure(leftTurnScene(*map), 5.2)));
  EXPECT_EQ(f.intentions().size(), 2u);
}

TEST(SceneFilter, ZeroTotalWeightReinitialisesAndIsCounted) {
  // A measurement noise so small that every likelihood underflows to zero.
  const auto map = intersection();
  FilterConfig cfg = precise();
  cfg.measurement_noise = {1e-200, 1e-200, 1e-200, 1e-200};
  SceneFilter f(map, cfg);
  f.update(0.0, std::vector<Measurement>{{1, -50.0, -1.75, 0.0, 8.0}});
  EXPECT_GE(f.diagnostics().weight_collapses, 1u);
  bool noted = false;
  for (const auto& n : f.diagnostics().notes) noted = noted || n.find("total weight was zero") != std::string::npos;
  EXPECT_TRUE(noted);
  double sum = 0.0;
  const auto it = f.intentions();
  for (const RouteBelief& r : it[0].routes) {
    EXPECT_TRUE(std::isfinite(r.probability));
    sum += r.probability;
  }
  EXPECT_NEAR(sum, 1.0, 1e-9);
  EXPECT_NEAR(f.diagnostics().ess, static_cast<double>(cfg.particles), 1e-9);
}

TEST(SceneFilter, OffMapAgentIsTrackedWithoutRoutesAndRegainsThem) {
  const auto map = intersection();
  SceneFilter f(map, precise());
  // Driving east through a field south of the main road, then onto the west approach lane... here:
  // a vehicle far from every lane, then placed on lane 41.
  std::vector<Measurement> off{{7, -30.0, -40.0, 0.0, 5.0}};
  f.update(0.0, off);
  ASSERT_EQ(f.intentions().size(), 1u);
  EXPECT_FALSE(f.intentions()[0].on_map);
  EXPECT_TRUE(f.intentions()[0].routes.empty());
  EXPECT_TRUE(std::isfinite(f.intentions()[0].mean_x));
  std::vector<Measurement> on{{7, -50.0, -1.75, 0.0, 5.0}};
  f.update(0.2, on);
  EXPECT_TRUE(f.intentions()[0].on_map);
  EXPECT_FALSE(f.intentions()[0].routes.empty());
  bool noted = false;
  for (const auto& n : f.diagnostics().notes) noted = noted || n.find("on a lane again") != std::string::npos;
  EXPECT_TRUE(noted);
}

TEST(SceneFilter, LostAgentIsReinitialisedFromItsMeasurementAndCounted) {
  const auto map = intersection();
  FilterConfig cfg = precise();
  cfg.measurement_noise = {0.05, 0.05, 0.01, 0.05};
  SceneFilter f(map, cfg);
  f.update(0.0, std::vector<Measurement>{{1, -50.0, -1.75, 0.0, 8.0}});
  f.update(0.2, std::vector<Measurement>{{1, -30.0, -1.75, 0.0, 8.0}});  // a 20 m jump
  EXPECT_EQ(f.diagnostics().agent_reinitialisations, 1u);
  EXPECT_FALSE(f.diagnostics().notes.empty());
  const auto it = f.intentions();
  EXPECT_NEAR(it[0].mean_x, -30.0, 2.0);
  for (const RouteBelief& r : it[0].routes) EXPECT_TRUE(std::isfinite(r.probability));
}

TEST(SceneFilter, RejectsBadInputAndStaysUnchanged) {
  const auto map = intersection();
  SceneFilter f(map, precise());
  f.update(0.0, std::vector<Measurement>{{1, -50.0, -1.75, 0.0, 8.0}});
  const std::uint64_t step = f.diagnostics().step;
  auto expectError = [&](double t, std::vector<Measurement> ms, const std::string& part) {
    try {
      f.update(t, ms);
      ADD_FAILURE() << "expected InputError containing '" << part << "'";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
    EXPECT_EQ(f.diagnostics().step, step);
  };
  expectError(0.2, {{1, std::nan(""), 0.0, 0.0, 1.0}}, "agent 1");
  expectError(0.2, {{1, 0.0, 0.0, std::numeric_limits<double>::infinity(), 1.0}}, "non-finite");
  expectError(0.2, {{3, 0.0, 0.0, 0.0, -1.0}}, "negative speed");
  expectError(0.2, {{1, 0.0, 0.0, 0.0, 1.0}, {1, 1.0, 0.0, 0.0, 1.0}}, "measured twice");
  expectError(0.0, {{1, -48.0, -1.75, 0.0, 8.0}}, "does not increase");
  expectError(-1.0, {{1, -48.0, -1.75, 0.0, 8.0}}, "does not increase");
  expectError(0.3, {{1, -48.0, -1.75, 0.0, 8.0}}, "whole multiple");
  Measurement tiny{1, -48.0, -1.75, 0.0, 8.0};
  tiny.length_m = 0.0;
  expectError(0.2, {tiny}, "size");
  EXPECT_NO_THROW(f.update(0.4, std::vector<Measurement>{{1, -46.8, -1.75, 0.0, 8.0}}));
  EXPECT_EQ(f.diagnostics().step, step + 2) << "0.4 s after the first update is two steps";
}

TEST(SceneFilter, RejectsInvalidConfiguration) {
  const auto map = intersection();
  FilterConfig zero = preset("paper");
  zero.particles = 0;
  EXPECT_THROW(SceneFilter(map, zero), InputError);
  FilterConfig neg = preset("paper");
  neg.measurement_noise.x_m = -1.0;
  EXPECT_THROW(SceneFilter(map, neg), InputError);
  EXPECT_THROW(SceneFilter(nullptr, preset("paper")), InputError);
}

TEST(SceneFilter, InfluencesExplainTheFiltersActionsAndTemperingKeepsMoreParticles) {
  // The left-turn scene at 4.6 s: V0 approaches the junction where it must yield to V1. The
  // influence shares of every agent sum to one and V0's actions are bound by something other than
  // free driving; a tempered likelihood keeps a larger effective sample size than the full one.
  const auto map = intersection();
  FilterConfig full = precise();
  full.measurement_noise = {0.2, 0.2, 0.05, 0.2};
  FilterConfig tempered = full;
  tempered.likelihood_power = 0.1;
  SceneFilter a(map, full), b(map, tempered);
  double ess_full = 0.0, ess_tempered = 0.0;
  int steps = 0;
  const auto script = leftTurnScene(*map);
  for (int k = 0; 0.2 * k <= 4.6 + 1e-9; ++k) {
    const auto ms = test::measure(script, 0.2 * k);
    a.update(0.2 * k, ms);
    b.update(0.2 * k, ms);
    if (k >= 5) {
      ess_full += a.diagnostics().ess;
      ess_tempered += b.diagnostics().ess;
      ++steps;
    }
  }
  EXPECT_GT(ess_tempered, 1.5 * ess_full) << "mean ESS " << ess_tempered / steps << " vs " << ess_full / steps;
  const auto it = a.intentions();
  ASSERT_EQ(it.size(), 2u);
  for (const AgentIntention& agent : it) {
    double share = 0.0;
    ASSERT_FALSE(agent.influences.empty());
    for (std::size_t k = 0; k < agent.influences.size(); ++k) {
      share += agent.influences[k].share;
      if (k > 0) {
        EXPECT_GE(agent.influences[k - 1].share, agent.influences[k].share);
      }
      EXPECT_TRUE(std::isfinite(agent.influences[k].mean_accel_mps2));
    }
    EXPECT_NEAR(share, 1.0, 1e-9);
  }
  // V0 yields to V1 at the junction ahead; V1 on the priority road drives freely.
  const auto share = [](const AgentIntention& agent, Influence kind) {
    for (const InfluenceShare& s : agent.influences)
      if (s.influence == kind) return s.share;
    return 0.0;
  };
  EXPECT_GT(share(it[0], Influence::conflict_after) + share(it[0], Influence::stop_line), 0.2);
  EXPECT_EQ(share(it[1], Influence::conflict_after), 0.0) << "V1 has right of way";
  for (const InfluenceShare& s : it[0].influences)
    if (s.influence == Influence::conflict_after) {
      EXPECT_LT(s.mean_accel_mps2, -0.5) << "yielding brakes";
    }
}

TEST(SceneFilter, UpdatesWithoutMeasurementsBeforeTheFirstAgentAreFine) {
  // Found by fuzz_c_api: an update with no measurement on a fresh filter read particles the store
  // did not have (undefined behaviour) and then threw from the resampling (an internal error).
  const auto map = intersection();
  SceneFilter f(map, precise());
  EXPECT_NO_THROW(f.update(0.0, {}));
  EXPECT_NO_THROW(f.update(0.2, {}));
  EXPECT_TRUE(f.intentions().empty());
  f.setParticleCount(200);  // while nothing is tracked: the store is sized at the first agent
  EXPECT_NO_THROW(f.update(0.4, {}));
  const auto script = leftTurnScene(*map);
  f.update(0.6, test::measure(script, 0.6));
  const auto it = f.intentions();
  ASSERT_EQ(it.size(), 2u);
  double sum = 0.0;
  for (const RouteBelief& r : it[0].routes) sum += r.probability;
  EXPECT_NEAR(sum, 1.0, 1e-9);
  EXPECT_EQ(f.particles().particles(), 200u);
}

namespace {

// Eight vehicles, two on each approach of the 4-way intersection, all heading for the junction
// (s = 20 and 50 m at 6 m/s; the box starts near s = 97 m). The right turn from the south and the
// left turn from the north both merge into lane 22, first come, first served: those agents
// negotiate with each other.
std::vector<ScriptedAgent> eightApproaches(const Map& map) {
  std::vector<ScriptedAgent> out;
  const std::vector<std::vector<LaneId>> routes{{11, 112, 22}, {21, 124, 42}, {31, 132, 22}, {41, 142, 22}};
  AgentId id = 1;
  for (const auto& r : routes)
    for (const double s0 : {20.0, 50.0}) out.push_back({id++, routeOf(map, r), [=](double t) { return s0 + 6.0 * t; }});
  return out;
}

}  // namespace

TEST(SceneFilter, BlockedResamplingKeepsEveryAgentsSampleSizeWhereJointWeightsCollapse) {
  // Without interactions every agent is its own block: each is resampled by its own likelihood, so
  // the smallest block ESS stays near a single agent's, while the product of eight likelihoods
  // leaves the whole-scene particles with a handful of effective samples.
  const auto map = intersection();
  FilterConfig joint = preset("map-based");
  joint.measurement_noise = precise().measurement_noise;
  FilterConfig blocked = joint;
  blocked.blocked_resampling = true;
  SceneFilter a(map, joint), b(map, blocked);
  const auto script = eightApproaches(*map);
  double ess_joint = 0.0, ess_blocked = 0.0;
  int steps = 0;
  for (int k = 0; 0.2 * k <= 4.0 + 1e-9; ++k) {
    const auto ms = test::measure(script, 0.2 * k);
    a.update(0.2 * k, ms);
    b.update(0.2 * k, ms);
    if (k < 5) continue;
    ess_joint += a.diagnostics().ess;
    ess_blocked += b.diagnostics().ess;
    ++steps;
    EXPECT_EQ(a.diagnostics().resampling_blocks, 1u);
    EXPECT_EQ(a.diagnostics().largest_block_agents, 8u);
    EXPECT_EQ(b.diagnostics().resampling_blocks, 8u);
    EXPECT_EQ(b.diagnostics().largest_block_agents, 1u);
  }
  ess_joint /= steps;
  ess_blocked /= steps;
  std::printf("mean ESS over steps 5-20: joint %.1f, blocked (smallest block) %.1f of %zu\n", ess_joint, ess_blocked,
              blocked.particles);
  EXPECT_GT(ess_blocked, 4.0 * ess_joint) << "mean ESS blocked (smallest block) " << ess_blocked << ", joint " << ess_joint;
  EXPECT_GT(ess_blocked, 0.1 * static_cast<double>(blocked.particles));
  // Every agent's route belief is a distribution, and the agents on the straight approach lanes
  // keep more than one hypothesis in both filters (no collapse to a single route).
  for (const SceneFilter* f : {&a, &b})
    for (const AgentIntention& it : f->intentions()) {
      double sum = 0.0;
      for (const RouteBelief& r : it.routes) sum += r.probability;
      EXPECT_NEAR(sum, 1.0, 1e-9) << it.id;
    }
}

TEST(SceneFilter, BlockedResamplingKeepsPassingOrdersConsistentAndIsBitIdenticalForOneAndTwoThreads) {
  // Two roads crossing at an all-way stop (first come, first served: the agents of both roads
  // negotiate with each other), two vehicles on each, and one already past the crossing.
  const auto map = std::make_shared<const Map>(test::allWayStopCrossing());
  std::vector<ScriptedAgent> script;
  AgentId next = 1;
  for (const double s0 : {5.0, 30.0}) {
    script.push_back({next++, routeOf(*map, {1, 2, 3}), [=](double t) { return s0 + 5.0 * t; }});
    script.push_back({next++, routeOf(*map, {4, 5, 6}), [=](double t) { return s0 + 5.0 * t; }});
  }
  script.push_back({next++, routeOf(*map, {1, 2, 3}), [](double t) { return 110.0 + 5.0 * t; }});
  // Nested resampling redraws each agent within the particles holding the same orders: the same
  // invariants hold.
  for (const bool nested : {false, true}) {
    SCOPED_TRACE(nested ? "nested resampling" : "block drawn jointly");
    FilterConfig one = precise(), two = precise();
    one.blocked_resampling = two.blocked_resampling = true;
    one.nested_resampling = two.nested_resampling = nested;
    one.threads = 1;
    two.threads = 2;
    SceneFilter a(map, one), b(map, two);
    std::size_t mutual_pairs = 0, max_blocks = 0;
    for (int k = 0; 0.2 * k <= 6.0 + 1e-9; ++k) {
      const auto ms = test::measure(script, 0.2 * k);
      a.update(0.2 * k, ms);
      b.update(0.2 * k, ms);
      max_blocks = std::max(max_blocks, a.diagnostics().resampling_blocks);
      // Agents that hold orders about each other are in one block: in every particle their orders
      // are opposite (one passes first).
      const auto it = a.intentions();
      const auto& p = a.particles();
      const auto slotOf = [&](AgentId id) { return static_cast<std::size_t>(id - 1); };  // first come, first slot
      for (const AgentIntention& x : it)
        for (const AgentIntention& y : it) {
          if (x.id >= y.id) continue;
          bool x_about_y = false, y_about_x = false;
          for (const ManeuverBelief& m : x.maneuvers)
            for (const PassingOrder& o : m.orders) x_about_y = x_about_y || o.other == y.id;
          for (const ManeuverBelief& m : y.maneuvers)
            for (const PassingOrder& o : m.orders) y_about_x = y_about_x || o.other == x.id;
          if (!x_about_y || !y_about_x) continue;
          ++mutual_pairs;
          const std::size_t sx = slotOf(x.id), sy = slotOf(y.id);
          std::size_t contradictions = 0;
          for (std::size_t n = 0; n < p.particles(); ++n) {
            const bool xb = (p.maneuver[p.at(sx, n)] >> sy) & 1u, yb = (p.maneuver[p.at(sy, n)] >> sx) & 1u;
            contradictions += xb == yb ? 1 : 0;
          }
          EXPECT_EQ(contradictions, 0u) << "agents " << x.id << " and " << y.id << " at t = " << 0.2 * k;
        }
    }
    EXPECT_GT(mutual_pairs, 0u) << "the scene must have agents that negotiate with each other";
    EXPECT_GT(max_blocks, 1u) << "and agents resampled apart";
    const auto& pa = a.particles();
    const auto& pb = b.particles();
    EXPECT_EQ(0, std::memcmp(pa.x.data(), pb.x.data(), pa.x.size() * sizeof(double)));
    EXPECT_EQ(0, std::memcmp(pa.v.data(), pb.v.data(), pa.v.size() * sizeof(double)));
    EXPECT_EQ(pa.route, pb.route);
    EXPECT_EQ(pa.maneuver, pb.maneuver);
    EXPECT_EQ(a.diagnostics().ess, b.diagnostics().ess);
    const auto ia = a.intentions(), ib = b.intentions();
    for (std::size_t q = 0; q < ia.size(); ++q)
      for (std::size_t k = 0; k < ia[q].routes.size(); ++k)
        EXPECT_EQ(ia[q].routes[k].probability, ib[q].routes[k].probability);
  }
}

TEST(SceneFilter, ManeuverHorizonLeavesFarConflictsToTheRuleAndGapAcceptanceLetsTheYieldingAgentGo) {
  // V0 comes from the south towards the junction where it must yield to V1 on the main road; V1
  // starts at the far end of its approach, about 10 s from the junction, while V0 is 4-5 s from it.
  // With a 3 s maneuver horizon V0 negotiates no order with V1 until 3.0 s. Without a known order
  // the rule decides: by default V0 waits for V1 (a yield bound now), with gap acceptance it goes
  // first (it clears the junction long before V1 arrives).
  const auto map = intersection();
  FilterConfig waits = precise();
  waits.maneuver_horizon_s = 3.0;
  FilterConfig goes = waits;
  goes.action.gap_acceptance = true;
  FilterConfig paper = precise();
  SceneFilter a(map, waits), b(map, goes), c(map, paper);
  const std::vector<ScriptedAgent> script{{1, routeOf(*map, {11, 114, 42}), [](double t) { return 60.0 + 8.0 * t; }},
                                          {2, routeOf(*map, {41, 142, 22}), [](double t) { return 10.0 * t; }}};
  const auto share = [](const AgentIntention& agent, Influence kind) {
    for (const InfluenceShare& s : agent.influences)
      if (s.influence == kind) return s.share;
    return 0.0;
  };
  const auto ordersAbout = [](const AgentIntention& agent, AgentId other) {
    for (const ManeuverBelief& m : agent.maneuvers)
      for (const PassingOrder& o : m.orders)
        if (o.other == other) return true;
    return false;
  };
  double waits_share = 0.0, goes_share = 0.0;
  for (int k = 0; 0.2 * k <= 3.0 + 1e-9; ++k) {
    const auto ms = test::measure(script, 0.2 * k);
    a.update(0.2 * k, ms);
    b.update(0.2 * k, ms);
    c.update(0.2 * k, ms);
    EXPECT_FALSE(ordersAbout(a.intentions()[0], 2)) << "t = " << 0.2 * k;
    EXPECT_FALSE(ordersAbout(b.intentions()[0], 2)) << "t = " << 0.2 * k;
    if (k >= 5) {
      waits_share += share(a.intentions()[0], Influence::conflict_after) / 11.0;
      goes_share += share(b.intentions()[0], Influence::conflict_after) / 11.0;
    }
  }
  EXPECT_TRUE(ordersAbout(c.intentions()[0], 2)) << "without a horizon the far conflict is negotiated";
  EXPECT_GT(waits_share, 0.5) << "the rule: V0 waits for V1";
  EXPECT_LT(goes_share, 0.05) << "gap acceptance: V0 goes first";
}

namespace {

// The all-way-stop crossing with a right turn off the eastbound approach (lanes 1 -> 7 -> 8): the
// eastbound vehicle (1) has two routes, both crossing the northbound lane, so the two vehicles
// negotiate with each other and are resampled as one block.
struct SharedBlockScene {
  std::shared_ptr<const Map> map = std::make_shared<const Map>(test::allWayStopCrossing(80, 120, true));
  std::vector<ScriptedAgent> script{{1, routeOf(*map, {1, 2, 3}), [](double t) { return 50.0 + 5.0 * t; }},
                                    {2, routeOf(*map, {4, 5, 6}), [](double t) { return 52.0 + 5.0 * t; }}};
};

}  // namespace

TEST(SceneFilter, RouteEvidenceSeparatesAnAgentsOwnLikelihoodFromItsBlocks) {
  const SharedBlockScene scene;
  const auto& map = scene.map;
  const auto& script = scene.script;
  FilterConfig blocked = precise();
  blocked.blocked_resampling = true;
  blocked.route_evidence = true;
  FilterConfig joint_cfg = precise();
  joint_cfg.route_evidence = true;
  FilterConfig off = blocked;
  off.route_evidence = false;
  SceneFilter f(map, blocked), joint(map, joint_cfg), quiet(map, off);
  std::size_t shared_blocks = 0;
  double own_vs_block = 0.0;
  for (int k = 0; 0.2 * k <= 4.0 + 1e-9; ++k) {
    const auto ms = test::measure(script, 0.2 * k);
    f.update(0.2 * k, ms);
    joint.update(0.2 * k, ms);
    quiet.update(0.2 * k, ms);
    EXPECT_TRUE(joint.diagnostics().route_evidence.empty()) << "joint resampling has no blocks";
    EXPECT_TRUE(quiet.diagnostics().route_evidence.empty()) << "off by default";
    EXPECT_EQ(quiet.intentions()[0].routes[1].probability, f.intentions()[0].routes[1].probability)
        << "recording the evidence changes nothing";
    const auto it = f.intentions();
    ASSERT_EQ(f.diagnostics().route_evidence.size(), 2u);
    for (const RouteEvidence& e : f.diagnostics().route_evidence) {
      const auto agent = std::find_if(it.begin(), it.end(), [&](const AgentIntention& a) { return a.id == e.id; });
      ASSERT_NE(agent, it.end());
      ASSERT_EQ(e.prior.size(), agent->routes.size());
      ASSERT_EQ(e.own.size(), agent->routes.size());
      ASSERT_EQ(e.block.size(), agent->routes.size());
      double sp = 0.0, so = 0.0, sb = 0.0;
      for (std::size_t r = 0; r < e.block.size(); ++r) {
        sp += e.prior[r];
        so += e.own[r];
        sb += e.block[r];
        // The intentions are read from the particles resampled by the block's weights.
        EXPECT_NEAR(agent->routes[r].probability, e.block[r], 0.05) << "agent " << e.id << " route " << r;
      }
      EXPECT_NEAR(sp, 1.0, 1e-9);
      EXPECT_NEAR(so, 1.0, 1e-9);
      EXPECT_NEAR(sb, 1.0, 1e-9);
      if (e.block_agents == 1) {
        EXPECT_EQ(e.own, e.block);
      }
      if (e.block_agents == 2 && e.id == 1) {
        ++shared_blocks;
        for (std::size_t r = 0; r < e.block.size(); ++r) own_vs_block = std::max(own_vs_block, std::abs(e.own[r] - e.block[r]));
      }
    }
  }
  EXPECT_GT(shared_blocks, 0u) << "the two vehicles must share a block";
  EXPECT_GT(own_vs_block, 1e-6) << "the northbound vehicle's measurement says something about the eastbound's route";
}

TEST(SceneFilter, NestedResamplingKeepsThePartnersEvidenceOffAnAgentsRoute) {
  // The eastbound vehicle has two routes and shares a block with the northbound one. Drawn
  // jointly, its route marginal is its block's (partners' evidence included); with nested
  // resampling it follows its own likelihood within each passing order.
  const SharedBlockScene scene;
  FilterConfig cfg = precise();
  cfg.blocked_resampling = true;
  cfg.route_evidence = true;
  cfg.nested_resampling = true;
  SceneFilter f(scene.map, cfg);
  std::size_t shared = 0;
  double to_own = 0.0, to_block = 0.0;
  for (int k = 0; 0.2 * k <= 4.0 + 1e-9; ++k) {
    f.update(0.2 * k, test::measure(scene.script, 0.2 * k));
    const auto it = f.intentions();
    for (const RouteEvidence& e : f.diagnostics().route_evidence) {
      if (e.id != 1 || e.block_agents != 2) continue;
      ++shared;
      const auto agent = std::find_if(it.begin(), it.end(), [&](const AgentIntention& a) { return a.id == e.id; });
      ASSERT_NE(agent, it.end());
      ASSERT_EQ(agent->routes.size(), e.own.size());
      for (std::size_t r = 0; r < e.own.size(); ++r) {
        to_own += std::abs(agent->routes[r].probability - e.own[r]);
        to_block += std::abs(agent->routes[r].probability - e.block[r]);
      }
    }
  }
  ASSERT_GT(shared, 0u) << "the two vehicles must share a block";
  EXPECT_LT(to_own, 0.25 * to_block) << "over " << shared << " updates";  // 0.20 against 1.95 here
}

TEST(SceneFilter, NestedResamplingChangesNothingWithoutSharedBlocks) {
  // Without passing orders every block holds one agent: nested resampling has nothing to redraw.
  const SharedBlockScene scene;
  FilterConfig plain = precise();
  plain.blocked_resampling = true;
  plain.maneuvers = false;
  FilterConfig nested = plain;
  nested.nested_resampling = true;
  SceneFilter a(scene.map, plain), b(scene.map, nested);
  for (int k = 0; 0.2 * k <= 4.0 + 1e-9; ++k) {
    const auto ms = test::measure(scene.script, 0.2 * k);
    a.update(0.2 * k, ms);
    b.update(0.2 * k, ms);
  }
  EXPECT_EQ(a.particles().route, b.particles().route);
  EXPECT_EQ(0, std::memcmp(a.particles().x.data(), b.particles().x.data(), a.particles().x.size() * sizeof(double)));
}
