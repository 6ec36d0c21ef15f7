// The map builder on tiny maps built in code.
//
//          lane 5 (north)
//            ^
//            |
//   lane 1 ------> lane 2 ------>   (west to east, y = 0, 3.5 m wide)
//            |
//          lane 5 crosses lane 2 at x = 15

#include "interplay/error.hpp"
#include "interplay/map/map_builder.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

using namespace interplay;

namespace {

constexpr double kWidth = 3.5;

// A straight lane from p0 to p1 with the given bound ids.
LaneSpec straightLane(LaneId id, Vec2 p0, Vec2 p1, std::int64_t left_id = 0, std::int64_t right_id = 0) {
  const Vec2 d = (p1 - p0).normalized();
  const Vec2 n(-d.y(), d.x());
  LaneSpec s;
  s.id = id;
  s.left = {p0 + 0.5 * kWidth * n, p1 + 0.5 * kWidth * n};
  s.right = {p0 - 0.5 * kWidth * n, p1 - 0.5 * kWidth * n};
  s.left_bound_id = left_id;
  s.right_bound_id = right_id;
  s.origin = "test: lane " + std::to_string(id);
  return s;
}

bool hasMessage(const std::vector<std::string>& list, const std::string& part) {
  return std::any_of(list.begin(), list.end(), [&](const std::string& m) { return m.find(part) != std::string::npos; });
}

const LaneOverlap* overlapOf(const Map& map, LaneId a, LaneId b) {
  const LaneIndex ia = *map.find(a), ib = *map.find(b);
  for (const LaneOverlap& ov : map.overlaps())
    if ((ov.a == ia && ov.b == ib) || (ov.a == ib && ov.b == ia)) return &ov;
  return nullptr;
}

}  // namespace

TEST(MapBuilder, BuildsCentrelinePolygonAndWidthFromBounds) {
  MapBuilder b("test");
  b.addLane(straightLane(1, {0, 0}, {10, 0}));
  const Map map = b.build();
  ASSERT_EQ(map.size(), 1u);
  const Lane& lane = map.lane(0);
  EXPECT_NEAR(lane.length(), 10.0, 1e-9);
  EXPECT_NEAR(lane.widthAt(3.3), kWidth, 1e-9);
  EXPECT_NEAR(lane.centerline.headingAt(5.0), 0.0, 1e-12);
  EXPECT_GT(signedArea(lane.polygon), 0.0);
  EXPECT_NEAR(signedArea(lane.polygon), 10.0 * kWidth, 1e-6);
  EXPECT_EQ(lane.left.size(), lane.centerline.size());
  EXPECT_EQ(lane.right.size(), lane.centerline.size());
  EXPECT_NEAR(lane.speed_limit_mps, 50.0 / 3.6, 1e-12);
  EXPECT_FALSE(lane.speed_limit_from_map);
  EXPECT_TRUE(map.diagnostics().warnings.empty());
}

// A bound of hundreds of kilometres is a coordinate error (fuzz_osm_map: one node 5 degrees off
// made a 1110 km bound whose outline took minutes to check): the lane is skipped with an error
// naming it; a 40 km lane still loads.
TEST(MapBuilder, SkipsALaneWhoseBoundIsLongerThan50Km) {
  MapBuilder b("test");
  b.addLane(straightLane(1, {0, 0}, {10, 0}));
  b.addLane(straightLane(2, {0, 100}, {60000, 100}));
  b.addLane(straightLane(3, {0, 200}, {40000, 200}));
  const Map map = b.build();
  ASSERT_EQ(map.size(), 2u);
  EXPECT_FALSE(map.find(2).has_value());
  EXPECT_TRUE(map.find(3).has_value());
  EXPECT_TRUE(hasMessage(map.diagnostics().errors, "test: lane 2: has a bound of 60 km, longer than 50 km"))
      << (map.diagnostics().errors.empty() ? std::string("no error") : map.diagnostics().errors.front());
}

// The cross-section and the outline of a part of a lane, which the SVG drawing and the view page
// draw conflict areas and stop lines with.
TEST(Lane, CrossSectionAndOutlineOfAPart) {
  MapBuilder b("test");
  b.addLane(straightLane(1, {0, 0}, {10, 0}));
  const Map map = b.build();
  const Lane& lane = map.lane(0);
  const auto [l, r] = lane.crossSectionAt(4.0);
  EXPECT_NEAR((l - Vec2(4.0, 0.5 * kWidth)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((r - Vec2(4.0, -0.5 * kWidth)).norm(), 0.0, 1e-9);
  const auto [l_end, r_end] = lane.crossSectionAt(99.0);  // clamped to the end
  EXPECT_NEAR(l_end.x(), 10.0, 1e-9);
  EXPECT_NEAR(r_end.x(), 10.0, 1e-9);
  const std::vector<Vec2> part = lane.outline(2.0, 6.0);
  ASSERT_GE(part.size(), 4u);
  ASSERT_EQ(part.size() % 2, 0u);  // one point on each bound per cross-section
  const std::size_t half = part.size() / 2;
  for (std::size_t i = 0; i < half; ++i) {  // the right bound forward, then the left bound back
    EXPECT_NEAR(part[i].y(), -0.5 * kWidth, 1e-9);
    EXPECT_NEAR(part[half + i].y(), 0.5 * kWidth, 1e-9);
    EXPECT_NEAR(part[half + i].x(), part[half - 1 - i].x(), 1e-9);
    if (i > 0) {
      EXPECT_GT(part[i].x(), part[i - 1].x());
    }
  }
  EXPECT_NEAR(part.front().x(), 2.0, 1e-9);
  EXPECT_NEAR(part[half - 1].x(), 6.0, 1e-9);
  EXPECT_NEAR(signedArea(part), 4.0 * kWidth, 1e-9);
  EXPECT_NEAR(signedArea(lane.outline(0.0, lane.length())), signedArea(lane.polygon), 1e-9);
}

TEST(MapBuilder, DerivesSuccessorsFromSharedEndCrossSections) {
  MapBuilder b("test");
  b.addLane(straightLane(1, {0, 0}, {10, 0}));
  b.addLane(straightLane(2, {10, 0}, {20, 0}));
  const Map map = b.build();
  const Lane& l1 = map.lane(*map.find(1));
  const Lane& l2 = map.lane(*map.find(2));
  ASSERT_EQ(l1.successors.size(), 1u);
  EXPECT_EQ(map.lane(l1.successors[0]).id, 2);
  ASSERT_EQ(l2.predecessors.size(), 1u);
  EXPECT_EQ(map.lane(l2.predecessors[0]).id, 1);
  EXPECT_EQ(map.entryLanes(), std::vector<LaneIndex>{*map.find(1)});
  EXPECT_EQ(overlapOf(map, 1, 2), nullptr) << "consecutive lanes touch but do not overlap";
}

TEST(MapBuilder, RepairsSmallGapsInTheSuccessorGraphWithAWarning) {
  MapBuilder b("test");
  b.addLane(straightLane(1, {0, 0}, {10, 0}));
  b.addLane(straightLane(2, {10.4, 0}, {20, 0}));
  b.addLane(straightLane(3, {25, 0}, {30, 0}));  // 5 m gap: a real end, not repaired
  const Map map = b.build();
  EXPECT_EQ(map.lane(*map.find(1)).successors, std::vector<LaneIndex>{*map.find(2)});
  EXPECT_TRUE(map.lane(*map.find(2)).successors.empty());
  EXPECT_TRUE(hasMessage(map.diagnostics().warnings, "test: lane 1: ends 0.40 m from the start of lane 2"));
}

TEST(MapBuilder, ExplicitSuccessorsWithoutDerivation) {
  MapBuildOptions opt;
  opt.derive_successors = false;
  MapBuilder b("test", opt);
  auto l1 = straightLane(1, {0, 0}, {10, 0});
  l1.successors = {2, 99};
  b.addLane(l1);
  b.addLane(straightLane(2, {10, 0}, {20, 0}));
  b.addLane(straightLane(3, {10, 0}, {20, 0}));
  const Map map = b.build();
  EXPECT_EQ(map.lane(*map.find(1)).successors, std::vector<LaneIndex>{*map.find(2)});
  EXPECT_TRUE(hasMessage(map.diagnostics().errors, "test: lane 1: successor 99 is not a lane of the map"));
}

TEST(MapBuilder, InvertsAReversedLeftBoundOfABowtieLanelet) {
  MapBuilder b("test");
  auto s = straightLane(7, {0, 0}, {10, 0});
  std::reverse(s.left.begin(), s.left.end());
  b.addLane(s);
  const Map map = b.build();
  const Lane& lane = map.lane(0);
  EXPECT_NEAR(lane.centerline.headingAt(1.0), 0.0, 1e-12) << "direction follows the right bound";
  EXPECT_NEAR(lane.widthAt(5.0), kWidth, 1e-9);
  EXPECT_TRUE(hasMessage(map.diagnostics().warnings, "test: lane 7: has its bounds in opposite directions"));
}

TEST(MapBuilder, ReversesALaneletWhoseBoundsRunAgainstItsDirection) {
  // Both ways drawn eastwards, but the left one lies south: the lane runs westwards.
  MapBuilder b("test");
  auto s = straightLane(8, {0, 0}, {10, 0});
  std::swap(s.left, s.right);
  b.addLane(s);
  const Map map = b.build();
  const Lane& lane = map.lane(0);
  EXPECT_NEAR(std::abs(lane.centerline.headingAt(5.0)), std::numbers::pi, 1e-12);
  EXPECT_TRUE(lane.left.front().isApprox(Vec2(10, -1.75)));
  EXPECT_GT(signedArea(lane.polygon), 0.0);
  EXPECT_TRUE(hasMessage(map.diagnostics().warnings, "test: lane 8: has both bounds drawn against its direction"));
}

TEST(MapBuilder, InvertsTheRightBoundWhenOnlyThatKeepsTheLeftBoundOnTheLeft) {
  // Left way eastwards along the north side, right way westwards along the south side: inverting
  // the left one would put it on the right, so the lane runs east and the right way is inverted.
  MapBuilder b("test");
  auto s = straightLane(9, {0, 0}, {10, 0});
  std::reverse(s.right.begin(), s.right.end());
  b.addLane(s);
  const Map map = b.build();
  EXPECT_NEAR(map.lane(0).centerline.headingAt(5.0), 0.0, 1e-12);
  EXPECT_TRUE(hasMessage(map.diagnostics().warnings, "test: lane 9: has its bounds in opposite directions (bowtie); right bound inverted"));
}

TEST(MapBuilder, SkipsUnusableLanesAndThrowsWhenNoneIsLeft) {
  {
    MapBuilder b("test");
    b.addLane(straightLane(1, {0, 0}, {10, 0}));
    auto bad = straightLane(2, {0, 5}, {10, 5});
    bad.left = {bad.left.front()};
    b.addLane(bad);
    auto nan = straightLane(3, {0, 9}, {10, 9});
    nan.right[1].x() = std::nan("");
    b.addLane(nan);
    b.addLane(straightLane(1, {0, 20}, {10, 20}));
    const Map map = b.build();
    EXPECT_EQ(map.size(), 1u);
    EXPECT_TRUE(hasMessage(map.diagnostics().errors, "test: lane 2: needs at least two distinct points per bound"));
    EXPECT_TRUE(hasMessage(map.diagnostics().errors, "test: lane 3: has a non-finite bound point"));
    EXPECT_TRUE(hasMessage(map.diagnostics().errors, "duplicate lane id 1"));
  }
  MapBuilder empty("empty.osm");
  try {
    empty.build();
    FAIL() << "expected MapError";
  } catch (const MapError& e) {
    EXPECT_NE(std::string(e.what()).find("empty.osm"), std::string::npos);
  }
}

TEST(MapBuilder, WarnsAboutSelfIntersectingOutlines) {
  MapBuilder b("test");
  LaneSpec s;
  s.id = 9;
  s.origin = "test: lane 9";
  s.left = {{0, 1.75}, {5, -3}, {10, 1.75}};  // dips across the right bound
  s.right = {{0, -1.75}, {10, -1.75}};
  b.addLane(s);
  const Map map = b.build();
  EXPECT_TRUE(hasMessage(map.diagnostics().warnings, "test: lane 9: has a self-intersecting outline"));
}

TEST(MapBuilder, FindsCrossingOverlapWithEntryAndExitOnBothLanes) {
  MapBuilder b("test");
  b.addLane(straightLane(1, {0, 0}, {30, 0}));
  b.addLane(straightLane(5, {15, -20}, {15, 20}));
  const Map map = b.build();
  const LaneOverlap* ov = overlapOf(map, 1, 5);
  ASSERT_NE(ov, nullptr);
  EXPECT_EQ(ov->kind, OverlapKind::Crossing);
  const bool first_is_1 = map.lane(ov->a).id == 1;
  const double e1 = first_is_1 ? ov->a_entry_s_m : ov->b_entry_s_m, x1 = first_is_1 ? ov->a_exit_s_m : ov->b_exit_s_m;
  const double e5 = first_is_1 ? ov->b_entry_s_m : ov->a_entry_s_m, x5 = first_is_1 ? ov->b_exit_s_m : ov->a_exit_s_m;
  EXPECT_NEAR(e1, 15.0 - 0.5 * kWidth, 0.02);
  EXPECT_NEAR(x1, 15.0 + 0.5 * kWidth, 0.02);
  EXPECT_NEAR(e5, 20.0 - 0.5 * kWidth, 0.02);
  EXPECT_NEAR(x5, 20.0 + 0.5 * kWidth, 0.02);
  EXPECT_EQ(map.overlapsOf(*map.find(1)).size(), 1u);
}

TEST(MapBuilder, ClassifiesMergingAndDivergingOverlapsFromTheLaneGraph) {
  // Lanes 1 and 2 converge into lane 3; lane 3 splits into lanes 4 and 5.
  MapBuilder b("test");
  LaneSpec l1, l2;
  l1.id = 1;
  l1.left = {{0, 8}, {10, 1.75}};
  l1.right = {{0, 4.5}, {10, -1.75}};
  l2.id = 2;
  l2.left = {{0, 1.75}, {10, 1.75}};
  l2.right = {{0, -1.75}, {10, -1.75}};
  b.addLane(l1);
  b.addLane(l2);
  b.addLane(straightLane(3, {10, 0}, {20, 0}));
  LaneSpec l4, l5;
  l4.id = 4;
  l4.left = {{20, 1.75}, {30, 8}};
  l4.right = {{20, -1.75}, {30, 4.5}};
  l5.id = 5;
  l5.left = {{20, 1.75}, {30, 1.75}};
  l5.right = {{20, -1.75}, {30, -1.75}};
  b.addLane(l4);
  b.addLane(l5);
  const Map map = b.build();
  ASSERT_NE(overlapOf(map, 1, 2), nullptr);
  EXPECT_EQ(overlapOf(map, 1, 2)->kind, OverlapKind::Merging);
  ASSERT_NE(overlapOf(map, 4, 5), nullptr);
  EXPECT_EQ(overlapOf(map, 4, 5)->kind, OverlapKind::Diverging);
  EXPECT_EQ(map.lane(*map.find(3)).predecessors.size(), 2u);
  EXPECT_EQ(map.lane(*map.find(3)).successors.size(), 2u);
}

TEST(MapBuilder, NeighboursShareABoundAndDoNotOverlap) {
  MapBuilder b("test");
  b.addLane(straightLane(1, {0, 0}, {20, 0}, 100, 101));
  b.addLane(straightLane(2, {0, kWidth}, {20, kWidth}, 102, 100));
  const Map map = b.build();
  const Lane& l1 = map.lane(*map.find(1));
  EXPECT_EQ(l1.left_neighbor, *map.find(2));
  EXPECT_EQ(map.lane(*map.find(2)).right_neighbor, *map.find(1));
  EXPECT_EQ(overlapOf(map, 1, 2), nullptr);
}

TEST(MapBuilder, AdjacentLanesWithSeparateButCoincidentBoundsDoNotOverlap) {
  MapBuilder b("test");
  b.addLane(straightLane(1, {0, 0}, {20, 0}));
  b.addLane(straightLane(2, {20, kWidth}, {0, kWidth}));  // oncoming lane beside it
  const Map map = b.build();
  EXPECT_EQ(overlapOf(map, 1, 2), nullptr);
}

TEST(MapBuilder, PlacesRuleStopLinesAndFreeStopLinesOnTheCentreline) {
  MapBuilder b("test");
  auto l1 = straightLane(1, {0, 0}, {20, 0});
  l1.rules.push_back({77, RuleKind::RightOfWay, RuleRole::Yield, {{18, -2}, {18, 2}}, 0, std::nullopt});
  l1.speed_limit_mps = 10.0;
  b.addLane(l1);
  b.addLane(straightLane(2, {20, 0}, {40, 0}));
  b.addStopLine({300, {{30, -2}, {30, 2}}, true});
  b.addStopLine({301, {{30, 50}, {31, 50}}, true});
  const Map map = b.build();
  const Lane& a = map.lane(*map.find(1));
  ASSERT_EQ(a.rules.size(), 1u);
  ASSERT_TRUE(a.rules[0].stop_s_m.has_value());
  EXPECT_NEAR(*a.rules[0].stop_s_m, 18.0, 1e-9);
  ASSERT_EQ(a.stop_lines.size(), 1u);
  EXPECT_FALSE(a.stop_lines[0].must_stop) << "a right_of_way ref line is a yield line";
  EXPECT_TRUE(a.speed_limit_from_map);
  EXPECT_DOUBLE_EQ(a.speed_limit_mps, 10.0);
  const Lane& c = map.lane(*map.find(2));
  ASSERT_EQ(c.stop_lines.size(), 1u);
  EXPECT_NEAR(c.stop_lines[0].s_m, 10.0, 1e-9);
  EXPECT_TRUE(c.stop_lines[0].must_stop);
  EXPECT_TRUE(hasMessage(map.diagnostics().warnings, "stop line 301 crosses no lane"));
}

TEST(MapBuilder, RuleLineDefaultsAndLinesAtTheLaneEnd) {
  MapBuilder b("test");
  auto l1 = straightLane(1, {0, 0}, {20, 0});
  LaneRuleSpec light{80, RuleKind::TrafficLight, RuleRole::Yield, {{18, -2}, {18, 2}}, 0, std::nullopt};
  l1.rules.push_back(light);
  b.addLane(l1);
  auto l2 = straightLane(2, {0, 10}, {20, 10});
  LaneRuleSpec sign{81, RuleKind::StopSign, RuleRole::Yield, {}, 0, std::nullopt};
  sign.line_at_end = true;
  l2.rules.push_back(sign);
  b.addLane(l2);
  b.addPlainStopLine({402, {{5, 9}, {5, 11}}});
  b.addPlainStopLine({401, {{6, 9}, {6, 11}}});
  const Map map = b.build();
  const Lane& a = map.lane(*map.find(1));
  ASSERT_EQ(a.stop_lines.size(), 1u);
  EXPECT_FALSE(a.stop_lines[0].must_stop) << "a traffic light of unknown state is no stop every time";
  const Lane& c = map.lane(*map.find(2));
  ASSERT_EQ(c.stop_lines.size(), 1u) << "plain stop lines give no stop";
  EXPECT_NEAR(c.stop_lines[0].s_m, 19.5, 1e-9);
  EXPECT_EQ(c.stop_lines[0].source_id, 81);
  EXPECT_TRUE(c.stop_lines[0].must_stop) << "a stop sign's line is a full stop";
  ASSERT_TRUE(c.rules[0].stop_s_m.has_value());
  EXPECT_NEAR(*c.rules[0].stop_s_m, 19.5, 1e-9);
  ASSERT_EQ(map.plainStopLines().size(), 2u);
  EXPECT_EQ(map.plainStopLines()[0].source_id, 401) << "sorted by id";
  EXPECT_EQ(map.plainStopLines()[1].source_id, 402);
}

TEST(MapBuilder, LaneLookupByIdAndIndex) {
  MapBuilder b("test");
  b.addLane(straightLane(42, {0, 0}, {10, 0}));
  const Map map = b.build();
  EXPECT_EQ(map.find(42), std::optional<LaneIndex>(0));
  EXPECT_FALSE(map.find(43).has_value());
  EXPECT_THROW(map.lane(5), InputError);
}
