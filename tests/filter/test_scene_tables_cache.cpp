// The scene tables' build cache (detail::SceneTablesCache): a build that reuses what earlier builds
// computed gives the same tables as one from scratch, bit for bit, and computes only the routes and
// pairs it has not met; a change of map or action parameters starts over.

#include "interplay/filter/scene_tables_build.hpp"
#include "interplay/kernels/random.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/routing/lane_matching.hpp"
#include "interplay/routing/route_search.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

using namespace interplay;
using namespace interplay::kernels;

namespace {

// Every agent's route hypotheses from a random pose on an approach lane of the grid map, extended
// as the filter extends them.
std::vector<std::vector<Route>> randomRouteSets(const Map& map, std::size_t agents, std::uint64_t seed) {
  RandomStream rng(seed, RandomPurpose::Initialise, 0, 0, 0);
  std::vector<LaneIndex> approaches;
  for (LaneIndex l = 0; l < map.lanes().size(); ++l)
    if (map.lane(l).successors.size() >= 2) approaches.push_back(l);
  std::vector<std::vector<Route>> out;
  while (out.size() < agents) {
    const LaneIndex l = approaches[rng.below(static_cast<std::uint32_t>(approaches.size()))];
    const Lane& lane = map.lane(l);
    const double s = 3.0 + rng.uniform() * (lane.length() - 6.0);
    std::vector<Route> rs;
    for (const Route& r : searchRoutes(map, matchLanes(map, lane.centerline.pointAt(s), lane.centerline.headingAt(s))).routes)
      rs.push_back(extendRoute(map, r, r.start_s_m + detail::kTableLookahead_m));
    if (!rs.empty()) out.push_back(std::move(rs));
  }
  return out;
}

// Doubles compared by their bits (a NaN or -inf must come back as itself).
template <class T>
bool sameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

bool sameConflict(const ConflictEntry& a, const ConflictEntry& b) {
  const double x[] = {a.own_entry, a.own_exit, a.other_entry, a.other_exit, a.own_stop, a.own_line, a.other_line};
  const double y[] = {b.own_entry, b.own_exit, b.other_entry, b.other_exit, b.own_stop, b.own_line, b.other_line};
  return std::memcmp(x, y, sizeof x) == 0 && a.own_priority == b.own_priority && a.other_priority == b.other_priority &&
         a.merge == b.merge;
}

void expectSameTables(const SceneTables& a, const SceneTables& b) {
  ASSERT_EQ(a.agents, b.agents);
  EXPECT_EQ(a.active, b.active);
  EXPECT_TRUE(sameBits(a.length_m, b.length_m));
  EXPECT_EQ(a.route_begin, b.route_begin);
  EXPECT_EQ(a.route_count, b.route_count);
  EXPECT_EQ(a.pair_begin, b.pair_begin);
  EXPECT_EQ(a.related_begin, b.related_begin);
  EXPECT_EQ(a.related, b.related);
  ASSERT_EQ(a.routes.size(), b.routes.size());
  for (std::size_t q = 0; q < a.routes.size(); ++q) {
    const RouteProfile &p = a.routes[q], &r = b.routes[q];
    EXPECT_TRUE(sameBits(p.px, r.px) && sameBits(p.py, r.py) && sameBits(p.ps, r.ps)) << "route " << q;
    EXPECT_TRUE(sameBits(p.curve_s, r.curve_s) && sameBits(p.curve_v, r.curve_v)) << "route " << q;
    EXPECT_TRUE(sameBits(p.limit_s, r.limit_s) && sameBits(p.limit_v, r.limit_v) && sameBits(p.stop_s, r.stop_s)) << "route " << q;
    EXPECT_TRUE(sameBits(p.kappa_s, r.kappa_s) && sameBits(p.kappa, r.kappa)) << "route " << q;
    EXPECT_TRUE(sameBits(p.curve_best, r.curve_best) && sameBits(p.seg_at_m, r.seg_at_m) && sameBits(p.inv_len2, r.inv_len2))
        << "route " << q;
    EXPECT_EQ(std::memcmp(&p.length, &r.length, sizeof p.length), 0) << "route " << q;
    EXPECT_EQ(p.limit_v_max, r.limit_v_max) << "route " << q;
    EXPECT_EQ(p.curve_v_max, r.curve_v_max) << "route " << q;
    EXPECT_EQ(p.curve_brake, r.curve_brake) << "route " << q;
  }
  ASSERT_EQ(a.pairs.size(), b.pairs.size());
  for (std::size_t k = 0; k < a.pairs.size(); ++k) {
    const PairSlice &x = a.pairs[k], &y = b.pairs[k];
    EXPECT_TRUE(x.conflict_begin == y.conflict_begin && x.conflict_count == y.conflict_count &&
                x.follow_begin == y.follow_begin && x.follow_count == y.follow_count)
        << "pair " << k;
  }
  ASSERT_EQ(a.conflicts.size(), b.conflicts.size());
  for (std::size_t k = 0; k < a.conflicts.size(); ++k) EXPECT_TRUE(sameConflict(a.conflicts[k], b.conflicts[k])) << "conflict " << k;
  ASSERT_EQ(a.follows.size(), b.follows.size());
  for (std::size_t k = 0; k < a.follows.size(); ++k) {
    const FollowEntry &x = a.follows[k], &y = b.follows[k];
    const double u[] = {x.own_begin, x.own_end, x.other_begin}, v[] = {y.own_begin, y.own_end, y.other_begin};
    EXPECT_EQ(std::memcmp(u, v, sizeof u), 0) << "follow " << k;
  }
}

std::vector<detail::SlotRoutes> slotsOf(std::vector<std::vector<Route>>& sets) {
  std::vector<detail::SlotRoutes> slots;
  for (auto& r : sets) slots.push_back({true, 4.5, r.empty() ? nullptr : &r});
  return slots;
}

std::size_t relatedPairs(const SceneTables& t) {
  std::size_t n = 0;
  for (const PairSlice& p : t.pairs) n += (p.conflict_count + p.follow_count) > 0 ? 1 : 0;
  return n;
}

}  // namespace

TEST(SceneTablesCache, ASequenceOfChangingRouteSetsBuildsTheSameTablesAsFromScratch) {
  const Map map = loadBuiltinMap("grid");
  const ActionParams params;
  detail::SceneTablesCache cache;
  std::vector<std::vector<Route>> sets = randomRouteSets(map, 12, 5);
  const std::vector<std::vector<Route>> others = randomRouteSets(map, 12, 6);
  std::size_t total_routes = 0;
  for (const auto& s : sets) total_routes += s.size();

  // First build: everything is computed.
  SceneTables cached = detail::buildSceneTables(map, slotsOf(sets), params, &cache);
  expectSameTables(cached, detail::buildSceneTables(map, slotsOf(sets), params));
  EXPECT_EQ(cache.route_hits, 0u);
  EXPECT_EQ(cache.route_misses, total_routes);
  EXPECT_GT(cache.pair_misses, 0u);
  EXPECT_EQ(cache.pair_hits, 0u);
  const std::size_t related_first = cache.pair_misses;

  // The same slots again: everything comes from the cache.
  cached = detail::buildSceneTables(map, slotsOf(sets), params, &cache);
  expectSameTables(cached, detail::buildSceneTables(map, slotsOf(sets), params));
  EXPECT_EQ(cache.route_misses, 0u);
  EXPECT_EQ(cache.pair_misses, 0u);
  EXPECT_EQ(cache.route_hits, total_routes);
  EXPECT_EQ(cache.pair_hits, related_first);

  // Step by step, one agent's route set changes, a slot empties, a slot is added: only the new
  // routes are computed, and the tables stay those of a build from scratch.
  for (std::size_t step = 0; step < 8; ++step) {
    const std::size_t who = (3 * step + 1) % sets.size();
    if (step == 4) sets[who].clear();
    else if (step == 6) sets.push_back(others[step]);
    else sets[who] = others[step];
    const std::size_t routes_new = step == 4 ? 0 : (step == 6 ? sets.back().size() : sets[who].size());
    cached = detail::buildSceneTables(map, slotsOf(sets), params, &cache);
    const SceneTables scratch = detail::buildSceneTables(map, slotsOf(sets), params);
    expectSameTables(cached, scratch);
    EXPECT_LE(cache.route_misses, routes_new) << "step " << step;
    EXPECT_LT(cache.pair_misses, relatedPairs(scratch)) << "step " << step;
    if (step == 4) {
      EXPECT_EQ(cache.route_misses + cache.pair_misses, 0u) << "an emptied slot computes nothing";
    }
    EXPECT_GE(cache.pair_hits + cache.pair_misses, relatedPairs(scratch)) << "step " << step;
    // Every related pair was looked up (the quick rejection also lets some unrelated ones through).
    // What the build did not use is gone: the cache holds this build's routes only.
    std::size_t routes_now = 0;
    for (const auto& s : sets) routes_now += s.size();
    EXPECT_LE(cache.routes.size(), routes_now) << "step " << step;
  }
}

TEST(SceneTablesCache, OtherActionParametersOrAnotherMapStartOver) {
  const Map map = loadBuiltinMap("grid");
  std::vector<std::vector<Route>> sets = randomRouteSets(map, 6, 9);
  std::size_t total_routes = 0;
  for (const auto& s : sets) total_routes += s.size();
  detail::SceneTablesCache cache;
  ActionParams params;
  detail::buildSceneTables(map, slotsOf(sets), params, &cache);

  // The curve speeds of the profiles depend on a_lat: the cached profiles must not be reused.
  params.lat_accel_max_mps2 = 0.5;
  SceneTables cached = detail::buildSceneTables(map, slotsOf(sets), params, &cache);
  expectSameTables(cached, detail::buildSceneTables(map, slotsOf(sets), params));
  EXPECT_EQ(cache.route_misses, total_routes);
  EXPECT_EQ(cache.route_hits, 0u);

  // A copy of the map is another map (the cache keeps no lanes of its own to compare).
  const Map copy = map;
  cached = detail::buildSceneTables(copy, slotsOf(sets), params, &cache);
  expectSameTables(cached, detail::buildSceneTables(copy, slotsOf(sets), params));
  EXPECT_EQ(cache.route_misses, total_routes);
}
