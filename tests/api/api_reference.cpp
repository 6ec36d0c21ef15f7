// Reference output of the C++ Engine for the pytest suite (python.pytest): the paper's
// configuration on the built-in 4-way intersection (three vehicles, as in bench/bench_filter.cpp),
// `steps` updates, then a 3 s prediction, printed as JSON with full double precision.
// Usage: interplay_api_reference SEED STEPS

#include "interplay/engine.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <numbers>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: interplay_api_reference SEED STEPS\n";
    return 2;
  }
  try {
    interplay::EngineOptions o;
    o.config_json = std::string(R"({"preset": "paper", "seed": )") + argv[1] + "}";
    interplay::Engine engine(o);
    const int steps = std::stoi(argv[2]);
    for (int k = 0; k < steps; ++k) {
      const double t = 0.2 * k;
      const std::vector<interplay::Measurement> z{{1, 1.75, -30.0 + 6.0 * t, std::numbers::pi / 2, 6.0},
                                                  {2, -35.0 + 7.0 * t, -1.75, 0.0, 7.0},
                                                  {3, 35.0 - 7.0 * t, 1.75, std::numbers::pi, 7.0}};
      engine.update(t, z);
    }
    nlohmann::json out;
    for (const auto& it : engine.intentions()) {
      nlohmann::json a;
      a["id"] = it.id;
      for (const auto& r : it.routes) a["route_probabilities"].push_back(r.probability);
      a["mean_state"] = {it.mean_x, it.mean_y, it.mean_theta, it.mean_v};
      out["intentions"].push_back(a);
    }
    interplay::PredictOptions po;
    po.horizon_s = 3.0;
    const interplay::ScenePrediction p = engine.predict(po);
    for (const auto& a : p.agents) {
      nlohmann::json modes;
      for (const auto& m : a.modes)
        modes.push_back({{"probability", m.probability}, {"x", m.points.back().x}, {"y", m.points.back().y}});
      out["predictions"][std::to_string(a.id)] = modes;
    }
    std::cout << out.dump(1) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "interplay_api_reference: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
