// Evaluation on recorded tracks: true-route matching, path distances, the replay and its report.
#include "interplay/error.hpp"
#include "interplay/eval/evaluation.hpp"
#include "interplay/eval/interacting.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/map/map_io.hpp"
#include "interplay/routing/lane_matching.hpp"
#include "interplay/routing/route_search.hpp"
#include "interplay/sim/paper_scenes.hpp"
#include "interplay/sim/simulator.hpp"
#include "sim_recording.hpp"
#include "support/test_support.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

namespace interplay {
namespace {

std::shared_ptr<const Map> builtin(const std::string& name) { return std::make_shared<const Map>(loadBuiltinMap(name)); }

bool onRoute(const Map& map, const Route& h, const std::vector<LaneId>& truth) {
  for (std::size_t start = 0; start < truth.size(); ++start) {
    bool ok = true;
    for (std::size_t k = 0; k < h.lanes.size() && ok; ++k)
      ok = start + k < truth.size() && truth[start + k] == map.lane(h.lanes[k]).id;
    if (ok) return true;
  }
  return false;
}

std::vector<Route> hypothesesAt(const Map& map, const TrajectoryPoint& p) {
  return searchRoutes(map, matchLanes(map, Vec2(p.x, p.y), p.theta), {30.0}).routes;
}

// Every simulated vehicle, every second: the matched hypotheses are exactly those on its true route.
TEST(TrueRoute, MatchesTheSimulatedRoutes) {
  const auto map = builtin("intersection4");
  for (const std::string& scene : {std::string("scene1"), std::string("scene2"), std::string("tjunction")}) {
    const SimScene sc = paperScene(scene, 3);
    const auto m = builtin(sc.map);
    const SimResult sim = simulate(*m, sc);
    std::size_t determined = 0, exact = 0;
    for (const SimTrack& tr : sim.tracks) {
      for (std::size_t i = 0; i + 1 < tr.points.size(); i += 10) {
        const std::vector<Route> hyps = hypothesesAt(*m, tr.points[i]);
        if (hyps.empty()) continue;
        const RouteMatch match =
            matchTrueRoute(*m, hyps, std::span<const TrajectoryPoint>(tr.points).subspan(i), RouteMatchOptions{});
        std::vector<std::size_t> truth;
        for (std::size_t h = 0; h < hyps.size(); ++h)
          if (onRoute(*m, hyps[h], tr.route)) truth.push_back(h);
        if (match.status == RouteMatch::Status::Ambiguous) continue;  // nothing to tell them apart by
        ASSERT_EQ(match.status, RouteMatch::Status::Determined) << scene << " vehicle " << tr.id << " t " << tr.points[i].t_s;
        for (std::size_t h : truth)
          EXPECT_NE(std::find(match.consistent.begin(), match.consistent.end(), h), match.consistent.end())
              << scene << " vehicle " << tr.id << " t " << tr.points[i].t_s << ": true hypothesis " << h << " not matched";
        // Within l_H of the vehicle two turns may both still hold the truth (their lanes part only
        // a few metres before the end of the check); mostly the match is exact.
        exact += match.consistent == truth ? 1 : 0;
        ++determined;
      }
    }
    EXPECT_GT(determined, 3u) << scene;
    EXPECT_GE(10 * exact, 8 * determined) << scene << ": " << exact << " of " << determined << " exact";
  }
}

TEST(TrueRoute, StandingIsAmbiguousLeavingTheLanesIsUnmatchedOffMapHasNone) {
  const auto map = builtin("intersection4");
  const SimResult sim = simulate(*map, paperScene("scene1", 1));
  const SimTrack& tr = sim.tracks.front();
  std::size_t i = 0;
  while (i + 1 < tr.points.size() && hypothesesAt(*map, tr.points[i]).size() < 2) ++i;
  const std::vector<Route> hyps = hypothesesAt(*map, tr.points[i]);
  ASSERT_GE(hyps.size(), 2u);
  std::vector<TrajectoryPoint> standing(20, tr.points[i]);
  EXPECT_EQ(matchTrueRoute(*map, hyps, standing).status, RouteMatch::Status::Ambiguous);
  std::vector<TrajectoryPoint> sideways;
  for (int k = 0; k < 20; ++k) {
    TrajectoryPoint p = tr.points[i];
    p.x += std::cos(p.theta + 1.5708) * 0.5 * k;  // drifts off to the left, 10 m
    p.y += std::sin(p.theta + 1.5708) * 0.5 * k;
    sideways.push_back(p);
  }
  EXPECT_EQ(matchTrueRoute(*map, hyps, sideways).status, RouteMatch::Status::Unmatched);
  EXPECT_EQ(matchTrueRoute(*map, {}, standing).status, RouteMatch::Status::NoHypotheses);
}

TEST(PathDistance, SegmentsPointsAndCrossings) {
  auto pts = [](std::initializer_list<std::pair<double, double>> xy) {
    std::vector<TrajectoryPoint> out;
    for (auto [x, y] : xy) out.push_back({0.0, x, y, 0.0, 0.0});
    return out;
  };
  EXPECT_DOUBLE_EQ(pathDistance(pts({{0, 0}, {10, 0}}), pts({{5, 3}, {15, 3}})), 3.0);
  EXPECT_DOUBLE_EQ(pathDistance(pts({{0, 0}, {10, 0}}), pts({{5, -5}, {5, 5}})), 0.0);
  EXPECT_DOUBLE_EQ(pathDistance(pts({{1, 1}}), pts({{4, 5}})), 5.0);
  EXPECT_DOUBLE_EQ(pathDistance(pts({{0, 0}, {10, 0}}), pts({{12, 0}})), 2.0);
  EXPECT_TRUE(std::isinf(pathDistance({}, pts({{0, 0}}))));
}

using test::SimFiles;
using test::simulatedRecording;

EvalOptions smallOptions() {
  EvalOptions o;
  o.filter = preset("interaction");
  o.filter.particles = 200;
  o.filter.threads = 1;
  return o;
}

TEST(Evaluate, EverySampleOfASimulatedSceneMatchesItsTrueRoute) {
  for (const std::string& scene : {std::string("scene1"), std::string("tjunction"), std::string("roundabout")}) {
    const SimFiles sim = simulatedRecording(scene, 2);
    EvalOptions o = smallOptions();
    o.models = {"interactive"};
    o.true_routes = {sim.routes};
    const EvalReport r = evaluate(sim.map, {sim.file}, o);
    EXPECT_GT(r.samples, 10u) << scene;
    EXPECT_EQ(r.route_unmatched, 0u) << scene;
    EXPECT_EQ(r.route_no_hypotheses, 0u) << scene;
    EXPECT_GT(r.route_determined, 0u) << scene;
    EXPECT_EQ(r.sidecar_checked, r.route_determined + r.route_ambiguous) << scene;
    // Ambiguous samples (standing, or one hypothesis) hold every hypothesis; the others agree exactly.
    EXPECT_GE(r.sidecar_agree, r.route_determined) << scene;
  }
}

TEST(Evaluate, JsonHasTheDocumentedSchema) {
  const SimFiles sim = simulatedRecording("scene1", 1);
  EvalOptions o = smallOptions();
  const EvalReport r = evaluate(sim.map, {sim.file}, o);
  const nlohmann::json j = nlohmann::json::parse(evalReportToJson(r));
  for (const char* model : {"interactive", "map-based", "lane-cv", "ctrv", "cv"}) {
    ASSERT_TRUE(j["models"].contains(model)) << model;
    for (const char* subset : {"all", "interacting"}) {
      const nlohmann::json& m = j["models"][model][subset];
      EXPECT_TRUE(m["samples"].is_number_integer());
      for (const char* metric : {"ml_fde", "wrmse", "min_ade6", "min_fde6", "nll"})
        for (const char* h : {"1", "2", "3", "5"}) EXPECT_TRUE(m[metric].contains(h)) << model << subset << metric << h;
      EXPECT_TRUE(m["mr"].contains("3"));
      EXPECT_TRUE(m.contains("route_kl"));
    }
    EXPECT_TRUE(j["models"][model]["all"]["ml_fde"]["3"].is_number()) << model;
  }
  EXPECT_TRUE(j["models"]["interactive"]["all"]["route_kl"].is_number());
  EXPECT_TRUE(j["models"]["cv"]["all"]["route_kl"].is_null());
  EXPECT_TRUE(j["models"]["lane-cv"]["all"]["route_kl"].is_null());
  EXPECT_EQ(j["models"]["lane-cv"]["all"]["samples"], j["samples"]);
  for (const char* k : {"ms_per_step_mean", "ms_per_step_p99", "agents_per_step_mean", "steps"})
    EXPECT_TRUE(j["runtime"][k].is_number()) << k;
  EXPECT_EQ(j["samples"].get<std::size_t>(), r.samples);
  EXPECT_TRUE(j["route_unmatched"].is_number_integer());
  EXPECT_EQ(j["models"]["cv"]["all"]["samples"], j["samples"]);
  EXPECT_EQ(j["models"]["cv"]["interacting"]["samples"], j["interacting_samples"]);
  // CV on a scene with a standing vehicle that turns: worse than nothing at 5 s is impossible to
  // assert; but its errors are finite and ordered by horizon.
  EXPECT_LT(j["models"]["cv"]["all"]["ml_fde"]["1"].get<double>(), j["models"]["cv"]["all"]["ml_fde"]["5"].get<double>());
}

TEST(Evaluate, ReportsTheFiltersHealthAndBlockedResamplingKeepsMoreEffectiveParticles) {
  // The roundabout scene's vehicles, map-based (no passing orders): joint resampling weights whole
  // scenes by the product of every vehicle's likelihood, blocked resampling each vehicle by its own.
  const SimFiles sim = simulatedRecording("roundabout", 2);
  EvalOptions joint = smallOptions();
  joint.models = {"map-based"};
  joint.filter.measurement_noise = {0.2, 0.2, 0.05, 0.2};
  EvalOptions blocked = joint;
  blocked.filter.blocked_resampling = true;
  const EvalReport a = evaluate(sim.map, {sim.file}, joint), b = evaluate(sim.map, {sim.file}, blocked);
  const ModelReport &ma = a.models[0], &mb = b.models[0];
  ASSERT_GT(ma.ess_fraction.n, 10u);
  EXPECT_EQ(ma.ess_fraction.n, mb.ess_fraction.n);
  for (const ModelReport* m : {&ma, &mb}) {
    EXPECT_GT(m->ess_fraction.mean().value(), 0.0);
    EXPECT_LE(m->ess_fraction.mean().value(), 1.0);
    EXPECT_GE(m->ess_below_tenth.mean().value(), 0.0);
    EXPECT_LE(m->ess_below_tenth.mean().value(), 1.0);
  }
  EXPECT_NEAR(mb.largest_block_agents.mean().value(), 1.0, 1e-12) << "without orders every vehicle is its own block";
  EXPECT_GT(ma.largest_block_agents.mean().value(), 1.5) << "joint: one block of every agent";
  EXPECT_GT(mb.ess_fraction.mean().value(), ma.ess_fraction.mean().value());
  const nlohmann::json j = nlohmann::json::parse(evalReportToJson(b));
  const nlohmann::json& rt = j["runtime"]["models"]["map-based"];
  EXPECT_DOUBLE_EQ(rt["ess_fraction_mean"].get<double>(), mb.ess_fraction.mean().value());
  EXPECT_TRUE(rt["ess_below_tenth_fraction"].is_number());
  EXPECT_TRUE(rt["largest_block_agents_mean"].is_number());
  std::printf("mean ESS / N: joint %.3f (largest block %.2f agents), blocked %.3f\n", ma.ess_fraction.mean().value(),
              ma.largest_block_agents.mean().value(), mb.ess_fraction.mean().value());
}

TEST(Evaluate, SameSeedSameResultForOneAndTwoThreads) {
  const SimFiles sim = simulatedRecording("scene2", 1);
  EvalOptions o = smallOptions();
  o.models = {"interactive", "ctrv"};
  const EvalReport a = evaluate(sim.map, {sim.file}, o);
  o.filter.threads = 2;
  const EvalReport b = evaluate(sim.map, {sim.file}, o);
  for (std::size_t m = 0; m < a.models.size(); ++m)
    for (std::size_t h = 0; h < a.horizons_s.size(); ++h) {
      EXPECT_EQ(a.models[m].all.ml_fde[h].sum, b.models[m].all.ml_fde[h].sum);
      EXPECT_EQ(a.models[m].all.nll[h].sum, b.models[m].all.nll[h].sum);
    }
  EXPECT_EQ(a.models[0].all.route_kl.sum, b.models[0].all.route_kl.sum);
}

TEST(Evaluate, InterpretCsvHasOneCasePerPredictionTime) {
  const SimFiles sim = simulatedRecording("scene1", 1);
  EvalOptions o = smallOptions();
  o.models = {"cv"};
  std::ostringstream csv;
  o.interpret_csv = &csv;
  const EvalReport r = evaluate(sim.map, {sim.file}, o);
  std::istringstream in(csv.str());
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "case_id,track_id,frame_id,timestamp_ms,x1,y1,x2,y2,x3,y3,x4,y4,x5,y5,x6,y6");
  std::size_t rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 30 * r.samples);  // 3 s at 10 Hz per sampled vehicle
}

TEST(Evaluate, BadOptionsAreRejected) {
  const SimFiles sim = simulatedRecording("scene1", 1);
  EvalOptions o = smallOptions();
  o.models = {"telepathy"};
  EXPECT_THROW(evaluate(sim.map, {sim.file}, o), InputError);
  o = smallOptions();
  o.horizons_s = {1.0, 2.3};
  EXPECT_THROW(evaluate(sim.map, {sim.file}, o), InputError);
  o = smallOptions();
  o.min_tracked_s = 1000.0;
  EXPECT_THROW(evaluate(sim.map, {sim.file}, o), InputError);  // no samples at all
}

TEST(Evaluate, OffMapTracksAreCountedAndWarned) {
  std::istringstream in(
      "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n" + [] {
        std::string rows;
        for (int f = 1; f <= 40; ++f)
          rows += "1," + std::to_string(f) + "," + std::to_string(100 * f) + ",car," + std::to_string(5000 + f) +
                  ",5000,10,0,0,4.5,1.8\n";
        return rows;
      }());
  const TrackFile f = parseTrackCsv(in, "far.csv");
  EvalOptions o = smallOptions();
  const EvalReport r = evaluate(builtin("intersection4"), {f}, o);
  EXPECT_EQ(r.measurements_off_map, r.measurements);
  EXPECT_EQ(r.route_no_hypotheses, r.samples);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings.back().find("off the map"), std::string::npos);
}

TEST(Evaluate, EndToEndOnTestScenarioForScripts) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  auto map = std::make_shared<const Map>(loadMap(test::sharedData("interaction/maps/lanelet2_written/TestScenarioForScripts.osm")));
  const TrackFile f = readTrackCsv(test::sharedData("interaction/tracks/TestScenarioForScripts/vehicle_tracks_000.csv"));
  const EvalReport r = evaluate(map, {f}, smallOptions());
  EXPECT_EQ(r.samples, 13u);
  EXPECT_EQ(r.measurements_off_map, 0u);
  // Both cars drive at a constant 10 m/s on a straight road: CV is exact (to the file's 1 mm); the
  // interactive model's drivers speed up towards the 50 km/h default limit (0.25 m after 1 s).
  EXPECT_NEAR(r.models[3].all.ml_fde[3].mean().value(), 0.0, 0.01);
  EXPECT_LT(r.models[0].all.ml_fde[0].mean().value(), 0.5);
}

TEST(Evaluate, EndToEndOnASliceOfEp0) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  auto map = std::make_shared<const Map>(loadMap(test::sharedData("interaction/maps/original/DR_USA_Intersection_EP0.osm")));
  const TrackFile f =
      sliceTracks(readTrackCsv(test::sharedData("interaction/tracks/DR_USA_Intersection_EP0/vehicle_tracks_000.csv")), 40.0);
  EvalOptions o = smallOptions();
  o.max_combinations = 16;
  const EvalReport r = evaluate(map, {f}, o);
  EXPECT_GT(r.samples, 50u);
  EXPECT_GT(r.interacting_samples, 0u);
  EXPECT_LT(r.measurements_off_map, r.measurements / 20);
  EXPECT_GT(r.route_determined, 10u);
  for (const ModelReport& m : r.models) {
    EXPECT_EQ(m.all.samples, r.samples);
    EXPECT_TRUE(std::isfinite(m.all.wrmse[2].mean().value())) << m.name;
    EXPECT_LT(m.all.ml_fde[0].mean().value(), 3.0) << m.name;  // 1 s ahead: within a few metres
  }
}

// The first 90 s of the EP0 validation file (vehicle_tracks_001) and its map (shared data).
std::pair<std::shared_ptr<const Map>, TrackFile> ep0ValidationStart() {
  auto map = std::make_shared<const Map>(loadMap(test::sharedData("interaction/maps/original/DR_USA_Intersection_EP0.osm")));
  return {map, sliceTracks(readTrackCsv(test::sharedData("interaction/tracks/DR_USA_Intersection_EP0/vehicle_tracks_001.csv")), 90.0)};
}

// The interactive model alone with the `fitted` preset on one thread.
EvalOptions fittedInteractiveOneThread() {
  EvalOptions o;
  o.filter = preset("fitted");
  o.filter.threads = 1;
  o.models = {"interactive"};
  return o;
}

TEST(Evaluate, TheFittedTwoSecondManeuverHorizonShrinksTheBlocksAtTheAllWayStop) {
  // At EP0's all-way stop every approaching vehicle reaches every conflict within 5 s, so with a
  // 5 s horizon everyone negotiates with everyone and the blocks of blocked resampling grow; the
  // fitted preset's 2 s keeps them small and their ESS up (docs/model.md, maneuver horizon).
  INTERPLAY_REQUIRE_SHARED_DATA();
  const auto [map, f] = ep0ValidationStart();
  EvalOptions two = fittedInteractiveOneThread();
  two.max_combinations = 8;
  ASSERT_EQ(two.filter.maneuver_horizon_s, 2.0);
  EvalOptions five = two;
  five.filter.maneuver_horizon_s = 5.0;
  const EvalReport a = evaluate(map, {f}, two), b = evaluate(map, {f}, five);
  const ModelReport &m2 = a.models[0], &m5 = b.models[0];
  ASSERT_GT(m2.largest_block_agents.n, 100u);
  EXPECT_LT(m2.largest_block_agents.mean().value(), m5.largest_block_agents.mean().value() - 0.3);
  EXPECT_LT(m2.ess_below_tenth.mean().value(), m5.ess_below_tenth.mean().value());
  EXPECT_GT(m2.ess_fraction.mean().value(), m5.ess_fraction.mean().value());
  std::printf("EP0 001, first 90 s: largest block %.2f / %.2f agents, smallest-block ESS below N/10 in %.3f / %.3f of "
              "updates (2 s / 5 s horizon)\n",
              m2.largest_block_agents.mean().value(), m5.largest_block_agents.mean().value(),
              m2.ess_below_tenth.mean().value(), m5.ess_below_tenth.mean().value());
}

TEST(Evaluate, TheStopLinesOwnHeadwayTakesTheBiasOutOfTheApproachToTheAllWayStop) {
  // With the likelihood's T_d (0.265 s) as the stop line's headway, the rollouts brake late for
  // EP0's stop lines and run ahead of the drivers; the fitted 3 s for the line removes that bias
  // (docs/fit.md, replay grids). Everything else is the fitted preset in both runs. The samples
  // are those a stop line bound in the first second with 0.265 s, the same (track, t0) in both.
  INTERPLAY_REQUIRE_SHARED_DATA();
  const auto [map, f] = ep0ValidationStart();
  EvalOptions fitted = fittedInteractiveOneThread();
  fitted.breakdown = true;
  ASSERT_EQ(fitted.filter.action.stop_line_time_headway_s, 3.0);
  EvalOptions shared = fitted;
  shared.filter.action.stop_line_time_headway_s = 0.26497479794604767;  // the likelihood stage's T_d
  const EvalReport a = evaluate(map, {f}, fitted), b = evaluate(map, {f}, shared);
  const std::size_t h3 = 2;  // the default horizons are 1, 2, 3, 5 s
  ASSERT_EQ(fitted.horizons_s[h3], 3.0);
  std::map<std::pair<AgentId, long>, const BreakdownRow*> now;
  for (const BreakdownRow& r : a.breakdown) now[{r.track, std::lround(r.t0_s * 10.0)}] = &r;
  double along_before = 0.0, along_now = 0.0, fde_before = 0.0, fde_now = 0.0;
  std::size_t n = 0;
  for (const BreakdownRow& r : b.breakdown) {
    if (r.binding_1s != Influence::stop_line || !r.along_m[h3]) continue;
    const auto it = now.find({r.track, std::lround(r.t0_s * 10.0)});
    if (it == now.end() || !it->second->along_m[h3]) continue;
    along_before += *r.along_m[h3];
    along_now += *it->second->along_m[h3];
    fde_before += *r.ml_fde[h3];
    fde_now += *it->second->ml_fde[h3];
    ++n;
  }
  ASSERT_GT(n, 20u) << "the slice must hold approaches bound by a stop line";
  const double k = static_cast<double>(n);
  std::printf("EP0 001, first 90 s, %zu samples bound by a stop line: along-track error at 3 s %+.2f -> %+.2f m, "
              "ML-FDE %.2f -> %.2f m (stop line headway 0.265 s -> 3 s)\n",
              n, along_before / k, along_now / k, fde_before / k, fde_now / k);
  // Measured: +2.33 -> -0.52 m along, ML-FDE 3.24 -> 1.75 m (35 samples; deterministic for the
  // fixed seed). The bounds leave room for a change elsewhere, not for the bias to come back.
  EXPECT_GT(along_before / k, 1.5);
  EXPECT_LT(std::abs(along_now / k), 0.75);
  EXPECT_LT(fde_now, 0.7 * fde_before);
}

}  // namespace
}  // namespace interplay
