#pragma once
// The interacting subset of an evaluation: samples where another vehicle's true future path comes
// within EvalOptions::interacting_distance_m of this vehicle's true future path.

#include "interplay/types.hpp"

#include <span>

namespace interplay {

/// The smallest distance between two polylines given by their points (m); infinity when either is
/// empty. A single point is a degenerate polyline.
double pathDistance(std::span<const TrajectoryPoint> a, std::span<const TrajectoryPoint> b);

}  // namespace interplay
