// Matching poses to lanes on the built-in 4-way intersection (drawing in test_routes.cpp).

#include "interplay/map/json_map.hpp"
#include "interplay/routing/lane_matching.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>

using namespace interplay;

namespace {

constexpr double kNorth = std::numbers::pi / 2.0;

std::vector<LaneId> matchedIds(const Map& map, const std::vector<LaneMatch>& ms) {
  std::vector<LaneId> out;
  for (const auto& m : ms) out.push_back(map.lane(m.lane).id);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

TEST(LaneMatching, PoseOnAnApproachMatchesItsLaneOnly) {
  const Map map = loadBuiltinMap("intersection4");
  const auto ms = matchLanes(map, {2.0, -50.0}, kNorth + 0.1);
  ASSERT_EQ(ms.size(), 1u);
  EXPECT_EQ(map.lane(ms[0].lane).id, 11);
  EXPECT_NEAR(ms[0].s_m, 58.0, 1e-9);
  EXPECT_NEAR(ms[0].lateral_m, -0.25, 1e-9);
  EXPECT_NEAR(ms[0].heading_error_rad, 0.1, 1e-9);
  EXPECT_TRUE(ms[0].inside);
}

TEST(LaneMatching, HeadingDecidesBetweenOppositeLanes) {
  const Map map = loadBuiltinMap("intersection4");
  // On the centre line of the road between 11 (northbound) and 12 (southbound).
  EXPECT_EQ(matchedIds(map, matchLanes(map, {0.0, -50.0}, kNorth)), std::vector<LaneId>{11});
  EXPECT_EQ(matchedIds(map, matchLanes(map, {0.0, -50.0}, -kNorth)), std::vector<LaneId>{12});
  // Sideways to both: no lane.
  EXPECT_TRUE(matchLanes(map, {0.0, -50.0}, 0.0).empty());
}

TEST(LaneMatching, InsideTheBoxOverlappingConnectorsAllMatch) {
  const Map map = loadBuiltinMap("intersection4");
  // Just inside the box from the south, heading north: the three connectors from arm 1 overlap.
  const auto ms = matchLanes(map, {1.75, -7.5}, kNorth);
  EXPECT_EQ(matchedIds(map, ms), (std::vector<LaneId>{112, 113, 114}));
}

TEST(LaneMatching, AtALaneJointTheSuccessorWins) {
  const Map map = loadBuiltinMap("intersection4");
  const auto ms = matchLanes(map, {-50.0, -1.75}, 0.0);
  ASSERT_EQ(ms.size(), 1u);
  const auto joint = matchLanes(map, {-8.0, -1.75}, 0.0);
  EXPECT_EQ(matchedIds(map, joint), (std::vector<LaneId>{141, 142, 143}));
}

TEST(LaneMatching, OffTheMapIsReportedNotForced) {
  const Map map = loadBuiltinMap("intersection4");
  EXPECT_TRUE(matchLanes(map, {40.0, 40.0}, 0.0).empty());
  EXPECT_TRUE(matchLanes(map, {500.0, 0.0}, 0.0).empty());
  // Just beyond the end of the outgoing east lane.
  EXPECT_TRUE(matchLanes(map, {110.0, -1.75}, 0.0).empty());
  // A lateral offset slightly beyond the bound is within the margin; far beyond it is not.
  EXPECT_EQ(matchLanes(map, {-50.0, -1.75 - 2.0}, 0.0).size(), 1u);
  EXPECT_TRUE(matchLanes(map, {-50.0, -1.75 - 3.0}, 0.0).empty());
}

TEST(LaneMatching, NonFiniteInputMatchesNothing) {
  const Map map = loadBuiltinMap("intersection4");
  EXPECT_TRUE(matchLanes(map, {std::nan(""), 0.0}, 0.0).empty());
  EXPECT_TRUE(matchLanes(map, {0.0, -50.0}, std::numeric_limits<double>::infinity()).empty());
}
