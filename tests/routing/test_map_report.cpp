// The map summary behind `interplay map`, its JSON form, and the SVG drawing.

#include "interplay/map/json_map.hpp"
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
