#include "interplay/map/osm_loader.hpp"

#include "interplay/error.hpp"
#include "support/test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace interplay {
namespace {

// ---------------------------------------------------------------------------------------------
// Helpers

/// Composes small OSM documents. Points are metres, written as local_x/local_y tags (with dummy
/// lat/lon) unless lat/lon mode is chosen, in which case they are converted to degrees near (0, 0).
class OsmText {
 public:
  explicit OsmText(bool latlon = false) : latlon_(latlon) {}

  OsmText& node(std::int64_t id, double x, double y) {
    std::ostringstream out;
    out.precision(12);
    if (latlon_) {
      out << "  <node id='" << id << "' visible='true' version='1' lat='" << y / 110574.0
          << "' lon='" << x / 111320.0 << "' />\n";
    } else {
      out << "  <node id='" << id << "' lat='0' lon='0'><tag k='local_x' v='" << x
          << "' /><tag k='local_y' v='" << y << "' /></node>\n";
    }
    nodes_ += out.str();
    return *this;
  }
  /// A way with nodes of its own, ids 100 * way id + i.
  OsmText& way(std::int64_t id, const std::vector<std::pair<double, double>>& points,
               const std::string& tags = "") {
    std::vector<std::int64_t> ids;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const auto node_id = 100 * id + static_cast<std::int64_t>(i);
      node(node_id, points[i].first, points[i].second);
      ids.push_back(node_id);
    }
    return wayOf(id, ids, tags);
  }
  OsmText& wayOf(std::int64_t id, const std::vector<std::int64_t>& node_ids,
                 const std::string& tags = "") {
    ways_ += "  <way id='" + std::to_string(id) + "' visible='true' version='1'>\n";
    for (const std::int64_t n : node_ids) ways_ += "    <nd ref='" + std::to_string(n) + "' />\n";
    ways_ += tags + "  </way>\n";
    return *this;
  }
  /// A lanelet; `extra` holds further members and tags.
  OsmText& lanelet(std::int64_t id, std::int64_t left, std::int64_t right,
                   const std::string& extra = "", const std::string& subtype = "road") {
    std::string inner;
    if (left != 0) inner += member("way", left, "left");
    if (right != 0) inner += member("way", right, "right");
    inner += extra + tag("subtype", subtype) + tag("type", "lanelet");
    return relation(id, inner);
  }
  OsmText& relation(std::int64_t id, const std::string& inner) {
    relations_ += "  <relation id='" + std::to_string(id) + "' visible='true' version='1'>\n" +
                  inner + "  </relation>\n";
    return *this;
  }
  std::string str() const {
    return "<?xml version='1.0' encoding='UTF-8'?>\n<osm version='0.6' generator='test'>\n" +
           nodes_ + ways_ + relations_ + "</osm>\n";
  }

  static std::string tag(const std::string& k, const std::string& v) {
    return "    <tag k='" + k + "' v='" + v + "' />\n";
  }
  static std::string member(const std::string& type, std::int64_t ref, const std::string& role) {
    return "    <member type='" + type + "' ref='" + std::to_string(ref) + "' role='" + role +
           "' />\n";
  }

 private:
  bool latlon_;
  std::string nodes_, ways_, relations_;
};

std::string doubleQuoted(std::string text) {
  std::replace(text.begin(), text.end(), '\'', '"');
  return text;
}

/// Two lanelets in a row, eastbound: 1 on x in [0, 10], 2 on x in [10, 20]; width 3.5 m.
OsmText twoLaneletsInARow(const std::string& extra1 = "", const std::string& extra2 = "") {
  OsmText osm;
  osm.node(1, 0, 3.5).node(2, 10, 3.5).node(3, 20, 3.5);
  osm.node(4, 0, 0).node(5, 10, 0).node(6, 20, 0);
  osm.wayOf(101, {1, 2}).wayOf(102, {4, 5}).wayOf(103, {2, 3}).wayOf(104, {5, 6});
  osm.lanelet(1, 101, 102, extra1).lanelet(2, 103, 104, extra2);
  return osm;
}

/// A crossing: lanelet 10 eastbound (y in [0, 3.5]); lanelet 20 northbound (x in [0.5, 4]) ending
/// at y = -2; lanelet 30 southbound (x in [0, 3.5]) ending at y = 5.5. Ways 130 and 150 lie across
/// the ends of 20 and 30; `line_tags` tags them.
OsmText crossing(const std::string& line_tags) {
  OsmText osm;
  osm.way(110, {{-10, 0}, {10, 0}}).way(111, {{-10, 3.5}, {10, 3.5}});
  osm.way(120, {{4, -20}, {4, -2}}).way(121, {{0.5, -20}, {0.5, -2}});
  osm.way(140, {{0, 25}, {0, 5.5}}).way(141, {{3.5, 25}, {3.5, 5.5}});
  osm.way(130, {{0.5, -2}, {4, -2}}, line_tags).way(150, {{0, 5.5}, {3.5, 5.5}}, line_tags);
  return osm;
}

bool anyContains(const std::vector<std::string>& messages, const std::vector<std::string>& parts) {
  return std::any_of(messages.begin(), messages.end(), [&](const std::string& m) {
    return std::all_of(parts.begin(), parts.end(),
                       [&](const std::string& p) { return m.find(p) != std::string::npos; });
  });
}

std::string joined(const std::vector<std::string>& messages) {
  std::string out;
  for (const auto& m : messages) out += "  " + m + "\n";
  return out;
}

#define EXPECT_MESSAGE(messages, ...) \
  EXPECT_TRUE(anyContains(messages, {__VA_ARGS__})) << "messages:\n" << joined(messages)

const Lane& laneById(const Map& map, LaneId id) {
  const auto index = map.find(id);
  if (!index) throw std::runtime_error("no lane " + std::to_string(id));
  return map.lane(*index);
}

std::set<LaneId> successorIds(const Map& map, LaneId id) {
  std::set<LaneId> out;
  for (const LaneIndex s : laneById(map, id).successors) out.insert(map.lane(s).id);
  return out;
}

const LaneRule* findRule(const Lane& lane, std::int64_t element_id) {
  for (const LaneRule& rule : lane.rules)
    if (rule.source_id == element_id) return &rule;
  return nullptr;
}

std::string messageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const MapError& e) {
    return e.what();
  }
  return "(no MapError)";
}

Map loadShared(const std::string& relative, const OsmLoadOptions& options = {}) {
  return loadOsmMap(test::sharedData(relative), options);
}

OsmLoadOptions karlsruheOrigin() {
  OsmLoadOptions options;
  options.origin_lat_deg = 49.0;
  options.origin_lon_deg = 8.4;
  return options;
}

// ---------------------------------------------------------------------------------------------
// Projection

TEST(OsmProjection, OriginMapsToZeroInZone31) {
  const UtmProjector projector(0.0, 0.0);
  EXPECT_EQ(projector.zone(), 31);
  const Vec2 p = projector.forward(0.0, 0.0);
  EXPECT_NEAR(p.x(), 0.0, 1e-9);
  EXPECT_NEAR(p.y(), 0.0, 1e-9);
}

TEST(OsmProjection, InteractionNodeMatchesDatasetCoordinates) {
  // Node 1000 of DR_USA_Intersection_EP0; the dataset's tracks use this frame.
  const Vec2 p = UtmProjector(0.0, 0.0).forward(0.00884570148, 0.00927236958);
  EXPECT_NEAR(p.x(), 1033.21, 0.01);
  EXPECT_NEAR(p.y(), 979.06, 0.01);
}

TEST(OsmProjection, PointNorthOfOriginIsMeridianArcTimesScale) {
  // 0.001 deg of meridian at the equator is 110.574 m; at lon 0, 3 deg west of zone 31's central
  // meridian, the UTM scale is 1.00098, so the northing grows by 110.683 m.
  const Vec2 p = UtmProjector(0.0, 0.0).forward(0.001, 0.0);
  EXPECT_NEAR(p.x(), 0.0, 1e-4);  // grid north is not true north off the central meridian
  EXPECT_NEAR(p.y(), 110.683, 0.01);
  EXPECT_NEAR(p.y(), 110.57, 0.2);
}

TEST(OsmProjection, SouthOfEquatorContinuesTheOriginHemisphere) {
  const Vec2 p = UtmProjector(0.0, 0.0).forward(-0.001, 0.0);
  EXPECT_NEAR(p.x(), 0.0, 1e-4);
  EXPECT_NEAR(p.y(), -110.683, 0.01);
}

TEST(OsmProjection, OriginChoosesItsStandardZone) {
  const UtmProjector projector(49.0, 8.4);
  EXPECT_EQ(projector.zone(), 32);
  const Vec2 near = projector.forward(49.001, 8.4);
  EXPECT_NEAR(near.norm(), 111.2, 0.3);  // 0.001 deg of meridian at 49 N, scale ~0.9996
}

TEST(OsmProjection, NeighbouringZoneIsProjectedInTheOriginZone) {
  // Karlsruhe (8.4 E) lies in zone 32; with origin (0, 0) it is forced into zone 31, which
  // GeographicLib allows (easting ~895 km < 1000 km) at a scale of 1.00152 instead of 0.99962.
  const UtmProjector zone31(0.0, 0.0);
  const UtmProjector zone32(49.0, 8.4);
  const Vec2 a31 = zone31.forward(49.0, 8.4), b31 = zone31.forward(49.004, 8.406);
  const Vec2 a32 = zone32.forward(49.0, 8.4), b32 = zone32.forward(49.004, 8.406);
  EXPECT_GT(a31.x(), 700e3);
  EXPECT_GT(a31.y(), 5.4e6);
  const double ratio = (b31 - a31).norm() / (b32 - a32).norm();
  EXPECT_NEAR(ratio, 1.00152 / 0.99962, 2e-4);
}

TEST(OsmProjection, PointsTooFarFromTheOriginZoneThrowInputError) {
  const UtmProjector projector(0.0, 0.0);
  try {
    projector.forward(0.0, 30.0);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("zone 31"), std::string::npos) << e.what();
  }
  EXPECT_THROW(projector.forward(95.0, 0.0), InputError);
  EXPECT_THROW(projector.forward(std::nan(""), 0.0), InputError);
  EXPECT_THROW(UtmProjector(100.0, 0.0), InputError);
}

// ---------------------------------------------------------------------------------------------
// Inline maps

TEST(OsmParse, InlineLaneletsLoadWithSuccessorAndSource) {
  const Map map = parseOsmMap(twoLaneletsInARow().str(), "inline.osm");
  ASSERT_EQ(map.size(), 2u);
  EXPECT_EQ(map.source(), "inline.osm");
  EXPECT_EQ(successorIds(map, 1), (std::set<LaneId>{2}));
  EXPECT_TRUE(successorIds(map, 2).empty());
  const Lane& lane = laneById(map, 1);
  EXPECT_EQ(lane.subtype, "road");
  EXPECT_NEAR(lane.length(), 10.0, 1e-6);
  EXPECT_NEAR(lane.centerline.front().y(), 1.75, 1e-9);
  EXPECT_FALSE(lane.speed_limit_from_map);
  EXPECT_TRUE(lane.rules.empty());
}

TEST(OsmParse, SingleAndDoubleQuotesLoadTheSame) {
  const std::string single = twoLaneletsInARow().str();
  const Map a = parseOsmMap(single, "single.osm");
  const Map b = parseOsmMap(doubleQuoted(single), "double.osm");
  ASSERT_EQ(a.size(), b.size());
  for (const LaneId id : {1, 2})
    EXPECT_TRUE(laneById(a, id).centerline.points() == laneById(b, id).centerline.points());
}

TEST(OsmParse, LatLonNodesAreProjectedFromTheOrigin) {
  OsmText osm(/*latlon=*/true);
  osm.way(101, {{0, 3.5}, {10, 3.5}}).way(102, {{0, 0}, {10, 0}}).lanelet(1, 101, 102);
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  ASSERT_EQ(map.size(), 1u);
  // The degrees were made with a spherical rule of thumb; UTM scale adds ~0.1 %.
  EXPECT_NEAR(map.lane(0).length(), 10.0, 0.03);
  EXPECT_NEAR(map.lane(0).centerline.front().y(), 1.75, 0.01);
}

TEST(OsmParse, LocalXyIsUsedOnlyWhenEveryNodeHasIt) {
  // Nodes carry both: lat/lon about 111 m apart, local_x/local_y 10 m apart.
  const std::string text =
      "<osm>\n"
      "<node id='1' lat='0.00003' lon='0'><tag k='local_x' v='0'/><tag k='local_y' v='3'/></node>\n"
      "<node id='2' lat='0.00003' lon='0.001'><tag k='local_x' v='10'/><tag k='local_y' v='3'/>"
      "</node>\n"
      "<node id='3' lat='0' lon='0'><tag k='local_x' v='0'/><tag k='local_y' v='0'/></node>\n"
      "<node id='4' lat='0' lon='0.001'><tag k='local_x' v='10'/><tag k='local_y' v='0'/></node>\n"
      "<way id='11'><nd ref='1'/><nd ref='2'/></way><way id='12'><nd ref='3'/><nd ref='4'/></way>\n"
      "<relation id='1'><member type='way' ref='11' role='left'/>"
      "<member type='way' ref='12' role='right'/><tag k='type' v='lanelet'/></relation>\n"
      "</osm>\n";
  EXPECT_NEAR(parseOsmMap(text, "inline.osm").lane(0).length(), 10.0, 1e-6);
  OsmLoadOptions latlon;
  latlon.prefer_local_xy = false;
  EXPECT_NEAR(parseOsmMap(text, "inline.osm", latlon).lane(0).length(), 111.4, 0.2);

  // One node without local coordinates: lat/lon for all, with a warning.
  std::string partial = text;
  partial.replace(partial.find("<tag k='local_x' v='0'/><tag k='local_y' v='0'/>"),
                  std::string("<tag k='local_x' v='0'/><tag k='local_y' v='0'/>").size(), "");
  const Map map = parseOsmMap(partial, "inline.osm");
  EXPECT_NEAR(map.lane(0).length(), 111.4, 0.2);
  EXPECT_MESSAGE(map.diagnostics().warnings, "inline.osm", "1 of 4 nodes", "lat/lon");
}

TEST(OsmParse, LaneletSpeedLimitTagsAreConverted) {
  const std::vector<std::pair<std::string, double>> cases = {
      {"50", 50.0 / 3.6}, {"50 km/h", 50.0 / 3.6}, {"50kmh", 50.0 / 3.6},
      {"30mph", 13.4112}, {"15 mph", 6.7056},      {"10 m/s", 10.0}};
  for (const auto& [text, mps] : cases) {
    const Map map =
        parseOsmMap(twoLaneletsInARow(OsmText::tag("speed_limit", text)).str(), "inline.osm");
    EXPECT_NEAR(laneById(map, 1).speed_limit_mps, mps, 1e-9) << text;
    EXPECT_TRUE(laneById(map, 1).speed_limit_from_map) << text;
    EXPECT_FALSE(laneById(map, 2).speed_limit_from_map) << text;
  }
  const Map bad =
      parseOsmMap(twoLaneletsInARow(OsmText::tag("speed_limit", "fast")).str(), "inline.osm");
  EXPECT_FALSE(laneById(bad, 1).speed_limit_from_map);
  EXPECT_MESSAGE(bad.diagnostics().warnings, "inline.osm: lanelet 1", "fast");
}

TEST(OsmParse, SpeedLimitElementAppliesUnlessTheLaneletIsTagged) {
  OsmText osm = twoLaneletsInARow(
      OsmText::member("relation", 50, "regulatory_element"),
      OsmText::member("relation", 50, "regulatory_element") + OsmText::tag("speed_limit", "30"));
  osm.relation(50, OsmText::tag("sign_type", "15mph") + OsmText::tag("subtype", "speed_limit") +
                       OsmText::tag("type", "regulatory_element"));
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  EXPECT_NEAR(laneById(map, 1).speed_limit_mps, 6.7056, 1e-9);
  EXPECT_NEAR(laneById(map, 2).speed_limit_mps, 30.0 / 3.6, 1e-9);
}

TEST(OsmParse, SpeedLimitFromAnUnknownTrafficSignWarns) {
  OsmText osm = twoLaneletsInARow(OsmText::member("relation", 50, "regulatory_element"));
  osm.way(60, {{5, -2}, {5, -1}},
          OsmText::tag("subtype", "de274_1") + OsmText::tag("type", "traffic_sign"));
  osm.relation(50, OsmText::member("way", 60, "refers") + OsmText::tag("subtype", "speed_limit") +
                       OsmText::tag("type", "regulatory_element"));
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  EXPECT_FALSE(laneById(map, 1).speed_limit_from_map);
  EXPECT_MESSAGE(map.diagnostics().warnings, "inline.osm", "50", "de274_1");

  // A sign whose subtype reads as a speed is used.
  OsmText readable = twoLaneletsInARow(OsmText::member("relation", 50, "regulatory_element"));
  readable.way(60, {{5, -2}, {5, -1}},
               OsmText::tag("subtype", "25mph") + OsmText::tag("type", "traffic_sign"));
  readable.relation(50, OsmText::member("way", 60, "refers") +
                            OsmText::tag("subtype", "speed_limit") +
                            OsmText::tag("type", "regulatory_element"));
  EXPECT_NEAR(laneById(parseOsmMap(readable.str(), "inline.osm"), 1).speed_limit_mps, 11.176, 1e-9);
}

TEST(OsmParse, TwoWayLaneletAddsTheReverseDirection) {
  const Map map = parseOsmMap(
      twoLaneletsInARow(OsmText::tag("one_way", "no") + OsmText::tag("speed_limit", "30")).str(),
      "inline.osm");
  ASSERT_EQ(map.size(), 3u);
  const Lane& forward = laneById(map, 1);
  const Lane& reverse = laneById(map, -1);
  EXPECT_NEAR(forward.centerline.front().x(), 0.0, 1e-9);
  EXPECT_NEAR(reverse.centerline.front().x(), 10.0, 1e-9);
  EXPECT_NEAR(reverse.centerline.back().x(), 0.0, 1e-9);
  // Reverse: its left bound is the forward right bound (y = 0), reversed.
  EXPECT_NEAR(reverse.left.front().y(), 0.0, 1e-9);
  EXPECT_NEAR(reverse.right.front().y(), 3.5, 1e-9);
  EXPECT_NEAR(reverse.speed_limit_mps, 30.0 / 3.6, 1e-9);
  EXPECT_EQ(successorIds(map, 1), (std::set<LaneId>{2}));
  EXPECT_TRUE(successorIds(map, -1).empty());
  EXPECT_EQ(forward.left_neighbor, kNoLane);
  EXPECT_EQ(forward.right_neighbor, kNoLane);
  EXPECT_TRUE(map.diagnostics().warnings.empty()) << joined(map.diagnostics().warnings);
}

TEST(OsmParse, NonDrivableLaneletsAreSummarisedInOneWarning) {
  OsmText osm = twoLaneletsInARow();
  osm.lanelet(3, 101, 102, "", "crosswalk").lanelet(4, 103, 104, "", "crosswalk");
  osm.lanelet(5, 101, 102, "", "walkway");
  osm.relation(6, OsmText::member("way", 101, "left") + OsmText::member("way", 102, "right") +
                      OsmText::tag("type", "lanelet"));  // no subtype: road
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  EXPECT_EQ(map.size(), 3u);
  EXPECT_TRUE(map.find(6).has_value());
  const auto& warnings = map.diagnostics().warnings;
  EXPECT_EQ(std::count_if(warnings.begin(), warnings.end(),
                          [](const std::string& m) { return m.find("crosswalk") != m.npos; }),
            1);
  EXPECT_MESSAGE(warnings, "inline.osm", "3 non-drivable", "crosswalk 2", "walkway 1");
}

TEST(OsmParse, RightOfWayRolesAndStopLine) {
  OsmText osm = crossing(OsmText::tag("type", "stop_line"));
  osm.lanelet(10, 111, 110).lanelet(20, 121, 120).lanelet(30, 141, 140);
  // Both directions of reference: 20 lists the element, the element lists 10, 20 and 30.
  osm.relation(
      50, OsmText::member("way", 150, "ref_line") + OsmText::member("way", 130, "ref_line") +
              OsmText::member("relation", 10, "right_of_way") +
              OsmText::member("relation", 20, "yield") + OsmText::member("relation", 30, "yield") +
              OsmText::tag("subtype", "right_of_way") + OsmText::tag("type", "regulatory_element"));
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  ASSERT_EQ(map.size(), 3u);
  const LaneRule* priority = findRule(laneById(map, 10), 50);
  ASSERT_NE(priority, nullptr);
  EXPECT_EQ(priority->kind, RuleKind::RightOfWay);
  EXPECT_EQ(priority->role, RuleRole::Priority);
  EXPECT_FALSE(priority->stop_s_m.has_value());
  for (const LaneId id : {20, 30}) {
    const Lane& lane = laneById(map, id);
    const LaneRule* rule = findRule(lane, 50);
    ASSERT_NE(rule, nullptr) << id;
    EXPECT_EQ(rule->role, RuleRole::Yield);
    ASSERT_TRUE(rule->stop_s_m.has_value()) << id;
    // Each yield lane gets the line across its own end.
    EXPECT_NEAR(*rule->stop_s_m, lane.length(), 0.05) << id;
    ASSERT_EQ(lane.stop_lines.size(), 1u) << id;
    EXPECT_TRUE(lane.stop_lines[0].must_stop) << id;
  }
  EXPECT_TRUE(laneById(map, 10).stop_lines.empty());

  // The same with undrawn (virtual) lines: yield lines.
  OsmText virtual_lines = crossing(OsmText::tag("type", "virtual"));
  virtual_lines.lanelet(10, 111, 110).lanelet(20, 121, 120);
  virtual_lines.relation(50, OsmText::member("way", 130, "ref_line") +
                                 OsmText::member("relation", 10, "right_of_way") +
                                 OsmText::member("relation", 20, "yield") +
                                 OsmText::tag("subtype", "right_of_way") +
                                 OsmText::tag("type", "regulatory_element"));
  const Map yield_map = parseOsmMap(virtual_lines.str(), "inline.osm");
  ASSERT_EQ(laneById(yield_map, 20).stop_lines.size(), 1u);
  EXPECT_FALSE(laneById(yield_map, 20).stop_lines[0].must_stop);
}

TEST(OsmParse, LaneletReferencingARuleWithoutARoleWarns) {
  OsmText osm = crossing("");
  osm.lanelet(10, 111, 110)
      .lanelet(20, 121, 120, OsmText::member("relation", 50, "regulatory_element"));
  osm.relation(50, OsmText::member("relation", 10, "right_of_way") +
                       OsmText::tag("subtype", "right_of_way") +
                       OsmText::tag("type", "regulatory_element"));
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  EXPECT_TRUE(laneById(map, 20).rules.empty());
  EXPECT_MESSAGE(map.diagnostics().warnings, "inline.osm: lanelet 20", "50",
                 "no right_of_way or yield role");
}

TEST(OsmParse, AllWayStopPairsRefLinesWithYieldLaneletsByOrder) {
  OsmText osm = crossing(OsmText::tag("type", "stop_line"));
  osm.lanelet(20, 121, 120).lanelet(30, 141, 140);
  osm.relation(
      51, OsmText::member("way", 130, "ref_line") + OsmText::member("way", 150, "ref_line") +
              OsmText::member("relation", 20, "yield") + OsmText::member("relation", 30, "yield") +
              OsmText::tag("subtype", "all_way_stop") + OsmText::tag("type", "regulatory_element"));
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  for (const LaneId id : {20, 30}) {
    const Lane& lane = laneById(map, id);
    const LaneRule* rule = findRule(lane, 51);
    ASSERT_NE(rule, nullptr) << id;
    EXPECT_EQ(rule->kind, RuleKind::AllWayStop);
    EXPECT_EQ(rule->role, RuleRole::Yield);
    ASSERT_TRUE(rule->stop_s_m.has_value()) << id;
    EXPECT_NEAR(*rule->stop_s_m, lane.length(), 0.05) << id;
    ASSERT_EQ(lane.stop_lines.size(), 1u);
    EXPECT_TRUE(lane.stop_lines[0].must_stop);
  }
  EXPECT_FALSE(anyContains(map.diagnostics().warnings, {"proximity"}));
}

TEST(OsmParse, AllWayStopWithMismatchedRefLinesMatchesByProximityAndWarns) {
  OsmText osm = crossing(OsmText::tag("type", "stop_line"));
  osm.lanelet(20, 121, 120).lanelet(30, 141, 140);
  osm.relation(
      51, OsmText::member("way", 150, "ref_line") + OsmText::member("relation", 20, "yield") +
              OsmText::member("relation", 30, "yield") + OsmText::tag("subtype", "all_way_stop") +
              OsmText::tag("type", "regulatory_element"));
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  EXPECT_MESSAGE(map.diagnostics().warnings, "inline.osm", "51", "1 ref_line(s) for 2 yield",
                 "proximity");
  const LaneRule* rule30 = findRule(laneById(map, 30), 51);
  ASSERT_NE(rule30, nullptr);
  ASSERT_TRUE(rule30->stop_s_m.has_value());
  EXPECT_NEAR(*rule30->stop_s_m, laneById(map, 30).length(), 0.05);
}

TEST(OsmParse, TrafficLightReferencedByALanelet) {
  OsmText osm = crossing(OsmText::tag("type", "stop_line"));
  osm.lanelet(10, 111, 110)
      .lanelet(20, 121, 120, OsmText::member("relation", 52, "regulatory_element"));
  osm.way(160, {{5, -2}, {5, -1}}, OsmText::tag("type", "traffic_light"));
  osm.relation(52, OsmText::member("way", 130, "ref_line") + OsmText::member("way", 160, "refers") +
                       OsmText::tag("subtype", "traffic_light") +
                       OsmText::tag("type", "regulatory_element"));
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  const LaneRule* rule = findRule(laneById(map, 20), 52);
  ASSERT_NE(rule, nullptr);
  EXPECT_EQ(rule->kind, RuleKind::TrafficLight);
  EXPECT_EQ(rule->role, RuleRole::Yield);
  ASSERT_TRUE(rule->stop_s_m.has_value());
  EXPECT_NEAR(*rule->stop_s_m, laneById(map, 20).length(), 0.05);
  EXPECT_TRUE(laneById(map, 10).rules.empty());
  // The signal state is unknown: the line is where a vehicle waits when it has to, not a stop
  // every time (a mandatory stop would be a permanent red).
  ASSERT_EQ(laneById(map, 20).stop_lines.size(), 1u);
  EXPECT_FALSE(laneById(map, 20).stop_lines[0].must_stop);
  // Way 150 is a stop line no rule uses: a plain marking.
  ASSERT_EQ(map.plainStopLines().size(), 1u);
  EXPECT_EQ(map.plainStopLines()[0].source_id, 150);
}

TEST(OsmParse, TrafficLightWithoutRefLineHasItsLineAtTheLaneletEnd) {
  OsmText osm = crossing("");
  osm.lanelet(20, 121, 120, OsmText::member("relation", 52, "regulatory_element"));
  osm.way(160, {{5, -2}, {5, -1}}, OsmText::tag("type", "traffic_light"));
  osm.relation(52, OsmText::member("way", 160, "refers") + OsmText::tag("subtype", "traffic_light") +
                       OsmText::tag("type", "regulatory_element"));
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  const Lane& lane = laneById(map, 20);
  const LaneRule* rule = findRule(lane, 52);
  ASSERT_NE(rule, nullptr);
  ASSERT_TRUE(rule->stop_s_m.has_value());
  EXPECT_NEAR(*rule->stop_s_m, lane.length() - 0.5, 1e-6);
  ASSERT_EQ(lane.stop_lines.size(), 1u);
  EXPECT_EQ(lane.stop_lines[0].source_id, 52) << "a line without a way carries the element's id";
  EXPECT_FALSE(lane.stop_lines[0].must_stop);
}

/// Lanelet 20 (northbound, ending at y = -2) references element 60, a traffic_sign whose `refers`
/// is way 161 tagged `sign_tags` and whose ref_line is way 130 (if `with_line`); lanelet 10 crosses.
OsmText stopSignCrossing(const std::string& sign_tags, const std::string& element_tags,
                         bool with_line) {
  OsmText osm = crossing(OsmText::tag("type", "stop_line"));
  osm.lanelet(10, 111, 110)
      .lanelet(20, 121, 120, OsmText::member("relation", 60, "regulatory_element"));
  osm.way(161, {{5, -3}, {5, -2.5}}, sign_tags);
  osm.relation(60, (with_line ? OsmText::member("way", 130, "ref_line") : std::string()) +
                       OsmText::member("way", 161, "refers") + element_tags +
                       OsmText::tag("subtype", "traffic_sign") +
                       OsmText::tag("type", "regulatory_element"));
  return osm;
}

TEST(OsmParse, StopSignElementStopsItsLaneletAtItsRefLine) {
  // As Autoware writes it: the sign is a traffic_sign way with subtype stop_sign.
  const OsmText osm = stopSignCrossing(
      OsmText::tag("subtype", "stop_sign") + OsmText::tag("type", "traffic_sign"), "", true);
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  const Lane& lane = laneById(map, 20);
  const LaneRule* rule = findRule(lane, 60);
  ASSERT_NE(rule, nullptr);
  EXPECT_EQ(rule->kind, RuleKind::StopSign);
  EXPECT_EQ(rule->role, RuleRole::Yield);
  ASSERT_TRUE(rule->stop_s_m.has_value());
  EXPECT_NEAR(*rule->stop_s_m, lane.length(), 0.05);
  ASSERT_EQ(lane.stop_lines.size(), 1u);
  EXPECT_EQ(lane.stop_lines[0].source_id, 130);
  EXPECT_TRUE(lane.stop_lines[0].must_stop);
  EXPECT_TRUE(laneById(map, 10).rules.empty()) << "the crossing lanelet does not reference it";
  EXPECT_TRUE(laneById(map, 10).stop_lines.empty());
  // 130 is the element's line; 150 is referenced by nothing.
  ASSERT_EQ(map.plainStopLines().size(), 1u);
  EXPECT_EQ(map.plainStopLines()[0].source_id, 150);
  EXPECT_FALSE(anyContains(map.diagnostics().warnings, {"unsupported"}));
}

TEST(OsmParse, StopSignNamedBySignCodeOrSignTypeTag) {
  // A US sign code on the sign, and an element without a refers subtype that names the sign itself.
  const OsmText us = stopSignCrossing(
      OsmText::tag("subtype", "usR1-1") + OsmText::tag("type", "traffic_sign"), "", true);
  const Map us_map = parseOsmMap(us.str(), "us.osm");  // the rule points into it: keep it alive
  const LaneRule* rule = findRule(laneById(us_map, 20), 60);
  ASSERT_NE(rule, nullptr);
  EXPECT_EQ(rule->kind, RuleKind::StopSign);
  const OsmText tagged =
      stopSignCrossing(OsmText::tag("type", "traffic_sign"), OsmText::tag("sign_type", "de206"), false);
  const Map map = parseOsmMap(tagged.str(), "de.osm");
  const Lane& lane = laneById(map, 20);
  rule = findRule(lane, 60);
  ASSERT_NE(rule, nullptr);
  EXPECT_EQ(rule->kind, RuleKind::StopSign);
  // Without a ref_line the stop is at the lanelet's end, and both drawn lines are plain markings.
  ASSERT_TRUE(rule->stop_s_m.has_value());
  EXPECT_NEAR(*rule->stop_s_m, lane.length() - 0.5, 1e-6);
  ASSERT_EQ(lane.stop_lines.size(), 1u);
  EXPECT_TRUE(lane.stop_lines[0].must_stop);
  EXPECT_EQ(map.plainStopLines().size(), 2u);
  // A national code on the sign and the kind in sign_type: still a stop sign.
  const OsmText both = stopSignCrossing(
      OsmText::tag("subtype", "jp330") + OsmText::tag("type", "traffic_sign"),
      OsmText::tag("sign_type", "stop_sign"), true);
  const Map jp_map = parseOsmMap(both.str(), "jp.osm");
  rule = findRule(laneById(jp_map, 20), 60);
  ASSERT_NE(rule, nullptr);
  EXPECT_EQ(rule->kind, RuleKind::StopSign);
}

TEST(OsmParse, TrafficSignThatIsNotAStopSignIsIgnored) {
  const OsmText osm = stopSignCrossing(
      OsmText::tag("subtype", "de205") + OsmText::tag("type", "traffic_sign"), "", true);
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  EXPECT_TRUE(laneById(map, 20).rules.empty());
  EXPECT_TRUE(laneById(map, 20).stop_lines.empty());
  EXPECT_MESSAGE(map.diagnostics().warnings, "inline.osm", "ignored 1", "traffic_sign (de205) 1");
  EXPECT_EQ(map.plainStopLines().size(), 2u) << "an ignored element's line gives no stop either";
}

TEST(OsmParse, AllWayStopRefusesRightOfWayLanelets) {
  OsmText osm = crossing(OsmText::tag("type", "stop_line"));
  osm.lanelet(10, 111, 110).lanelet(20, 121, 120).lanelet(30, 141, 140);
  osm.relation(
      51, OsmText::member("relation", 10, "right_of_way") + OsmText::member("relation", 20, "yield") +
              OsmText::member("relation", 30, "yield") + OsmText::tag("subtype", "all_way_stop") +
              OsmText::tag("type", "regulatory_element"));
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  EXPECT_TRUE(laneById(map, 10).rules.empty());
  EXPECT_MESSAGE(map.diagnostics().warnings, "inline.osm: regulatory element 51", "lanelet 10",
                 "right_of_way", "takes no part");
  // Without ref_lines every yield lanelet stops at its end (Lanelet2's AllWayStop).
  for (const LaneId id : {20, 30}) {
    const Lane& lane = laneById(map, id);
    const LaneRule* rule = findRule(lane, 51);
    ASSERT_NE(rule, nullptr) << id;
    EXPECT_EQ(rule->kind, RuleKind::AllWayStop);
    ASSERT_TRUE(rule->stop_s_m.has_value()) << id;
    EXPECT_NEAR(*rule->stop_s_m, lane.length() - 0.5, 1e-6) << id;
    ASSERT_EQ(lane.stop_lines.size(), 1u) << id;
    EXPECT_TRUE(lane.stop_lines[0].must_stop) << id;
  }
}

TEST(OsmParse, FallbackRightOfWayGivesNoMandatoryStop) {
  OsmText osm = crossing(OsmText::tag("type", "stop_line"));
  osm.lanelet(10, 111, 110).lanelet(20, 121, 120);
  osm.relation(50, OsmText::member("way", 130, "ref_line") +
                       OsmText::member("relation", 10, "right_of_way") +
                       OsmText::member("relation", 20, "yield") + OsmText::tag("fallback", "yes") +
                       OsmText::tag("subtype", "right_of_way") +
                       OsmText::tag("type", "regulatory_element"));
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  const Lane& yielding = laneById(map, 20);
  ASSERT_NE(findRule(yielding, 50), nullptr);
  EXPECT_EQ(findRule(yielding, 50)->role, RuleRole::Yield) << "the roles still hold";
  ASSERT_EQ(yielding.stop_lines.size(), 1u);
  EXPECT_EQ(yielding.stop_lines[0].source_id, 130);
  EXPECT_FALSE(yielding.stop_lines[0].must_stop) << "drawn as a stop line, but only a fallback";
}

TEST(OsmParse, RightOfWayWithoutRefLineYieldsAtTheEndOfTheYieldLanelet) {
  OsmText osm = crossing("");
  osm.lanelet(10, 111, 110).lanelet(20, 121, 120);
  osm.relation(50, OsmText::member("relation", 10, "right_of_way") +
                       OsmText::member("relation", 20, "yield") +
                       OsmText::tag("subtype", "right_of_way") +
                       OsmText::tag("type", "regulatory_element"));
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  const Lane& yielding = laneById(map, 20);
  ASSERT_EQ(yielding.stop_lines.size(), 1u);
  EXPECT_NEAR(yielding.stop_lines[0].s_m, yielding.length() - 0.5, 1e-6);
  EXPECT_FALSE(yielding.stop_lines[0].must_stop) << "a yield line, not a stop";
  EXPECT_TRUE(laneById(map, 10).stop_lines.empty()) << "the right_of_way lanelet gets no line";
}

TEST(OsmParse, UnsupportedRegulatoryElementsAreSummarisedInOneWarning) {
  OsmText osm = twoLaneletsInARow(OsmText::member("relation", 53, "regulatory_element"));
  osm.relation(
      53, OsmText::tag("subtype", "traffic_sign") + OsmText::tag("type", "regulatory_element"));
  osm.relation(
      54, OsmText::tag("subtype", "traffic_sign") + OsmText::tag("type", "regulatory_element"));
  osm.relation(
      55, OsmText::tag("subtype", "detection_area") + OsmText::tag("type", "regulatory_element"));
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  EXPECT_TRUE(laneById(map, 1).rules.empty());
  EXPECT_MESSAGE(map.diagnostics().warnings, "inline.osm", "ignored 3", "detection_area 1",
                 "traffic_sign (no sign type) 2");
}

TEST(OsmParse, StopLineThatNoRuleReferencesIsAPlainMarkingWarnedAboutOnce) {
  OsmText osm = twoLaneletsInARow();
  osm.way(70, {{5, -0.5}, {5, 4}}, OsmText::tag("type", "stop_line"));
  osm.way(71, {{15, -0.5}, {15, 4}}, OsmText::tag("type", "stop_line"));
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  EXPECT_TRUE(laneById(map, 1).stop_lines.empty()) << "a line without a rule gives no stop";
  EXPECT_TRUE(laneById(map, 2).stop_lines.empty());
  ASSERT_EQ(map.plainStopLines().size(), 2u);
  EXPECT_EQ(map.plainStopLines()[0].source_id, 70);
  EXPECT_EQ(map.plainStopLines()[1].source_id, 71);
  EXPECT_EQ(map.plainStopLines()[0].line.size(), 2u);
  const auto& warnings = map.diagnostics().warnings;
  EXPECT_EQ(std::count_if(warnings.begin(), warnings.end(),
                          [](const std::string& m) { return m.find("plain marking") != m.npos; }),
            1);
  EXPECT_MESSAGE(warnings, "inline.osm: 2 stop line(s)", "plain markings", "ways 70, 71");
}

TEST(OsmParse, BoundSplitIntoSeveralWaysIsJoinedAtSharedNodes) {
  // As in the INTERACTION originals drawn in JOSM: a bound listed as several ways with the same
  // role, sharing end nodes, the second one drawn backwards.
  OsmText osm;
  osm.node(1, 0, 3.5).node(2, 4, 3.5).node(3, 10, 3.5).node(4, 0, 0).node(5, 10, 0);
  osm.wayOf(201, {1, 2}).wayOf(202, {3, 2}).wayOf(203, {4, 5});
  osm.relation(1, OsmText::member("way", 201, "left") + OsmText::member("way", 202, "left") +
                      OsmText::member("way", 203, "right") + OsmText::tag("type", "lanelet"));
  // A neighbour on the left with the same two ways: both know the bound by its longest way, 202.
  osm.node(6, 0, 7).node(7, 10, 7).wayOf(204, {6, 7});
  osm.relation(2, OsmText::member("way", 204, "left") + OsmText::member("way", 201, "right") +
                      OsmText::member("way", 202, "right") + OsmText::tag("type", "lanelet"));
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  ASSERT_EQ(map.size(), 2u);
  const Lane& lane = laneById(map, 1);
  EXPECT_NEAR(lane.length(), 10.0, 1e-6);
  EXPECT_NEAR(lane.left.front().x(), 0.0, 1e-9);
  EXPECT_NEAR(lane.left.back().x(), 10.0, 1e-9);
  EXPECT_TRUE(map.diagnostics().warnings.empty()) << joined(map.diagnostics().warnings);
  EXPECT_EQ(lane.left_neighbor, map.find(2));

  // Ways that share no node are joined across the gap, with a warning.
  OsmText gap;
  gap.node(1, 0, 3.5).node(2, 4, 3.5).node(8, 4.2, 3.5).node(3, 10, 3.5);
  gap.node(4, 0, 0).node(5, 10, 0);
  gap.wayOf(201, {1, 2}).wayOf(202, {8, 3}).wayOf(203, {4, 5});
  gap.relation(1, OsmText::member("way", 201, "left") + OsmText::member("way", 202, "left") +
                      OsmText::member("way", 203, "right") + OsmText::tag("type", "lanelet"));
  const Map gap_map = parseOsmMap(gap.str(), "inline.osm");
  EXPECT_NEAR(gap_map.lane(0).length(), 10.0, 1e-6);
  EXPECT_MESSAGE(gap_map.diagnostics().warnings, "inline.osm: lanelet 1", "201", "202",
                 "share no end node", "0.2 m");
}

// ---------------------------------------------------------------------------------------------
// Bad input

TEST(OsmParse, MalformedXmlNamesTheFileAndLine) {
  const std::string text =
      "<?xml version='1.0'?>\n<osm version='0.6'>\n  <node id='1' lat='0'\n"
      "</osm>\n";
  const std::string message = messageOf([&] { parseOsmMap(text, "inline.osm"); });
  EXPECT_EQ(message.rfind("inline.osm:", 0), 0u) << message;
  EXPECT_NE(message.find("malformed XML"), std::string::npos) << message;
  EXPECT_TRUE(message.find("inline.osm:3:") == 0 || message.find("inline.osm:4:") == 0) << message;
  const std::string mismatch =
      messageOf([] { parseOsmMap("<osm>\n<node id='1'>\n</way>\n</osm>\n", "inline.osm"); });
  EXPECT_EQ(mismatch.rfind("inline.osm:3:", 0), 0u) << mismatch;
}

TEST(OsmParse, RootOtherThanOsmIsAMapError) {
  const std::string message = messageOf([] { parseOsmMap("<gpx><trk/></gpx>", "inline.osm"); });
  EXPECT_NE(message.find("inline.osm"), std::string::npos) << message;
  EXPECT_NE(message.find("<gpx>"), std::string::npos) << message;
  EXPECT_NE(message.find("<osm>"), std::string::npos) << message;
  EXPECT_THROW(parseOsmMap("", "inline.osm"), MapError);
}

TEST(OsmParse, UnreadableFileIsAOneLineMapError) {
  const std::string message = messageOf([] { loadOsmMap("/nonexistent/none.osm"); });
  EXPECT_NE(message.find("/nonexistent/none.osm"), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  const std::string directory = messageOf([] { loadOsmMap("/tmp"); });
  EXPECT_NE(directory.find("/tmp"), std::string::npos) << directory;
  EXPECT_NE(directory.find("directory"), std::string::npos) << directory;
}

TEST(OsmParse, LoadOsmMapNamesMessagesByTheFileBaseName) {
  const auto path = std::filesystem::temp_directory_path() / "interplay_osm_loader_test.osm";
  {
    std::ofstream out(path);
    out << twoLaneletsInARow(OsmText::tag("speed_limit", "fast")).str();
  }
  const Map map = loadOsmMap(path.string());
  std::filesystem::remove(path);
  EXPECT_EQ(map.size(), 2u);
  EXPECT_MESSAGE(map.diagnostics().warnings, "interplay_osm_loader_test.osm: lanelet 1");
}

TEST(OsmParse, WayWithAMissingNodeDropsTheNode) {
  OsmText osm;
  osm.node(1, 0, 3.5).node(2, 10, 3.5).node(4, 0, 0).node(5, 10, 0);
  osm.wayOf(101, {1, 999, 2}).wayOf(102, {4, 5}).lanelet(1, 101, 102);
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  ASSERT_EQ(map.size(), 1u);
  EXPECT_NEAR(map.lane(0).length(), 10.0, 1e-6);
  EXPECT_MESSAGE(map.diagnostics().warnings, "inline.osm: way 101", "999", "missing");
}

TEST(OsmParse, WayLeftWithOnePointSkipsItsLanelet) {
  OsmText osm = twoLaneletsInARow();
  osm.node(7, 0, 7).wayOf(105, {7, 998}).lanelet(3, 105, 101);
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  EXPECT_EQ(map.size(), 2u);
  EXPECT_MESSAGE(map.diagnostics().warnings, "inline.osm: way 105", "998", "way skipped");
  EXPECT_MESSAGE(map.diagnostics().errors, "inline.osm: lanelet 3", "left bound way 105",
                 "lanelet skipped");
}

TEST(OsmParse, LaneletWithAMissingWayIsSkipped) {
  OsmText osm = twoLaneletsInARow();
  osm.lanelet(3, 999, 102);
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  EXPECT_EQ(map.size(), 2u);
  EXPECT_FALSE(map.find(3).has_value());
  EXPECT_MESSAGE(map.diagnostics().errors,
                 "inline.osm: lanelet 3: left bound way 999 is missing; lanelet skipped");
}

TEST(OsmParse, LaneletWithoutARightMemberIsSkipped) {
  OsmText osm = twoLaneletsInARow();
  osm.lanelet(3, 101, 0);
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  EXPECT_EQ(map.size(), 2u);
  EXPECT_MESSAGE(map.diagnostics().errors, "inline.osm: lanelet 3", "no right bound",
                 "lanelet skipped");
}

TEST(OsmParse, BoundWithOnePointIsSkipped) {
  OsmText osm = twoLaneletsInARow();
  osm.node(7, 0, 7).wayOf(105, {7}).lanelet(3, 105, 101);
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  EXPECT_EQ(map.size(), 2u);
  EXPECT_MESSAGE(map.diagnostics().errors, "inline.osm: lanelet 3", "left bound way 105",
                 "1 usable point", "lanelet skipped");
}

TEST(OsmParse, RegulatoryElementWithAMissingLaneletWarns) {
  OsmText osm = twoLaneletsInARow();
  osm.relation(50, OsmText::member("relation", 1, "right_of_way") +
                       OsmText::member("relation", 777, "yield") +
                       OsmText::tag("subtype", "right_of_way") +
                       OsmText::tag("type", "regulatory_element"));
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  EXPECT_NE(findRule(laneById(map, 1), 50), nullptr);
  EXPECT_MESSAGE(map.diagnostics().warnings, "inline.osm", "element 50", "lanelet 777", "missing");
}

TEST(OsmParse, LaneletWithAMissingRegulatoryElementWarns) {
  const Map map =
      parseOsmMap(twoLaneletsInARow(OsmText::member("relation", 888, "regulatory_element")).str(),
                  "inline.osm");
  EXPECT_EQ(map.size(), 2u);
  EXPECT_MESSAGE(map.diagnostics().warnings, "inline.osm: lanelet 1", "regulatory element 888",
                 "missing");
}

TEST(OsmParse, NodeWithNonNumericLatIsSkipped) {
  OsmText osm(/*latlon=*/true);
  osm.way(101, {{0, 3.5}, {10, 3.5}, {20, 3.5}}).way(102, {{0, 0}, {20, 0}}).lanelet(1, 101, 102);
  std::string text = osm.str();
  const std::string good = "<node id='10101' visible='true' version='1' lat='";
  const auto at = text.find(good);
  ASSERT_NE(at, std::string::npos);
  text.replace(at + good.size(), text.find('\'', at + good.size()) - (at + good.size()), "north");
  const Map map = parseOsmMap(text, "inline.osm");
  ASSERT_EQ(map.size(), 1u);
  EXPECT_MESSAGE(map.diagnostics().errors, "inline.osm: node 10101", "not numeric", "skipped");
  EXPECT_MESSAGE(map.diagnostics().warnings, "inline.osm: way 101", "10101");
}

TEST(OsmParse, FileWithoutADrivableLaneletIsAMapError) {
  OsmText osm;
  osm.way(101, {{0, 3.5}, {10, 3.5}})
      .way(102, {{0, 0}, {10, 0}})
      .lanelet(1, 101, 102, "", "crosswalk");
  const std::string message = messageOf([&] { parseOsmMap(osm.str(), "inline.osm"); });
  EXPECT_NE(message.find("inline.osm"), std::string::npos) << message;
  EXPECT_NE(message.find("no drivable lanelet"), std::string::npos) << message;
  EXPECT_THROW(parseOsmMap("<osm version='0.6'/>", "inline.osm"), MapError);
  // Drivable lanelets that are all broken: also a MapError.
  OsmText broken;
  broken.lanelet(1, 101, 102);
  EXPECT_THROW(parseOsmMap(broken.str(), "inline.osm"), MapError);
}

TEST(OsmParse, BowtieLaneletLoadsWithAWarningNamingIt) {
  OsmText osm;
  osm.way(101, {{10, 3.5}, {0, 3.5}}).way(102, {{0, 0}, {10, 0}}).lanelet(7, 101, 102);
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  ASSERT_EQ(map.size(), 1u);
  EXPECT_NEAR(map.lane(0).centerline.front().x(), 0.0, 1e-6);
  EXPECT_NEAR(map.lane(0).centerline.front().y(), 1.75, 1e-6);
  EXPECT_MESSAGE(map.diagnostics().warnings, "inline.osm: lanelet 7");
}

TEST(OsmParse, SwappedBoundsLoadWithAWarningNamingTheLanelet) {
  OsmText osm;
  osm.way(101, {{0, 3.5}, {10, 3.5}}).way(102, {{0, 0}, {10, 0}}).lanelet(8, 102, 101);
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  ASSERT_EQ(map.size(), 1u);
  // Which way it then runs is the builder's call; its left bound must be on its left.
  const Lane& lane = map.lane(0);
  EXPECT_GT(lane.centerline.project(lane.left.pointAt(0.5 * lane.left.length())).lateral_m, 0.0);
  EXPECT_MESSAGE(map.diagnostics().warnings, "inline.osm: lanelet 8");
}

TEST(OsmParse, TwoWayLaneletDrawnAgainstItsWaysStillGivesBothDirections) {
  // Ways drawn westbound with the left member on the south: the lanelet runs eastbound.
  OsmText osm;
  osm.way(101, {{10, 0}, {0, 0}}).way(102, {{10, 3.5}, {0, 3.5}});
  osm.lanelet(9, 102, 101, OsmText::tag("one_way", "no"));
  const Map map = parseOsmMap(osm.str(), "inline.osm");
  ASSERT_EQ(map.size(), 2u);
  const double forward = laneById(map, 9).centerline.headingAt(1.0);
  const double reverse = laneById(map, -9).centerline.headingAt(1.0);
  EXPECT_NEAR(std::abs(std::remainder(forward - reverse, 2.0 * std::numbers::pi)), std::numbers::pi,
              1e-6);
  EXPECT_FALSE(anyContains(map.diagnostics().warnings, {"reverse direction"}))
      << joined(map.diagnostics().warnings);
}

// ---------------------------------------------------------------------------------------------
// Recorded maps (skipped without ../shared/data)

TEST(OsmSharedMaps, AllMapsLoadWithTheirLaneCounts) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  // Drivable lanelet relations counted in the files (mapping_example: 337 road + 8 highway, plus
  // one reverse lane for each of its 77 one_way=no roads).
  const std::vector<std::pair<std::string, std::size_t>> maps = {
      {"interaction/maps/original/DR_CHN_Merging_ZS.osm", 49},
      {"interaction/maps/original/DR_DEU_Merging_MT.osm", 14},
      {"interaction/maps/original/DR_DEU_Roundabout_OF.osm", 48},
      {"interaction/maps/original/DR_USA_Intersection_EP0.osm", 59},
      {"interaction/maps/original/DR_USA_Roundabout_FT.osm", 48},
      {"interaction/maps/original/TC_BGR_Intersection_VA.osm", 38},
      {"interaction/maps/lanelet2_written/DR_USA_Intersection_EP0.osm", 59},
      {"interaction/maps/lanelet2_written/DR_USA_Roundabout_FT.osm", 48},
      {"interaction/maps/lanelet2_written/TestScenarioForScripts.osm", 2},
  };
  for (const auto& [file, lanes] : maps) {
    SCOPED_TRACE(file);
    const Map map = loadShared(file);
    EXPECT_EQ(map.size(), lanes);
    EXPECT_TRUE(map.diagnostics().errors.empty()) << joined(map.diagnostics().errors);
  }
  const Map example = loadShared("lanelet2/mapping_example.osm", karlsruheOrigin());
  EXPECT_EQ(example.size(), 345u + 77u);
  EXPECT_MESSAGE(example.diagnostics().warnings, "mapping_example.osm", "bicycle_lane 14",
                 "crosswalk 8", "rail 2", "walkway 2");
}

TEST(OsmSharedMaps, MappingExampleWithOriginZeroIsProjectedInZone31) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  const Map local = loadShared("lanelet2/mapping_example.osm", karlsruheOrigin());
  const Map forced = loadShared("lanelet2/mapping_example.osm");
  ASSERT_EQ(local.size(), forced.size());
  // Its own origin gives small coordinates; the forced zone only scales lengths by ~0.19 %.
  EXPECT_LT(local.bounds().max.cwiseAbs().maxCoeff(), 5000.0);
  EXPECT_LT(local.bounds().min.cwiseAbs().maxCoeff(), 5000.0);
  EXPECT_GT(forced.bounds().min.y(), 5.4e6);
  double local_length = 0.0, forced_length = 0.0;
  for (LaneIndex i = 0; i < local.size(); ++i) {
    local_length += local.lane(i).length();
    forced_length += forced.lane(i).length();
  }
  EXPECT_NEAR(forced_length / local_length, 1.00152 / 0.99962, 5e-4);
}

/// Expects the same lanes, successors, subtypes, speeds and rules; returns the ids of the lanes
/// whose centrelines differ by more than 1e-6 m, with their largest deviation.
std::map<LaneId, double> expectSameLaneGraph(const Map& a, const Map& b) {
  std::map<LaneId, double> moved;
  EXPECT_EQ(a.size(), b.size());
  for (const Lane& lane : a.lanes()) {
    SCOPED_TRACE("lane " + std::to_string(lane.id));
    const auto other_index = b.find(lane.id);
    if (!other_index) {
      ADD_FAILURE() << "missing in the second map";
      continue;
    }
    const Lane& other = b.lane(*other_index);
    EXPECT_EQ(successorIds(a, lane.id), successorIds(b, lane.id));
    EXPECT_EQ(lane.subtype, other.subtype);
    EXPECT_DOUBLE_EQ(lane.speed_limit_mps, other.speed_limit_mps);
    EXPECT_EQ(lane.left_neighbor == kNoLane, other.left_neighbor == kNoLane);
    EXPECT_EQ(lane.right_neighbor == kNoLane, other.right_neighbor == kNoLane);
    EXPECT_EQ(lane.rules.size(), other.rules.size());
    for (std::size_t i = 0; i < std::min(lane.rules.size(), other.rules.size()); ++i) {
      EXPECT_EQ(lane.rules[i].source_id, other.rules[i].source_id);
      EXPECT_EQ(lane.rules[i].kind, other.rules[i].kind);
      EXPECT_EQ(lane.rules[i].role, other.rules[i].role);
      EXPECT_EQ(lane.rules[i].stop_s_m.has_value(), other.rules[i].stop_s_m.has_value());
    }
    double deviation = 0.0;
    if (lane.centerline.size() == other.centerline.size()) {
      for (std::size_t i = 0; i < lane.centerline.size(); ++i)
        deviation = std::max(deviation,
                             (lane.centerline.points()[i] - other.centerline.points()[i]).norm());
    } else {
      for (const Vec2& p : lane.centerline.points())
        deviation = std::max(deviation, other.centerline.project(p).distance_m);
      deviation = std::max(deviation, 1e-3);  // a different resampling is a difference anyway
    }
    if (deviation > 1e-6) moved[lane.id] = deviation;
  }
  return moved;
}

TEST(OsmSharedMaps, TwoWritingsGiveTheSameLaneGraph) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  // The lanelet2 writing is not a pure re-serialisation: it merged the JOSM bounds made of several
  // ways (FT 30000, 30016, 30045, ...: identical after joining) and moved a few nodes by up to
  // 1.4 m (EP0 nodes 1050, 1106, 1147, 1194, 1206, 1254, 1431; FT 1291, 1480, 1481). Only the
  // lanes on those nodes may differ, and only slightly.
  const std::vector<std::pair<std::string, std::set<LaneId>>> cases = {
      {"DR_USA_Intersection_EP0.osm", {30005, 30026, 30031}},
      {"DR_USA_Roundabout_FT.osm", {30018}}};
  for (const auto& [name, edited] : cases) {
    SCOPED_TRACE(name);
    const Map original = loadShared("interaction/maps/original/" + name);
    const Map written = loadShared("interaction/maps/lanelet2_written/" + name);
    const auto moved = expectSameLaneGraph(original, written);
    std::set<LaneId> moved_ids;
    for (const auto& [id, deviation] : moved) {
      moved_ids.insert(id);
      EXPECT_LT(deviation, 1.5) << id;
    }
    EXPECT_EQ(moved_ids, edited);
  }
}

TEST(OsmSharedMaps, Ep0SuccessorsMatchTheSharedNodes) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  const Map map = loadShared("interaction/maps/original/DR_USA_Intersection_EP0.osm");
  // Checked in the XML: 30003 (left way 10019 1125 -> 1243, right 10100 1150 -> 1315) and 30013
  // (left 10049 1216 -> 1243, right 10096 1000 -> 1315) both end where 30012 (left 10047 from
  // 1243, right 10061 from 1315) starts: two lanes merging into one.
  EXPECT_EQ(successorIds(map, 30003), (std::set<LaneId>{30012}));
  EXPECT_EQ(successorIds(map, 30013), (std::set<LaneId>{30012}));
  EXPECT_EQ(successorIds(map, 30012), (std::set<LaneId>{30034}));
  EXPECT_EQ(laneById(map, 30012).predecessors.size(), 2u);
  // A chain through the all-way stop: 30008 -> 30046 -> 30026 -> 30047.
  EXPECT_EQ(successorIds(map, 30008), (std::set<LaneId>{30046}));
  EXPECT_EQ(successorIds(map, 30046), (std::set<LaneId>{30026}));
  EXPECT_EQ(successorIds(map, 30026), (std::set<LaneId>{30047}));
  // Node 1000 (see OsmProjection) starts 30013's right bound.
  EXPECT_NEAR(laneById(map, 30013).right.front().x(), 1033.21, 0.01);
  EXPECT_NEAR(laneById(map, 30013).right.front().y(), 979.06, 0.01);
  // 30011 is one of the lanelets drawn with ways in opposite directions; the builder repairs it.
  EXPECT_MESSAGE(map.diagnostics().warnings, "DR_USA_Intersection_EP0.osm: lanelet 30011");
}

TEST(OsmSharedMaps, Ep0Rules) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  const Map map = loadShared("interaction/maps/original/DR_USA_Intersection_EP0.osm");
  const auto expectRule = [&](LaneId id, std::int64_t element, RuleKind kind, RuleRole role,
                              bool with_stop) {
    SCOPED_TRACE("lanelet " + std::to_string(id) + ", element " + std::to_string(element));
    const LaneRule* rule = findRule(laneById(map, id), element);
    ASSERT_NE(rule, nullptr);
    EXPECT_EQ(rule->kind, kind);
    EXPECT_EQ(rule->role, role);
    EXPECT_EQ(rule->stop_s_m.has_value(), with_stop);
  };
  expectRule(30056, 50002, RuleKind::RightOfWay, RuleRole::Yield, true);
  expectRule(30012, 50002, RuleKind::RightOfWay, RuleRole::Priority, false);
  expectRule(30035, 50002, RuleKind::RightOfWay, RuleRole::Priority, false);
  expectRule(30057, 50003, RuleKind::RightOfWay, RuleRole::Yield, true);
  expectRule(30015, 50003, RuleKind::RightOfWay, RuleRole::Priority, false);
  for (const LaneId id : {30028, 30048, 30041, 30046})
    expectRule(id, 50001, RuleKind::AllWayStop, RuleRole::Yield, true);
  // 50002's ref line 10105 is drawn as a stop line (with a stop sign): a full stop.
  const Lane& yielding = laneById(map, 30056);
  ASSERT_FALSE(yielding.stop_lines.empty());
  EXPECT_TRUE(yielding.stop_lines.front().must_stop);
  // The all-way stop lines lie near the ends of their lanes.
  for (const LaneId id : {30028, 30048, 30041, 30046}) {
    const Lane& lane = laneById(map, id);
    EXPECT_GT(*findRule(lane, 50001)->stop_s_m, 0.5 * lane.length()) << id;
  }
  // Speed limit element 50000 (sign_type 15mph) is referenced by every lanelet.
  for (const Lane& lane : map.lanes()) {
    EXPECT_NEAR(lane.speed_limit_mps, 6.7056, 1e-9) << lane.id;
    EXPECT_TRUE(lane.speed_limit_from_map) << lane.id;
  }
  // Lanes outside the rules have none, apart from the speed limit.
  EXPECT_TRUE(laneById(map, 30000).rules.empty());
  // All five stop_line ways are ref_lines of its elements: none is a plain marking.
  EXPECT_TRUE(map.plainStopLines().empty());
}

TEST(OsmSharedMaps, FtRules) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  const Map map = loadShared("interaction/maps/original/DR_USA_Roundabout_FT.osm");
  const std::vector<std::tuple<std::int64_t, LaneId, LaneId>> elements = {
      {50001, 30028, 30016}, {50002, 30043, 30044}, {50003, 30039, 30023}, {50004, 30020, 30027},
      {50005, 30042, 30041}, {50006, 30039, 30006}, {50007, 30002, 30022}};
  for (const auto& [element, priority, yield] : elements) {
    SCOPED_TRACE("element " + std::to_string(element));
    const LaneRule* p = findRule(laneById(map, priority), element);
    const LaneRule* y = findRule(laneById(map, yield), element);
    ASSERT_NE(p, nullptr);
    ASSERT_NE(y, nullptr);
    EXPECT_EQ(p->role, RuleRole::Priority);
    EXPECT_EQ(y->role, RuleRole::Yield);
    EXPECT_EQ(y->kind, RuleKind::RightOfWay);
    EXPECT_TRUE(y->stop_s_m.has_value());
  }
  // FT's ref lines are virtual: yield lines, not stops.
  const Lane& lane = laneById(map, 30016);
  ASSERT_FALSE(lane.stop_lines.empty());
  EXPECT_FALSE(lane.stop_lines.front().must_stop);
  for (const Lane& l : map.lanes()) EXPECT_NEAR(l.speed_limit_mps, 25 * 0.44704, 1e-9) << l.id;
}

TEST(OsmSharedMaps, VaHasNoRulesAndItsStopLinesArePlainMarkings) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  const Map map = loadShared("interaction/maps/original/TC_BGR_Intersection_VA.osm");
  for (const Lane& lane : map.lanes()) {
    EXPECT_TRUE(lane.rules.empty()) << lane.id;
    EXPECT_FALSE(lane.speed_limit_from_map) << lane.id;
    EXPECT_TRUE(lane.stop_lines.empty()) << lane.id << ": no regulatory element, so no stop";
  }
  // Its five stop_line ways, referenced by no element, warned about in one message.
  EXPECT_EQ(map.plainStopLines().size(), 5u);
  const auto& warnings = map.diagnostics().warnings;
  EXPECT_EQ(std::count_if(warnings.begin(), warnings.end(),
                          [](const std::string& m) { return m.find("plain markings") != m.npos; }),
            1);
  EXPECT_MESSAGE(warnings, "TC_BGR_Intersection_VA.osm: 5 stop line(s)", "plain markings");
}

TEST(OsmSharedMaps, MappingExampleRules) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  const Map map = loadShared("lanelet2/mapping_example.osm", karlsruheOrigin());
  const LaneRule* light = findRule(laneById(map, 45014), 45226);
  ASSERT_NE(light, nullptr);
  EXPECT_EQ(light->kind, RuleKind::TrafficLight);
  EXPECT_EQ(light->role, RuleRole::Yield);
  EXPECT_TRUE(light->stop_s_m.has_value());
  // Line 43584 is the ref_line of the light 45226 and of the fallback right_of_way 45230: neither
  // makes it a mandatory stop (unknown signal state; a fallback holds only when the light is out).
  std::size_t lines_43584 = 0;
  for (const StopLine& line : laneById(map, 45014).stop_lines)
    if (line.source_id == 43584) {
      ++lines_43584;
      EXPECT_FALSE(line.must_stop);
    }
  EXPECT_GT(lines_43584, 0u);
  // 28 stop_line ways, 4 of them ref_lines of the lights and right_of_way elements.
  EXPECT_EQ(map.plainStopLines().size(), 24u);
  const LaneRule* yield = findRule(laneById(map, 45014), 45230);
  ASSERT_NE(yield, nullptr);
  EXPECT_EQ(yield->role, RuleRole::Yield);
  const LaneRule* priority = findRule(laneById(map, 44968), 45236);
  ASSERT_NE(priority, nullptr);
  EXPECT_EQ(priority->role, RuleRole::Priority);
  // 45070 lists right_of_way element 45230, which gives it no role.
  EXPECT_EQ(findRule(laneById(map, 45070), 45230), nullptr);
  EXPECT_MESSAGE(map.diagnostics().warnings, "mapping_example.osm: lanelet 45070", "45230");
  // Speed limit element 45390 only refers to a de274_1 sign.
  EXPECT_MESSAGE(map.diagnostics().warnings, "45390", "de274_1");
  // Two-way roads come with their reverse lanes.
  EXPECT_TRUE(map.find(-42973).has_value());
}

}  // namespace
}  // namespace interplay
