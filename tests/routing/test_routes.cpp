// Route search and the route matching function on the built-in 4-way intersection.
//
//                 31 |  ^ 32          arm 3 (north, minor road)
//                    v  |
//   42 <---------   +------+  <--------- 21   arm 2 (east, main road)
//   41 --------->   |  box |  ---------> 22
//   arm 4 (west)    +------+
//                 12 |  ^ 11          arm 1 (south, minor road)
//                    v  |
// Connector 1XY leads from arm X to arm Y: from the south, 112 turns right (east), 113 goes
// straight (north), 114 turns left (west).

#include "interplay/error.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/routing/route_search.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

using namespace interplay;

namespace {

std::vector<LaneId> ids(const Map& map, const Route& r) {
  std::vector<LaneId> out;
  for (LaneIndex i : r.lanes) out.push_back(map.lane(i).id);
  return out;
}

std::set<std::vector<LaneId>> idSets(const Map& map, const RouteSet& rs) {
  std::set<std::vector<LaneId>> out;
  for (const Route& r : rs.routes) out.insert(ids(map, r));
  return out;
}

class RoutesOnIntersection : public ::testing::Test {
 protected:
  Map map = loadBuiltinMap("intersection4");
  LaneIndex lane(LaneId id) const { return *map.find(id); }
};

}  // namespace

TEST_F(RoutesOnIntersection, SearchFromApproachFindsTheThreeTurns) {
  // 10 m before the box on the south approach: every turn reaches the outgoing arm within 30 m.
  const RouteSet rs = searchRoutes(map, lane(11), 90.0);
  EXPECT_FALSE(rs.truncated);
  const std::set<std::vector<LaneId>> expected{{11, 112, 22}, {11, 113, 32}, {11, 114, 42}};
  EXPECT_EQ(idSets(map, rs), expected);
}

TEST_F(RoutesOnIntersection, ShortHorizonStopsInsideTheBox) {
  RouteSearchOptions opt;
  opt.horizon_m = 12.0;  // 10 m to the box, then into every connector
  const RouteSet rs = searchRoutes(map, lane(11), 90.0, opt);
  const std::set<std::vector<LaneId>> expected{{11, 112}, {11, 113}, {11, 114}};
  EXPECT_EQ(idSets(map, rs), expected);
}

TEST_F(RoutesOnIntersection, HorizonWithinTheFirstLaneGivesOneRoute) {
  const RouteSet rs = searchRoutes(map, lane(41), 0.0);
  ASSERT_EQ(rs.routes.size(), 1u);
  EXPECT_EQ(ids(map, rs.routes[0]), (std::vector<LaneId>{41}));
}

TEST_F(RoutesOnIntersection, DeadEndsEndTheRoute) {
  const RouteSet rs = searchRoutes(map, lane(22), 95.0);
  ASSERT_EQ(rs.routes.size(), 1u);
  EXPECT_EQ(ids(map, rs.routes[0]), (std::vector<LaneId>{22}));
}

TEST_F(RoutesOnIntersection, RouteGeometryJoinsTheLanes) {
  const Route r = makeRoute(map, {lane(11), lane(114), lane(42)}, 90.0);
  const double l11 = map.lane(lane(11)).length(), l114 = map.lane(lane(114)).length();
  EXPECT_NEAR(r.length(), l11 + l114 + map.lane(lane(42)).length(), 1e-6);
  EXPECT_NEAR(r.path.length(), r.length(), 1e-9);
  EXPECT_NEAR(r.lane_start_s_m[1], l11, 1e-6);
  EXPECT_NEAR(r.start_s_m, 90.0, 1e-9);
  EXPECT_EQ(r.laneAt(50.0), 0u);
  EXPECT_EQ(r.laneAt(l11 + 1.0), 1u);
  EXPECT_EQ(r.laneAt(1e9), 2u);
  // The left turn is an arc of radius 8.25 m, turning left (positive curvature).
  EXPECT_NEAR(r.curvatureAt(l11 + 0.5 * l114), 1.0 / 8.25, 0.1 / 8.25);
  EXPECT_NEAR(r.curvatureAt(50.0), 0.0, 1e-9);
  EXPECT_NEAR(r.speedLimitAt(map, 10.0), 13.889, 1e-3);
  // The yield line at the end of the south approach is on the route.
  ASSERT_EQ(r.stops.size(), 1u);
  EXPECT_FALSE(r.stops[0].must_stop);
  EXPECT_NEAR(r.stops[0].s_m, l11, 1.0);
}

TEST_F(RoutesOnIntersection, MakeRouteRejectsLanesThatDoNotFollow) {
  EXPECT_THROW(makeRoute(map, {lane(11), lane(124)}), InputError);
  EXPECT_THROW(makeRoute(map, {}), InputError);
  EXPECT_THROW(makeRoute(map, {lane(11), 9999}), InputError);
}

TEST_F(RoutesOnIntersection, MatchingFunctionKeepsTheSameDecisions) {
  const Route left = makeRoute(map, {lane(11), lane(114)}, 90.0);
  const Route straight = makeRoute(map, {lane(11), lane(113)}, 90.0);
  // Later the agent is in the box on the left-turn connector.
  const Route inside_left = makeRoute(map, {lane(114), lane(42)}, 3.0);
  EXPECT_TRUE(routeContinues(inside_left, left));
  EXPECT_FALSE(routeContinues(inside_left, straight));
  // Still on the approach, with a longer view: compatible with both shorter routes' decisions.
  const Route longer_left = makeRoute(map, {lane(11), lane(114), lane(42)}, 95.0);
  EXPECT_TRUE(routeContinues(longer_left, left));
  EXPECT_FALSE(routeContinues(longer_left, straight));
  // A route starting on a lane the old one never reaches is no continuation.
  const Route elsewhere = makeRoute(map, {lane(41), lane(142)}, 95.0);
  EXPECT_FALSE(routeContinues(elsewhere, left));
}

TEST_F(RoutesOnIntersection, SearchFromMatchesRemovesDuplicates) {
  const std::vector<LaneMatch> matches{{lane(11), 90.0, 0.0, 0.0, true}, {lane(11), 91.0, 0.0, 0.0, true}};
  const RouteSet rs = searchRoutes(map, matches);
  EXPECT_EQ(rs.routes.size(), 3u);
}

TEST(Routes, MaxRoutesTruncatesTheSearchAndSaysSo) {
  const Map map = loadBuiltinMap("intersection4");
  RouteSearchOptions opt;
  opt.max_routes = 2;
  const RouteSet rs = searchRoutes(map, *map.find(11), 90.0, opt);
  EXPECT_EQ(rs.routes.size(), 2u);
  EXPECT_TRUE(rs.truncated);
}
