#pragma once
// The transition of the scene particle filter: for every particle and agent, the action model's
// influences (paper Table I; action_bounds.hpp) give an acceleration range, an action is sampled,
// and the kinematics (eq. 2) with process noise Q move the agent. Parallel over particles; every
// draw is keyed by (seed, step, agent, particle), so the result is the same for any thread count.

#include "interplay/kernels/action_model.hpp"
#include "interplay/kernels/particle_store.hpp"
#include "interplay/kernels/scene_tables.hpp"

#include <cstdint>

namespace interplay::kernels {

/// Process noise Q as standard deviations.
struct ProcessSigma {
  double x = 0.5, y = 0.5, theta = 0.05, v = 1.5;
};

/// Everything propagate needs besides the store and the tables.
struct PropagateParams {
  ActionParams action;
  ProcessSigma noise;
  bool maneuvers = true;  ///< false: no passing-order hypotheses (yield to priority, else first come)
  std::uint64_t seed = 1;
  std::uint64_t step = 0;
  /// Optional, one entry per agent slot: which passing-order bits of the agent's maneuver are
  /// hypotheses. A conflict with an agent whose bit is not known is treated as without maneuvers.
  /// Null: every bit is a hypothesis (the filter's case).
  const ManeuverBits* maneuver_known = nullptr;
};

/// Propagates every active agent of every particle from `in` to `out` (same shape; `out` must not
/// alias `in`). Agents without a route (off the map) move with zero-mean acceleration and keep their
/// yaw rate (map-free motion). Routes and maneuvers are copied; route_s is re-projected locally.
void propagate(const ParticleStore& in, ParticleStore& out, const SceneTables& tables, const PropagateParams& p);

}  // namespace interplay::kernels
