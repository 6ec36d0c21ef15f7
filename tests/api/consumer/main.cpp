// The shortest C++ embedding (docs/embedding.md): only the installed headers are on the path.
#include <interplay/engine.hpp>

#include <cstdio>
#include <vector>

int main() {
  interplay::Engine engine(interplay::EngineOptions{.map = "builtin:intersection4"});
  for (int k = 0; k < 10; ++k) {
    const double t = 0.2 * k;
    std::vector<interplay::Measurement> z{{.id = 1, .x = 1.75, .y = -30.0 + 6.0 * t, .theta = 1.5708, .v = 6.0}};
    engine.update(t, z);
  }
  const std::vector<interplay::AgentIntention> agents = engine.intentions();
  for (const auto& route : agents.at(0).routes)
    std::printf("route via lane %lld: %.3f\n", static_cast<long long>(route.lanes.back()), route.probability);
  const interplay::ScenePrediction p = engine.predict({.horizon_s = 3.0});
  std::printf("%zu modes, step %.2f ms\n", p.agents.at(0).modes.size(), engine.diagnostics().ms_total);
  return p.agents.at(0).modes.empty() ? 1 : 0;
}
