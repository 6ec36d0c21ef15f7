#pragma once
// Building the kernels' flat scene tables from route sets: for the filter and the rollouts (internal to
// the engine, namespace detail; not part of the stable API).

#include "interplay/kernels/action_model.hpp"
#include "interplay/kernels/scene_tables.hpp"
#include "interplay/map/map.hpp"
#include "interplay/routing/route.hpp"

#include <cstdint>
#include <map>
#include <utility>
#include <vector>

namespace interplay::detail {

/// How far ahead of an agent its route hypotheses are extended for the tables (m): the action
/// model sees conflicts and curves this far (or l_H, if longer).
inline constexpr double kTableLookahead_m = 120.0;

/// What the builder needs to know about one agent slot.
struct SlotRoutes {
  bool active = false;
  double length_m = 4.5;
  const std::vector<Route>* routes = nullptr;  ///< null or empty: no route hypotheses
};

/// The flattened profile of one route.
kernels::RouteProfile makeRouteProfile(const Map& map, const Route& route, const kernels::ActionParams& params);

/// What one build can hand to the next: the profile of every route and the relation (conflict
/// areas, shared parts) of every pair of routes it met. A route is known by its lanes and start,
/// which make it (makeRoute), so a later build that meets the same route or pair copies what the
/// cache holds instead of computing it again: only the agents whose route sets changed cost
/// anything. A build with a cache gives the same tables as one without, bit for bit. The cache
/// belongs to one map; a build on another map, or with other action parameters, clears it, and
/// each build drops what it did not use.
struct SceneTablesCache {
  struct RouteKey {
    std::vector<LaneIndex> lanes;
    double start_s_m = 0.0;
    auto operator<=>(const RouteKey&) const = default;
  };
  struct CachedRoute {
    std::uint32_t id = 0;  ///< names the route in `pairs` (never reused)
    std::uint64_t used = 0;
    kernels::RouteProfile profile;  ///< before finalizeSceneTables
    std::vector<LaneIndex> lanes_sorted, touch_sorted;  ///< the quick rejection's lane lists
  };
  struct CachedPair {
    std::uint64_t used = 0;
    std::vector<kernels::ConflictEntry> conflicts;
    std::vector<kernels::FollowEntry> follows;
  };
  const Map* map = nullptr;
  kernels::ActionParams params;
  std::uint64_t build = 0;
  std::uint32_t next_id = 0;
  std::map<RouteKey, CachedRoute> routes;
  std::map<std::pair<std::uint32_t, std::uint32_t>, CachedPair> pairs;  ///< by (own, other) route id
  /// Of the last build: routes and related pairs found in the cache, and computed.
  std::size_t route_hits = 0, route_misses = 0, pair_hits = 0, pair_misses = 0;
};

/// All tables for the given slots (slots.size() == agent capacity); with a cache, reusing what
/// earlier builds computed (the same result).
kernels::SceneTables buildSceneTables(const Map& map, const std::vector<SlotRoutes>& slots,
                                      const kernels::ActionParams& params, SceneTablesCache* cache = nullptr);

}  // namespace interplay::detail
