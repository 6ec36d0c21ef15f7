#include "interplay/routing/conflict_area.hpp"

namespace interplay {

const char* toString(RelationKind kind) {
  switch (kind) {
    case RelationKind::Identical: return "identical";
    case RelationKind::Merging: return "merging";
    case RelationKind::Diverging: return "diverging";
    case RelationKind::Crossing: return "crossing";
  }
  return "?";
}

const char* toString(ConflictPriority priority) {
  switch (priority) {
    case ConflictPriority::A: return "a";
    case ConflictPriority::B: return "b";
    case ConflictPriority::None: return "none";
  }
  return "?";
}

const char* toString(PrioritySource source) {
  switch (source) {
    case PrioritySource::MapRule: return "map_rule";
    case PrioritySource::AllWayStop: return "all_way_stop";
    case PrioritySource::TrafficLight: return "traffic_light";
    case PrioritySource::TurnRule: return "left_turn_yields";
    case PrioritySource::Default: return "default";
  }
  return "?";
}

}  // namespace interplay
