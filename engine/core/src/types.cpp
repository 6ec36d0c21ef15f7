#include "interplay/types.hpp"

namespace interplay {

const AgentPrediction* ScenePrediction::agent(AgentId id) const {
  for (const AgentPrediction& a : agents)
    if (a.id == id) return &a;
  return nullptr;
}

}  // namespace interplay
