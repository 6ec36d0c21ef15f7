#include "interplay/routing/map_report.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <set>
#include <sstream>

namespace interplay {

MapSummary summarizeMap(const Map& map, const RouteSearchOptions& routes) {
  MapSummary s;
  s.source = map.source();
  s.lanes = map.size();
  s.route_horizon_m = routes.horizon_m;
  s.bounds = map.bounds();
  s.diagnostics = map.diagnostics();
  std::set<std::pair<LaneIndex, LaneIndex>> crossing, merging, diverging;
  for (const LaneOverlap& ov : map.overlaps()) {
    const auto key = std::make_pair(ov.a, ov.b);
    if (ov.kind == OverlapKind::Crossing) crossing.insert(key);
    if (ov.kind == OverlapKind::Merging) merging.insert(key);
    if (ov.kind == OverlapKind::Diverging) diverging.insert(key);
  }
  s.crossing_pairs = crossing.size();
  s.merging_pairs = merging.size();
  s.diverging_pairs = diverging.size();
  s.conflicts = s.crossing_pairs + s.merging_pairs;
  for (LaneIndex i = 0; i < map.size(); ++i) {
    const Lane& lane = map.lanes()[i];
    s.total_length_m += lane.length();
    if (lane.predecessors.empty()) ++s.entry_lanes;
    if (lane.successors.empty()) ++s.exit_lanes;
    if (!lane.rules.empty()) ++s.lanes_with_rules;
    bool pri = false, yld = false, aws = false, tl = false, ss = false;
    for (const LaneRule& r : lane.rules) {
      pri |= r.kind == RuleKind::RightOfWay && r.role == RuleRole::Priority;
      yld |= r.kind == RuleKind::RightOfWay && r.role == RuleRole::Yield;
      aws |= r.kind == RuleKind::AllWayStop;
      tl |= r.kind == RuleKind::TrafficLight;
      ss |= r.kind == RuleKind::StopSign;
    }
    s.priority_lanes += pri;
    s.yield_lanes += yld;
    s.all_way_stop_lanes += aws;
    s.traffic_light_lanes += tl;
    s.stop_sign_lanes += ss;
    s.stop_lines += lane.stop_lines.size();
    s.default_speed_limit_lanes += !lane.speed_limit_from_map;
  }
  for (const PlainStopLine& line : map.plainStopLines()) s.plain_stop_lines.push_back(line.source_id);
  for (LaneIndex e : map.entryLanes()) {
    const RouteSet rs = searchRoutes(map, e, 0.0, routes);
    s.routes += rs.routes.size();
    s.routes_truncated = s.routes_truncated || rs.truncated;
  }
  return s;
}

std::string toJson(const MapSummary& s, int indent) {
  nlohmann::json j;
  j["source"] = s.source;
  j["lanes"] = s.lanes;
  j["conflicts"] = s.conflicts;
  j["crossing_pairs"] = s.crossing_pairs;
  j["merging_pairs"] = s.merging_pairs;
  j["diverging_pairs"] = s.diverging_pairs;
  j["entry_lanes"] = s.entry_lanes;
  j["exit_lanes"] = s.exit_lanes;
  j["routes"] = s.routes;
  j["routes_truncated"] = s.routes_truncated;
  j["route_horizon_m"] = s.route_horizon_m;
  j["lanes_with_rules"] = s.lanes_with_rules;
  j["priority_lanes"] = s.priority_lanes;
  j["yield_lanes"] = s.yield_lanes;
  j["all_way_stop_lanes"] = s.all_way_stop_lanes;
  j["traffic_light_lanes"] = s.traffic_light_lanes;
  j["stop_sign_lanes"] = s.stop_sign_lanes;
  j["stop_lines"] = s.stop_lines;
  j["plain_stop_lines"] = s.plain_stop_lines;
  j["default_speed_limit_lanes"] = s.default_speed_limit_lanes;
  j["total_length_m"] = s.total_length_m;
  j["load_ms"] = s.load_ms;
  j["bounds"] = {{"min", {s.bounds.min.x(), s.bounds.min.y()}}, {"max", {s.bounds.max.x(), s.bounds.max.y()}}};
  j["warnings"] = s.diagnostics.warnings;
  j["errors"] = s.diagnostics.errors;
  return j.dump(indent);
}

std::string toText(const MapSummary& s) {
  std::ostringstream os;
  char buf[256];
  os << "map: " << s.source << "\n";
  std::snprintf(buf, sizeof buf, "  lanes            %zu (%.0f m of centreline)\n", s.lanes, s.total_length_m);
  os << buf;
  std::snprintf(buf, sizeof buf, "  entry/exit lanes %zu / %zu\n", s.entry_lanes, s.exit_lanes);
  os << buf;
  std::snprintf(buf, sizeof buf, "  conflicts        %zu lane pairs (%zu crossing, %zu merging; %zu diverging)\n",
                s.conflicts, s.crossing_pairs, s.merging_pairs, s.diverging_pairs);
  os << buf;
  std::snprintf(buf, sizeof buf, "  routes           %zu from the entry lanes at l_H = %.0f m%s\n", s.routes,
                s.route_horizon_m, s.routes_truncated ? " (truncated)" : "");
  os << buf;
  std::snprintf(buf, sizeof buf,
                "  rules            %zu priority, %zu yield, %zu all-way-stop, %zu traffic-light, %zu stop-sign lanes; "
                "%zu stop lines\n",
                s.priority_lanes, s.yield_lanes, s.all_way_stop_lanes, s.traffic_light_lanes, s.stop_sign_lanes,
                s.stop_lines);
  os << buf;
  os << "  plain markings   " << s.plain_stop_lines.size() << " stop lines that no rule references (no stop)";
  for (std::size_t i = 0; i < s.plain_stop_lines.size(); ++i)
    os << (i == 0 ? ": " : ", ") << s.plain_stop_lines[i];
  os << "\n";
  std::snprintf(buf, sizeof buf, "  speed limits     %zu lanes use the default\n", s.default_speed_limit_lanes);
  os << buf;
  std::snprintf(buf, sizeof buf, "  extent           x %.1f .. %.1f, y %.1f .. %.1f m\n", s.bounds.min.x(),
                s.bounds.max.x(), s.bounds.min.y(), s.bounds.max.y());
  os << buf;
  std::snprintf(buf, sizeof buf, "  loaded in        %.1f ms\n", s.load_ms);
  os << buf;
  os << "  warnings         " << s.diagnostics.warnings.size() << "\n";
  for (const auto& w : s.diagnostics.warnings) os << "    warning: " << w << "\n";
  os << "  errors           " << s.diagnostics.errors.size() << "\n";
  for (const auto& e : s.diagnostics.errors) os << "    error: " << e << "\n";
  return os.str();
}

}  // namespace interplay
