#pragma once
// Longitudinal variants of a predicted mode: the route/maneuver modes of the scene models differ by
// where an agent goes, not by how fast. These split each mode into variants along the same path
// that together span the agent's speed uncertainty, so that minFDE@k, miss rates and NLL measure a
// distribution and not only the routes (docs/model.md, "Mode variants").

#include "interplay/types.hpp"

#include <vector>

namespace interplay {

/// The agent's state at the prediction's start (its last measurement, or the filter's mean).
struct VariantStart {
  double x = 0.0, y = 0.0, theta = 0.0, v = 0.0;
  double t0_s = 0.0;
};

/// Below this speed at t0 an agent counts as standing (m/s).
inline constexpr double kStandingSpeed_mps = 0.5;

/// The mode re-timed along its own path: arc length s(t) + accel_offset t^2 / 2 (never backwards,
/// never below 0; beyond the path's end it continues straight at the last heading), speeds offset
/// by accel_offset t (never below 0). Probability, route, orders and explanation are kept; sigma_m
/// is kept too.
AgentMode retimedMode(const AgentMode& mode, const VariantStart& start, double accel_offset_mps2);

/// Every mode split into variants, most probable first:
/// - a standing agent (v < kStandingSpeed_mps) with start_rate_per_s > 0: "waits" (stays where it
///   is for the whole horizon, P = exp(-rate T) of the mode's probability, T the mode's horizon) and
///   "nominal" (the rollout, the rest);
/// - a moving agent with spread_mps2 > 0: "nominal" (2/3), "slow" and "fast" (1/6 each), re-timed by
///   an acceleration offset of -/+ sqrt(3) spread (the three-point Gauss-Hermite rule of a Gaussian
///   offset), every variant's sigma_m widened by the spread's standard deviation sqrt(1/3) spread t^2/2.
/// Modes stay as they are when neither applies.
std::vector<AgentMode> longitudinalVariants(const std::vector<AgentMode>& modes, const VariantStart& start,
                                            double start_rate_per_s, double spread_mps2);

}  // namespace interplay
