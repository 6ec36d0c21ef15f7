#pragma once
// Longitudinal variants of a predicted mode: the route/maneuver modes of the scene models differ by
// where an agent goes, not by how fast. These split each mode into variants along the same path
// that together span the agent's speed uncertainty, so that minFDE@k, miss rates and NLL measure a
// distribution and not only the routes (docs/model.md, "Mode variants").

#include "interplay/types.hpp"

#include <array>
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

/// The speed variants of a mode: the optimal (Lloyd-Max) quantizer of a standard normal
/// acceleration offset with `count` levels. Each level is the mean of the offset over its cell
/// (cells bounded by the midpoints between levels), its mass the cell's probability; the variance
/// the levels leave out (the mean square error within the cells) is what every variant's sigma_m
/// keeps. Levels ascending (slowest first), the middle one 0 ("nominal").
struct SpeedQuantizer {
  unsigned count = 0;
  std::array<double, 7> levels{};  ///< in units of the spread; the first `count` are used
  std::array<double, 7> masses{};  ///< sum to 1
  std::array<const char*, 7> names{};
  double within_variance = 0.0;  ///< 1 - sum masses * levels^2, in units of the spread squared
};

/// The quantizer with 3, 5 or 7 levels; std::invalid_argument for any other count.
const SpeedQuantizer& speedQuantizer(unsigned count);

/// The speed-variant counts speedQuantizer accepts.
inline constexpr std::array<unsigned, 3> kSpeedVariantCounts{3, 5, 7};

/// Every mode split into variants, most probable first:
/// - a standing agent (v < kStandingSpeed_mps) with start_rate_per_s > 0: "waits" (stays where it
///   is for the whole horizon, P = exp(-rate T) of the mode's probability, T the mode's horizon) and
///   "nominal" (the rollout, the rest);
/// - a moving agent with spread_mps2 > 0: `speed_variants` variants (3: "slow", "nominal", "fast";
///   5 adds "slower" and "faster"; 7 adds "slowest" and "fastest"), re-timed by the acceleration
///   offsets of speedQuantizer(speed_variants) times the spread, with the cells' masses; every
///   variant's sigma_m widened by the spread left within the cells, sqrt(within_variance) spread
///   t^2/2. "nominal" (offset 0) is the most probable variant of its mode.
/// Modes stay as they are when neither applies.
std::vector<AgentMode> longitudinalVariants(const std::vector<AgentMode>& modes, const VariantStart& start,
                                            double start_rate_per_s, double spread_mps2,
                                            unsigned speed_variants = 3);

/// Modes of one agent that follow the same route and stay within distance_m of each other at every
/// point (they differ only in passing orders that leave the path as it is, e.g. orders about an
/// agent that binds in neither) are one mode. Greedily in probability order, each mode joins the
/// most probable kept mode of its route that is within distance_m at every point; probabilities
/// add, the points are the probability-weighted means (headings by their unit vectors), sigma_m
/// covers the spread within and between the joined modes, and orders, explanation, variant and
/// left_map are the most probable member's. Modes with different point times never join.
/// distance_m <= 0 (the paper): the modes come back as they are. Order of the result: the kept
/// modes in the order of their most probable member.
std::vector<AgentMode> mergeCloseModes(const std::vector<AgentMode>& modes, double distance_m);

}  // namespace interplay
