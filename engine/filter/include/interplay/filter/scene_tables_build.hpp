#pragma once
// Building the kernels' flat scene tables from route sets: for the filter and the rollouts (internal to
// the engine, namespace detail; not part of the stable API).

#include "interplay/kernels/action_model.hpp"
#include "interplay/kernels/scene_tables.hpp"
#include "interplay/map/map.hpp"
#include "interplay/routing/route.hpp"

#include <vector>

namespace interplay::detail {

/// How far ahead of an agent its route hypotheses are extended for the tables (m): the action
/// model sees conflicts and curves this far (or l_H, if longer).
inline constexpr double kTableLookahead_m = 120.0;

/// What the builder needs to know about one agent slot.
struct SlotRoutes {
  bool active = false;
  double length_m = 4.5;
  const std::vector<Route>* routes = nullptr;  ///< null or empty: no route hypotheses
};

/// The flattened profile of one route.
kernels::RouteProfile makeRouteProfile(const Map& map, const Route& route, const kernels::ActionParams& params);

/// All tables for the given slots (slots.size() == agent capacity).
kernels::SceneTables buildSceneTables(const Map& map, const std::vector<SlotRoutes>& slots,
                                      const kernels::ActionParams& params);

}  // namespace interplay::detail
