#pragma once
// Deterministic multi-agent forward simulation of one route/maneuver combination: every step each
// agent takes the mean action of the same action model the filter samples from (so agents still
// react to each other), and moves by eq. 2 without noise.

#include "interplay/kernels/action_bounds.hpp"
#include "interplay/kernels/propagate.hpp"

#include <cstddef>
#include <span>
#include <vector>

namespace interplay::kernels {

/// A fixed future for one agent slot (ego conditioning): states at steps 1..H.
struct FixedPlan {
  std::size_t slot = 0;
  std::vector<Kinematics> states;
};

/// The simulated future: per step (1..H) and agent slot, agent-major: state[slot * steps + k - 1].
struct RolloutResult {
  std::size_t steps = 0;
  std::vector<Kinematics> states;
  std::vector<std::uint8_t> left_route;  ///< per slot: ran past its route's end (map-free after)
  /// Why each step's action was taken, same layout as states (kind free for agents without route).
  std::vector<Explanation> explanation;
};

/// Runs `steps` steps from `start` (one particle: the combination's mean state, its routes and
/// maneuvers). Agents past the end of their route continue at constant speed and heading.
/// The start's accel and yaw_rate are the agents' current action: with rollout_accel_relax_s /
/// rollout_yaw_relax_s > 0 step k takes model + (start - model) exp(-t / tau), t = (k - 1) dt, so
/// the prediction starts as the vehicle moves now and reaches the model's behaviour gradually.
/// `scratch` must have start's shape; besides the result only a one-particle copy is allocated.
RolloutResult rollout(const ParticleStore& start, ParticleStore& scratch, const SceneTables& tables,
                      const PropagateParams& params, std::size_t steps, std::span<const FixedPlan> fixed = {});

/// The same from `start`, which it steps in place instead of copying (for callers that reset it
/// for every rollout): afterwards `start` and `scratch` hold intermediate states. At most
/// kMaxAgents agents (std::invalid_argument otherwise).
RolloutResult rolloutFrom(ParticleStore& start, ParticleStore& scratch, const SceneTables& tables,
                          const PropagateParams& params, std::size_t steps, std::span<const FixedPlan> fixed = {});

}  // namespace interplay::kernels
