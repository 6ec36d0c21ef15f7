// lane-cv on the built-in 4-way intersection (drawing in tests/routing/test_routes.cpp): constant
// speed along the lane, the lateral offset's quintic decay, route probabilities from lateral
// offset and heading difference at a junction, the CV fallback off the map and when slow, errors.

#include "interplay/error.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/predict/baselines.hpp"
#include "interplay/routing/lane_matching.hpp"
#include "interplay/routing/route_search.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <set>
#include <string>
#include <vector>

using namespace interplay;

namespace {

constexpr double kNorth = std::numbers::pi / 2.0;

std::shared_ptr<const Map> intersection() { return std::make_shared<const Map>(loadBuiltinMap("intersection4")); }

Measurement meas(AgentId id, double x, double y, double theta, double v) { return {id, x, y, theta, v}; }

PredictOptions horizon(double t_s) {
  PredictOptions o;
  o.horizon_s = t_s;
  return o;
}

const AgentPrediction& agentOf(const ScenePrediction& p, AgentId id) {
  for (const AgentPrediction& a : p.agents)
    if (a.id == id) return a;
  throw std::runtime_error("agent " + std::to_string(id) + " missing from the prediction");
}

double probabilitySum(const AgentPrediction& a) {
  double s = 0.0;
  for (const AgentMode& m : a.modes) s += m.probability;
  return s;
}

// The quintic of the lateral offset, written out: d(t) = d0 (1 - 10 u^3 + 15 u^4 - 6 u^5), u = t / T,
// for a start with no lateral rate.
double decayed(double d0, double t, double T) {
  if (t >= T) return 0.0;
  const double u = t / T;
  return d0 * (1.0 - 10.0 * u * u * u + 15.0 * u * u * u * u - 6.0 * u * u * u * u * u);
}

}  // namespace

TEST(LaneCv, OnAStraightLaneEveryRouteGoesVTimesTAlongIt) {
  auto p = makeLaneCv(intersection());
  EXPECT_EQ(p->name(), "lane-cv");
  // Lane 11 runs north at x = 1.75 from y = -108 to the box at y = -8; the junction is within l_H.
  p->update(0.0, std::vector<Measurement>{meas(1, 1.75, -35.0, kNorth, 5.0)});
  const ScenePrediction pr = p->predict(horizon(4.0));
  EXPECT_EQ(pr.model, "lane-cv");
  const AgentPrediction& a = agentOf(pr, 1);
  // Right, straight and left from lane 11, one lane matched: equally likely.
  ASSERT_EQ(a.modes.size(), 3u);
  EXPECT_NEAR(probabilitySum(a), 1.0, 1e-12);
  std::set<std::vector<LaneId>> routes;
  for (const AgentMode& m : a.modes) {
    EXPECT_NEAR(m.probability, 1.0 / 3.0, 1e-12);
    ASSERT_EQ(m.points.size(), 20u);
    ASSERT_EQ(m.sigma_m.size(), 20u);
    ASSERT_FALSE(m.route.empty());
    EXPECT_EQ(m.route.front(), 11);
    routes.insert(m.route);
    EXPECT_FALSE(m.left_map);
    for (std::size_t k = 0; k < m.points.size(); ++k) {
      const double t = 0.2 * static_cast<double>(k + 1);
      EXPECT_NEAR(m.points[k].t_s, t, 1e-12);
      EXPECT_NEAR(m.points[k].x, 1.75, 1e-9);
      EXPECT_NEAR(m.points[k].y, -35.0 + 5.0 * t, 1e-9);
      EXPECT_NEAR(m.points[k].theta, kNorth, 1e-9);
      EXPECT_NEAR(m.points[k].v, 5.0, 1e-9);
      if (k > 0) {
        EXPECT_GT(m.sigma_m[k], m.sigma_m[k - 1]);  // the spread grows with time
      }
    }
  }
  // l_H = 30 m ahead ends on the connectors.
  EXPECT_EQ(routes, (std::set<std::vector<LaneId>>{{11, 112}, {11, 113}, {11, 114}}));
}

TEST(LaneCv, TheLateralOffsetDecaysToTheCentrelineOnAQuintic) {
  LaneCvConfig c;
  c.lateral_decay_s = 4.0;
  auto p = makeLaneCv(intersection(), c);
  // 0.8 m right of lane 11's centreline (lateral -0.8), heading along the lane.
  p->update(0.0, std::vector<Measurement>{meas(1, 2.55, -80.0, kNorth, 4.0)});
  const AgentPrediction a = agentOf(p->predict(horizon(6.0)), 1);
  for (const AgentMode& m : a.modes) {
    double previous = 0.8;
    for (const TrajectoryPoint& q : m.points) {
      const double offset = q.x - 1.75, t = q.t_s;
      EXPECT_NEAR(offset, -decayed(-0.8, t, 4.0), 1e-9) << "t " << t;
      EXPECT_LE(std::abs(offset), previous + 1e-12);
      previous = std::abs(offset);
      EXPECT_NEAR(q.y, -80.0 + 4.0 * t, 1e-9);
    }
    EXPECT_NEAR(m.points[9].x, 1.75 + 0.4, 1e-9);  // half way at half the decay time
    EXPECT_NEAR(m.points.back().x, 1.75, 1e-12);   // on the centreline from 4 s on
  }
}

TEST(LaneCv, AtAJunctionRoutesGetProbabilitiesFromLateralOffsetAndHeading) {
  const auto map = intersection();
  LaneCvConfig c;
  auto p = makeLaneCv(map, c);
  // In the box from the south, turned a little to the left: the three connectors of arm 1 overlap.
  const Measurement m = meas(7, 1.2, -3.0, kNorth + 0.25, 6.0);
  p->update(0.0, std::vector<Measurement>{m});
  const AgentPrediction a = agentOf(p->predict(horizon(3.0)), 7);

  // The expected probabilities, independently: the likelihood of each matched lane, given to each
  // of its routes, normalised over all routes.
  const auto matches = matchLanes(*map, Vec2(m.x, m.y), m.theta);
  ASSERT_GE(matches.size(), 2u);
  std::map<LaneId, double> likelihood;
  std::map<LaneId, int> routes_of;
  double total = 0.0;
  for (const LaneMatch& lm : matches) {
    const double d = lm.lateral_m / c.sigma_lateral_m, psi = lm.heading_error_rad / c.sigma_heading_rad;
    const LaneId id = map->lane(lm.lane).id;
    likelihood[id] = 1.0 / std::max(d * d + psi * psi, 1e-6);
    routes_of[id] = static_cast<int>(searchRoutes(*map, lm.lane, lm.s_m).routes.size());
    total += likelihood[id] * routes_of[id];
  }
  ASSERT_EQ(a.modes.size(), [&] {
    std::size_t n = 0;
    for (const auto& [id, k] : routes_of) n += static_cast<std::size_t>(k);
    return n;
  }());
  EXPECT_NEAR(probabilitySum(a), 1.0, 1e-12);
  for (const AgentMode& mode : a.modes) {
    ASSERT_FALSE(mode.route.empty());
    EXPECT_NEAR(mode.probability, likelihood.at(mode.route.front()) / total, 1e-12);
  }
  // Most probable first; turned to the left, the left turn (114) is the best and clearly apart.
  for (std::size_t k = 1; k < a.modes.size(); ++k) EXPECT_GE(a.modes[k - 1].probability, a.modes[k].probability);
  EXPECT_EQ(a.modes.front().route.front(), 114);
  EXPECT_GT(a.modes.front().probability, 1.5 * a.modes.back().probability);
}

TEST(LaneCv, OffTheMapTheAgentIsPredictedByCvAndFlagged) {
  BaselineConfig b;
  auto p = makeLaneCv(intersection(), {}, b);
  auto cv = makeBaseline(BaselineModel::ConstantVelocity, b);
  const std::vector<Measurement> z{meas(3, 40.0, 40.0, 0.3, 5.0), meas(4, 1.75, -35.0, kNorth, 5.0)};
  p->update(0.0, z);
  cv->update(0.0, z);
  const ScenePrediction pr = p->predict(horizon(2.0)), reference = cv->predict(horizon(2.0));
  const AgentPrediction& a = agentOf(pr, 3);
  ASSERT_EQ(a.modes.size(), 1u);
  const AgentMode& m = a.modes.front();
  EXPECT_TRUE(m.left_map);
  EXPECT_TRUE(m.route.empty());
  EXPECT_DOUBLE_EQ(m.probability, 1.0);
  const AgentMode& r = agentOf(reference, 3).modes.front();
  ASSERT_EQ(m.points.size(), r.points.size());
  for (std::size_t k = 0; k < m.points.size(); ++k) {
    EXPECT_DOUBLE_EQ(m.points[k].x, r.points[k].x);
    EXPECT_DOUBLE_EQ(m.points[k].y, r.points[k].y);
    EXPECT_DOUBLE_EQ(m.sigma_m[k], r.sigma_m[k]);
  }
  // The joint combination holds every agent's most probable mode, flagged the same way.
  ASSERT_EQ(pr.combinations.size(), 1u);
  ASSERT_EQ(pr.combinations[0].agents.size(), 2u);
  EXPECT_EQ(pr.combinations[0].left_map[0], 1);
  EXPECT_EQ(pr.combinations[0].left_map[1], 0);
  EXPECT_NEAR(pr.combinations[0].probability, 1.0 / 3.0, 1e-12);
  EXPECT_EQ(pr.combinations_total, 3u);
}

TEST(LaneCv, BelowTheMinimumSpeedTheAgentIsPredictedByCvOnTheMap) {
  auto p = makeLaneCv(intersection());
  p->update(0.0, std::vector<Measurement>{meas(1, 1.75, -60.0, kNorth, 0.5)});
  const AgentPrediction a = agentOf(p->predict(horizon(1.0)), 1);
  ASSERT_EQ(a.modes.size(), 1u);
  EXPECT_TRUE(a.modes.front().route.empty());
  EXPECT_FALSE(a.modes.front().left_map);
  EXPECT_NEAR(a.modes.front().points.back().y, -60.0 + 0.5, 1e-9);
}

TEST(LaneCv, PastTheEndOfTheMapTheModeGoesStraightOnAndIsFlagged) {
  auto p = makeLaneCv(intersection());
  // Lane 22 leaves the box to the east and ends at x = 108 (it has no successor).
  const auto map = intersection();
  p->update(0.0, std::vector<Measurement>{meas(1, 100.0, -1.75, 0.0, 10.0)});
  const AgentPrediction a = agentOf(p->predict(horizon(3.0)), 1);
  ASSERT_EQ(a.modes.size(), 1u);
  const AgentMode& m = a.modes.front();
  EXPECT_EQ(m.route, std::vector<LaneId>{22});
  EXPECT_TRUE(m.left_map);
  EXPECT_NEAR(m.points.back().x, 130.0, 1e-9);
  EXPECT_NEAR(m.points.back().y, -1.75, 1e-9);
}

TEST(LaneCv, AgentsTimeOutAndCanBeRemoved) {
  auto p = makeLaneCv(intersection());
  p->update(0.0, std::vector<Measurement>{meas(1, 1.75, -60.0, kNorth, 5.0), meas(2, 40.0, 40.0, 0.0, 1.0)});
  p->remove(2);
  EXPECT_THROW(p->remove(2), InputError);
  p->update(0.2, std::vector<Measurement>{meas(1, 1.75, -59.0, kNorth, 5.0)});
  EXPECT_EQ(p->predict(horizon(1.0)).agents.size(), 1u);
  p->update(1.6, std::vector<Measurement>{meas(5, 1.75, -50.0, kNorth, 5.0)});  // agent 1 unmeasured for 1.4 s
  const ScenePrediction pr = p->predict(horizon(1.0));
  ASSERT_EQ(pr.agents.size(), 1u);
  EXPECT_EQ(pr.agents[0].id, 5);
}

TEST(LaneCv, BadInputIsAnErrorNamingIt) {
  const auto message = [](const auto& f) {
    try {
      f();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([] { makeLaneCv(nullptr); }).find("no map"), std::string::npos);
  LaneCvConfig c;
  c.lateral_decay_s = 0.0;
  EXPECT_NE(message([&] { makeLaneCv(intersection(), c); }).find("lateral_decay_s"), std::string::npos);
  c = {};
  c.sigma_heading_rad = std::nan("");
  EXPECT_NE(message([&] { makeLaneCv(intersection(), c); }).find("sigma_heading_rad"), std::string::npos);
  c = {};
  c.min_speed_mps = -1.0;
  EXPECT_NE(message([&] { makeLaneCv(intersection(), c); }).find("min_speed_mps"), std::string::npos);
  auto p = makeLaneCv(intersection());
  EXPECT_NE(message([&] { p->predict(horizon(1.0)); }).find("lane-cv predict: no update yet"), std::string::npos);
  p->update(0.0, std::vector<Measurement>{meas(1, 1.75, -35.0, kNorth, 5.0)});
  EXPECT_NE(message([&] { p->predict(horizon(0.3)); }).find("lane-cv predict: horizon"), std::string::npos);
  EXPECT_NE(message([&] { p->remove(9); }).find("agent 9"), std::string::npos);
  const std::vector<Measurement> bad{meas(1, std::nan(""), 0.0, 0.0, 1.0)};
  EXPECT_THROW(p->update(0.2, bad), InputError);
  // Unchanged after the throw.
  EXPECT_EQ(agentOf(p->predict(horizon(1.0)), 1).modes.size(), 3u);
}
