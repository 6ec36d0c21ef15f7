// The page data of `interplay view` (ViewRecorder, docs/view.md), decoded here independently of the
// page's script and checked against the recording, the map and the metrics.
#include "interplay/error.hpp"
#include "interplay/eval/evaluation.hpp"
#include "interplay/eval/metrics.hpp"
#include "interplay/eval/view_data.hpp"
#include "sim_recording.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <map>
#include <set>

namespace interplay {
namespace {

using nlohmann::json;

// A path of the page: whole cm relative to the origin, the first point absolute, then differences.
std::vector<Vec2> decode(const json& path, const Vec2& origin) {
  std::vector<Vec2> out;
  std::int64_t x = 0, y = 0;
  for (std::size_t i = 0; i + 1 < path.size(); i += 2) {
    x += path[i].get<std::int64_t>();
    y += path[i + 1].get<std::int64_t>();
    out.push_back(origin + Vec2(static_cast<double>(x), static_cast<double>(y)) / 100.0);
  }
  return out;
}

std::vector<std::int64_t> cumsum(const json& deltas) {
  std::vector<std::int64_t> out;
  std::int64_t s = 0;
  for (const json& d : deltas) out.push_back(s += d.get<std::int64_t>());
  return out;
}

struct Page {
  json data;
  EvalReport report;
};

Page record(const test::SimFiles& sim, unsigned threads, double every_s) {
  EvalOptions o;
  o.filter = preset("interaction");
  o.filter.particles = 200;
  o.filter.threads = threads;
  o.models = {"interactive", "map-based", "cv"};
  o.horizons_s = {0.2, 1.0, 3.0};
  o.sample_period_s = every_s;
  o.min_tracked_s = 0.0;
  o.true_routes = {sim.routes};
  ViewOptions v;
  v.models = o.models;
  v.every_s = every_s;
  v.horizon_s = 3.0;
  v.error_horizons_s = {1.0, 3.0};
  v.map_name = "builtin:intersection4";
  std::vector<std::string> pages;
  ViewRecorder recorder(sim.map, v, [&](std::size_t file, const std::string& page) {
    EXPECT_EQ(file, 0u);
    pages.push_back(page);
  });
  o.observer = &recorder;
  Page out;
  out.report = evaluate(sim.map, {sim.file}, o);
  EXPECT_EQ(pages.size(), 1u);
  out.data = json::parse(pages.at(0));
  return out;
}

const test::SimFiles& scene1() {
  static const test::SimFiles sim = test::simulatedRecording("scene1", 3);
  return sim;
}

TEST(ViewData, TracksAndMapDecodeToTheRecordingAndTheMap) {
  const auto& sim = scene1();
  const json d = record(sim, 1, 1.0).data;
  EXPECT_EQ(d["format"], "interplay-view");
  EXPECT_EQ(d["version"], 1);
  EXPECT_EQ(d["step_ms"], 200);
  EXPECT_EQ(d["frame_ms"], 100);
  const Vec2 origin(d["origin_m"][0].get<double>(), d["origin_m"][1].get<double>());
  ASSERT_EQ(d["tracks"].size(), sim.file.vehicles.size());
  for (std::size_t i = 0; i < sim.file.vehicles.size(); ++i) {
    const Track& tr = sim.file.vehicles[i];
    const json& t = d["tracks"][i];
    EXPECT_EQ(t["id"], tr.id);
    const std::vector<Vec2> xy = decode(t["xy"], origin);
    const std::vector<std::int64_t> times = cumsum(t["t_ms"]);
    ASSERT_EQ(xy.size(), tr.points.size());
    ASSERT_EQ(times.size(), tr.points.size());
    for (std::size_t k = 0; k < xy.size(); ++k) {
      ASSERT_EQ(times[k], tr.points[k].timestamp_ms);
      ASSERT_LT((xy[k] - Vec2(tr.points[k].x, tr.points[k].y)).norm(), 0.01) << "track " << tr.id << " point " << k;
      ASSERT_NEAR(t["v_cmps"][k].get<double>() / 100.0, tr.points[k].speed(), 0.006);
    }
  }
  const Map& map = *sim.map;
  ASSERT_EQ(d["map"]["lanes"].size(), map.size());
  EXPECT_EQ(d["map"]["name"], "builtin:intersection4");
  for (std::size_t i = 0; i < map.size(); ++i) {
    const std::vector<Vec2> outline = decode(d["map"]["lanes"][i]["outline"], origin);
    ASSERT_EQ(outline.size(), map.lanes()[i].polygon.size());
    for (std::size_t k = 0; k < outline.size(); ++k) ASSERT_LT((outline[k] - map.lanes()[i].polygon[k]).norm(), 0.01);
  }
  std::size_t conflicts = 0, lines = 0;
  for (const LaneOverlap& ov : map.overlaps()) conflicts += ov.kind == OverlapKind::Diverging ? 0 : 1;
  for (const Lane& l : map.lanes()) lines += l.stop_lines.size();
  EXPECT_EQ(d["map"]["conflicts"].size(), conflicts);
  EXPECT_EQ(d["map"]["lines"].size(), lines);
  EXPECT_GT(conflicts, 0u);
  EXPECT_GT(lines, 0u);
}

// Every second, every vehicle of the scene has modes; the most probable mode's last point is where
// the stored ML-FDE says, against the truth; probabilities add up with the mass left out.
TEST(ViewData, PredictionsErrorsAndBeliefsAgreeWithTheRecording) {
  const auto& sim = scene1();
  const json d = record(sim, 1, 1.0).data;
  const Vec2 origin(d["origin_m"][0].get<double>(), d["origin_m"][1].get<double>());
  std::map<AgentId, std::vector<TrajectoryPoint>> truth;
  std::map<std::int64_t, std::set<AgentId>> present;
  for (const Track& tr : sim.file.vehicles) {
    truth[tr.id] = tr.trajectory();
    for (const TrackPoint& p : tr.points) present[p.timestamp_ms].insert(tr.id);
  }
  ASSERT_EQ(d["models"].size(), 3u);
  std::size_t checked_errors = 0;
  for (const json& m : d["models"]) {
    const bool scene = m["scene_model"].get<bool>();
    EXPECT_EQ(scene, m["name"] != "cv");
    ASSERT_GT(m["predictions"].size(), 20u) << m["name"];
    std::int64_t previous = -1;
    for (const json& p : m["predictions"]) {
      const std::int64_t t0 = p["t_ms"].get<std::int64_t>();
      EXPECT_GT(t0, previous);
      EXPECT_EQ((t0 - d["t_first_ms"].get<std::int64_t>()) % 1000, 0) << "a prediction every second";
      previous = t0;
      std::set<AgentId> ids;
      for (const json& a : p["agents"]) {
        ids.insert(a["id"].get<AgentId>());
        double total = a["hidden_p"].get<double>() / 1e4, last_p = 1.0;
        ASSERT_FALSE(a["modes"].empty());
        for (const json& mode : a["modes"]) {
          const double pm = mode["p"].get<double>() / 1e4;
          EXPECT_LE(pm, last_p + 1e-9);
          EXPECT_GE(pm, 0.01 - 1e-4);
          last_p = pm;
          total += pm;
          EXPECT_EQ(mode["xy"].size(), 2 * 15u) << "3 s at 0.2 s";
          EXPECT_EQ(mode["sigma_cm"].size(), 15u);
          EXPECT_EQ(mode.contains("route"), scene);
        }
        EXPECT_NEAR(total, 1.0, 2e-3 * static_cast<double>(a["modes"].size() + 1));
        // ML-FDE at 3 s is the distance of the most probable mode's last point to the truth then.
        const auto& tr = truth.at(a["id"].get<AgentId>());
        const double t_h = static_cast<double>(t0) / 1000.0 + 3.0;
        const auto at_h = std::find_if(tr.begin(), tr.end(), [&](const TrajectoryPoint& q) { return std::abs(q.t_s - t_h) < 1e-6; });
        if (at_h == tr.end()) {
          EXPECT_TRUE(a["ml_fde_cm"][1].is_null());
          continue;
        }
        const Vec2 end = decode(a["modes"][0]["xy"], origin).back();
        ASSERT_FALSE(a["ml_fde_cm"][1].is_null());
        EXPECT_NEAR(a["ml_fde_cm"][1].get<double>() / 100.0, (end - Vec2(at_h->x, at_h->y)).norm(), 0.02);
        EXPECT_LE(a["min_fde6_cm"][1].get<double>(), a["ml_fde_cm"][1].get<double>());
        ++checked_errors;
      }
      EXPECT_EQ(ids, present.at(t0)) << m["name"] << " at " << t0 << " ms";
    }
    // Route beliefs: every step of every vehicle on the map, summing to 1, keys unique per step.
    if (!scene) {
      EXPECT_TRUE(m["beliefs"].empty());
      continue;
    }
    ASSERT_EQ(m["beliefs"].size(), sim.file.vehicles.size());
    for (const json& b : m["beliefs"]) {
      const std::vector<std::int64_t> times = cumsum(b["t_ms"]);
      ASSERT_EQ(times.size(), b["routes"].size());
      for (std::size_t k = 1; k < times.size(); ++k) EXPECT_EQ(times[k] - times[k - 1], 200);
      for (const json& row : b["routes"]) {
        ASSERT_EQ(row.size() % 3, 0u);
        double total = 0.0;
        std::set<int> keys;
        for (std::size_t c = 0; c < row.size(); c += 3) {
          keys.insert(row[c].get<int>());
          EXPECT_LT(row[c + 1].get<std::size_t>(), d["routes"].size());
          total += row[c + 2].get<double>() / 1e4;
        }
        EXPECT_EQ(keys.size(), row.size() / 3);
        EXPECT_NEAR(total, 1.0, 1e-3 * static_cast<double>(row.size()));
      }
    }
  }
  EXPECT_GT(checked_errors, 20u);
}

TEST(ViewData, SameSeedSamePageForOneAndTwoThreads) {
  const auto& sim = scene1();
  EXPECT_EQ(record(sim, 1, 1.0).data, record(sim, 2, 1.0).data);
}

TEST(ViewData, EveryStepGivesAPredictionEveryStep) {
  const auto& sim = scene1();
  const json d = record(sim, 1, 0.2).data;
  const json& p = d["models"][0]["predictions"];
  ASSERT_GT(p.size(), 100u);
  for (std::size_t i = 1; i < p.size(); ++i) EXPECT_EQ(p[i]["t_ms"].get<std::int64_t>() - p[i - 1]["t_ms"].get<std::int64_t>(), 200);
}

TEST(ViewData, BadOptionsAreRejected) {
  const auto& sim = scene1();
  ViewOptions v;
  EXPECT_THROW(ViewRecorder(sim.map, v, {}), InputError);  // no models
  v.models = {"cv"};
  v.horizon_s = 0.0;
  EXPECT_THROW(ViewRecorder(sim.map, v, {}), InputError);
  v.horizon_s = 3.0;
  v.every_s = std::nan("");
  EXPECT_THROW(ViewRecorder(sim.map, v, {}), InputError);
}

TEST(RoutesContinue, SameRouteAsItDropsLanesBehindAndGrowsAhead) {
  EXPECT_TRUE(routesContinue({1, 2, 3}, {1, 2, 3}));
  EXPECT_TRUE(routesContinue({1, 2, 3}, {2, 3, 4}));      // dropped 1 behind, grew 4 ahead
  EXPECT_TRUE(routesContinue({1, 2}, {1, 2, 5, 6}));      // grew ahead
  EXPECT_TRUE(routesContinue({1, 2, 3}, {3, 7}));         // the two branches after 3 ...
  EXPECT_TRUE(routesContinue({1, 2, 3}, {3, 8}));         // ... both continue it
  EXPECT_TRUE(routesContinue({2, 3, 4}, {1, 2, 3, 4}));   // a later search reaching further back
  EXPECT_FALSE(routesContinue({1, 2, 3}, {2, 4}));        // parts at 2
  EXPECT_FALSE(routesContinue({1, 2, 3}, {5, 6}));
  EXPECT_FALSE(routesContinue({}, {1}));
  EXPECT_FALSE(routesContinue({1}, {}));
}

}  // namespace
}  // namespace interplay
