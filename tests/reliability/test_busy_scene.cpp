// Busy scenes never stop the engine: 100 vehicles at once on the grid map, through the Engine and
// eval (the C ABI: test_busy_c_api.cpp). The joint filter holds 64 (first come, first served); the other 36 are predicted
// by lane-cv, flagged as fallback, and move into the filter when slots free.
#include "interplay/engine.hpp"
#include "interplay/error.hpp"
#include "interplay/eval/evaluation.hpp"
#include "interplay/filter/config.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/predict/prediction_io.hpp"
#include "interplay/predict/scene_predictor.hpp"
#include "interplay/sim/scaling.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace interplay {
namespace {

constexpr std::size_t kVehicles = 100;
constexpr std::size_t kJoint = 64;
const char* const kConfig = R"({"particles": 64, "seed": 5})";

std::shared_ptr<const Map> grid() { return std::make_shared<const Map>(loadBuiltinMap("grid")); }

EngineOptions busyOptions(int threads) {
  EngineOptions o;
  o.config_json = kConfig;
  o.threads = threads;
  return o;
}

std::size_t countNotes(const FilterDiagnostics& d, const std::string& part) {
  return static_cast<std::size_t>(
      std::count_if(d.notes.begin(), d.notes.end(), [&](const std::string& n) { return n.find(part) != std::string::npos; }));
}

std::set<AgentId> fallbackIds(const ScenePrediction& p) {
  std::set<AgentId> ids;
  for (const AgentPrediction& a : p.agents)
    if (a.fallback) ids.insert(a.id);
  return ids;
}

std::set<AgentId> idRange(AgentId from, AgentId to) {
  std::set<AgentId> ids;
  for (AgentId id = from; id <= to; ++id) ids.insert(id);
  return ids;
}

TEST(BusyScene, HundredVehiclesThroughTheEngineFirstComeFirstServed) {
  const auto map = grid();
  const ScaleScene scene(map, kVehicles);
  Engine e(map, busyOptions(1));
  // The same vehicles beyond the capacity, alone in a lane-cv Engine: what the fallback must give.
  EngineOptions lc;
  lc.model = "lane-cv";
  lc.config_json = kConfig;
  Engine lane(map, lc);
  std::size_t warnings = 0;
  for (int k = 0; k < 4; ++k) {
    const double t = 0.2 * k;
    const std::vector<Measurement> z = scene.measurements(t);
    ASSERT_EQ(z.size(), kVehicles);
    ASSERT_NO_THROW(e.update(t, z));
    lane.update(t, std::vector<Measurement>(z.begin() + kJoint, z.end()));
    const FilterDiagnostics d = e.diagnostics();
    EXPECT_EQ(d.agents, kJoint);
    EXPECT_EQ(d.fallback_agents, kVehicles - kJoint);
    EXPECT_EQ(d.fallback_total, kVehicles - kJoint);
    warnings += countNotes(d, "more than 64 agents at once");
  }
  EXPECT_EQ(warnings, 1u);  // a warning once, not every update
  EXPECT_EQ(e.intentions().size(), kJoint);

  PredictOptions po;
  po.horizon_s = 3.0;
  const ScenePrediction p = e.predict(po);
  ASSERT_EQ(p.agents.size(), kVehicles);
  EXPECT_EQ(fallbackIds(p), idRange(65, 100));  // ids 1..100 in measurement order: the first 64 are joint
  for (const SceneMode& c : p.combinations) EXPECT_EQ(c.agents.size(), kJoint);
  // The JSON output flags them, and only them.
  const nlohmann::json j = nlohmann::json::parse(predictionToJson(p));
  for (const nlohmann::json& a : j.at("agents"))
    EXPECT_EQ(a.value("fallback", ""), a.at("id").get<AgentId>() > 64 ? "lane-cv" : "") << a.at("id");
  const ScenePrediction q = lane.predict(po);
  for (const AgentPrediction& want : q.agents) {
    const AgentPrediction* got = p.agent(want.id);
    ASSERT_NE(got, nullptr);
    ASSERT_EQ(got->modes.size(), want.modes.size()) << want.id;
    for (std::size_t m = 0; m < want.modes.size(); ++m) {
      EXPECT_EQ(got->modes[m].probability, want.modes[m].probability);
      ASSERT_EQ(got->modes[m].points.size(), want.modes[m].points.size());
      for (std::size_t k = 0; k < want.modes[m].points.size(); ++k) {
        EXPECT_EQ(got->modes[m].points[k].x, want.modes[m].points[k].x);
        EXPECT_EQ(got->modes[m].points[k].y, want.modes[m].points[k].y);
      }
    }
  }
  // The joint agents are the scene model's: every one has at least one finite rollout.
  for (const AgentPrediction& a : p.agents)
    for (const AgentMode& m : a.modes)
      for (const TrajectoryPoint& pt : m.points) ASSERT_TRUE(std::isfinite(pt.x) && std::isfinite(pt.y)) << a.id;

  // An ego vehicle in the fallback cannot condition the others: a clear error, nothing changes.
  PredictOptions ego = po;
  ego.ego = 70;
  ego.ego_plan = {{0.8, 0.0, 0.0, 0.0, 5.0}};
  EXPECT_THROW((void)e.predict(ego), InputError);

  // Ten joint vehicles leave: the ten earliest waiting ones (65..74) move into the filter at their
  // next measurement; a fallback vehicle can be removed too.
  for (AgentId id = 1; id <= 10; ++id) e.remove(id);
  e.remove(100);
  std::vector<Measurement> z = scene.measurements(0.8);
  std::erase_if(z, [](const Measurement& m) { return m.id <= 10 || m.id == 100; });
  e.update(0.8, z);
  const FilterDiagnostics d = e.diagnostics();
  EXPECT_EQ(d.agents, kJoint);
  EXPECT_EQ(d.fallback_agents, 25u);
  EXPECT_EQ(d.fallback_promotions, 10u);
  EXPECT_EQ(countNotes(d, "moved from the lane-cv fallback into the joint filter"), 10u);
  EXPECT_EQ(countNotes(d, "more than 64 agents at once"), 0u);
  EXPECT_EQ(fallbackIds(e.predict(po)), idRange(75, 99));
  EXPECT_THROW(e.remove(100), InputError);  // gone
}

TEST(BusyScene, SameSeedSameResultForOneAndTwoThreads) {
  const auto map = grid();
  const ScaleScene scene(map, kVehicles);
  PredictOptions po;
  po.horizon_s = 2.0;
  std::vector<ScenePrediction> out;
  for (int threads : {1, 2}) {
    Engine e(map, busyOptions(threads));
    for (int k = 0; k < 3; ++k) e.update(0.2 * k, scene.measurements(0.2 * k));
    out.push_back(e.predict(po));
  }
  ASSERT_EQ(out[0].agents.size(), out[1].agents.size());
  for (std::size_t a = 0; a < out[0].agents.size(); ++a) {
    const AgentPrediction &x = out[0].agents[a], &y = out[1].agents[a];
    ASSERT_EQ(x.id, y.id);
    ASSERT_EQ(x.fallback, y.fallback);
    ASSERT_EQ(x.modes.size(), y.modes.size()) << x.id;
    for (std::size_t m = 0; m < x.modes.size(); ++m) {
      EXPECT_EQ(x.modes[m].probability, y.modes[m].probability) << x.id;
      EXPECT_EQ(x.modes[m].points.back().x, y.modes[m].points.back().x) << x.id;
      EXPECT_EQ(x.modes[m].points.back().y, y.modes[m].points.back().y) << x.id;
    }
  }
}

// A recording of the 100 vehicles (3 s at 10 Hz) through eval: every vehicle is sampled and
// scored, the fallback is warned about once per file and model.
TEST(BusyScene, HundredVehiclesThroughEval) {
  const auto map = grid();
  const ScaleScene scene(map, kVehicles);
  TrackFile file;
  file.path = "busy.csv";
  std::vector<Track> tracks(kVehicles);
  for (std::int64_t frame = 0; frame <= 30; ++frame) {
    const double t = 0.1 * static_cast<double>(frame);
    for (const Measurement& m : scene.measurements(t)) {
      Track& tr = tracks[static_cast<std::size_t>(m.id - 1)];
      tr.id = m.id;
      tr.agent_type = "car";
      tr.length_m = m.length_m;
      tr.width_m = m.width_m;
      tr.points.push_back({frame, frame * 100, m.x, m.y, m.v * std::cos(m.theta), m.v * std::sin(m.theta), m.theta});
    }
  }
  file.vehicles = tracks;
  file.vehicle_rows = kVehicles * 31;
  file.first_frame = 0;
  file.last_frame = 30;
  EvalOptions o;
  o.models = {"interactive"};
  o.horizons_s = {1.0};
  o.filter = parseFilterConfig(kConfig, "config");
  o.max_combinations = 8;
  const EvalReport r = evaluate(map, {file}, o);
  EXPECT_EQ(r.samples, 2 * kVehicles);  // at 1 s and 2 s
  ASSERT_EQ(r.models.size(), 1u);
  EXPECT_EQ(r.models[0].all.samples, 2 * kVehicles);
  EXPECT_TRUE(std::isfinite(r.models[0].all.ml_fde[0].mean().value()));
  const auto warned = std::count_if(r.warnings.begin(), r.warnings.end(), [](const std::string& w) {
    return w.find("busy.csv: interactive: 36 vehicles") != std::string::npos && w.find("lane-cv") != std::string::npos;
  });
  EXPECT_EQ(warned, 1);
}

}  // namespace
}  // namespace interplay
