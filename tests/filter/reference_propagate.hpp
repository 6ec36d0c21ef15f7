#pragma once
// A slow scalar reference of the propagate kernel, written straight from the model description:
// relations, curvature and lane keeping are recomputed from the engine's Route objects for every
// particle and agent, without the kernel's flattened tables or local projections.

#include "interplay/kernels/action_bounds.hpp"
#include "interplay/kernels/propagate.hpp"
#include "interplay/map/map.hpp"
#include "interplay/routing/route.hpp"

#include <vector>

namespace interplay::test {

struct ReferenceScene {
  const Map* map = nullptr;
  std::vector<std::vector<Route>> routes;  ///< per slot
  std::vector<double> length_m;            ///< per slot
  std::vector<bool> active;                ///< per slot
};

/// The action bounds of agent i in particle n, computed the slow way.
kernels::ActionBounds referenceBounds(const kernels::ParticleStore& in, const ReferenceScene& scene,
                                      const kernels::PropagateParams& p, std::size_t i, std::size_t n);

/// One transition of every particle, serially.
void referencePropagate(const kernels::ParticleStore& in, kernels::ParticleStore& out, const ReferenceScene& scene,
                        const kernels::PropagateParams& p);

}  // namespace interplay::test
