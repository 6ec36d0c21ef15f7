#pragma once
// A conflict area: where the lanes of two routes overlap and two agents must pass one after the
// other, with who has right of way there and which rule says so. Found by relateRoutes
// (route_relations.hpp).

#include "interplay/map/map.hpp"

#include <cstdint>

namespace interplay {

/// The kind of a related part of two routes (RoutePart) or of a conflict area (Crossing, Merging).
enum class RelationKind { Identical, Merging, Diverging, Crossing };

/// Who has right of way at a conflict area.
enum class ConflictPriority {
  A,     ///< the agent on the first route
  B,     ///< the agent on the second route
  None,  ///< neither: passing order is negotiated (all-way stop, first come first served)
};

/// Where the priority of a conflict area comes from.
enum class PrioritySource {
  MapRule,       ///< a right_of_way element (or a yield role against an unregulated lane)
  AllWayStop,    ///< both lanes stop; first come first served
  TrafficLight,  ///< signalised, state unknown; treated as negotiated
  TurnRule,      ///< both lanes have priority: a left turn gives way to oncoming traffic
  Default,       ///< no rule in the map: the map's DefaultRightOfWay
};

/// An area both routes pass where their lanes overlap and the agents must be ordered.
struct ConflictArea {
  RelationKind kind = RelationKind::Crossing;  ///< Crossing or Merging
  double a_entry_s_m = 0.0, a_exit_s_m = 0.0;  ///< on route a
  double b_entry_s_m = 0.0, b_exit_s_m = 0.0;  ///< on route b
  LaneIndex a_lane = kNoLane;  ///< lane of route a where the area begins
  LaneIndex b_lane = kNoLane;  ///< lane of route b where the area begins
  ConflictPriority priority = ConflictPriority::None;
  PrioritySource source = PrioritySource::Default;
  std::int64_t rule_id = 0;  ///< the map element deciding it, 0 for none
};

/// Name of a relation kind ("identical", "merging", "diverging", "crossing").
const char* toString(RelationKind kind);
const char* toString(ConflictPriority priority);
const char* toString(PrioritySource source);

}  // namespace interplay
