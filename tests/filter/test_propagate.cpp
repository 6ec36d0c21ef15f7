// The propagate kernel against its slow scalar reference, across thread counts, and the map-based
// switch. Scene: the built-in 4-way intersection (drawing in test_routes.cpp) with V0 approaching
// from the south (minor road), V1 from the west and V2 from the east (main road).

#include "interplay/filter/scene_tables_build.hpp"
#include "interplay/kernels/action_bounds.hpp"
#include "interplay/kernels/propagate.hpp"
#include "interplay/kernels/random.hpp"
#include "interplay/kernels/rollout.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/routing/lane_matching.hpp"
#include "interplay/routing/route_search.hpp"
#include "support/all_way_stop_map.hpp"
#include "reference_propagate.hpp"

#include <gtest/gtest.h>
#include <oneapi/tbb/task_arena.h>

#include <array>
#include <cmath>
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

TEST(Propagate, FittedOptionsAgreeWithTheScalarReference) {
  // The options real drivers need (desired speed relative to the limit, a kept lateral offset, a
  // sampling mean closer to the upper bound, a shorter gap where the other has right of way): the
  // kernel and the reference agree on the bounds and the transition, and each option changes
  // something.
  Scene sc(128);
  sc.params.action.desired_speed_factor = 1.4;
  sc.params.action.lateral_offset_time_s = 2.0;
  sc.params.action.sampling_sigma_factor = 0.3;
  sc.params.action.lat_accel_max_mps2 = 3.0;
  sc.params.action.conflict_time_gap_s = 3.0;
  sc.params.action.yield_time_gap_s = 0.2;
  refreshCurves(sc.tables, sc.params.action);
  Scene plain(128);
  Scene gap3(128);  // the plain scene with the 3 s gap everywhere: the yield gap alone differs
  gap3.params.action = sc.params.action;
  gap3.params.action.yield_time_gap_s = -1.0;
  refreshCurves(gap3.tables, gap3.params.action);
  std::size_t changed_limit = 0, changed_yaw = 0, changed_yield = 0;
  for (std::size_t n = 0; n < 128; ++n)
    for (std::size_t i = 0; i < 3; ++i) {
      const ActionBounds fast = actionBounds(sc.store, sc.tables, sc.params, i, n);
      expectBoundsEqual(fast, test::referenceBounds(sc.store, sc.ref, sc.params, i, n), "particle " + std::to_string(n));
      const ActionBounds base = actionBounds(plain.store, plain.tables, plain.params, i, n);
      changed_limit += fast.speed_limit != base.speed_limit;
      changed_yaw += std::abs(fast.lane_keeping_yaw_rate - base.lane_keeping_yaw_rate) > 1e-6;
      const ActionBounds one_gap = actionBounds(gap3.store, gap3.tables, gap3.params, i, n);
      expectBoundsEqual(one_gap, test::referenceBounds(gap3.store, gap3.ref, gap3.params, i, n), "one gap, particle " + std::to_string(n));
      changed_yield += fast.conflict_max != one_gap.conflict_max || fast.conflict_min != one_gap.conflict_min;
    }
  EXPECT_GT(changed_limit, 100u);
  EXPECT_GT(changed_yaw, 100u);
  EXPECT_GT(changed_yield, 0u) << "the yield gap changes no conflict bound";
  ParticleStore fast(3, 128), slow(3, 128);
  propagate(sc.store, fast, sc.tables, sc.params);
  test::referencePropagate(sc.store, slow, sc.ref, sc.params);
  for (std::size_t q = 0; q < 3 * 128; ++q) {
    EXPECT_NEAR(fast.x[q], slow.x[q], 1e-9) << q;
    EXPECT_NEAR(fast.accel[q], slow.accel[q], 1e-12) << q;
    EXPECT_NEAR(fast.yaw_rate[q], slow.yaw_rate[q], 1e-12) << q;
  }
}

TEST(Propagate, LateralOffsetDecaysInsteadOfSnappingToTheCentreline) {
  // One vehicle 1.5 m left of a straight lane's centreline, heading along it: without the option
  // lane keeping steers back within one look-ahead; with it the yaw rate towards the centreline is
  // smaller, and the longer the time constant the smaller.
  const Map map = loadBuiltinMap("intersection4");
  const auto matches = matchLanes(map, {-30.0, -1.75 + 1.0}, 0.0);
  std::vector<Route> routes = searchRoutes(map, matches).routes;
  ASSERT_FALSE(routes.empty());
  std::vector<detail::SlotRoutes> slots{{true, 4.5, &routes}};
  PropagateParams p;
  const SceneTables tables = detail::buildSceneTables(map, slots, p.action);
  ParticleStore st(1, 1);
  st.x[0] = -30.0;
  st.y[0] = -1.75 + 1.0;
  st.theta[0] = 0.0;
  st.v[0] = 8.0;
  st.route[0] = 0;
  st.route_s[0] = routes[0].path.project({st.x[0], st.y[0]}).s_m;
  std::vector<double> yaw;
  for (double tau : {0.0, 1.0, 4.0}) {
    p.action.lateral_offset_time_s = tau;
    yaw.push_back(actionBounds(st, tables, p, 0, 0).lane_keeping_yaw_rate);
  }
  EXPECT_LT(yaw[0], -0.05);  // right, back towards the centreline
  EXPECT_LT(yaw[0], yaw[1]);
  EXPECT_LT(yaw[1], yaw[2]);
  EXPECT_LE(yaw[2], 0.0);
}

TEST(Propagate, ExplanationNamesTheBindingInfluence) {
  Scene sc(128);
  std::array<std::size_t, kBoundKinds> seen{};
  for (std::size_t n = 0; n < 128; ++n)
    for (std::size_t i = 0; i < 3; ++i) {
      const ActionBounds b = actionBounds(sc.store, sc.tables, sc.params, i, n);
      const double offset = sc.params.action.sigma_accel_mps2;
      const double a = meanAccelerationWithOffset(b.range, offset, sc.params.action);
      const Explanation e = explain(b, a, offset);
      ++seen[static_cast<std::size_t>(e.kind)];
      // The bound named is the one the range came from.
      if (e.kind == BoundKind::conflict_before) {
        EXPECT_EQ(static_cast<double>(e.bound), static_cast<double>(static_cast<float>(b.range.min)));
        EXPECT_GE(e.other, 0);
        EXPECT_FALSE(std::isnan(e.at_s));
      } else if (e.kind != BoundKind::vehicle_dynamics) {
        EXPECT_EQ(static_cast<double>(e.bound), static_cast<double>(static_cast<float>(b.range.max)));
      }
      if (e.kind == BoundKind::conflict_after) {
        EXPECT_EQ(b.conflict_max, b.range.max);
        EXPECT_GE(e.other, 0);
        EXPECT_NE(static_cast<std::size_t>(e.other), i);
      }
      if (e.kind == BoundKind::curvature) {
        EXPECT_GE(static_cast<double>(e.at_s), sc.store.route_s[sc.store.at(i, n)] - 1e-6);
      }
    }
  EXPECT_GT(seen[static_cast<std::size_t>(BoundKind::conflict_after)] + seen[static_cast<std::size_t>(BoundKind::conflict_before)], 0u);
  // The propagate kernel stores the same influence per entry.
  ParticleStore out(3, 128);
  propagate(sc.store, out, sc.tables, sc.params);
  for (std::size_t n = 0; n < 128; ++n)
    for (std::size_t i = 0; i < 3; ++i) {
      const ActionBounds b = actionBounds(sc.store, sc.tables, sc.params, i, n);
      const double offset = sc.params.action.sigma_accel_mps2;
      const Explanation e = explain(b, meanAccelerationWithOffset(b.range, offset, sc.params.action), offset);
      EXPECT_EQ(out.influence[out.at(i, n)], static_cast<std::uint8_t>(e.kind));
    }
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

TEST(Propagate, MergeFollowingAgreesWithTheScalarReferenceAndChangesOnlyMerges) {
  // Merge following on: the kernel and the reference agree, some particles' bounds change (the
  // scene's turns merge into the others' exit lanes), and those that change were bound by a
  // conflict before.
  Scene sc(256), plain(256);
  sc.params.action.merge_following = true;
  std::size_t changed = 0;
  for (std::size_t n = 0; n < 256; ++n)
    for (std::size_t i = 0; i < 3; ++i) {
      const ActionBounds fast = actionBounds(sc.store, sc.tables, sc.params, i, n);
      expectBoundsEqual(fast, test::referenceBounds(sc.store, sc.ref, sc.params, i, n), "particle " + std::to_string(n));
      const ActionBounds base = actionBounds(plain.store, plain.tables, plain.params, i, n);
      EXPECT_EQ(fast.conflict_min, base.conflict_min) << "passing before is unchanged";
      EXPECT_EQ(fast.preceding, base.preceding);
      if (fast.conflict_max != base.conflict_max) {
        ++changed;
        EXPECT_LT(base.conflict_max, kInf) << "particle " << n;
      }
    }
  EXPECT_GT(changed, 5u) << "the scene must exercise merges";
  ParticleStore fast(3, 256), slow(3, 256);
  propagate(sc.store, fast, sc.tables, sc.params);
  test::referencePropagate(sc.store, slow, sc.ref, sc.params);
  for (std::size_t q = 0; q < 3 * 256; ++q) EXPECT_NEAR(fast.accel[q], slow.accel[q], 1e-12) << q;
}

TEST(Propagate, MergingAfterALeaderAheadIsFollowingItNotWaitingForTheAreaToClear) {
  // V0 (from the south) turns right into V1's eastbound exit lane; V1 goes straight, 5 m before the
  // merge point, V0 15 m before it, both at 8 m/s, V0 after V1. Projected to the merge point V1 is
  // ahead: with merge following V0's bound is the IDM law behind a leader at that gap; without it,
  // V0 must stay out of the merging area until V1 has left it, which asks for more braking.
  Scene sc(1);
  const std::size_t n = 0;
  const std::size_t i0 = sc.store.at(0, n), i1 = sc.store.at(1, n), i2 = sc.store.at(2, n);
  sc.store.route[i2] = ParticleStore::kNoRoute;
  int k0 = -1, k1 = -1;
  const ConflictEntry* merge = nullptr;
  for (std::size_t a = 0; a < sc.routes[0].size() && merge == nullptr; ++a)
    for (std::size_t b = 0; b < sc.routes[1].size() && merge == nullptr; ++b) {
      const PairSlice& slice = sc.tables.pair(0, a, 1, b);
      for (std::uint32_t c = 0; c < slice.conflict_count; ++c)
        if (sc.tables.conflicts[slice.conflict_begin + c].merge) {
          merge = &sc.tables.conflicts[slice.conflict_begin + c];
          k0 = static_cast<int>(a);
          k1 = static_cast<int>(b);
        }
    }
  ASSERT_NE(merge, nullptr) << "the scene has a merge of V0 and V1";
  ASSERT_FALSE(merge->own_priority);
  sc.store.route[i0] = static_cast<std::uint16_t>(k0);
  sc.store.route[i1] = static_cast<std::uint16_t>(k1);
  sc.store.route_s[i0] = merge->own_exit - 15.0;
  sc.store.route_s[i1] = merge->other_exit - 5.0;
  sc.store.v[i0] = sc.store.v[i1] = 8.0;
  sc.store.maneuver[i0] = 0;  // V0 after V1
  const ProfilePoint p0 = profilePointAt(sc.tables.route(0, k0), sc.store.route_s[i0]);
  sc.store.x[i0] = p0.x;
  sc.store.y[i0] = p0.y;
  sc.store.theta[i0] = p0.heading;
  ASSERT_GT(merge->own_entry, sc.store.route_s[i0] + 2.25) << "V0 is before the merging area";

  const ActionBounds waits = actionBounds(sc.store, sc.tables, sc.params, 0, n);
  sc.params.action.merge_following = true;
  const ActionBounds follows = actionBounds(sc.store, sc.tables, sc.params, 0, n);
  const double v_lim = sc.map.lane(sc.routes[0][k0].lanes[sc.routes[0][k0].laneAt(sc.store.route_s[i0])]).speed_limit_mps;
  // Gap: V0's front 15 - 2.25 m before the merge point, V1's rear 5 + 2.25 m before it.
  EXPECT_DOUBLE_EQ(follows.conflict_max, idmAcceleration(8.0, v_lim, (15.0 - 2.25) - (5.0 + 2.25), 8.0, sc.params.action));
  EXPECT_EQ(follows.conflict_max_other, 1);
  EXPECT_LT(waits.conflict_max, follows.conflict_max - 0.5);

  // With V1 behind at the merge point (V0 5 m before it, V1 15 m), V0 must still let it in first:
  // the area bound, with or without the option.
  sc.store.route_s[i0] = merge->own_exit - 5.0;
  sc.store.route_s[i1] = merge->other_exit - 15.0;
  const ActionBounds behind_on = actionBounds(sc.store, sc.tables, sc.params, 0, n);
  sc.params.action.merge_following = false;
  const ActionBounds behind_off = actionBounds(sc.store, sc.tables, sc.params, 0, n);
  EXPECT_EQ(behind_on.conflict_max, behind_off.conflict_max);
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

TEST(Rollout, StartsWithTheMeasuredActionAndRelaxesToTheModel) {
  // Kinematic continuity: with relaxation the first step takes the start's acceleration and yaw
  // rate exactly, later steps approach the model's action; without it the model acts from step 1.
  Scene sc(1);
  ParticleStore start(3, 1), scratch(3, 1);
  sc.store.copyParticleTo(start, 0, 0);
  for (std::size_t i = 0; i < 3; ++i) {
    start.accel[start.at(i, 0)] = 1.5;
    start.yaw_rate[start.at(i, 0)] = 0.02;
  }
  PropagateParams p = sc.params;
  p.action.rollout_accel_relax_s = 1.0;
  p.action.rollout_yaw_relax_s = 0.5;
  const RolloutResult relaxed = rollout(start, scratch, sc.tables, p, 25);
  const RolloutResult model = rollout(start, scratch, sc.tables, sc.params, 25);
  ASSERT_EQ(relaxed.explanation.size(), 3u * 25u);
  for (std::size_t i = 0; i < 3; ++i) {
    const double v0 = start.v[start.at(i, 0)];
    EXPECT_NEAR(relaxed.states[i * 25].v, v0 + 1.5 * p.action.dt_s, 1e-9) << i;
    EXPECT_NEAR(relaxed.explanation[i * 25].accel, 1.5, 1e-6) << i;
    EXPECT_NE(model.states[i * 25].v, relaxed.states[i * 25].v) << i;
    // After 5 s (5 time constants) the blend weight is below 1 %: the accelerations agree closely
    // with the model's action from the relaxed state (checked through the explanation's bound).
    const Explanation& late = relaxed.explanation[i * 25 + 24];
    if (late.kind != BoundKind::conflict_before && late.kind != BoundKind::vehicle_dynamics) {
      EXPECT_NEAR(late.accel, std::clamp(static_cast<double>(late.bound) - p.action.rollout_sigma_factor * p.action.sigma_accel_mps2,
                                         p.action.accel_min_mps2, p.action.accel_max_mps2), 0.1) << i;
    }
  }
}

TEST(Rollout, SteppingTheStartInPlaceGivesTheSameFuture) {
  // rolloutFrom steps its start instead of a copy (the predictor's reuse of its stores): the same
  // states and explanations as rollout, bit for bit.
  Scene sc(1);
  ParticleStore start(3, 1), scratch(3, 1), scratch2(3, 1);
  sc.store.copyParticleTo(start, 0, 0);
  PropagateParams p = sc.params;
  p.action.rollout_accel_relax_s = 1.0;
  const RolloutResult copied = rollout(start, scratch, sc.tables, p, 40);
  ParticleStore consumed = start;
  const RolloutResult in_place = rolloutFrom(consumed, scratch2, sc.tables, p, 40);
  ASSERT_EQ(copied.states.size(), in_place.states.size());
  EXPECT_EQ(0, std::memcmp(copied.states.data(), in_place.states.data(), copied.states.size() * sizeof(Kinematics)));
  EXPECT_EQ(copied.left_route, in_place.left_route);
  for (std::size_t k = 0; k < copied.explanation.size(); ++k) {
    EXPECT_EQ(copied.explanation[k].kind, in_place.explanation[k].kind) << k;
    EXPECT_EQ(copied.explanation[k].accel, in_place.explanation[k].accel) << k;
  }
}

TEST(Propagate, AStopLinesOwnHeadwayBrakesEarlierThereAndNowhereElse) {
  // Two roads at an all-way stop, the line at x = -5; a vehicle 40 m before it at 8 m/s, and a slower
  // leader 20 m ahead of it. With a stop line headway of 3 s instead of T_d the line's IDM bound
  // is lower (braking begins earlier), the leader's bound is the same, and the kernel agrees with
  // the scalar reference either way.
  const Map map = test::allWayStopCrossing();
  const std::array<std::array<double, 2>, 2> xv{{{-45.0, 8.0}, {-25.0, 3.0}}};
  std::vector<std::vector<Route>> routes;
  for (const auto& a : xv) routes.push_back(searchRoutes(map, matchLanes(map, {a[0], 0.0}, 0.0)).routes);
  std::vector<detail::SlotRoutes> slots;
  for (auto& r : routes) slots.push_back({true, 4.5, &r});
  test::ReferenceScene ref{&map, routes, {4.5, 4.5}, {true, true}};
  ParticleStore store(2, 1);
  for (std::size_t i = 0; i < 2; ++i) {
    ASSERT_EQ(routes[i].size(), 1u);
    const std::size_t idx = store.at(i, 0);
    store.x[idx] = xv[i][0];
    store.v[idx] = xv[i][1];
    store.route[idx] = 0;
    store.route_s[idx] = routes[i][0].path.project({xv[i][0], 0.0}).s_m;
  }
  const auto bounds = [&](double stop_headway_s) {
    PropagateParams p;
    p.action.idm_time_headway_s = 0.5;
    p.action.stop_line_time_headway_s = stop_headway_s;
    const SceneTables tables = detail::buildSceneTables(map, slots, p.action);
    const ActionBounds b = actionBounds(store, tables, p, 0, 0);
    expectBoundsEqual(b, test::referenceBounds(store, ref, p, 0, 0), "stop line headway " + std::to_string(stop_headway_s));
    return b;
  };
  const ActionBounds same = bounds(-1.0), own = bounds(3.0), half = bounds(0.5);
  ASSERT_LT(same.stop, kInf) << "the stop line must bind";
  ASSERT_LT(same.preceding, kInf) << "the leader must bind";
  EXPECT_EQ(half.stop, same.stop);  // negative = T_d
  EXPECT_LT(own.stop, same.stop - 0.1);
  EXPECT_EQ(own.preceding, same.preceding);
  EXPECT_EQ(own.speed_limit, same.speed_limit);
  ActionParams ap;
  ap.idm_time_headway_s = 0.5;
  ap.stop_line_time_headway_s = 3.0;
  EXPECT_EQ(stopLineHeadway(ap), 3.0);
  ap.stop_line_time_headway_s = -1.0;
  EXPECT_EQ(stopLineHeadway(ap), 0.5);
}
