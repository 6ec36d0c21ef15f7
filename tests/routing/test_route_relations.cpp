// Route relations and conflict areas on the built-in 4-way intersection (drawing in
// test_routes.cpp) and on tiny crossings built in code for the rule cases.

#include "interplay/map/json_map.hpp"
#include "interplay/map/map_builder.hpp"
#include "interplay/routing/route_relations.hpp"

#include <gtest/gtest.h>

using namespace interplay;

namespace {

class RelationsOnIntersection : public ::testing::Test {
 protected:
  Map map = loadBuiltinMap("intersection4");
  Route route(std::vector<LaneId> ids, double start_s = 90.0) const {
    std::vector<LaneIndex> lanes;
    for (LaneId id : ids) lanes.push_back(*map.find(id));
    return makeRoute(map, lanes, start_s);
  }
};

int count(const RouteRelation& rel, RelationKind kind) {
  int n = 0;
  for (const auto& p : rel.parts) n += p.kind == kind;
  for (const auto& c : rel.conflicts) n += c.kind == kind;
  return n;
}

}  // namespace

TEST_F(RelationsOnIntersection, MinorLeftTurnCrossesMainRoadAndYields) {
  const Route v0 = route({11, 114, 42});  // south approach, left turn
  const Route v1 = route({41, 142, 22});  // main road from the west, straight
  const RouteRelation rel = relateRoutes(map, v0, v1);
  ASSERT_EQ(rel.conflicts.size(), 1u);
  const ConflictArea& c = rel.conflicts[0];
  EXPECT_EQ(c.kind, RelationKind::Crossing);
  EXPECT_EQ(c.priority, ConflictPriority::B);
  EXPECT_EQ(c.source, PrioritySource::MapRule);
  EXPECT_EQ(c.rule_id, 901);
  EXPECT_EQ(map.lane(c.a_lane).id, 114);
  EXPECT_EQ(map.lane(c.b_lane).id, 142);
  // V1's lane spans y in [-3.5, 0]; V0 enters it soon after entering the box (route s = 100).
  EXPECT_GT(c.a_entry_s_m, 100.0);
  EXPECT_LT(c.a_entry_s_m, c.a_exit_s_m);
  EXPECT_LT(c.a_exit_s_m, 100.0 + map.lane(*map.find(114)).length());
  EXPECT_GT(c.b_entry_s_m, 100.0);
  EXPECT_LT(c.b_exit_s_m, 116.0);
  EXPECT_TRUE(rel.parts.empty());
  // The same pair seen from the other side.
  const RouteRelation back = relateRoutes(map, v1, v0);
  ASSERT_EQ(back.conflicts.size(), 1u);
  EXPECT_EQ(back.conflicts[0].priority, ConflictPriority::A);
  EXPECT_NEAR(back.conflicts[0].a_entry_s_m, c.b_entry_s_m, 1e-9);
  EXPECT_NEAR(back.conflicts[0].b_exit_s_m, c.a_exit_s_m, 1e-9);
}

TEST_F(RelationsOnIntersection, MinorLeftTurnMergesWithMainRoadFromTheEast) {
  const Route v0 = route({11, 114, 42});
  const Route v1 = route({21, 124, 42});
  const RouteRelation rel = relateRoutes(map, v0, v1);
  ASSERT_EQ(rel.conflicts.size(), 1u);
  const ConflictArea& c = rel.conflicts[0];
  EXPECT_EQ(c.kind, RelationKind::Merging);
  EXPECT_EQ(c.priority, ConflictPriority::B);
  // The merge area ends where both routes enter lane 42.
  EXPECT_NEAR(c.a_exit_s_m, v0.lane_start_s_m[2], 1e-6);
  EXPECT_NEAR(c.b_exit_s_m, v1.lane_start_s_m[2], 1e-6);
  EXPECT_LT(c.a_entry_s_m, c.a_exit_s_m);
  ASSERT_EQ(count(rel, RelationKind::Identical), 1);
  EXPECT_NEAR(rel.parts[0].a_begin_s_m, v0.lane_start_s_m[2], 1e-6);
}

TEST_F(RelationsOnIntersection, TwoMinorApproachesNegotiateFirstComeFirstServed) {
  const RouteRelation rel = relateRoutes(map, route({11, 114, 42}), route({31, 131, 12}));
  ASSERT_EQ(rel.conflicts.size(), 1u);
  EXPECT_EQ(rel.conflicts[0].kind, RelationKind::Crossing);
  EXPECT_EQ(rel.conflicts[0].priority, ConflictPriority::None);
  EXPECT_EQ(rel.conflicts[0].source, PrioritySource::Default);
}

TEST_F(RelationsOnIntersection, OppositeStraightMovementsDoNotConflict) {
  const RouteRelation rel = relateRoutes(map, route({41, 142, 22}), route({21, 124, 42}));
  EXPECT_TRUE(rel.conflicts.empty());
  EXPECT_TRUE(rel.parts.empty());
}

TEST_F(RelationsOnIntersection, SameApproachSplitsIntoDivergingPart) {
  const Route straight = route({41, 142, 22});
  const Route left = route({41, 143, 32});
  const RouteRelation rel = relateRoutes(map, straight, left);
  EXPECT_TRUE(rel.conflicts.empty());
  ASSERT_EQ(rel.parts.size(), 2u);
  EXPECT_EQ(rel.parts[0].kind, RelationKind::Identical);
  EXPECT_NEAR(rel.parts[0].a_end_s_m, straight.lane_start_s_m[1], 1e-6);
  EXPECT_EQ(rel.parts[1].kind, RelationKind::Diverging);
  EXPECT_NEAR(rel.parts[1].a_begin_s_m, straight.lane_start_s_m[1], 1e-6);
  EXPECT_GT(rel.parts[1].a_end_s_m, rel.parts[1].a_begin_s_m);
}

TEST_F(RelationsOnIntersection, IdenticalRoutesAreOneIdenticalPart) {
  const Route r = route({41, 142, 22});
  const RouteRelation rel = relateRoutes(map, r, r);
  EXPECT_TRUE(rel.conflicts.empty());
  ASSERT_EQ(rel.parts.size(), 1u);
  EXPECT_EQ(rel.parts[0].kind, RelationKind::Identical);
  EXPECT_NEAR(rel.parts[0].a_end_s_m, r.length(), 1e-9);
}

TEST_F(RelationsOnIntersection, MainRoadLeftTurnGivesWayToOncomingTraffic) {
  // Both lanes are priority lanes of the same element; the left turn yields to the oncoming car.
  const RouteRelation rel = relateRoutes(map, route({41, 143, 32}), route({21, 124, 42}));
  ASSERT_EQ(rel.conflicts.size(), 1u);
  EXPECT_EQ(rel.conflicts[0].kind, RelationKind::Crossing);
  EXPECT_EQ(rel.conflicts[0].priority, ConflictPriority::B);
  EXPECT_EQ(rel.conflicts[0].source, PrioritySource::TurnRule);
  // Opposite left turns that overlap are still negotiated.
  const RouteRelation lefts = relateRoutes(map, route({41, 143, 32}), route({21, 121, 12}));
  for (const ConflictArea& c : lefts.conflicts) EXPECT_NE(c.source, PrioritySource::TurnRule);
}

TEST_F(RelationsOnIntersection, RuleIsFoundBehindARouteStartingInsideTheBox) {
  // V0 already past its yield line, inside the box: its approach lane is no longer on the route.
  const Route v0 = route({114, 42}, 2.0);
  const RouteRelation rel = relateRoutes(map, v0, route({41, 142, 22}));
  ASSERT_EQ(rel.conflicts.size(), 1u);
  EXPECT_EQ(rel.conflicts[0].priority, ConflictPriority::B);
}

namespace {

// One eastbound lane (1) crossed by one northbound lane (5) at x = 15, both 3.5 m wide.
Map crossing(DefaultRightOfWay rule, std::vector<LaneRuleSpec> rules1, std::vector<LaneRuleSpec> rules5) {
  MapBuildOptions opt;
  opt.default_rule = rule;
  MapBuilder b("crossing", opt);
  LaneSpec l1, l5;
  l1.id = 1;
  l1.left = {{0, 1.75}, {30, 1.75}};
  l1.right = {{0, -1.75}, {30, -1.75}};
  l1.rules = std::move(rules1);
  l5.id = 5;
  l5.left = {{13.25, -20}, {13.25, 20}};
  l5.right = {{16.75, -20}, {16.75, 20}};
  l5.rules = std::move(rules5);
  b.addLane(l1);
  b.addLane(l5);
  return b.build();
}

ConflictArea onlyConflict(const Map& map) {
  const Route a = makeRoute(map, {*map.find(1)}), b = makeRoute(map, {*map.find(5)});
  const RouteRelation rel = relateRoutes(map, a, b);
  EXPECT_EQ(rel.conflicts.size(), 1u);
  return rel.conflicts.empty() ? ConflictArea{} : rel.conflicts[0];
}

}  // namespace

TEST(RouteRelations, RightBeforeLeftGivesPriorityToTheAgentFromTheRight) {
  // Eastbound lane 1 sees northbound lane 5 arrive from its right (the south).
  const ConflictArea c = onlyConflict(crossing(DefaultRightOfWay::RightBeforeLeft, {}, {}));
  EXPECT_EQ(c.priority, ConflictPriority::B);
  EXPECT_EQ(c.source, PrioritySource::Default);
  EXPECT_NEAR(c.a_entry_s_m, 13.25, 0.02);
  EXPECT_NEAR(c.a_exit_s_m, 16.75, 0.02);
  EXPECT_NEAR(c.b_entry_s_m, 18.25, 0.02);
  EXPECT_NEAR(c.b_exit_s_m, 21.75, 0.02);
}

TEST(RouteRelations, FirstComeFirstServedLeavesTheOrderOpen) {
  const ConflictArea c = onlyConflict(crossing(DefaultRightOfWay::FirstComeFirstServed, {}, {}));
  EXPECT_EQ(c.priority, ConflictPriority::None);
  EXPECT_EQ(c.source, PrioritySource::Default);
}

TEST(RouteRelations, AllWayStopIsNegotiated) {
  const LaneRuleSpec aws{50, RuleKind::AllWayStop, RuleRole::Yield, {}, 0, std::nullopt};
  const ConflictArea c = onlyConflict(crossing(DefaultRightOfWay::RightBeforeLeft, {aws}, {aws}));
  EXPECT_EQ(c.priority, ConflictPriority::None);
  EXPECT_EQ(c.source, PrioritySource::AllWayStop);
  EXPECT_EQ(c.rule_id, 50);
}

TEST(RouteRelations, YieldAgainstAnUnregulatedLaneLoses) {
  const LaneRuleSpec yield{60, RuleKind::RightOfWay, RuleRole::Yield, {}, 0, std::nullopt};
  const ConflictArea c = onlyConflict(crossing(DefaultRightOfWay::RightBeforeLeft, {}, {yield}));
  EXPECT_EQ(c.priority, ConflictPriority::A);
  EXPECT_EQ(c.source, PrioritySource::MapRule);
  EXPECT_EQ(c.rule_id, 60);
}

TEST(RouteRelations, StopSignAgainstAnUnregulatedLaneLosesAndTwoStopSignsAreNegotiated) {
  const LaneRuleSpec sign{90, RuleKind::StopSign, RuleRole::Yield, {}, 0, std::nullopt};
  const ConflictArea c = onlyConflict(crossing(DefaultRightOfWay::RightBeforeLeft, {sign}, {}));
  EXPECT_EQ(c.priority, ConflictPriority::B);
  EXPECT_EQ(c.source, PrioritySource::MapRule);
  EXPECT_EQ(c.rule_id, 90);
  // Two stop-sign approaches (a two-way stop seen from both stopped sides): the map's default.
  const LaneRuleSpec other{91, RuleKind::StopSign, RuleRole::Yield, {}, 0, std::nullopt};
  const ConflictArea both = onlyConflict(crossing(DefaultRightOfWay::FirstComeFirstServed, {sign}, {other}));
  EXPECT_EQ(both.priority, ConflictPriority::None);
  EXPECT_EQ(both.source, PrioritySource::Default);
}

TEST(RouteRelations, SharedRightOfWayElementDecides) {
  const LaneRuleSpec pri{70, RuleKind::RightOfWay, RuleRole::Priority, {}, 0, std::nullopt};
  const LaneRuleSpec yld{70, RuleKind::RightOfWay, RuleRole::Yield, {}, 0, std::nullopt};
  const ConflictArea c = onlyConflict(crossing(DefaultRightOfWay::RightBeforeLeft, {yld}, {pri}));
  EXPECT_EQ(c.priority, ConflictPriority::B);
  EXPECT_EQ(c.rule_id, 70);
}

TEST(RouteRelations, TrafficLightsAreNegotiatedBecauseTheirStateIsUnknown) {
  const LaneRuleSpec tl{80, RuleKind::TrafficLight, RuleRole::Yield, {}, 0, std::nullopt};
  const ConflictArea c = onlyConflict(crossing(DefaultRightOfWay::RightBeforeLeft, {tl}, {}));
  EXPECT_EQ(c.priority, ConflictPriority::None);
  EXPECT_EQ(c.source, PrioritySource::TrafficLight);
}
