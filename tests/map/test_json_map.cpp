#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include "interplay/error.hpp"
#include "interplay/map/json_map.hpp"

namespace interplay {
namespace {

using ::testing::HasSubstr;

// Lane 1 runs east from (0,0) to (10,0); lane 2 continues to (20,0); lane 3 branches off at (10,0),
// 2 m straight then a left quarter circle of radius 10 around (12,10):
//
//                 3
//                 |
//              .-'
//   1 ----> 2 ---->
constexpr const char* kTinyMap = R"({
  "format": "interplay-map", "version": 1, "name": "tiny",
  "lanes": [
    {"id": 1, "successors": [2, 3], "centerline": [[0, 0], [10, 0]], "width_m": 3.5},
    {"id": 2, "centerline": [[10, 0], [20, 0]], "width_m": 3.5},
    {"id": 3, "width_m": 3, "centerline": [
      {"line": [[10, 0], [12, 0]]},
      {"arc": {"center": [12, 10], "radius": 10, "from_deg": -90, "to_deg": 0}}]}
  ]
})";

const Lane& laneById(const Map& map, LaneId id) {
  const auto index = map.find(id);
  if (!index) throw InputError("test map has no lane " + std::to_string(id));
  return map.lane(*index);
}

std::set<LaneId> ids(const Map& map, const std::vector<LaneIndex>& indices) {
  std::set<LaneId> out;
  for (LaneIndex i : indices) out.insert(map.lane(i).id);
  return out;
}

double headingChange(const Lane& lane) {
  return wrapAngle(lane.centerline.headingAt(lane.length()) - lane.centerline.headingAt(0.0));
}

const LaneRule* ruleOf(const Lane& lane, std::int64_t rule_id) {
  for (const LaneRule& rule : lane.rules)
    if (rule.source_id == rule_id) return &rule;
  return nullptr;
}

/// A one-lane map with `lane` as its lane and `rest` appended to the top level.
std::string oneLane(const std::string& lane, const std::string& rest = "") {
  return R"({"format": "interplay-map", "version": 1, "lanes": [)" + lane + "]" + rest + "}";
}

constexpr const char* kGoodLane = R"({"id": 7, "centerline": [[0, 0], [10, 0]], "width_m": 3.5})";

/// Parses `text` as "bad.json" and returns the MapError message; fails the test when nothing throws.
std::string mapErrorOf(const std::string& text) {
  try {
    (void)parseJsonMap(text, "bad.json");
  } catch (const MapError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no MapError for:\n" << text;
  return {};
}

/// Expects the lane to yield under `rule_id` with its yield line within 1 m of its end.
void expectYieldLine(const Map& map, LaneId lane_id, std::int64_t rule_id) {
  SCOPED_TRACE("lane " + std::to_string(lane_id));
  const Lane& lane = laneById(map, lane_id);
  const LaneRule* rule = ruleOf(lane, rule_id);
  ASSERT_NE(rule, nullptr);
  EXPECT_EQ(rule->kind, RuleKind::RightOfWay);
  EXPECT_EQ(rule->role, RuleRole::Yield);
  ASSERT_TRUE(rule->stop_s_m.has_value());
  EXPECT_NEAR(*rule->stop_s_m, lane.length(), 1.0);
  ASSERT_EQ(lane.stop_lines.size(), 1u);
  EXPECT_FALSE(lane.stop_lines[0].must_stop);
}

TEST(JsonMap, LoadsTinyMapWithSuccessorsWidthsAndLengths) {
  const Map map = parseJsonMap(kTinyMap, "tiny.json");
  ASSERT_EQ(map.size(), 3u);
  EXPECT_TRUE(map.diagnostics().warnings.empty());
  EXPECT_TRUE(map.diagnostics().errors.empty());
  EXPECT_EQ(map.source(), "tiny.json");

  const Lane& one = laneById(map, 1);
  const Lane& two = laneById(map, 2);
  const Lane& three = laneById(map, 3);
  EXPECT_EQ(ids(map, one.successors), (std::set<LaneId>{2, 3}));
  EXPECT_TRUE(one.predecessors.empty());
  EXPECT_EQ(ids(map, two.predecessors), (std::set<LaneId>{1}));
  EXPECT_EQ(ids(map, three.predecessors), (std::set<LaneId>{1}));
  EXPECT_TRUE(two.successors.empty());
  EXPECT_EQ(ids(map, map.entryLanes()), (std::set<LaneId>{1}));

  EXPECT_NEAR(one.length(), 10.0, 1e-9);
  EXPECT_NEAR(two.length(), 10.0, 1e-9);
  EXPECT_NEAR(one.widthAt(5.0), 3.5, 1e-9);
  EXPECT_NEAR(three.widthAt(0.0), 3.0, 1e-9);
  EXPECT_NEAR(three.widthAt(three.length()), 3.0, 1e-9);
  EXPECT_NEAR(three.widthAt(0.5 * three.length()), 3.0, 0.02);
  EXPECT_EQ(one.subtype, "road");
}

TEST(JsonMap, ArcPieceHasCurvatureOneOverRadius) {
  const Map map = parseJsonMap(kTinyMap, "tiny.json");
  const Lane& three = laneById(map, 3);
  const double arc_length = 10.0 * std::numbers::pi / 2.0;
  EXPECT_NEAR(three.length(), 2.0 + arc_length, 0.02);
  EXPECT_NEAR(three.centerline.curvatureAt(2.0 + 0.5 * arc_length), 0.1, 0.002);
  // The builder's centreline is made of chords, so its end heading lags the arc's by half a chord.
  EXPECT_NEAR(headingChange(three), std::numbers::pi / 2.0, 0.06);
  EXPECT_NEAR((three.centerline.back() - Vec2(22.0, 10.0)).norm(), 0.0, 1e-9);
}

TEST(JsonMap, ClockwiseArcWhenToIsBelowFrom) {
  const Map map = parseJsonMap(oneLane(R"({"id": 1, "width_m": 2, "centerline": [
      {"arc": {"center": [0, 0], "radius": 20, "from_deg": 90, "to_deg": 0}}]})"),
                               "cw.json");
  const Lane& lane = laneById(map, 1);
  EXPECT_NEAR(lane.centerline.curvatureAt(0.5 * lane.length()), -0.05, 0.001);
  EXPECT_NEAR(headingChange(lane), -std::numbers::pi / 2.0, 0.06);
  // Sampled finely enough that every chord stays within 2.5 cm of the circle (1 m spacing).
  for (const Vec2& p : lane.centerline.points()) EXPECT_NEAR(p.norm(), 20.0, 0.025);
  EXPECT_NEAR((lane.centerline.front() - Vec2(0.0, 20.0)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((lane.centerline.back() - Vec2(20.0, 0.0)).norm(), 0.0, 1e-9);
}

TEST(JsonMap, CornerOfAPointPathKeepsBothBoundsBesideIt) {
  const Map map = parseJsonMap(
      oneLane(R"({"id": 1, "width_m": 4, "centerline": [[0, 0], [10, 0], [10, 10]]})"), "c.json");
  const Lane& lane = laneById(map, 1);
  // Mitred offsets: the bounds run parallel to both legs, 2 m away (checked away from the corner,
  // which the builder's resampling may cut).
  for (const Vec2& on_left : {Vec2(1.0, 2.0), Vec2(6.0, 2.0), Vec2(8.0, 4.0), Vec2(8.0, 9.0)})
    EXPECT_LT(lane.left.project(on_left).distance_m, 1e-9) << on_left.transpose();
  for (const Vec2& on_right : {Vec2(1.0, -2.0), Vec2(10.0, -2.0), Vec2(12.0, 0.0), Vec2(12.0, 9.0)})
    EXPECT_LT(lane.right.project(on_right).distance_m, 1e-9) << on_right.transpose();
  EXPECT_NEAR(lane.widthAt(0.0), 4.0, 1e-9);
  EXPECT_NEAR(lane.widthAt(lane.length()), 4.0, 1e-9);
  EXPECT_NEAR(headingChange(lane), std::numbers::pi / 2.0, 1e-9);
}

TEST(JsonMap, LaneFromLeftAndRightBounds) {
  const Map map = parseJsonMap(oneLane(R"({"id": 5, "subtype": "highway", "speed_limit_mps": 20,
                  "left": [[0, 2], [30, 2]], "right": [[0, -1], [30, -1]]})"),
                               "bounds.json");
  const Lane& lane = laneById(map, 5);
  EXPECT_NEAR(lane.length(), 30.0, 1e-9);
  EXPECT_NEAR(lane.widthAt(15.0), 3.0, 1e-9);
  EXPECT_NEAR(lane.centerline.pointAt(0.0).y(), 0.5, 1e-9);
  EXPECT_EQ(lane.subtype, "highway");
  EXPECT_DOUBLE_EQ(lane.speed_limit_mps, 20.0);
  EXPECT_TRUE(lane.speed_limit_from_map);
  EXPECT_TRUE(map.diagnostics().warnings.empty());
}

TEST(JsonMap, TopLevelDefaultsReachTheMap) {
  const Map map = parseJsonMap(
      oneLane(kGoodLane, R"(, "default_speed_limit_mps": 8.5, "default_right_of_way": "right_before_left")"),
      "defaults.json");
  EXPECT_DOUBLE_EQ(map.lane(0).speed_limit_mps, 8.5);
  EXPECT_FALSE(map.lane(0).speed_limit_from_map);
  EXPECT_EQ(map.defaultRightOfWay(), DefaultRightOfWay::RightBeforeLeft);
  const Map plain = parseJsonMap(oneLane(kGoodLane), "plain.json");
  EXPECT_EQ(plain.defaultRightOfWay(), DefaultRightOfWay::FirstComeFirstServed);
  EXPECT_NEAR(plain.lane(0).speed_limit_mps, 50.0 / 3.6, 1e-9);
}

TEST(JsonMap, ConnectivityIsExplicitUnlessDerivationIsAsked) {
  const std::string lanes = R"({"format": "interplay-map", "version": 1, %DERIVE% "lanes": [
      {"id": 1, "centerline": [[0, 0], [10, 0]], "width_m": 3.5},
      {"id": 2, "centerline": [[10, 0], [20, 0]], "width_m": 3.5}]})";
  auto with = [&](const std::string& derive) {
    std::string text = lanes;
    text.replace(text.find("%DERIVE%"), 8, derive);
    return parseJsonMap(text, "derive.json");
  };
  EXPECT_TRUE(with("").lane(0).successors.empty());
  const Map derived = with(R"("derive_successors": true,)");
  EXPECT_EQ(ids(derived, derived.lane(*derived.find(1)).successors), (std::set<LaneId>{2}));
}

TEST(JsonMap, RulesBecomeLaneRolesWithStopLines) {
  const Map map = parseJsonMap(R"({"format": "interplay-map", "version": 1,
    "lanes": [
      {"id": 1, "centerline": [[-30, 0], [-5, 0]], "width_m": 3.5},
      {"id": 2, "centerline": [[0, -30], [0, -5]], "width_m": 3.5},
      {"id": 3, "centerline": [[30, 0], [5, 0]], "width_m": 3.5},
      {"id": 4, "centerline": [[0, 30], [0, 5]], "width_m": 3.5}],
    "rules": [
      {"id": 900, "type": "right_of_way", "priority": [1], "yield": [2],
       "stop_lines": {"2": "end"}},
      {"id": 901, "type": "right_of_way", "priority": [1], "yield": [4],
       "stop_lines": {"4": {"line": [[-2, 10], [2, 10]], "must_stop": true}}},
      {"id": 902, "type": "all_way_stop", "lanes": [1, 3],
       "stop_lines": {"1": {"line": [[-8, -2], [-8, 2]]}}}]
  })",
                               "rules.json");
  EXPECT_TRUE(map.diagnostics().warnings.empty());
  const Lane& one = laneById(map, 1);
  const Lane& two = laneById(map, 2);
  const Lane& three = laneById(map, 3);
  const Lane& four = laneById(map, 4);

  const LaneRule* yield = ruleOf(two, 900);
  ASSERT_NE(yield, nullptr);
  EXPECT_EQ(yield->kind, RuleKind::RightOfWay);
  EXPECT_EQ(yield->role, RuleRole::Yield);
  ASSERT_TRUE(yield->stop_s_m.has_value());
  EXPECT_NEAR(*yield->stop_s_m, two.length() - 0.5, 0.01);
  ASSERT_EQ(two.stop_lines.size(), 1u);
  EXPECT_FALSE(two.stop_lines[0].must_stop);

  const LaneRule* priority = ruleOf(one, 900);
  ASSERT_NE(priority, nullptr);
  EXPECT_EQ(priority->role, RuleRole::Priority);

  const LaneRule* stop_sign = ruleOf(four, 901);
  ASSERT_NE(stop_sign, nullptr);
  ASSERT_TRUE(stop_sign->stop_s_m.has_value());
  EXPECT_NEAR(*stop_sign->stop_s_m, 20.0, 1e-6);
  ASSERT_EQ(four.stop_lines.size(), 1u);
  EXPECT_TRUE(four.stop_lines[0].must_stop);

  const LaneRule* all_way_given = ruleOf(one, 902);
  const LaneRule* all_way_end = ruleOf(three, 902);
  ASSERT_NE(all_way_given, nullptr);
  ASSERT_NE(all_way_end, nullptr);
  EXPECT_EQ(all_way_end->kind, RuleKind::AllWayStop);
  ASSERT_TRUE(all_way_given->stop_s_m && all_way_end->stop_s_m);
  EXPECT_NEAR(*all_way_given->stop_s_m, 22.0, 1e-6);
  EXPECT_NEAR(*all_way_end->stop_s_m, three.length() - 0.5, 0.01);
  ASSERT_EQ(three.stop_lines.size(), 1u);
  EXPECT_TRUE(three.stop_lines[0].must_stop);
}

TEST(JsonMap, FreeStopLinesAttachToTheLanesTheyCross) {
  const Map map = parseJsonMap(
      oneLane(kGoodLane, R"(, "stop_lines": [{"id": 50, "line": [[4, -3], [4, 3]], "must_stop": false}])"),
      "free.json");
  ASSERT_EQ(map.lane(0).stop_lines.size(), 1u);
  EXPECT_NEAR(map.lane(0).stop_lines[0].s_m, 4.0, 1e-6);
  EXPECT_EQ(map.lane(0).stop_lines[0].source_id, 50);
  EXPECT_FALSE(map.lane(0).stop_lines[0].must_stop);
}

TEST(JsonMap, LoadsFromFileAndNamesAnUnreadableOne) {
  const auto path = std::filesystem::temp_directory_path() / "interplay_test_json_map_tiny.json";
  {
    std::ofstream file(path);
    file << kTinyMap;
  }
  const Map map = loadJsonMap(path.string());
  EXPECT_EQ(map.size(), 3u);
  EXPECT_EQ(map.source(), path.string());
  std::filesystem::remove(path);
  try {
    (void)loadJsonMap("/nonexistent/nowhere.json");
    ADD_FAILURE() << "no MapError";
  } catch (const MapError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/nowhere.json"));
  }
}

TEST(JsonMap, RejectsInvalidJsonWithItsPosition) {
  const std::string message = mapErrorOf("{\"format\": \"interplay-map\",\n \"version\": 1,\n \"lanes\": [}");
  EXPECT_THAT(message, HasSubstr("bad.json"));
  EXPECT_THAT(message, HasSubstr("not valid JSON"));
  EXPECT_THAT(message, HasSubstr("line 3"));
}

TEST(JsonMap, RejectsWrongOrMissingFormat) {
  EXPECT_THAT(mapErrorOf(R"({"format": "lanelet2", "version": 1, "lanes": []})"),
              HasSubstr("bad.json: not an interplay map"));
  EXPECT_THAT(mapErrorOf(R"({"version": 1, "lanes": []})"), HasSubstr("'format'"));
  EXPECT_THAT(mapErrorOf(R"([1, 2])"), HasSubstr("bad.json: the map must be an object"));
  EXPECT_THAT(mapErrorOf(R"({"format": "interplay-map", "version": 2, "lanes": []})"),
              HasSubstr("unsupported version 2"));
}

TEST(JsonMap, RejectsMissingOrEmptyLanes) {
  const std::string missing = mapErrorOf(R"({"format": "interplay-map", "version": 1})");
  EXPECT_THAT(missing, HasSubstr("bad.json"));
  EXPECT_THAT(missing, HasSubstr("'lanes'"));
  EXPECT_THAT(mapErrorOf(oneLane("")), HasSubstr("'lanes' is empty"));
}

TEST(JsonMap, RejectsUnknownKeysNamingKeyAndLocation) {
  const std::string top = mapErrorOf(oneLane(kGoodLane, R"(, "rulez": [])"));
  EXPECT_THAT(top, HasSubstr("bad.json"));
  EXPECT_THAT(top, HasSubstr("unknown key 'rulez'"));
  EXPECT_THAT(top, HasSubstr("(at /rulez)"));

  const std::string lane = mapErrorOf(oneLane(R"({"id": 7, "centerline": [[0, 0], [9, 0]], "widht_m": 3})"));
  EXPECT_THAT(lane, HasSubstr("bad.json: lane 7: unknown key 'widht_m'"));
  EXPECT_THAT(lane, HasSubstr("/lanes/0/widht_m"));

  const std::string arc =
      mapErrorOf(oneLane(R"({"id": 8, "width_m": 3, "centerline": [{"line": [[0, -5], [5, -5]]},
      {"arc": {"center": [5, 0], "radious": 5, "from_deg": -90, "to_deg": 0}}]})"));
  EXPECT_THAT(arc, HasSubstr("lane 8"));
  EXPECT_THAT(arc, HasSubstr("'radious'"));
  EXPECT_THAT(arc, HasSubstr("/lanes/0/centerline/1/arc/radious"));

  const std::string piece =
      mapErrorOf(oneLane(R"({"id": 8, "width_m": 3, "centerline": [{"lines": [[0, 0], [5, 0]]}]})"));
  EXPECT_THAT(piece, HasSubstr("'lines'"));

  const std::string rule = mapErrorOf(
      oneLane(kGoodLane, R"(, "rules": [{"id": 900, "type": "all_way_stop", "lanes": [7], "prio": []}])"));
  EXPECT_THAT(rule, HasSubstr("rule 900"));
  EXPECT_THAT(rule, HasSubstr("'prio'"));
  EXPECT_THAT(rule, HasSubstr("/rules/0/prio"));

  const std::string stop = mapErrorOf(
      oneLane(kGoodLane, R"(, "stop_lines": [{"id": 3, "line": [[1, -2], [1, 2]], "must-stop": true}])"));
  EXPECT_THAT(stop, HasSubstr("'must-stop'"));
}

TEST(JsonMap, RejectsRepeatedKeys) {
  const std::string message =
      mapErrorOf(oneLane(R"({"id": 7, "centerline": [[0, 0], [9, 0]], "width_m": 3, "width_m": 4})"));
  EXPECT_THAT(message, HasSubstr("bad.json"));
  EXPECT_THAT(message, HasSubstr("duplicate key 'width_m'"));
  EXPECT_THAT(message, HasSubstr("/lanes/0/width_m"));
}

TEST(JsonMap, RejectsLaneWithoutOrWithBothGeometries) {
  const std::string none = mapErrorOf(oneLane(R"({"id": 7, "successors": []})"));
  EXPECT_THAT(none, HasSubstr("bad.json: lane 7:"));
  EXPECT_THAT(none, HasSubstr("needs geometry"));
  const std::string both = mapErrorOf(oneLane(
      R"({"id": 7, "centerline": [[0, 0], [9, 0]], "width_m": 3, "left": [[0, 1], [9, 1]], "right": [[0, -1], [9, -1]]})"));
  EXPECT_THAT(both, HasSubstr("lane 7"));
  EXPECT_THAT(both, HasSubstr("not both"));
  EXPECT_THAT(mapErrorOf(oneLane(R"({"id": 7, "centerline": [[0, 0], [9, 0]]})")), HasSubstr("'width_m'"));
  EXPECT_THAT(mapErrorOf(oneLane(R"({"id": 7, "left": [[0, 1], [9, 1]]})")), HasSubstr("'right'"));
}

TEST(JsonMap, RejectsPathsWithFewerThanTwoPoints) {
  const std::string one = mapErrorOf(oneLane(R"({"id": 7, "centerline": [[0, 0]], "width_m": 3})"));
  EXPECT_THAT(one, HasSubstr("bad.json: lane 7"));
  EXPECT_THAT(one, HasSubstr("at least 2"));
  EXPECT_THAT(mapErrorOf(oneLane(R"({"id": 7, "centerline": [[1, 1], [1, 1]], "width_m": 3})")),
              HasSubstr("at least 2 distinct points"));
  EXPECT_THAT(mapErrorOf(oneLane(R"({"id": 7, "centerline": [], "width_m": 3})")), HasSubstr("lane 7"));
  EXPECT_THAT(mapErrorOf(oneLane(R"({"id": 7, "left": [[0, 1], [9, 1]], "right": [[0, -1]]})")),
              HasSubstr("/lanes/0/right"));
  EXPECT_THAT(mapErrorOf(oneLane(R"({"id": 7, "centerline": [[0, 0], [9, 0, 1]], "width_m": 3})")),
              HasSubstr("[x, y]"));
}

TEST(JsonMap, RejectsNonFiniteNumbers) {
  const std::string message =
      mapErrorOf(oneLane(R"({"id": 7, "centerline": [[0, 0], [1e999, 0]], "width_m": 3})"));
  EXPECT_THAT(message, HasSubstr("bad.json"));
  EXPECT_THAT(message, HasSubstr("finite"));
  EXPECT_THAT(message, HasSubstr("line 1"));
}

TEST(JsonMap, RejectsDuplicateLaneIds) {
  const std::string message = mapErrorOf(oneLane(std::string(kGoodLane) + ", " + kGoodLane));
  EXPECT_THAT(message, HasSubstr("bad.json: lane 7"));
  EXPECT_THAT(message, HasSubstr("duplicate lane id 7"));
  EXPECT_THAT(message, HasSubstr("/lanes/1/id"));
}

TEST(JsonMap, RejectsReferencesToUnknownLanes) {
  const std::string successor =
      mapErrorOf(oneLane(R"({"id": 7, "successors": [99], "centerline": [[0, 0], [9, 0]], "width_m": 3})"));
  EXPECT_THAT(successor, HasSubstr("bad.json: lane 7"));
  EXPECT_THAT(successor, HasSubstr("successor 99"));

  const std::string rule = mapErrorOf(oneLane(
      kGoodLane, R"(, "rules": [{"id": 900, "type": "right_of_way", "priority": [7], "yield": [99]}])"));
  EXPECT_THAT(rule, HasSubstr("bad.json: rule 900"));
  EXPECT_THAT(rule, HasSubstr("lane 99"));

  const std::string stop_line =
      mapErrorOf(oneLane(kGoodLane, R"(, "rules": [{"id": 900, "type": "all_way_stop", "lanes": [7, 7]}])"));
  EXPECT_THAT(stop_line, HasSubstr("rule 900"));
  EXPECT_THAT(stop_line, HasSubstr("twice"));
}

TEST(JsonMap, RejectsBadRules) {
  const std::string two_lanes = R"({"id": 8, "centerline": [[0, 5], [9, 5]], "width_m": 3})";
  const std::string lanes = std::string(kGoodLane) + ", " + two_lanes;
  EXPECT_THAT(mapErrorOf(oneLane(lanes, R"(, "rules": [{"id": 900, "type": "stop_sign", "lanes": [7]}])")),
              HasSubstr("unknown rule type 'stop_sign'"));
  EXPECT_THAT(mapErrorOf(oneLane(lanes, R"(, "rules": [{"id": 900, "type": "right_of_way",
                  "priority": [7], "yield": [8], "stop_lines": {"7x": "end"}}])")),
              HasSubstr("'7x'"));
  EXPECT_THAT(mapErrorOf(oneLane(lanes, R"(, "rules": [{"id": 900, "type": "right_of_way",
                  "priority": [7], "yield": [7]}])")),
              HasSubstr("both a priority and a yield lane"));
  EXPECT_THAT(mapErrorOf(oneLane(lanes, R"(, "rules": [{"id": 900, "type": "right_of_way",
                  "priority": [7], "yield": [8], "stop_lines": {"8": "start"}}])")),
              HasSubstr("\"end\""));
  const std::string duplicate = mapErrorOf(oneLane(lanes, R"(, "rules": [
      {"id": 900, "type": "all_way_stop", "lanes": [7, 8]}, {"id": 900, "type": "all_way_stop", "lanes": [7, 8]}])"));
  EXPECT_THAT(duplicate, HasSubstr("duplicate rule id 900"));
  const std::string foreign =
      mapErrorOf(oneLane(lanes + R"(, {"id": 9, "centerline": [[0, 9], [9, 9]], "width_m": 3})",
                         R"(, "rules": [{"id": 900, "type": "right_of_way",
                  "priority": [7], "yield": [8], "stop_lines": {"9": "end"}}])"));
  EXPECT_THAT(foreign, HasSubstr("lane 9 has a stop line but is not part of this rule"));
}

TEST(JsonMap, RejectsNegativeOrZeroWidth) {
  const std::string negative =
      mapErrorOf(oneLane(R"({"id": 7, "centerline": [[0, 0], [9, 0]], "width_m": -3.5})"));
  EXPECT_THAT(negative, HasSubstr("bad.json: lane 7"));
  EXPECT_THAT(negative, HasSubstr("width"));
  EXPECT_THAT(negative, HasSubstr("positive"));
  EXPECT_THAT(mapErrorOf(oneLane(R"({"id": 7, "centerline": [[0, 0], [9, 0]], "width_m": 0})")),
              HasSubstr("/lanes/0/width_m"));
}

TEST(JsonMap, RejectsWrongTypes) {
  EXPECT_THAT(mapErrorOf(oneLane(R"({"id": "seven", "centerline": [[0, 0], [9, 0]], "width_m": 3})")),
              HasSubstr("the lane id must be an integer"));
  EXPECT_THAT(mapErrorOf(oneLane(R"({"id": 7.5, "centerline": [[0, 0], [9, 0]], "width_m": 3})")),
              HasSubstr("integer"));
  EXPECT_THAT(mapErrorOf(oneLane(R"({"id": 7, "centerline": [[0, 0], ["9", 0]], "width_m": 3})")),
              HasSubstr("/lanes/0/centerline/1/0"));
  EXPECT_THAT(mapErrorOf(oneLane(kGoodLane, R"(, "derive_successors": "yes")")), HasSubstr("true or false"));
  EXPECT_THAT(mapErrorOf(oneLane(kGoodLane, R"(, "default_right_of_way": "left_first")")),
              HasSubstr("'left_first'"));
}

TEST(JsonMap, RejectsPiecesThatDoNotJoinAndImpossibleArcs) {
  const std::string gap = mapErrorOf(oneLane(R"({"id": 7, "width_m": 3, "centerline": [
      {"line": [[0, 0], [5, 0]]}, {"line": [[6, 0], [9, 0]]}]})"));
  EXPECT_THAT(gap, HasSubstr("lane 7"));
  EXPECT_THAT(gap, HasSubstr("/lanes/0/centerline/1"));
  EXPECT_THAT(gap, HasSubstr("previous one ends"));
  const std::string tight = mapErrorOf(oneLane(R"({"id": 7, "width_m": 3.5, "centerline": [
      {"arc": {"center": [0, 0], "radius": 1.5, "from_deg": 0, "to_deg": 90}}]})"));
  EXPECT_THAT(tight, HasSubstr("lane 7"));
  EXPECT_THAT(tight, HasSubstr("too wide"));
  EXPECT_THAT(mapErrorOf(oneLane(R"({"id": 7, "width_m": 3, "centerline": [
      {"arc": {"center": [0, 0], "radius": 10, "from_deg": 10, "to_deg": 10}}]})")),
              HasSubstr("sweep"));
  EXPECT_THAT(mapErrorOf(oneLane(R"({"id": 7, "width_m": 3, "centerline": [
      {"arc": {"center": [0, 0], "radius": -10, "from_deg": 0, "to_deg": 10}}]})")),
              HasSubstr("radius must be positive"));
  EXPECT_THAT(
      mapErrorOf(oneLane(R"({"id": 7, "width_m": 3, "centerline": [[0, 0], {"line": [[0, 0], [1, 0]]}]})")),
      HasSubstr("[x, y]"));
}

TEST(JsonMap, DocumentedExampleLoads) {
  std::ifstream file(std::string(INTERPLAY_SOURCE_DIR) + "/docs/map_format.md");
  ASSERT_TRUE(file) << "docs/map_format.md not found";
  const std::string doc((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  const std::size_t begin = doc.find("```json\n");
  ASSERT_NE(begin, std::string::npos);
  const std::size_t end = doc.find("```", begin + 8);
  ASSERT_NE(end, std::string::npos);
  const Map map = parseJsonMap(doc.substr(begin + 8, end - begin - 8), "map_format.md");
  EXPECT_EQ(map.size(), 6u);
  EXPECT_TRUE(map.diagnostics().warnings.empty()) << ::testing::PrintToString(map.diagnostics().warnings);
  EXPECT_TRUE(map.diagnostics().errors.empty()) << ::testing::PrintToString(map.diagnostics().errors);
  EXPECT_EQ(ids(map, laneById(map, 6).predecessors), (std::set<LaneId>{2, 5}));
  expectYieldLine(map, 4, 100);
  for (const Lane& lane : map.lanes())
    for (LaneIndex next : lane.successors)
      EXPECT_LT(std::abs(wrapAngle(lane.centerline.headingAt(lane.length()) -
                                   map.lane(next).centerline.headingAt(0.0))),
                1e-9)
          << lane.id << " -> " << map.lane(next).id;
}

TEST(BuiltinMaps, NamesListTheFourMapsWithIntersectionFirst) {
  const std::vector<std::string> names = builtinMapNames();
  ASSERT_EQ(names.size(), 4u);
  EXPECT_EQ(names.front(), "intersection4");
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()),
            (std::set<std::string>{"intersection4", "tjunction", "roundabout", "grid"}));
}

TEST(BuiltinMaps, UnknownNameThrowsInputErrorListingTheNames) {
  try {
    (void)loadBuiltinMap("crossroads");
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'crossroads'"));
    for (const std::string& name : builtinMapNames()) EXPECT_THAT(e.what(), HasSubstr(name));
  }
  EXPECT_THROW((void)builtinMapJson(""), InputError);
}

TEST(BuiltinMaps, EveryMapLoadsWithoutDiagnostics) {
  for (const std::string& name : builtinMapNames()) {
    SCOPED_TRACE(name);
    const Map map = loadBuiltinMap(name);
    EXPECT_THAT(map.source(), HasSubstr(name));
    EXPECT_TRUE(map.diagnostics().warnings.empty()) << ::testing::PrintToString(map.diagnostics().warnings);
    EXPECT_TRUE(map.diagnostics().errors.empty()) << ::testing::PrintToString(map.diagnostics().errors);
    EXPECT_THAT(std::string(builtinMapJson(name)), HasSubstr("\"name\": \"" + name + "\""));
    for (const Lane& lane : map.lanes()) {
      EXPECT_NEAR(lane.widthAt(0.0), 3.5, 1e-6) << "lane " << lane.id;
      EXPECT_NEAR(lane.widthAt(lane.length()), 3.5, 1e-6) << "lane " << lane.id;
      EXPECT_NEAR(lane.speed_limit_mps, 13.889, 1e-9) << "lane " << lane.id;
    }
  }
}

TEST(BuiltinMaps, EveryConnectionIsTangentContinuous) {
  for (const std::string& name : builtinMapNames()) {
    SCOPED_TRACE(name);
    const Map map = loadBuiltinMap(name);
    for (const Lane& lane : map.lanes()) {
      for (LaneIndex next_index : lane.successors) {
        const Lane& next = map.lane(next_index);
        EXPECT_LT((lane.centerline.back() - next.centerline.front()).norm(), 1e-6)
            << lane.id << " -> " << next.id;
        EXPECT_LT(
            std::abs(wrapAngle(lane.centerline.headingAt(lane.length()) - next.centerline.headingAt(0.0))),
            1e-3)
            << lane.id << " -> " << next.id;
        EXPECT_NEAR(lane.widthAt(lane.length()), next.widthAt(0.0), 1e-6) << lane.id << " -> " << next.id;
      }
    }
  }
}

void expectPriority(const Map& map, LaneId lane_id, std::int64_t rule_id) {
  const LaneRule* rule = ruleOf(laneById(map, lane_id), rule_id);
  ASSERT_NE(rule, nullptr) << "lane " << lane_id << " rule " << rule_id;
  EXPECT_EQ(rule->role, RuleRole::Priority) << "lane " << lane_id;
  EXPECT_FALSE(rule->stop_s_m.has_value()) << "lane " << lane_id;
}

TEST(BuiltinMaps, Intersection4HasArmsConnectorsAndYieldingMinorRoad) {
  const Map map = loadBuiltinMap("intersection4");
  ASSERT_EQ(map.size(), 20u);
  EXPECT_EQ(ids(map, map.entryLanes()), (std::set<LaneId>{11, 21, 31, 41}));
  for (int arm = 1; arm <= 4; ++arm) {
    SCOPED_TRACE("arm " + std::to_string(arm));
    const Lane& in = laneById(map, 10 * arm + 1);
    const Lane& out = laneById(map, 10 * arm + 2);
    EXPECT_NEAR(in.length(), 100.0, 1e-9);
    EXPECT_NEAR(out.length(), 100.0, 1e-9);
    EXPECT_TRUE(out.successors.empty());
    const int right = arm % 4 + 1, straight = (arm + 1) % 4 + 1, left = (arm + 2) % 4 + 1;
    const LaneId right_id = 100 + 10 * arm + right, straight_id = 100 + 10 * arm + straight,
                 left_id = 100 + 10 * arm + left;
    EXPECT_EQ(ids(map, in.successors), (std::set<LaneId>{right_id, straight_id, left_id}));
    struct Movement {
      LaneId connector;
      int to_arm;
      double quarter_turns;  ///< positive = left
    };
    for (const Movement& m : {Movement{right_id, right, -1.0}, Movement{straight_id, straight, 0.0},
                              Movement{left_id, left, 1.0}}) {
      const Lane& lane = laneById(map, m.connector);
      EXPECT_EQ(ids(map, lane.successors), (std::set<LaneId>{10 * m.to_arm + 2})) << m.connector;
      EXPECT_NEAR(headingChange(lane), m.quarter_turns * std::numbers::pi / 2.0, 1e-9) << m.connector;
    }
  }
  expectYieldLine(map, 11, 901);
  expectYieldLine(map, 31, 903);
  for (const std::int64_t rule : {901, 903})
    for (const LaneId lane : {21, 41, 121, 123, 124, 141, 142, 143}) expectPriority(map, lane, rule);
  for (const LaneId lane : {21, 41, 12, 22, 112, 113, 114, 132})
    EXPECT_TRUE(laneById(map, lane).stop_lines.empty()) << lane;
  EXPECT_FALSE(map.overlaps().empty());
}

TEST(BuiltinMaps, TJunctionHasSixMovementsAndAYieldingMinorRoad) {
  const Map map = loadBuiltinMap("tjunction");
  ASSERT_EQ(map.size(), 12u);
  EXPECT_EQ(ids(map, map.entryLanes()), (std::set<LaneId>{11, 21, 41}));
  EXPECT_EQ(ids(map, laneById(map, 11).successors), (std::set<LaneId>{112, 114}));
  EXPECT_EQ(ids(map, laneById(map, 21).successors), (std::set<LaneId>{121, 124}));
  EXPECT_EQ(ids(map, laneById(map, 41).successors), (std::set<LaneId>{141, 142}));
  for (const LaneId connector : {112, 114, 121, 124, 141, 142}) {
    const Lane& lane = laneById(map, connector);
    EXPECT_EQ(ids(map, lane.successors), (std::set<LaneId>{10 * (connector % 10) + 2})) << connector;
  }
  EXPECT_EQ(map.find(31), std::nullopt);
  expectYieldLine(map, 11, 901);
  for (const LaneId lane : {21, 41, 121, 124, 141, 142}) expectPriority(map, lane, 901);
}

TEST(BuiltinMaps, RoundaboutRingMergesAndDivergesCounterClockwise) {
  const Map map = loadBuiltinMap("roundabout");
  ASSERT_EQ(map.size(), 24u);
  EXPECT_EQ(ids(map, map.entryLanes()), (std::set<LaneId>{11, 21, 31, 41}));
  for (int arm = 1; arm <= 4; ++arm) {
    SCOPED_TRACE("arm " + std::to_string(arm));
    const int next = arm % 4 + 1;
    const LaneId in = 10 * arm + 1, out = 10 * arm + 2, entry = 10 * arm + 3, exit = 10 * arm + 4,
                 passing = 10 * arm + 5, between = 10 * arm + 6;
    EXPECT_NEAR(laneById(map, in).length(), 80.0, 1e-9);
    EXPECT_NEAR(laneById(map, out).length(), 80.0, 1e-9);
    EXPECT_EQ(ids(map, laneById(map, in).successors), (std::set<LaneId>{entry}));
    // Merge: the entry and the ring lane before it lead into the same ring lane.
    EXPECT_EQ(ids(map, laneById(map, entry).successors), (std::set<LaneId>{between}));
    EXPECT_EQ(ids(map, laneById(map, passing).successors), (std::set<LaneId>{between}));
    EXPECT_EQ(ids(map, laneById(map, between).predecessors), (std::set<LaneId>{entry, passing}));
    // Diverge: the ring lane reaching the next arm splits into its exit and the ring.
    EXPECT_EQ(ids(map, laneById(map, between).successors), (std::set<LaneId>{10 * next + 4, 10 * next + 5}));
    EXPECT_EQ(ids(map, laneById(map, exit).successors), (std::set<LaneId>{out}));
    EXPECT_TRUE(laneById(map, out).successors.empty());
    // Counter-clockwise ring around (0, 0) with a radius of about 18-20 m; entries and exits turn right.
    for (const LaneId ring : {passing, between}) {
      const Lane& lane = laneById(map, ring);
      EXPECT_GT(headingChange(lane), 0.5) << ring;
      for (const Vec2& p : lane.centerline.points()) {
        EXPECT_GT(p.norm(), 18.0) << ring;
        EXPECT_LT(p.norm(), 22.5) << ring;
      }
    }
    EXPECT_LT(headingChange(laneById(map, entry)), -0.5);
    EXPECT_LT(headingChange(laneById(map, exit)), -0.5);
    expectYieldLine(map, in, 900 + arm);
    expectPriority(map, passing, 900 + arm);
    expectPriority(map, between, 900 + arm);
  }
  const bool merges = std::any_of(map.overlaps().begin(), map.overlaps().end(),
                                  [](const LaneOverlap& o) { return o.kind == OverlapKind::Merging; });
  EXPECT_TRUE(merges);
}

}  // namespace
}  // namespace interplay
