#include "interplay/types.hpp"

namespace interplay {

const AgentPrediction* ScenePrediction::agent(AgentId id) const {
  for (const AgentPrediction& a : agents)
    if (a.id == id) return &a;
  return nullptr;
}

}  // namespace interplay

namespace interplay {

const char* toString(Influence influence) {
  switch (influence) {
    case Influence::free: return "free";
    case Influence::vehicle_dynamics: return "vehicle_dynamics";
    case Influence::speed_limit: return "speed_limit";
    case Influence::curvature: return "curvature";
    case Influence::stop_line: return "stop_line";
    case Influence::preceding: return "preceding";
    case Influence::conflict_after: return "conflict_after";
    case Influence::conflict_before: return "conflict_before";
  }
  return "unknown";
}

}  // namespace interplay
