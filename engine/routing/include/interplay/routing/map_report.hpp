#pragma once
// A summary of a loaded map: what `interplay map` prints, as text or as one JSON object.

#include "interplay/map/map.hpp"
#include "interplay/routing/route_search.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace interplay {

/// Counts describing a map.
struct MapSummary {
  std::string source;
  std::size_t lanes = 0;
  std::size_t conflicts = 0;          ///< lane pairs whose areas cross or merge
  std::size_t crossing_pairs = 0;
  std::size_t merging_pairs = 0;
  std::size_t diverging_pairs = 0;
  std::size_t entry_lanes = 0;        ///< lanes with no predecessor
  std::size_t exit_lanes = 0;         ///< lanes with no successor
  std::size_t routes = 0;             ///< routes from every entry lane (from its start) at the horizon
  bool routes_truncated = false;
  std::size_t lanes_with_rules = 0;
  std::size_t priority_lanes = 0;
  std::size_t yield_lanes = 0;
  std::size_t all_way_stop_lanes = 0;
  std::size_t traffic_light_lanes = 0;
  std::size_t stop_sign_lanes = 0;
  std::size_t stop_lines = 0;         ///< stop and yield lines on lanes, from rules
  std::vector<std::int64_t> plain_stop_lines;  ///< source ids of stop lines no rule references
  std::size_t default_speed_limit_lanes = 0;
  double total_length_m = 0.0;
  double route_horizon_m = 0.0;
  double load_ms = 0.0;               ///< filled by the caller
  Box2 bounds;
  MapDiagnostics diagnostics;
};

/// Computes the summary (including the route search from every entry lane).
MapSummary summarizeMap(const Map& map, const RouteSearchOptions& routes = {});

/// The summary as one JSON object with keys lanes, conflicts, entry_lanes, routes, warnings, errors
/// and more (listed in README.md, "The command-line program").
std::string toJson(const MapSummary& summary, int indent = 2);

/// The summary as human-readable lines.
std::string toText(const MapSummary& summary);

}  // namespace interplay
