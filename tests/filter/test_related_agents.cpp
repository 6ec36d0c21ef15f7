// The related-agents lists and the curvature suffix minima of the scene tables against brute force:
// on random scenes of the built-in grid map, the lists equal the O(K^2) scan of every pair slice,
// and the action bounds computed through them equal the bounds of the scan over all agents.

#include "interplay/filter/scene_tables_build.hpp"
#include "interplay/kernels/action_bounds.hpp"
#include "interplay/kernels/propagate.hpp"
#include "interplay/kernels/random.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/routing/lane_matching.hpp"
#include "interplay/routing/route_search.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace interplay;
using namespace interplay::kernels;

namespace {

struct RandomScene {
  Map map = loadBuiltinMap("grid");
  std::vector<std::vector<Route>> routes;
  SceneTables tables;
  ParticleStore store;
  PropagateParams params;

  RandomScene(std::size_t agents, std::size_t particles, std::uint64_t seed) {
    RandomStream rng(seed, RandomPurpose::Initialise, 0, 0, 0);
    std::vector<LaneIndex> approaches;
    for (LaneIndex l = 0; l < map.lanes().size(); ++l)
      if (map.lane(l).successors.size() >= 2) approaches.push_back(l);
    std::vector<std::array<double, 4>> z;  // x, y, theta, v
    while (routes.size() < agents) {
      const LaneIndex l = approaches[rng.below(static_cast<std::uint32_t>(approaches.size()))];
      const Lane& lane = map.lane(l);
      const double s = 3.0 + rng.uniform() * (lane.length() - 6.0);
      const Vec2 p = lane.centerline.pointAt(s);
      const double th = lane.centerline.headingAt(s);
      const auto matches = matchLanes(map, p, th);
      std::vector<Route> rs;
      for (const Route& r : searchRoutes(map, matches).routes) rs.push_back(extendRoute(map, r, r.start_s_m + 120.0));
      if (rs.empty()) continue;
      routes.push_back(std::move(rs));
      z.push_back({p.x(), p.y(), th, 2.0 + 10.0 * rng.uniform()});
    }
    std::vector<detail::SlotRoutes> slots;
    for (auto& r : routes) slots.push_back({true, 4.5, &r});
    tables = detail::buildSceneTables(map, slots, params.action);
    store.resize(agents, particles);
    for (std::size_t n = 0; n < particles; ++n)
      for (std::size_t i = 0; i < agents; ++i) {
        RandomStream r(seed, RandomPurpose::Propagate, 1, static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(n));
        const std::size_t idx = store.at(i, n);
        const auto k = static_cast<std::uint16_t>(r.below(static_cast<std::uint32_t>(routes[i].size())));
        store.route[idx] = k;
        store.x[idx] = z[i][0] + r.normal(0.0, 1.0);
        store.y[idx] = z[i][1] + r.normal(0.0, 1.0);
        store.theta[idx] = z[i][2];
        store.v[idx] = std::max(0.0, z[i][3] + r.normal(0.0, 2.0));
        store.route_s[idx] = routes[i][k].path.project({store.x[idx], store.y[idx]}).s_m;
        store.maneuver[idx] = static_cast<ManeuverBits>(r.uniform() * 1e18) ^ (static_cast<ManeuverBits>(r.uniform() * 1e18) << 8);
      }
  }
};

}  // namespace

TEST(RelatedAgents, ListsEqualTheBruteForceScanOfEveryPair) {
  std::size_t related = 0, unrelated = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    RandomScene sc(4 + 2 * seed, 1, seed);
    const SceneTables& t = sc.tables;
    ASSERT_EQ(t.related_begin.size(), t.routes.size() + 1);
    for (std::size_t i = 0; i < t.agents; ++i)
      for (std::size_t k = 0; k < t.route_count[i]; ++k) {
        const std::size_t q = t.route_begin[i] + k;
        const std::vector<std::uint8_t> listed(t.related.begin() + t.related_begin[q], t.related.begin() + t.related_begin[q + 1]);
        EXPECT_EQ(listed, relatedAgentsBruteForce(t, i, k)) << "seed " << seed << " agent " << i << " route " << k;
        EXPECT_TRUE(std::is_sorted(listed.begin(), listed.end()));
        related += listed.size();
        unrelated += t.agents - 1 - listed.size();
      }
  }
  EXPECT_GT(related, 20u) << "the scenes must have related agents";
  EXPECT_GT(unrelated, related) << "and most pairs unrelated (that is the point of the lists)";
}

TEST(RelatedAgents, BoundsThroughTheListsEqualTheScanOverAllAgents) {
  std::size_t bounded = 0;
  for (std::uint64_t seed = 11; seed <= 14; ++seed) {
    RandomScene sc(12, 64, seed);
    SceneTables brute = sc.tables;
    brute.related_begin.clear();  // the kernel then scans every agent
    brute.related.clear();
    for (std::size_t n = 0; n < 64; ++n)
      for (std::size_t i = 0; i < 12; ++i) {
        const ActionBounds a = actionBounds(sc.store, sc.tables, sc.params, i, n);
        const ActionBounds b = actionBounds(sc.store, brute, sc.params, i, n);
        EXPECT_EQ(a.preceding, b.preceding) << seed << " " << i << " " << n;
        EXPECT_EQ(a.conflict_max, b.conflict_max) << seed << " " << i << " " << n;
        EXPECT_EQ(a.conflict_min, b.conflict_min) << seed << " " << i << " " << n;
        EXPECT_EQ(a.range.min, b.range.min);
        EXPECT_EQ(a.range.max, b.range.max);
        bounded += a.preceding < kInf || a.conflict_max < kInf || a.conflict_min > -kInf;
      }
  }
  EXPECT_GT(bounded, 50u) << "the scenes must exercise interactions";
}

TEST(RelatedAgents, CurvatureSuffixMinimumEqualsTheScanOfEveryPointAhead) {
  RandomScene sc(8, 1, 3);
  ActionParams p;
  std::size_t curved = 0;
  RandomStream rng(5, RandomPurpose::Initialise, 0, 0, 0);
  for (const RouteProfile& r : sc.tables.routes) {
    ASSERT_EQ(r.curve_best.size(), r.curve_s.size());
    RouteProfile scan = r;
    scan.curve_best.clear();
    for (int trial = 0; trial < 200; ++trial) {
      const double s = -5.0 + rng.uniform() * (r.length + 10.0);
      const double v = trial % 10 == 0 ? 0.0 : rng.uniform() * 20.0;
      const double fast = curvatureBound(r, v, s, p), slow = curvatureBound(scan, v, s, p);
      if (std::isinf(slow)) {
        EXPECT_EQ(fast, slow);
        continue;
      }
      ++curved;
      EXPECT_NEAR(fast, slow, 1e-9 * std::max(1.0, std::abs(slow))) << "s " << s << " v " << v;
    }
  }
  EXPECT_GT(curved, 200u);
}

TEST(RelatedAgents, SegmentIndexEqualsTheBinarySearch) {
  RandomScene sc(6, 1, 4);
  RandomStream rng(6, RandomPurpose::Initialise, 0, 0, 0);
  for (const RouteProfile& r : sc.tables.routes) {
    ASSERT_FALSE(r.seg_at_m.empty());
    RouteProfile plain = r;
    plain.seg_at_m.clear();
    for (int trial = 0; trial < 500; ++trial) {
      const double s = trial < 20 ? r.ps[static_cast<std::size_t>(trial) % r.ps.size()]  // exactly on vertices
                                  : -3.0 + rng.uniform() * (r.length + 6.0);
      EXPECT_EQ(profileSegmentAt(r, s), profileSegmentAt(plain, s)) << s;
    }
  }
}

TEST(RelatedAgents, ReprojectionWithInverseLengthsEqualsTheDivision) {
  // profileProject multiplies by the stored 1 / |segment|^2; without them it divides. Points near
  // and off every route, windows of every size: the arc lengths agree to rounding.
  RandomScene sc(7, 1, 4);
  RandomStream rng(7, RandomPurpose::Initialise, 0, 0, 0);
  std::size_t checked = 0;
  for (const RouteProfile& r : sc.tables.routes) {
    ASSERT_EQ(r.inv_len2.size(), r.ps.size() - 1);
    RouteProfile plain = r;
    plain.inv_len2.clear();
    for (int trial = 0; trial < 500; ++trial) {
      const double s = rng.uniform() * r.length;
      double x = 0.0, y = 0.0;
      profilePositionAt(r, s, x, y);
      x += 6.0 * (rng.uniform() - 0.5);
      y += 6.0 * (rng.uniform() - 0.5);
      const double w = 4.0 * rng.uniform();
      const double fast = profileProject(r, x, y, s - w, s + w), slow = profileProject(plain, x, y, s - w, s + w);
      EXPECT_NEAR(fast, slow, 1e-9) << s << ' ' << x << ' ' << y << ' ' << w;
      ++checked;
    }
  }
  EXPECT_GT(checked, 0u);
}
