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

namespace interplay::kernels {

/// The bounds of one agent's action in one particle, with the influences that made them.
struct ActionBounds {
  double vehicle_max = kInf, speed_limit = kInf, preceding = kInf, curvature = kInf, stop = kInf;
  double conflict_max = kInf, conflict_min = -kInf;
  double lane_keeping_yaw_rate = 0.0;
  AccelRange range;  ///< the combination: min over upper bounds, max over lower bounds
};

/// The influences for agent `agent` in particle `particle` of `in` (read-only).
ActionBounds actionBounds(const ParticleStore& in, const SceneTables& tables, const PropagateParams& p,
                          std::size_t agent, std::size_t particle);

}  // namespace interplay::kernels
