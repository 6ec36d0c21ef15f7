// The propagate kernel against its slow scalar reference, across thread counts, and the map-based
// switch. Scene: the built-in 4-way intersection (drawing in test_routes.cpp) with V0 approaching
// from the south (minor road), V1 from the west and V2 from the east (main road).

#include "interplay/filter/scene_tables_build.hpp"
#include "interplay/kernels/action_bounds.hpp"
#include "interplay/kernels/propagate.hpp"
#include "interplay/kernels/random.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/routing/lane_matching.hpp"
#include "interplay/routing/route_search.hpp"
#include "reference_propagate.hpp"

#include <gtest/gtest.h>
#include <oneapi/tbb/task_arena.h>

#include <cstring>
#include <numbers>

using namespace interplay;
using namespace interplay::kernels;

namespace {

struct Scene {
  Map map = loadBuiltinMap("intersection4");
  std::vector<std::vector<Route>> routes;
  SceneTables tables;
  test::ReferenceScene ref;
  ParticleStore store;
  PropagateParams params;

  explicit Scene(std::size_t particles, bool interactions = true, double curvature_window_m = 3.0,
                 double curve_brake_max_mps2 = 0.0) {
    const std::vector<std::array<double, 4>> z{{1.75, -20.0, std::numbers::pi / 2, 8.0},
                                               {-25.0, -1.75, 0.0, 10.0},
                                               {30.0, 1.75, std::numbers::pi, 9.0}};
    std::vector<detail::SlotRoutes> slots;
    for (const auto& m : z) {
      const auto matches = matchLanes(map, {m[0], m[1]}, m[2]);
      routes.push_back(searchRoutes(map, matches).routes);
    }
    for (auto& r : routes) slots.push_back({true, 4.5, &r});
    params.action.interactions = interactions;
    params.action.curvature_window_m = curvature_window_m;
    params.action.curve_brake_max_mps2 = curve_brake_max_mps2;
    params.seed = 7;
    params.step = 3;
    tables = detail::buildSceneTables(map, slots, params.action);
    ref.map = &map;
    ref.routes = routes;
    ref.length_m = {4.5, 4.5, 4.5};
    ref.active = {true, true, true};
    store.resize(3, particles);
    for (std::size_t n = 0; n < particles; ++n)
      for (std::size_t i = 0; i < 3; ++i) {
        RandomStream rng(99, RandomPurpose::Initialise, 0, static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(n));
        const std::size_t idx = store.at(i, n);
        store.x[idx] = z[i][0] + rng.normal(0.0, 1.0);
        store.y[idx] = z[i][1] + rng.normal(0.0, 1.0);
        store.theta[idx] = z[i][2] + rng.normal(0.0, 0.05);
        store.v[idx] = std::max(0.0, z[i][3] + rng.normal(0.0, 2.0));
        const auto k = static_cast<std::uint16_t>(rng.below(static_cast<std::uint32_t>(routes[i].size())));
        store.route[idx] = k;
        store.route_s[idx] = routes[i][k].path.project({store.x[idx], store.y[idx]}).s_m;
        store.maneuver[idx] = (rng.uniform() < 0.5 ? 0b010u : 0u) | (rng.uniform() < 0.5 ? 0b100u : 0u);
        store.log_weight[n] = -static_cast<double>(n);
      }
  }
};

void expectBoundsEqual(const ActionBounds& a, const ActionBounds& b, const std::string& where) {
  EXPECT_DOUBLE_EQ(a.speed_limit, b.speed_limit) << where;
  EXPECT_DOUBLE_EQ(a.preceding, b.preceding) << where;
  EXPECT_DOUBLE_EQ(a.curvature, b.curvature) << where;
  EXPECT_DOUBLE_EQ(a.stop, b.stop) << where;
  EXPECT_DOUBLE_EQ(a.conflict_max, b.conflict_max) << where;
  EXPECT_DOUBLE_EQ(a.conflict_min, b.conflict_min) << where;
  EXPECT_NEAR(a.lane_keeping_yaw_rate, b.lane_keeping_yaw_rate, 1e-12) << where;
  EXPECT_DOUBLE_EQ(a.range.min, b.range.min) << where;
  EXPECT_DOUBLE_EQ(a.range.max, b.range.max) << where;
}

}  // namespace

TEST(Propagate, ActionBoundsAgreeWithTheScalarReference) {
  Scene sc(128);
  std::size_t bounded = 0;
  for (std::size_t n = 0; n < 128; ++n)
    for (std::size_t i = 0; i < 3; ++i) {
      const ActionBounds fast = actionBounds(sc.store, sc.tables, sc.params, i, n);
      const ActionBounds slow = test::referenceBounds(sc.store, sc.ref, sc.params, i, n);
      expectBoundsEqual(fast, slow, "agent " + std::to_string(i) + " particle " + std::to_string(n));
      bounded += fast.conflict_max < kInf || fast.conflict_min > -kInf;
    }
  EXPECT_GT(bounded, 20u) << "the scene must exercise the conflict bounds";
}

TEST(Propagate, CurveOptionsAgreeWithTheScalarReference) {
  // A wider curvature window and a limit on curve braking: the kernel and the reference agree, and
  // the limit is felt (some particle's curve bound sits at it).
  Scene sc(128, true, 8.0, 1.0);
  std::size_t limited = 0;
  for (std::size_t n = 0; n < 128; ++n)
    for (std::size_t i = 0; i < 3; ++i) {
      const ActionBounds fast = actionBounds(sc.store, sc.tables, sc.params, i, n);
      expectBoundsEqual(fast, test::referenceBounds(sc.store, sc.ref, sc.params, i, n), "particle " + std::to_string(n));
      EXPECT_GE(fast.curvature, -1.0);
      limited += fast.curvature == -1.0;
    }
  EXPECT_GT(limited, 0u);
}

TEST(Propagate, TransitionAgreesWithTheScalarReference) {
  Scene sc(128);
  ParticleStore fast(3, 128), slow(3, 128);
  propagate(sc.store, fast, sc.tables, sc.params);
  test::referencePropagate(sc.store, slow, sc.ref, sc.params);
  for (std::size_t q = 0; q < 3 * 128; ++q) {
    EXPECT_NEAR(fast.x[q], slow.x[q], 1e-9) << q;
    EXPECT_NEAR(fast.y[q], slow.y[q], 1e-9) << q;
    EXPECT_NEAR(fast.theta[q], slow.theta[q], 1e-12) << q;
    EXPECT_NEAR(fast.v[q], slow.v[q], 1e-12) << q;
    EXPECT_NEAR(fast.accel[q], slow.accel[q], 1e-12) << q;
    EXPECT_NEAR(fast.yaw_rate[q], slow.yaw_rate[q], 1e-12) << q;
    EXPECT_NEAR(fast.route_s[q], slow.route_s[q], 1e-6) << q;
    EXPECT_EQ(fast.route[q], slow.route[q]);
    EXPECT_EQ(fast.maneuver[q], slow.maneuver[q]);
  }
  EXPECT_EQ(fast.log_weight, slow.log_weight);
}

TEST(Propagate, BitIdenticalForOneAndTwoThreads) {
  Scene sc(1000);
  ParticleStore one(3, 1000), two(3, 1000);
  tbb::task_arena a1(1), a2(2);
  a1.execute([&] { propagate(sc.store, one, sc.tables, sc.params); });
  a2.execute([&] { propagate(sc.store, two, sc.tables, sc.params); });
  EXPECT_EQ(0, std::memcmp(one.x.data(), two.x.data(), one.x.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(one.v.data(), two.v.data(), one.v.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(one.theta.data(), two.theta.data(), one.theta.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(one.route_s.data(), two.route_s.data(), one.route_s.size() * sizeof(double)));
}

TEST(Propagate, WithoutNoiseTheStateFollowsTheKinematicsOfTheMeanAction) {
  Scene sc(16);
  sc.params.noise = {0.0, 0.0, 0.0, 0.0};
  sc.params.action.sigma_accel_mps2 = 0.0;
  sc.params.action.sigma_yaw_rate_rps = 0.0;
  ParticleStore out(3, 16);
  propagate(sc.store, out, sc.tables, sc.params);
  for (std::size_t n = 0; n < 16; ++n)
    for (std::size_t i = 0; i < 3; ++i) {
      const std::size_t q = sc.store.at(i, n);
      const ActionBounds b = actionBounds(sc.store, sc.tables, sc.params, i, n);
      const double a = meanAcceleration(b.range, sc.params.action);
      const Kinematics k = integrate({sc.store.x[q], sc.store.y[q], sc.store.theta[q], sc.store.v[q]}, a,
                                     b.lane_keeping_yaw_rate, sc.params.action.dt_s);
      EXPECT_DOUBLE_EQ(out.x[q], k.x);
      EXPECT_DOUBLE_EQ(out.y[q], k.y);
      EXPECT_DOUBLE_EQ(out.v[q], k.v);
      EXPECT_DOUBLE_EQ(out.accel[q], a);
    }
}

TEST(Propagate, MapBasedSwitchRemovesPrecedingAndConflictBounds) {
  Scene interactive(256, true), alone(256, false);
  std::size_t interactive_bounded = 0;
  for (std::size_t n = 0; n < 256; ++n)
    for (std::size_t i = 0; i < 3; ++i) {
      const ActionBounds with = actionBounds(interactive.store, interactive.tables, interactive.params, i, n);
      const ActionBounds without = actionBounds(alone.store, alone.tables, alone.params, i, n);
      interactive_bounded += with.conflict_max < kInf || with.conflict_min > -kInf;
      EXPECT_EQ(without.preceding, kInf);
      EXPECT_EQ(without.conflict_max, kInf);
      EXPECT_EQ(without.conflict_min, -kInf);
      EXPECT_DOUBLE_EQ(without.curvature, with.curvature);
      EXPECT_DOUBLE_EQ(without.speed_limit, with.speed_limit);
    }
  EXPECT_GT(interactive_bounded, 20u);
}

TEST(Propagate, PriorityAgentsAreNotBoundByConflicts) {
  Scene sc(256);
  // V1 and V2 are on the main road: every conflict of theirs with V0 is theirs to take.
  for (std::size_t n = 0; n < 256; ++n) {
    const ActionBounds b = actionBounds(sc.store, sc.tables, sc.params, 1, n);
    const std::size_t q = sc.store.at(1, n);
    const auto& lanes = sc.routes[1][sc.store.route[q]].lanes;
    const bool straight = sc.map.lane(lanes[1]).id == 142;
    if (straight) {
      EXPECT_EQ(b.conflict_max, kInf) << n;
      EXPECT_EQ(b.conflict_min, -kInf) << n;
    }
  }
}

TEST(Propagate, OffMapAgentsMoveWithoutRoutes) {
  Scene sc(32);
  for (std::size_t n = 0; n < 32; ++n) sc.store.route[sc.store.at(0, n)] = ParticleStore::kNoRoute;
  ParticleStore out(3, 32), ref(3, 32);
  propagate(sc.store, out, sc.tables, sc.params);
  test::referencePropagate(sc.store, ref, sc.ref, sc.params);
  for (std::size_t n = 0; n < 32; ++n) {
    const std::size_t q = sc.store.at(0, n);
    EXPECT_EQ(out.route[q], ParticleStore::kNoRoute);
    EXPECT_NEAR(out.x[q], ref.x[q], 1e-9);
    EXPECT_TRUE(std::isfinite(out.x[q]) && std::isfinite(out.v[q]));
  }
}
