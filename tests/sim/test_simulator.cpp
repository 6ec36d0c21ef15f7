// The traffic simulator: kinematic sanity of its drivers, car following, gap acceptance, the
// scripted paper scenes (maps drawn in docs/map_format.md and test_routes.cpp), reproducibility and
// the INTERACTION-style output.

#include "interplay/sim/simulator.hpp"

#include "interplay/core/geometry.hpp"
#include "interplay/error.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/routing/route.hpp"
#include "interplay/sim/paper_scenes.hpp"
#include "support/all_way_stop_map.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

using namespace interplay;

namespace {

Route routeOf(const Map& map, const std::vector<LaneId>& ids) {
  std::vector<LaneIndex> lanes;
  for (LaneId id : ids) lanes.push_back(*map.find(id));
  return makeRoute(map, lanes);
}

double arcOf(const Route& r, const TrajectoryPoint& p) { return r.path.project(Vec2{p.x, p.y}).s_m; }

const SimTrack& track(const SimResult& r, AgentId id) {
  for (const SimTrack& t : r.tracks)
    if (t.id == id) return t;
  throw std::runtime_error("no track " + std::to_string(id));
}

/// Intervals [first, last] of recorded times at which the vehicle stood still.
std::vector<std::pair<double, double>> standIntervals(const SimTrack& t) {
  std::vector<std::pair<double, double>> out;
  bool standing = false;
  for (const TrajectoryPoint& p : t.points) {
    if (p.v < 0.01) {
      if (!standing) out.push_back({p.t_s, p.t_s});
      out.back().second = p.t_s;
      standing = true;
    } else {
      standing = false;
    }
  }
  return out;
}

/// From the first standing record to the first moving one.
double standDuration(const std::pair<double, double>& iv) { return iv.second - iv.first + 0.1; }

std::optional<bool> passesBefore(const SimTrack& t, AgentId other) {
  for (const PassingOrder& o : t.passing_orders)
    if (o.other == other) return o.before;
  return std::nullopt;
}

const TrajectoryPoint* pointAt(const SimTrack& t, double time_s) {
  for (const TrajectoryPoint& p : t.points)
    if (std::abs(p.t_s - time_s) < 1e-6) return &p;
  return nullptr;
}

ScriptedVehicle vehicle(AgentId id, std::vector<LaneId> route, double s, double v, double desired,
                        double start_time = 0.0, double critical_gap = 5.0) {
  ScriptedVehicle sv;
  sv.id = id;
  sv.route = std::move(route);
  sv.start_s_m = s;
  sv.initial_speed_mps = v;
  sv.start_time_s = start_time;
  sv.driver.desired_speed_mps = desired;
  sv.driver.critical_gap_s = critical_gap;
  return sv;
}

SimScene sceneOf(std::vector<ScriptedVehicle> vehicles, double duration = 30.0, double variation = 0.0) {
  SimScene sc;
  sc.name = "test";
  sc.vehicles = std::move(vehicles);
  sc.duration_s = duration;
  sc.driver_variation = variation;
  return sc;
}

/// Checks every track against the limits of its driver class, given the largest variation factor.
void expectKinematicsSane(const Map& map, const SimResult& r, double factor) {
  const DriverParams nominal;
  const double dt = r.scene.dt_s;
  for (const SimTrack& t : r.tracks) {
    ASSERT_FALSE(t.points.empty()) << "track " << t.id;
    const Route route = routeOf(map, t.route);
    for (std::size_t k = 0; k < t.points.size(); ++k) {
      const TrajectoryPoint& p = t.points[k];
      EXPECT_GE(p.v, 0.0) << "track " << t.id << " t " << p.t_s;
      const PolylineProjection pr = route.path.project(Vec2{p.x, p.y});
      EXPECT_LT(pr.distance_m, 1e-6) << "track " << t.id << " t " << p.t_s << " is off its centreline";
      EXPECT_LT(std::abs(wrapAngle(p.theta - route.path.headingAt(pr.s_m))), 0.15)
          << "track " << t.id << " t " << p.t_s;
      if (k == 0) continue;
      const TrajectoryPoint& q = t.points[k - 1];
      EXPECT_NEAR(p.t_s - q.t_s, dt, 1e-9);
      const double a = (p.v - q.v) / dt;
      EXPECT_LE(a, nominal.max_accel_mps2 * factor + 1e-9) << "track " << t.id << " t " << p.t_s;
      EXPECT_GE(a, -1.5 * nominal.comfort_decel_mps2 * factor - 1e-9) << "track " << t.id << " t " << p.t_s;
      // Positions are integrated from the speeds (trapezoid): no jumps.
      EXPECT_LE(std::hypot(p.x - q.x, p.y - q.y), 0.5 * (p.v + q.v) * dt + 1e-6);
    }
  }
}

}  // namespace

TEST(Simulator, KinematicsStayWithinTheDriversLimits) {
  for (const std::string& name : paperSceneNames())
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      SCOPED_TRACE(name + " seed " + std::to_string(seed));
      const SimScene sc = paperScene(name, seed);
      const Map map = loadBuiltinMap(sc.map);
      // Parameters vary by at most 2 sigma of driver_variation.
      expectKinematicsSane(map, simulate(map, sc), 1.0 + 2.0 * sc.driver_variation);
    }
}

TEST(Simulator, LoneVehicleReachesItsDesiredSpeedOnAStraightRoad) {
  const Map map = loadBuiltinMap("intersection4");
  const SimResult r = simulate(map, sceneOf({vehicle(0, {41, 142, 22}, 0.0, 0.0, 12.0)}, 25.0));
  expectKinematicsSane(map, r, 1.0);
  double v_max = 0.0;
  for (const TrajectoryPoint& p : r.tracks[0].points) v_max = std::max(v_max, p.v);
  EXPECT_GT(v_max, 0.98 * 12.0);
  EXPECT_LE(v_max, 12.0 + 1e-9);
  // It starts off briskly: full acceleration up to half the desired speed.
  ASSERT_NE(pointAt(r.tracks[0], 2.0), nullptr);
  EXPECT_NEAR(pointAt(r.tracks[0], 2.0)->v, 2.0 * DriverParams{}.max_accel_mps2, 1e-6);
}

TEST(Simulator, LoneVehicleSlowsToItsCurveSpeedInTurns) {
  const Map map = loadBuiltinMap("intersection4");
  const double a_lat = DriverParams{}.lat_accel_max_mps2;
  struct Turn {
    std::vector<LaneId> route;
    double radius_m;
  };
  for (const Turn& turn : {Turn{{11, 112, 22}, 4.75}, Turn{{11, 114, 42}, 8.25}}) {
    SCOPED_TRACE("connector " + std::to_string(turn.route[1]));
    const SimResult r = simulate(map, sceneOf({vehicle(0, turn.route, 50.0, 12.0, 13.0)}, 20.0));
    expectKinematicsSane(map, r, 1.0);
    const Route route = routeOf(map, turn.route);
    // The connector: a 1.5 m line, the quarter circle, a 1.5 m line.
    const double arc0 = route.lane_start_s_m[1] + 1.5;
    const double arc1 = route.lane_start_s_m[2] - 1.5;
    const double vc = std::sqrt(a_lat * turn.radius_m);
    int on_arc = 0;
    double v_min = 1e9;
    for (const TrajectoryPoint& p : r.tracks[0].points) {
      const double s = arcOf(route, p);
      if (s < arc0 || s > arc1) continue;
      ++on_arc;
      EXPECT_LE(p.v, vc * 1.05) << "s " << s;
      v_min = std::min(v_min, p.v);
    }
    EXPECT_GT(on_arc, 5);
    EXPECT_GT(v_min, 0.8 * vc);  // it slows to the curve speed, not to a crawl
    // Before the junction it drove faster than in the turn.
    EXPECT_GT(r.tracks[0].points.front().v, 1.5 * vc);
  }
}

TEST(Simulator, CarFollowingNeverClosesTheGapBelowTheMinimum) {
  const Map map = loadBuiltinMap("intersection4");
  const double min_gap = DriverParams{}.min_gap_m;
  const Route route = routeOf(map, {11, 113, 32});
  auto minGap = [&](const SimResult& r, AgentId leader, AgentId follower) {
    const SimTrack& l = track(r, leader);
    const SimTrack& f = track(r, follower);
    double g = 1e9;
    for (const TrajectoryPoint& pf : f.points)
      if (const TrajectoryPoint* pl = pointAt(l, pf.t_s))
        g = std::min(g, arcOf(route, *pl) - arcOf(route, pf) - 0.5 * (l.length_m + f.length_m));
    return g;
  };
  // A fast follower catching up with a slow leader.
  {
    const SimResult r = simulate(map, sceneOf({vehicle(0, {11, 113, 32}, 45.0, 5.0, 5.0),
                                               vehicle(1, {11, 113, 32}, 0.0, 13.0, 14.0)}, 30.0));
    expectKinematicsSane(map, r, 1.0);
    EXPECT_GE(minGap(r, 0, 1), min_gap - 1e-6);
    EXPECT_LT(minGap(r, 0, 1), min_gap + 20.0);  // it did catch up
  }
  // A queue at the yield line: the leader stops for crossing traffic, the follower stops behind it
  // at the minimum gap (with the drivers' own variations: at least 0.8 of the nominal gap).
  for (double variation : {0.0, 0.1})
    for (std::uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {
      SimScene sc = sceneOf({vehicle(0, {11, 113, 32}, 60.0, 10.0, 10.0, 0.0, 8.0),
                             vehicle(1, {11, 113, 32}, 40.0, 12.0, 12.0, 0.0, 8.0),
                             vehicle(2, {41, 142, 22}, 0.0, 12.0, 12.0, 2.0)},
                            30.0, variation);
      sc.seed = seed;
      const SimResult r = simulate(map, sc);
      expectKinematicsSane(map, r, 1.0 + 2.0 * variation);
      ASSERT_FALSE(standIntervals(track(r, 0)).empty());
      ASSERT_FALSE(standIntervals(track(r, 1)).empty());
      const double g = minGap(r, 0, 1);
      EXPECT_GE(g, (variation > 0 ? 0.8 : 1.0) * min_gap - 1e-6) << "seed " << seed;
      if (variation == 0.0) {
        EXPECT_NEAR(g, min_gap, 0.05);
      }
    }
}

TEST(Simulator, Scene1V0WaitsForV1ThenTurnsLeft) {
  const Map map = loadBuiltinMap("intersection4");
  const Route v0_route = routeOf(map, {11, 114, 42});
  const double stop_s = v0_route.stops.at(0).s_m;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const SimScene sc = paperScene("scene1", seed);
    EXPECT_EQ(sc.subject, 0);
    const SimResult r = simulate(map, sc);
    const SimTrack& v0 = track(r, 0);
    const SimTrack& v1 = track(r, 1);
    const auto stands = standIntervals(v0);
    ASSERT_EQ(stands.size(), 1u);
    EXPECT_GE(standDuration(stands[0]), 6.0);
    EXPECT_LE(standDuration(stands[0]), 10.0);
    EXPECT_GT(stands[0].first, 8.5);
    EXPECT_LT(stands[0].first, 12.0);
    // It stands with its front at the yield line.
    const TrajectoryPoint* at = pointAt(v0, stands[0].first);
    ASSERT_NE(at, nullptr);
    EXPECT_NEAR(arcOf(v0_route, *at) + 0.5 * v0.length_m, stop_s, 0.1);
    // V1 crosses V0's path (x = 1.75 on the westbound... the south approach) while V0 waits.
    double t_cross = -1.0;
    for (const TrajectoryPoint& p : v1.points)
      if (p.x >= 1.75) {
        t_cross = p.t_s;
        break;
      }
    EXPECT_GT(t_cross, stands[0].first);
    EXPECT_LT(t_cross, stands[0].second);
    EXPECT_GT(t_cross, 15.5);
    EXPECT_LT(t_cross, 20.0);
    EXPECT_EQ(passesBefore(v0, 1), std::optional<bool>(false));
    EXPECT_EQ(passesBefore(v1, 0), std::optional<bool>(true));
    // Then V0 turns left: it ends up going west on lane 42.
    EXPECT_LT(v0.points.back().x, -8.0);
    EXPECT_NEAR(std::abs(v0.points.back().theta), std::numbers::pi, 0.05);
  }
}

TEST(Simulator, Scene1bV0TurnsBeforeV1WithoutStopping) {
  const Map map = loadBuiltinMap("intersection4");
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const SimResult r = simulate(map, paperScene("scene1b", seed));
    const SimTrack& v0 = track(r, 0);
    const SimTrack& v1 = track(r, 1);
    double v_min = 1e9;
    for (const TrajectoryPoint& p : v0.points) v_min = std::min(v_min, p.v);
    EXPECT_GT(v_min, 1.0);
    EXPECT_TRUE(standIntervals(v1).empty());
    EXPECT_EQ(passesBefore(v0, 1), std::optional<bool>(true));
    EXPECT_EQ(passesBefore(v1, 0), std::optional<bool>(false));
    // V1 is already in the map when V0 decides (so a predictor sees the interaction).
    EXPECT_LT(v1.points.front().t_s, 6.0);
  }
}

TEST(Simulator, Scene2V1YieldsToV2AndV0QueuesBehindV1) {
  const Map map = loadBuiltinMap("intersection4");
  const Route approach = routeOf(map, {11, 113, 32});
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const SimResult r = simulate(map, paperScene("scene2", seed));
    const SimTrack& v0 = track(r, 0);
    const SimTrack& v1 = track(r, 1);
    const SimTrack& v2 = track(r, 2);
    const double start_gap = arcOf(approach, v1.points.front()) - arcOf(approach, v0.points.front());
    EXPECT_GE(start_gap, 15.0);
    EXPECT_LE(start_gap, 20.0);
    const auto s1 = standIntervals(v1);
    const auto s0 = standIntervals(v0);
    ASSERT_EQ(s1.size(), 1u);
    ASSERT_GE(s0.size(), 1u);
    EXPECT_GE(standDuration(s1[0]), 2.0);
    EXPECT_GE(standDuration(s0[0]), 0.5);
    // V0 stands while V1 stands, behind it.
    EXPECT_GT(s0[0].first, s1[0].first);
    EXPECT_LT(s0[0].first, s1[0].second);
    EXPECT_TRUE(standIntervals(v2).empty());
    EXPECT_EQ(passesBefore(v1, 2), std::optional<bool>(false));
    EXPECT_EQ(passesBefore(v0, 2), std::optional<bool>(false));
    EXPECT_EQ(passesBefore(v2, 1), std::optional<bool>(true));
    // No collision: on the common approach V0 stays behind V1 by more than the car lengths.
    for (const TrajectoryPoint& p0 : v0.points) {
      const TrajectoryPoint* p1 = pointAt(v1, p0.t_s);
      if (!p1) continue;
      const double a0 = arcOf(approach, p0), a1 = arcOf(approach, *p1);
      if (a1 > approach.lane_start_s_m[1]) break;  // V1 has left the shared lane
      EXPECT_GT(a1 - a0 - 0.5 * (v0.length_m + v1.length_m), 1.5) << "t " << p0.t_s;
    }
    // Both go on afterwards: V1 north, V0 west.
    EXPECT_GT(v1.points.back().y, 8.0);
    EXPECT_LT(v0.points.back().x, -8.0);
  }
}

TEST(Simulator, TJunctionAndRoundaboutHaveYieldingEvents) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    {
      const SimScene sc = paperScene("tjunction", seed);
      EXPECT_EQ(sc.map, "tjunction");
      EXPECT_GE(sc.vehicles.size(), 3u);
      const SimResult r = simulate(loadBuiltinMap(sc.map), sc);
      const SimTrack& v0 = track(r, 0);
      ASSERT_EQ(standIntervals(v0).size(), 1u);
      EXPECT_GE(standDuration(standIntervals(v0)[0]), 2.0);
      EXPECT_EQ(passesBefore(v0, 1), std::optional<bool>(false));
      EXPECT_EQ(passesBefore(v0, 2), std::optional<bool>(false));
    }
    {
      const SimScene sc = paperScene("roundabout", seed);
      EXPECT_EQ(sc.map, "roundabout");
      EXPECT_GE(sc.vehicles.size(), 3u);
      const SimResult r = simulate(loadBuiltinMap(sc.map), sc);
      const SimTrack& v0 = track(r, 0);
      const SimTrack& v2 = track(r, 2);
      ASSERT_FALSE(standIntervals(v0).empty());
      EXPECT_GE(standDuration(standIntervals(v0)[0]), 1.0);
      EXPECT_EQ(passesBefore(v0, 1), std::optional<bool>(false));  // entering V0 yields to circulating V1
      EXPECT_TRUE(standIntervals(track(r, 1)).empty());
      ASSERT_FALSE(standIntervals(v2).empty());                     // and V2 yields to circulating V0
      EXPECT_EQ(passesBefore(v2, 0), std::optional<bool>(false));
    }
  }
}

TEST(Simulator, NegotiatedConflictsDoNotDeadlock) {
  // The right turn from the south and the left turn from the north both merge into lane 22 and both
  // give way to the main road; between them the map says first come, first served.
  const Map map = loadBuiltinMap("intersection4");
  const SimResult r = simulate(map, sceneOf({vehicle(0, {11, 112, 22}, 80.0, 6.0, 8.0),
                                             vehicle(1, {31, 132, 22}, 80.0, 6.0, 8.0)}, 30.0));
  expectKinematicsSane(map, r, 1.0);
  for (const SimTrack& t : r.tracks) EXPECT_LT(t.points.back().t_s, 29.0) << "track " << t.id << " never left";
  EXPECT_NE(passesBefore(track(r, 0), 1), passesBefore(track(r, 1), 0));
}

TEST(Simulator, AllWayStopMeansAFullStopThenFirstComeFirstServed) {
  // Two roads crossing at (0, 0), both with a stop line 5 m before the centre:
  //
  //            6 ^
  //              |
  //   1 >--------+--------> 3      (2 and 5 are the 10 m pieces inside the crossing)
  //              |
  //            4 ^
  const Map map = test::allWayStopCrossing(60, 60);
  // Alone, a vehicle still stops for at least 1 s.
  {
    const SimResult r = simulate(map, sceneOf({vehicle(0, {1, 2, 3}, 20.0, 8.0, 8.0)}, 20.0));
    expectKinematicsSane(map, r, 1.0);
    const auto stands = standIntervals(r.tracks[0]);
    ASSERT_EQ(stands.size(), 1u);
    EXPECT_GE(standDuration(stands[0]), 0.95);
    EXPECT_LT(standDuration(stands[0]), 1.5);
    EXPECT_LT(r.tracks[0].points.back().t_s, 19.0);  // and then leaves
  }
  // Two arriving one after the other: the first to stand goes first, the other waits for it.
  {
    const SimResult r = simulate(map, sceneOf({vehicle(0, {1, 2, 3}, 20.0, 8.0, 8.0),
                                               vehicle(1, {4, 5, 6}, 15.0, 8.0, 8.0)}, 30.0));
    expectKinematicsSane(map, r, 1.0);
    const auto s0 = standIntervals(track(r, 0));
    const auto s1 = standIntervals(track(r, 1));
    ASSERT_EQ(s0.size(), 1u);
    ASSERT_EQ(s1.size(), 1u);
    EXPECT_LT(s0[0].first, s1[0].first);
    EXPECT_GT(standDuration(s1[0]), standDuration(s0[0]) + 0.5);
    EXPECT_EQ(passesBefore(track(r, 0), 1), std::optional<bool>(true));
    EXPECT_EQ(passesBefore(track(r, 1), 0), std::optional<bool>(false));
    for (const SimTrack& t : r.tracks) EXPECT_LT(t.points.back().t_s, 29.0) << "track " << t.id << " never left";
  }
}

TEST(Simulator, SameSeedSameTracksOtherSeedOtherTracks) {
  const Map map = loadBuiltinMap("intersection4");
  const SimResult a = simulate(map, paperScene("scene1", 7));
  const SimResult b = simulate(map, paperScene("scene1", 7));
  const SimResult c = simulate(map, paperScene("scene1", 8));
  ASSERT_EQ(a.tracks.size(), b.tracks.size());
  bool differs = false;
  for (std::size_t i = 0; i < a.tracks.size(); ++i) {
    ASSERT_EQ(a.tracks[i].points.size(), b.tracks[i].points.size());
    for (std::size_t k = 0; k < a.tracks[i].points.size(); ++k) {
      const TrajectoryPoint& p = a.tracks[i].points[k];
      const TrajectoryPoint& q = b.tracks[i].points[k];
      EXPECT_EQ(p.t_s, q.t_s);
      EXPECT_EQ(p.x, q.x);
      EXPECT_EQ(p.y, q.y);
      EXPECT_EQ(p.theta, q.theta);
      EXPECT_EQ(p.v, q.v);
    }
    const auto& pc = c.tracks[i].points;
    const auto& pa = a.tracks[i].points;
    differs = differs || pc.size() != pa.size() || pc.back().x != pa.back().x || pc.back().v != pa.back().v;
  }
  EXPECT_TRUE(differs);
  // Without variation the seed does not matter for the drivers.
  SimScene s1 = paperScene("scene1", 1), s2 = paperScene("scene1", 2);
  s1.driver_variation = s2.driver_variation = 0.0;
  EXPECT_EQ(simulate(map, s1).tracks[0].points.back().x, simulate(map, s2).tracks[0].points.back().x);
}

TEST(Simulator, MeasurementsAreNoisyButReproducible) {
  const Map map = loadBuiltinMap("intersection4");
  const SimResult r = simulate(map, paperScene("scene1", 3));
  // Before V1 enters the map only V0 is measured.
  const auto early = measurementsAt(r, 1.0, StateSigma{});
  ASSERT_EQ(early.size(), 1u);
  EXPECT_EQ(early[0].id, 0);
  const TrajectoryPoint* truth = pointAt(track(r, 0), 1.0);
  ASSERT_NE(truth, nullptr);
  EXPECT_EQ(early[0].x, truth->x);
  EXPECT_EQ(early[0].v, truth->v);
  EXPECT_EQ(early[0].length_m, track(r, 0).length_m);
  // Within dt/2 of a recorded time counts as that time.
  ASSERT_EQ(measurementsAt(r, 1.04, StateSigma{}).size(), 1u);
  EXPECT_EQ(measurementsAt(r, 1.04, StateSigma{})[0].x, truth->x);
  EXPECT_TRUE(measurementsAt(r, -1.0, StateSigma{}).empty());

  const StateSigma noise{0.5, 0.5, 0.1, 0.5};
  double sum_dx = 0.0, sum_dx2 = 0.0;
  int n = 0;
  for (int k = 80; k < 200; ++k) {
    const double t = 0.1 * k;
    const auto m = measurementsAt(r, t, noise);
    const auto again = measurementsAt(r, t, noise);
    ASSERT_EQ(m.size(), again.size());
    for (std::size_t i = 0; i < m.size(); ++i) {
      EXPECT_EQ(m[i].x, again[i].x);
      EXPECT_EQ(m[i].theta, again[i].theta);
      EXPECT_GE(m[i].v, 0.0);
      EXPECT_LE(std::abs(m[i].theta), std::numbers::pi);
      const TrajectoryPoint* p = pointAt(track(r, m[i].id), t);
      ASSERT_NE(p, nullptr);
      sum_dx += m[i].x - p->x;
      sum_dx2 += (m[i].x - p->x) * (m[i].x - p->x);
      ++n;
    }
  }
  ASSERT_GT(n, 100);
  const double mean = sum_dx / n, sd = std::sqrt(sum_dx2 / n - mean * mean);
  EXPECT_LT(std::abs(mean), 5.0 * 0.5 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.5, 0.15);
  // The noise depends on the scene's seed.
  SimResult other = r;
  other.scene.seed = 4;
  EXPECT_NE(measurementsAt(other, 10.0, noise)[0].x, measurementsAt(r, 10.0, noise)[0].x);
}

TEST(Simulator, WritesInteractionCsvAndSidecarJson) {
  const Map map = loadBuiltinMap("intersection4");
  const SimResult r = simulate(map, paperScene("scene2", 1));
  const auto dir = std::filesystem::path(::testing::TempDir()) / ("interplay_sim_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string csv = (dir / "scene2.csv").string();
  const std::string side = (dir / "scene2.json").string();
  writeInteractionCsv(r, csv);
  writeSidecarJson(r, side);

  std::ifstream in(csv);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width");
  std::map<long long, std::vector<long long>> frames;
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
    ASSERT_EQ(f.size(), 11u) << line;
    EXPECT_EQ(f[3], "car");
    const long long id = std::stoll(f[0]), frame = std::stoll(f[1]), ms = std::stoll(f[2]);
    EXPECT_EQ(frame, (ms + 50) / 100 + 1) << line;
    const SimTrack& t = track(r, id);
    const TrajectoryPoint& p = t.points.at(frames[id].size());
    EXPECT_EQ(ms, std::llround(p.t_s * 1000.0));
    EXPECT_NEAR(std::stod(f[4]), p.x, 1e-3);
    EXPECT_NEAR(std::stod(f[5]), p.y, 1e-3);
    EXPECT_NEAR(std::hypot(std::stod(f[6]), std::stod(f[7])), p.v, 2e-3);
    EXPECT_NEAR(std::stod(f[8]), p.theta, 1e-4);
    EXPECT_NEAR(std::stod(f[9]), t.length_m, 1e-2);
    frames[id].push_back(frame);
    ++rows;
  }
  std::size_t points = 0;
  for (const SimTrack& t : r.tracks) {
    points += t.points.size();
    ASSERT_EQ(frames[t.id].size(), t.points.size());
    EXPECT_EQ(frames[t.id].front(), std::llround(t.points.front().t_s / r.scene.dt_s) + 1);
    for (std::size_t k = 1; k < frames[t.id].size(); ++k) EXPECT_EQ(frames[t.id][k], frames[t.id][k - 1] + 1);
  }
  EXPECT_EQ(rows, points);
  EXPECT_EQ(frames[0].front(), 1);  // V0 is there from t = 0

  std::ifstream js(side);
  const nlohmann::json j = nlohmann::json::parse(js);
  EXPECT_EQ(j.at("scene"), "scene2");
  EXPECT_EQ(j.at("map"), "intersection4");
  EXPECT_EQ(j.at("subject"), 0);
  ASSERT_EQ(j.at("tracks").size(), r.tracks.size());
  for (std::size_t i = 0; i < r.tracks.size(); ++i) {
    const nlohmann::json& t = j["tracks"][i];
    EXPECT_EQ(t.at("track_id").get<AgentId>(), r.tracks[i].id);
    EXPECT_EQ(t.at("route").get<std::vector<LaneId>>(), r.tracks[i].route);
    ASSERT_EQ(t.at("passing_orders").size(), r.tracks[i].passing_orders.size());
    for (std::size_t k = 0; k < r.tracks[i].passing_orders.size(); ++k) {
      EXPECT_EQ(t["passing_orders"][k].at("other").get<AgentId>(), r.tracks[i].passing_orders[k].other);
      EXPECT_EQ(t["passing_orders"][k].at("passes"), r.tracks[i].passing_orders[k].before ? "before" : "after");
    }
  }
  EXPECT_EQ(j["tracks"][1]["route"], nlohmann::json({11, 113, 32}));

  const std::string bad = (dir / "no_such_dir" / "x.csv").string();
  try {
    writeInteractionCsv(r, bad);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
  EXPECT_THROW(writeSidecarJson(r, bad), InputError);
  std::filesystem::remove_all(dir);
}

TEST(Simulator, RejectsBadScenes) {
  const Map map = loadBuiltinMap("intersection4");
  auto expectError = [&](const SimScene& sc, const std::string& fragment) {
    try {
      simulate(map, sc);
      ADD_FAILURE() << "no error for " << fragment;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expectError(sceneOf({vehicle(3, {11, 999}, 0.0, 5.0, 5.0)}), "lane 999");
  expectError(sceneOf({vehicle(3, {11, 142}, 0.0, 5.0, 5.0)}), "vehicle 3");  // 142 does not follow 11
  expectError(sceneOf({vehicle(3, {}, 0.0, 5.0, 5.0)}), "vehicle 3");
  expectError(sceneOf({vehicle(3, {11, 113, 32}, 500.0, 5.0, 5.0)}), "start_s_m");
  expectError(sceneOf({vehicle(3, {11, 113, 32}, -1.0, 5.0, 5.0)}), "start_s_m");
  expectError(sceneOf({vehicle(3, {11, 113, 32}, 0.0, 5.0, 5.0), vehicle(3, {41, 142, 22}, 0.0, 5.0, 5.0)}),
              "twice");
  expectError(sceneOf({vehicle(3, {11, 113, 32}, 0.0, 5.0, 0.0)}), "desired_speed_mps");
  SimScene sc = sceneOf({vehicle(3, {11, 113, 32}, 0.0, 5.0, 5.0)});
  sc.dt_s = 0.0;
  expectError(sc, "dt_s");
  try {
    paperScene("scene9", 1);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scene9"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("roundabout"), std::string::npos);  // lists the known ones
  }
}

TEST(Simulator, PaperScenesAreDescribedAndOnBuiltinMaps) {
  const std::vector<std::string> names = paperSceneNames();
  EXPECT_EQ(names, (std::vector<std::string>{"scene1", "scene1b", "scene2", "tjunction", "roundabout"}));
  for (const std::string& name : names) {
    const SimScene sc = paperScene(name, 5);
    EXPECT_EQ(sc.name, name);
    EXPECT_EQ(sc.seed, 5u);
    EXPECT_EQ(sc.dt_s, 0.1);
    EXPECT_FALSE(sc.description.empty()) << name;
    EXPECT_NE(sc.description.find("V0"), std::string::npos) << name;
    bool has_subject = false;
    for (const ScriptedVehicle& v : sc.vehicles) has_subject = has_subject || v.id == sc.subject;
    EXPECT_TRUE(has_subject) << name;
    const SimResult r = simulate(loadBuiltinMap(sc.map), sc);
    EXPECT_EQ(r.tracks.size(), sc.vehicles.size());
    EXPECT_EQ(r.scene.name, name);
  }
}
