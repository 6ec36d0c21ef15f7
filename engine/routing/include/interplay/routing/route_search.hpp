#pragma once
// Route search: the routes ahead of a lane position or a matched pose, by breadth-first search on
// the lane graph up to the metric horizon l_H.

#include "interplay/map/map.hpp"
#include "interplay/routing/lane_matching.hpp"
#include "interplay/routing/route.hpp"

#include <cstddef>
#include <vector>

namespace interplay {

/// Knobs of the route search.
struct RouteSearchOptions {
  double horizon_m = 30.0;       ///< l_H: metric length of a route ahead of the start position
  std::size_t max_routes = 256;  ///< stop expanding (and say so in truncated) beyond this many
};

/// Result of a route search.
struct RouteSet {
  std::vector<Route> routes;
  bool truncated = false;  ///< max_routes was reached
};

/// Breadth-first search from (lane, s) along successors until every branch reaches horizon_m
/// ahead of s or a lane without successors. Routes are returned in search order.
RouteSet searchRoutes(const Map& map, LaneIndex start_lane, double start_s_m,
                      const RouteSearchOptions& options = {});

/// The union of the searches from every matched lane, without duplicates.
RouteSet searchRoutes(const Map& map, const std::vector<LaneMatch>& matches,
                      const RouteSearchOptions& options = {});

}  // namespace interplay
