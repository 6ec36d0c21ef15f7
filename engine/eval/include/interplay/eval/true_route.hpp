#pragma once
// The route a vehicle actually drove, among its route hypotheses: what the route KL divergence
// (eq. 6) of `interplay eval` is measured against.

#include "interplay/map/map.hpp"
#include "interplay/routing/route.hpp"
#include "interplay/types.hpp"

#include <cstddef>
#include <span>
#include <vector>

namespace interplay {

/// How a vehicle's true future relates to its route hypotheses at one time.
struct RouteMatch {
  enum class Status {
    Determined,    ///< the future lies on some hypotheses and rules out at least one
    Ambiguous,     ///< the future is consistent with every hypothesis (e.g. standing, or one hypothesis)
    Unmatched,     ///< no hypothesis holds the future (lane change, U-turn, leaving the lanes)
    NoHypotheses,  ///< the vehicle was off the map: no route hypotheses
  };
  Status status = Status::NoHypotheses;
  std::vector<std::size_t> consistent;  ///< indices of the hypotheses the vehicle drives through
};
const char* toString(RouteMatch::Status status);

/// Knobs of the true-route matching.
struct RouteMatchOptions {
  double horizon_m = 30.0;        ///< l_H: how far along each hypothesis the future is checked
  double lateral_margin_m = 1.0;  ///< allowed beyond half the lane width from the centreline
};

/// The hypotheses whose lanes the vehicle actually drives through over the next l_H metres: a
/// hypothesis holds the future when every true position (future[0] = now, then later ones, to the
/// end of the truth) whose projection lies between now and min(now + l_H, end of the route) is
/// within half the lane width + margin of the route's centreline.
RouteMatch matchTrueRoute(const Map& map, std::span<const Route> hypotheses,
                          std::span<const TrajectoryPoint> future, const RouteMatchOptions& options = {});

}  // namespace interplay
