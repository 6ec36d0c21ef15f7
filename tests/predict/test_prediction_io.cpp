// JSON and INTERPRET CSV output of predictions and intentions.

#include "interplay/error.hpp"
#include "interplay/predict/prediction_io.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sstream>

using namespace interplay;

namespace {

// Agent 7 with two modes moving along x at 10 and 5 m/s from (0, 0) at t0 = 2 s, 1 s horizon.
ScenePrediction twoModes() {
  ScenePrediction p;
  p.model = "interactive";
  p.t0_s = 2.0;
  p.dt_s = 0.2;
  p.horizon_s = 1.0;
  p.combinations_total = 3;
  p.pruned_probability = 0.1;
  AgentPrediction a;
  a.id = 7;
  for (double v : {10.0, 5.0}) {
    AgentMode m;
    m.probability = v == 10.0 ? 0.6 : 0.3;
    m.route = {11, 112};
    m.orders = {{8, v == 10.0}};
    for (int k = 1; k <= 5; ++k) {
      m.points.push_back({2.0 + 0.2 * k, v * 0.2 * k, 0.0, 0.0, v});
      m.sigma_m.push_back(0.1 * k);
    }
    a.modes.push_back(m);
  }
  p.agents.push_back(a);
  SceneMode sm;
  sm.probability = 0.6;
  sm.agents = {7};
  sm.trajectories = {a.modes[0].points};
  sm.left_map = {0};
  p.combinations.push_back(sm);
  return p;
}

}  // namespace

TEST(PredictionIo, PredictionJsonFollowsTheSchema) {
  const auto j = nlohmann::json::parse(predictionToJson(twoModes()));
  EXPECT_EQ(j["model"], "interactive");
  EXPECT_DOUBLE_EQ(j["t0_s"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(j["pruned_probability"].get<double>(), 0.1);
  ASSERT_EQ(j["agents"].size(), 1u);
  const auto& mode = j["agents"][0]["modes"][0];
  EXPECT_DOUBLE_EQ(mode["probability"].get<double>(), 0.6);
  EXPECT_EQ(mode["route"], nlohmann::json::array({11, 112}));
  EXPECT_EQ(mode["orders"][0]["other"], 8);
  EXPECT_EQ(mode["orders"][0]["passes"], "before");
  ASSERT_EQ(mode["points"].size(), 5u);
  EXPECT_DOUBLE_EQ(mode["points"][4][1].get<double>(), 10.0);
  EXPECT_EQ(mode["sigma_m"].size(), 5u);
  EXPECT_EQ(j["combinations"][0]["agents"][0]["id"], 7);
}

TEST(PredictionIo, IntentionsJsonHasRoutesManeuversAndCombinations) {
  AgentIntention it;
  it.id = 3;
  it.routes = {{{11, 114, 42}, 0.7}, {{11, 113, 32}, 0.3}};
  it.maneuvers = {{{{4, false}}, 1.0}};
  Combination c;
  c.probability = 1.0;
  c.parts = {{3, 0, {{4, false}}}};
  const auto j = nlohmann::json::parse(intentionsToJson(5.0, {it}, {c}));
  EXPECT_DOUBLE_EQ(j["t_s"].get<double>(), 5.0);
  EXPECT_EQ(j["agents"][0]["routes"][0]["lanes"], nlohmann::json::array({11, 114, 42}));
  EXPECT_DOUBLE_EQ(j["agents"][0]["routes"][1]["probability"].get<double>(), 0.3);
  EXPECT_EQ(j["agents"][0]["maneuvers"][0]["orders"][0]["passes"], "after");
  EXPECT_EQ(j["combinations"][0]["agents"][0]["route"], 0);
}

TEST(PredictionIo, InterpretCsvHasTheLeaderboardLayout) {
  EXPECT_EQ(interpretCsvHeader(), "case_id,track_id,frame_id,timestamp_ms,x1,y1,x2,y2,x3,y3,x4,y4,x5,y5,x6,y6");
  std::ostringstream os;
  InterpretCase c;
  c.case_id = 12;
  c.frame_id_t0 = 20;
  c.timestamp_ms_t0 = 2000;
  c.frames = 10;  // 1 s at 10 Hz
  writeInterpretCsv(os, twoModes(), c);
  std::istringstream lines(os.str());
  std::string first, line;
  std::getline(lines, first);
  EXPECT_EQ(first, "12,7,21,2100,1.000,0.000,0.500,0.000,1.000,0.000,1.000,0.000,1.000,0.000,1.000,0.000")
      << "0.1 s lies before the first predicted step (0.2 s): the first segment extended backwards";
  int rows = 1;
  std::string last;
  while (std::getline(lines, line)) {
    ++rows;
    last = line;
  }
  EXPECT_EQ(rows, 10);
  EXPECT_EQ(last, "12,7,30,3000,10.000,0.000,5.000,0.000,10.000,0.000,10.000,0.000,10.000,0.000,10.000,0.000");
}

TEST(PredictionIo, InterpretCsvRejectsFramesBeyondTheHorizon) {
  std::ostringstream os;
  InterpretCase c;  // 30 frames = 3 s > 1 s
  EXPECT_THROW(writeInterpretCsv(os, twoModes(), c), InputError);
}
