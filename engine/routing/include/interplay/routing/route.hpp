#pragma once
// A route: a sequence of consecutive lanes with its concatenated geometry and the profiles the
// action model reads along it; how a route continues (s_r) and how it is extended ahead.

#include "interplay/map/map.hpp"

#include <cstddef>
#include <vector>

namespace interplay {

/// A stop or yield line on a route.
struct RouteStop {
  double s_m = 0.0;  ///< route arc length
  bool must_stop = true;
  std::int64_t source_id = 0;
  LaneIndex lane = kNoLane;
};

/// A sequence of consecutive lanes. Route arc length 0 is the start of the first lane.
struct Route {
  std::vector<LaneIndex> lanes;
  /// Route arc length where each lane begins; one more entry than lanes, the last is the length.
  std::vector<double> lane_start_s_m;
  Polyline path;          ///< the lanes' centrelines joined
  double start_s_m = 0.0; ///< where the search started (the pose's arc length on the first lane)
  std::vector<RouteStop> stops;  ///< sorted by s_m

  double length() const { return lane_start_s_m.empty() ? 0.0 : lane_start_s_m.back(); }
  /// Position in lanes of the lane holding route arc length s (clamped to the route).
  std::size_t laneAt(double s_m) const;
  /// Speed limit at route arc length s (m/s).
  double speedLimitAt(const Map& map, double s_m) const;
  /// Signed curvature of the path at s (1/m).
  double curvatureAt(double s_m) const { return path.curvatureAt(s_m); }
};

/// Builds a route from consecutive lanes. Throws InputError naming the lane ids when a lane does
/// not follow its predecessor or an index is out of range.
Route makeRoute(const Map& map, std::vector<LaneIndex> lanes, double start_s_m = 0.0);

/// Beyond its route hypothesis (l_H ahead) a rollout needs more road: the route extended by the
/// straightest successor lane, repeatedly, until it is at least min_length_m long or ends.
Route extendRoute(const Map& map, const Route& route, double min_length_m);

/// The matching function s_r of the paper: true when `next` (found later, from further ahead)
/// implies the same decisions as `prev` wherever both are defined, i.e. next starts on a lane of
/// prev and the two lane sequences agree from there on.
bool routeContinues(const Route& next, const Route& prev);

}  // namespace interplay
