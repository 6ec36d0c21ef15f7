#pragma once
// Matching a vehicle pose to the lanes it may be driving on.

#include "interplay/map/map.hpp"

#include <numbers>
#include <vector>

namespace interplay {

/// One candidate lane for a pose.
struct LaneMatch {
  LaneIndex lane = kNoLane;
  double s_m = 0.0;                ///< arc length of the pose projected on the centreline
  double lateral_m = 0.0;          ///< signed offset from the centreline, positive to the left
  double heading_error_rad = 0.0;  ///< pose heading minus lane heading, wrapped
  bool inside = false;             ///< the position lies inside the lane polygon
};

/// Tolerances of lane matching.
struct LaneMatchOptions {
  double max_heading_error_rad = std::numbers::pi / 4.0;
  /// A position this far outside a lane's bounds (laterally) still matches it.
  double lateral_margin_m = 0.5;
};

/// All lanes whose area (grown by the lateral margin) holds the position and whose direction
/// agrees with the heading, best first (smallest |lateral| + heading error · 2 m/rad). At a lane
/// joint the lane being left is dropped in favour of its successor. An empty result means the pose
/// is off the map: it is never forced onto a lane.
std::vector<LaneMatch> matchLanes(const Map& map, const Vec2& position, double heading_rad,
                                  const LaneMatchOptions& options = {});

}  // namespace interplay
