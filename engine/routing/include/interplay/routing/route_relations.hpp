#pragma once
// How two routes relate: identical, merging, diverging and crossing parts, and the conflict areas
// (conflict_area.hpp) where the passing order of two agents matters, with who has right of way.

#include "interplay/map/map.hpp"
#include "interplay/routing/conflict_area.hpp"
#include "interplay/routing/route.hpp"

#include <vector>

namespace interplay {

/// A part of two routes with one relation, as intervals of route arc length on each.
struct RoutePart {
  RelationKind kind = RelationKind::Identical;
  double a_begin_s_m = 0.0, a_end_s_m = 0.0;
  double b_begin_s_m = 0.0, b_end_s_m = 0.0;
};

/// All relations between two routes.
struct RouteRelation {
  std::vector<RoutePart> parts;           ///< Identical and Diverging parts, in order along a
  std::vector<ConflictArea> conflicts;    ///< Merging and Crossing areas, in order along a
};

/// Relates two routes. The conflict's priority comes from the rules of the nearest rule-carrying
/// lane at or before the conflict on each route (within 50 m of the area); see docs/model.md.
RouteRelation relateRoutes(const Map& map, const Route& a, const Route& b);

}  // namespace interplay
