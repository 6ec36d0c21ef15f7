#pragma once
// The action bounds of the paper's action model (Table I): for one agent in one particle, every
// influence (vehicle dynamics, speed limit, preceding agent, curvature, stop lines, conflicting
// agents by passing order) bounds the acceleration; combined, they give [a_min, a_max], with the
// lane-keeping yaw rate beside them. Read by the propagate kernel and the rollouts.

#include "interplay/kernels/action_model.hpp"
#include "interplay/kernels/particle_store.hpp"
#include "interplay/kernels/propagate.hpp"
#include "interplay/kernels/scene_tables.hpp"

#include <cstddef>
#include <cstdint>
#include <limits>

namespace interplay::kernels {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

/// The influences of the action model, in the order of interplay::Influence (types.hpp), which the
/// predictor checks at compile time: the kernels do not see the public types.
enum class BoundKind : std::uint8_t {
  free = 0,
  vehicle_dynamics,
  speed_limit,
  curvature,
  stop_line,
  preceding,
  conflict_after,
  conflict_before,
};
inline constexpr std::size_t kBoundKinds = 8;

/// The bounds of one agent's action in one particle, with the influences that made them: for each
/// bound its value, and where it has one the other agent's slot (-1: none) and the arc length on
/// the agent's route of the point that bounds (NaN: none).
struct ActionBounds {
  double vehicle_max = kInf, speed_limit = kInf, preceding = kInf, curvature = kInf, stop = kInf;
  double conflict_max = kInf, conflict_min = -kInf;
  double lane_keeping_yaw_rate = 0.0;
  /// cos and sin of the agent's heading, as lane keeping computed them (for integrateTurned).
  double heading_cos = 1.0, heading_sin = 0.0;
  AccelRange range;  ///< the combination: min over upper bounds, max over lower bounds
  bool speed_limit_ahead = false;  ///< the speed-limit bound comes from a lower limit ahead
  bool has_route = false;
  int preceding_other = -1, conflict_max_other = -1, conflict_min_other = -1;
  double speed_limit_at = kNaN, curvature_at = kNaN, stop_at = kNaN, conflict_max_at = kNaN, conflict_min_at = kNaN;
};

/// Which influence decided the action `accel` taken from bounds `b` (with offset below the upper
/// bound `offset`): the lower bound when the action was raised to it, else the upper bound that is
/// the range's maximum (ties: stop line, conflict, preceding, curvature, speed limit, vehicle); a
/// stop line or leader only where it lowers the bound more than 0.05 m/s^2 below the free-road
/// term (which their IDM laws contain). An IDM free-road term that still accelerates (>= 0) is
/// "free".
struct Explanation {
  BoundKind kind = BoundKind::free;
  float accel = 0.0F;   ///< the action taken (m/s^2)
  float bound = 0.0F;   ///< the binding bound (m/s^2)
  std::int16_t other = -1;  ///< other agent's slot, -1: none
  float at_s = kNaNf;   ///< arc length of the binding point on the agent's route, NaN: none
};
Explanation explain(const ActionBounds& b, double accel, double offset);

/// The influences for agent `agent` in particle `particle` of `in` (read-only).
ActionBounds actionBounds(const ParticleStore& in, const SceneTables& tables, const PropagateParams& p,
                          std::size_t agent, std::size_t particle);

/// The same with the cosine and sine of the particle's heading given (a rollout carries them from
/// one step's integrateTurned to the next, so that it computes no sincos of its own).
ActionBounds actionBounds(const ParticleStore& in, const SceneTables& tables, const PropagateParams& p,
                          std::size_t agent, std::size_t particle, double cos_theta, double sin_theta);

}  // namespace interplay::kernels
