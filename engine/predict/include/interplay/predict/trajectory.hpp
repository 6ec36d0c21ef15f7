#pragma once
// Reading a trajectory (a predicted mode's points, a recorded track) at any time between its
// samples, by linear interpolation. Shared by the prediction output and the metrics.

#include "interplay/core/geometry.hpp"
#include "interplay/types.hpp"

#include <cstddef>
#include <optional>
#include <span>

namespace interplay {

/// Predictions and recordings are stamped with floating-point sums of dt, so a query time that is
/// "at" a sample may miss it by rounding; this much slack is far below any sampling period we use.
inline constexpr double kTrajectoryTimeTolerance_s = 1e-6;

/// Where t lies between two samples: value = (1 - f) * samples[i] + f * samples[j].
struct TimeBracket {
  std::size_t i = 0;
  std::size_t j = 0;
  double f = 0.0;
};

/// The samples around t (sorted by time); nullopt outside [first t, last t] (with the tolerance at
/// both ends), for an empty trajectory or a non-finite t.
std::optional<TimeBracket> bracketAt(std::span<const TrajectoryPoint> trajectory, double t_s);

/// The interpolated position of a bracket of this trajectory.
Vec2 positionOf(std::span<const TrajectoryPoint> trajectory, const TimeBracket& b);

/// Position at time t by linear interpolation between the points (sorted by time); nullopt outside
/// [first t, last t] (a tolerance of 1e-6 s at both ends).
std::optional<Vec2> positionAt(std::span<const TrajectoryPoint> trajectory, double t_s);

}  // namespace interplay
