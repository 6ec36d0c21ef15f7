// 100 vehicles at once through the C ABI (libinterplay.so alone, as a C caller links it): the
// first 64 in the joint filter, the other 36 predicted by lane-cv and flagged in their modes.
// The vehicles stand two to a straight lane of the built-in grid map (read from its JSON file) and
// drive along it.
#include "interplay/interplay_c.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <set>
#include <vector>

namespace {

struct Start {
  double x, y, heading;
};

std::vector<Start> starts() {
  std::ifstream in(std::string(INTERPLAY_SOURCE_DIR) + "/engine/map/maps/grid.json");
  const nlohmann::json map = nlohmann::json::parse(in);
  std::vector<Start> out;
  for (const nlohmann::json& lane : map.at("lanes")) {
    const nlohmann::json& c = lane.at("centerline");
    if (!c.front().is_array()) continue;  // arcs: the straight lanes are enough
    const double x0 = c.front()[0].get<double>(), y0 = c.front()[1].get<double>();
    const double x1 = c.back()[0].get<double>(), y1 = c.back()[1].get<double>();
    for (const double u : {0.3, 0.7})
      if (out.size() < 100) out.push_back({x0 + u * (x1 - x0), y0 + u * (y1 - y0), std::atan2(y1 - y0, x1 - x0)});
  }
  return out;
}

TEST(BusyScene, HundredVehiclesThroughTheCAbi) {
  const std::vector<Start> s = starts();
  ASSERT_EQ(s.size(), 100u);
  interplay_engine* e = nullptr;
  ASSERT_EQ(interplay_create("builtin:grid", R"({"particles": 64, "seed": 5})", &e), INTERPLAY_OK) << interplay_last_error();
  for (int k = 0; k < 3; ++k) {
    const double t = 0.2 * k;
    std::vector<int64_t> ids;
    std::vector<double> states;
    for (std::size_t q = 0; q < s.size(); ++q) {
      ids.push_back(static_cast<int64_t>(q + 1));
      states.insert(states.end(), {s[q].x + 8.0 * t * std::cos(s[q].heading), s[q].y + 8.0 * t * std::sin(s[q].heading),
                                   s[q].heading, 8.0});
    }
    ASSERT_EQ(interplay_update(e, t, ids.data(), states.data(), nullptr, ids.size()), INTERPLAY_OK) << interplay_last_error();
  }
  interplay_diagnostics d{};
  ASSERT_EQ(interplay_diagnostics_get(e, &d), INTERPLAY_OK);
  EXPECT_EQ(d.agents, 64u);
  EXPECT_EQ(d.fallback_agents, 36u);
  ASSERT_EQ(interplay_predict(e, 2.0, 0.0, 4), INTERPLAY_OK) << interplay_last_error();
  size_t n = 0;
  ASSERT_EQ(interplay_prediction_modes(e, nullptr, 0, &n), INTERPLAY_OK);
  std::vector<interplay_mode> modes(n);
  ASSERT_EQ(interplay_prediction_modes(e, modes.data(), modes.size(), &n), INTERPLAY_OK);
  std::set<int64_t> agents, flagged;
  for (const interplay_mode& m : modes) {
    agents.insert(m.agent_id);
    if (m.fallback) flagged.insert(m.agent_id);
    EXPECT_EQ(m.fallback != 0, m.agent_id > 64) << m.agent_id;
  }
  EXPECT_EQ(agents.size(), 100u);
  EXPECT_EQ(flagged.size(), 36u);
  EXPECT_EQ(*flagged.begin(), 65);
  EXPECT_EQ(interplay_destroy(e), INTERPLAY_OK);
}

}  // namespace
