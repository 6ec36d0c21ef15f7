// The map summary behind `interplay map`, its JSON form, and the SVG drawing.

#include "interplay/map/json_map.hpp"
#include "interplay/map/osm_loader.hpp"
#include "interplay/map/svg.hpp"
#include "interplay/routing/map_report.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

using namespace interplay;

namespace {

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST(MapReport, CountsLanesConflictsAndRoutesOfTheIntersection) {
  const Map map = loadBuiltinMap("intersection4");
  const MapSummary s = summarizeMap(map);
  EXPECT_EQ(s.lanes, 20u);
  EXPECT_EQ(s.entry_lanes, 4u);
  EXPECT_EQ(s.exit_lanes, 4u);
  EXPECT_EQ(s.merging_pairs, 12u) << "three connectors merge into each outgoing lane";
  EXPECT_EQ(s.diverging_pairs, 12u) << "three connectors split from each incoming lane";
  EXPECT_EQ(s.conflicts, s.crossing_pairs + s.merging_pairs);
  EXPECT_GE(s.crossing_pairs, 16u) << "a 4-leg junction with all 12 movements has 16 crossing points";
  EXPECT_EQ(s.routes, 4u) << "100 m approaches: a 30 m search from their start stays on them";
  EXPECT_EQ(s.yield_lanes, 2u);
  EXPECT_EQ(s.stop_lines, 2u);
  RouteSearchOptions far;
  far.horizon_m = 150.0;
  EXPECT_EQ(summarizeMap(map, far).routes, 12u) << "every movement once";
}

TEST(MapReport, JsonHasTheDocumentedKeys) {
  const Map map = loadBuiltinMap("intersection4");
  const auto j = nlohmann::json::parse(toJson(summarizeMap(map)));
  for (const char* key : {"lanes", "conflicts", "entry_lanes", "routes", "warnings", "errors", "source", "load_ms"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["lanes"], 20);
  EXPECT_TRUE(j["warnings"].is_array());
  EXPECT_TRUE(j["errors"].is_array());
  EXPECT_EQ(j["stop_sign_lanes"], 0);
  EXPECT_TRUE(j["plain_stop_lines"].is_array());
  EXPECT_TRUE(j["plain_stop_lines"].empty());
}

TEST(MapReport, ListsStopLinesThatNoRuleReferencesAndStopSignLanes) {
  // A road with a stop sign (element 60, line 130) and a drawn stop line 131 that no rule uses.
  const std::string osm = R"(<?xml version='1.0'?>
<osm version='0.6'>
  <node id='1' lat='0' lon='0'><tag k='local_x' v='0'/><tag k='local_y' v='3.5'/></node>
  <node id='2' lat='0' lon='0'><tag k='local_x' v='20'/><tag k='local_y' v='3.5'/></node>
  <node id='3' lat='0' lon='0'><tag k='local_x' v='0'/><tag k='local_y' v='0'/></node>
  <node id='4' lat='0' lon='0'><tag k='local_x' v='20'/><tag k='local_y' v='0'/></node>
  <node id='5' lat='0' lon='0'><tag k='local_x' v='18'/><tag k='local_y' v='0'/></node>
  <node id='6' lat='0' lon='0'><tag k='local_x' v='18'/><tag k='local_y' v='3.5'/></node>
  <node id='7' lat='0' lon='0'><tag k='local_x' v='8'/><tag k='local_y' v='0'/></node>
  <node id='8' lat='0' lon='0'><tag k='local_x' v='8'/><tag k='local_y' v='3.5'/></node>
  <node id='9' lat='0' lon='0'><tag k='local_x' v='19'/><tag k='local_y' v='-1'/></node>
  <node id='10' lat='0' lon='0'><tag k='local_x' v='19'/><tag k='local_y' v='-1.5'/></node>
  <way id='101'><nd ref='1'/><nd ref='2'/></way>
  <way id='102'><nd ref='3'/><nd ref='4'/></way>
  <way id='130'><nd ref='5'/><nd ref='6'/><tag k='type' v='stop_line'/></way>
  <way id='131'><nd ref='7'/><nd ref='8'/><tag k='type' v='stop_line'/></way>
  <way id='161'><nd ref='9'/><nd ref='10'/><tag k='type' v='traffic_sign'/><tag k='subtype' v='stop_sign'/></way>
  <relation id='1'><member type='way' ref='101' role='left'/><member type='way' ref='102' role='right'/>
    <member type='relation' ref='60' role='regulatory_element'/>
    <tag k='subtype' v='road'/><tag k='type' v='lanelet'/></relation>
  <relation id='60'><member type='way' ref='130' role='ref_line'/><member type='way' ref='161' role='refers'/>
    <tag k='subtype' v='traffic_sign'/><tag k='type' v='regulatory_element'/></relation>
</osm>)";
  const MapSummary s = summarizeMap(parseOsmMap(osm, "sign.osm"));
  EXPECT_EQ(s.stop_sign_lanes, 1u);
  EXPECT_EQ(s.stop_lines, 1u) << "only the stop sign's line is a stop";
  ASSERT_EQ(s.plain_stop_lines.size(), 1u);
  EXPECT_EQ(s.plain_stop_lines[0], 131);
  const auto j = nlohmann::json::parse(toJson(s));
  EXPECT_EQ(j["plain_stop_lines"], nlohmann::json::array({131}));
  EXPECT_EQ(j["stop_sign_lanes"], 1);
  const std::string text = toText(s);
  EXPECT_NE(text.find("1 stop-sign lanes; 1 stop lines"), std::string::npos) << text;
  EXPECT_NE(text.find("plain markings   1 stop lines that no rule references (no stop): 131"),
            std::string::npos)
      << text;
}

TEST(MapReport, TextNamesTheSourceAndCounts) {
  const Map map = loadBuiltinMap("tjunction");
  const std::string text = toText(summarizeMap(map));
  EXPECT_NE(text.find("map: builtin:tjunction"), std::string::npos) << text;
  EXPECT_NE(text.find("lanes "), std::string::npos);
  EXPECT_NE(text.find("warnings         0"), std::string::npos);
}

TEST(Svg, DrawsEveryLaneConflictAndStopLine) {
  const Map map = loadBuiltinMap("intersection4");
  const std::string svg = mapToSvg(map);
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_EQ(occurrences(svg, "<title>lane "), map.size());
  std::size_t drawn = 0;
  for (const LaneOverlap& ov : map.overlaps()) drawn += ov.kind != OverlapKind::Diverging;
  EXPECT_EQ(occurrences(svg, "<title>crossing ") + occurrences(svg, "<title>merging "), 2 * drawn);
  EXPECT_EQ(occurrences(svg, "<title>yield line "), 2u);
  SvgOptions bare;
  bare.conflicts = bare.stop_lines = bare.lane_ids = false;
  const std::string plain = mapToSvg(map, bare);
  EXPECT_EQ(occurrences(plain, "<title>crossing "), 0u);
  EXPECT_EQ(occurrences(plain, "<text "), 0u);
}
