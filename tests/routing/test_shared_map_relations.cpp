// Conflict relations on the shared INTERACTION maps, checked by hand against the drawings
// (`interplay map --map FILE --svg OUT`). Skipped when ../shared/data is absent.

#include "interplay/map/map_io.hpp"
#include "interplay/routing/route_relations.hpp"
#include "support/test_support.hpp"

#include <algorithm>

using namespace interplay;

namespace {

Map sharedMap(const std::string& name) {
  return loadMap(test::sharedData("interaction/maps/original/" + name + ".osm"));
}

const LaneOverlap* overlapOf(const Map& map, LaneId a, LaneId b) {
  const LaneIndex ia = *map.find(a), ib = *map.find(b);
  for (const LaneOverlap& ov : map.overlaps())
    if ((ov.a == ia && ov.b == ib) || (ov.a == ib && ov.b == ia)) return &ov;
  return nullptr;
}

Route route(const Map& map, std::vector<LaneId> ids, double start_s) {
  std::vector<LaneIndex> lanes;
  for (LaneId id : ids) lanes.push_back(*map.find(id));
  return makeRoute(map, lanes, start_s);
}

}  // namespace

TEST(SharedMapRelations, FtEntriesMergeIntoTheRingAndExitsDiverge) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  const Map map = sharedMap("DR_USA_Roundabout_FT");
  // West entry 30016 and ring lane 30038 both lead into ring lane 30015.
  ASSERT_NE(overlapOf(map, 30016, 30038), nullptr);
  EXPECT_EQ(overlapOf(map, 30016, 30038)->kind, OverlapKind::Merging);
  // North-east: entries 30034 and 30045 and ring lane 30039 all lead into 30032.
  for (auto [a, b] : {std::pair<LaneId, LaneId>{30034, 30039}, {30034, 30045}, {30039, 30045}}) {
    ASSERT_NE(overlapOf(map, a, b), nullptr) << a << "/" << b;
    EXPECT_EQ(overlapOf(map, a, b)->kind, OverlapKind::Merging) << a << "/" << b;
  }
  ASSERT_NE(overlapOf(map, 30001, 30031), nullptr);
  EXPECT_EQ(overlapOf(map, 30001, 30031)->kind, OverlapKind::Diverging);
  ASSERT_NE(overlapOf(map, 30027, 30031), nullptr);
  EXPECT_EQ(overlapOf(map, 30027, 30031)->kind, OverlapKind::Crossing);
  // Entering from the west yields to the ring.
  const Route entry = route(map, {30016, 30015}, 0.0);
  const Route ring = route(map, {30028, 30038, 30015}, 0.0);
  const RouteRelation rel = relateRoutes(map, entry, ring);
  ASSERT_EQ(rel.conflicts.size(), 1u);
  EXPECT_EQ(rel.conflicts[0].kind, RelationKind::Merging);
  EXPECT_EQ(rel.conflicts[0].priority, ConflictPriority::B);
  EXPECT_EQ(rel.conflicts[0].source, PrioritySource::MapRule);
}

TEST(SharedMapRelations, Ep0MinorApproachYieldsAndAllWayStopIsNegotiated) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  const Map map = sharedMap("DR_USA_Intersection_EP0");
  // South approach 30056 of the east junction yields to 30012 under element 50002.
  const Route minor = route(map, {30056, 30054}, map.lane(*map.find(30056)).length() - 1.0);
  const Route main_road = route(map, {30012, 30034, 30018}, 0.0);
  const RouteRelation rel = relateRoutes(map, minor, main_road);
  ASSERT_EQ(rel.conflicts.size(), 1u);
  EXPECT_EQ(rel.conflicts[0].kind, RelationKind::Crossing);
  EXPECT_EQ(rel.conflicts[0].priority, ConflictPriority::B);
  EXPECT_EQ(rel.conflicts[0].rule_id, 50002);
  // At the west junction (all-way stop 50001) the north approach and the west approach negotiate.
  const Route north = route(map, {30048, 30004, 30015}, map.lane(*map.find(30048)).length() - 1.0);
  const Route west = route(map, {30028, 30036}, 0.0);
  const RouteRelation aws = relateRoutes(map, north, west);
  ASSERT_EQ(aws.conflicts.size(), 1u);
  EXPECT_EQ(aws.conflicts[0].kind, RelationKind::Merging);
  EXPECT_EQ(aws.conflicts[0].priority, ConflictPriority::None);
  EXPECT_EQ(aws.conflicts[0].source, PrioritySource::AllWayStop);
  EXPECT_EQ(aws.conflicts[0].rule_id, 50001);
}

TEST(SharedMapRelations, Ep0LaneDirectionsFollowTheRecordedTraffic) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  const Map map = sharedMap("DR_USA_Intersection_EP0");
  // 30002 and 30028 are drawn with both ways against the traffic on them (their left way lies on
  // the right); vehicles in vehicle_tracks_000.csv drive west on 30002's road and east on 30028.
  const Lane& l2 = map.lane(*map.find(30002));
  const Lane& l28 = map.lane(*map.find(30028));
  EXPECT_GT(std::abs(wrapAngle(l2.centerline.headingAt(0.5 * l2.length()))), 2.0);
  EXPECT_LT(std::abs(wrapAngle(l28.centerline.headingAt(0.5 * l28.length()))), 0.6);
}
