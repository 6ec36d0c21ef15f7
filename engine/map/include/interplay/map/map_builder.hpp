#pragma once
// Turns raw lane descriptions from any loader into a Map: repairs bound directions, builds
// centrelines and polygons, derives connectivity, finds stop lines and lane overlaps. Everything
// it repairs or skips is recorded in the map's diagnostics, naming the source and the lane id.

#include "interplay/map/map.hpp"

#include <optional>
#include <string>
#include <vector>

namespace interplay {

/// A rule as the source describes it for one lane; the stop line is geometry, placed by the builder.
struct LaneRuleSpec {
  std::int64_t source_id = 0;
  RuleKind kind = RuleKind::RightOfWay;
  RuleRole role = RuleRole::Yield;
  std::vector<Vec2> stop_line;  ///< the rule's ref/stop line, empty when it has none
  std::int64_t stop_line_id = 0;  ///< source id of that line (OSM way id); 0 = the rule's own id
  /// Whether the line demands a full stop; unset: true for AllWayStop and StopSign, false for
  /// RightOfWay (a yield line) and TrafficLight (the signal state is unknown, so the line is where
  /// a vehicle waits when it has to, not a stop every time).
  std::optional<bool> must_stop;
  /// Without a stop_line: whether the line lies at the lane's end (0.5 m before it, across the lane),
  /// as Lanelet2 places the line of a rule that has no ref_line.
  bool line_at_end = false;
};

/// A stop or yield line across a lane, as geometry.
struct StopLineSpec {
  std::int64_t source_id = 0;
  std::vector<Vec2> line;
  bool must_stop = true;
};

/// One lane as a loader read it. Bounds may come in either direction; the builder orients the lane
/// so that the left bound lies on its left (docs/model.md) and warns about what it changed.
struct LaneSpec {
  LaneId id = 0;
  std::string subtype = "road";
  std::vector<Vec2> left;
  std::vector<Vec2> right;
  std::int64_t left_bound_id = 0;   ///< source id of the left bound (0 = none); equal ids mark neighbours
  std::int64_t right_bound_id = 0;  ///< source id of the right bound (0 = none)
  std::optional<double> speed_limit_mps;
  /// Explicit successors by source id. When derive_successors is off these are the whole truth;
  /// when it is on they are added to the geometrically derived ones.
  std::vector<LaneId> successors;
  std::vector<LaneRuleSpec> rules;
  std::vector<StopLineSpec> stop_lines;
  std::string origin;  ///< where it came from, for messages, e.g. "map.osm: lanelet 30012"
};

/// Knobs of the map builder.
struct MapBuildOptions {
  double default_speed_limit_mps = 50.0 / 3.6;
  /// Connect lane a to lane b when a's end cross-section equals b's start cross-section within this.
  double connect_tolerance_m = 0.05;
  /// Repair gaps in the successor graph up to this size (endpoint distance), with a warning.
  double gap_repair_tolerance_m = 1.0;
  bool derive_successors = true;
  /// Spacing of the resampled cross-sections (centreline vertices).
  double resample_step_m = 1.0;
  DefaultRightOfWay default_rule = DefaultRightOfWay::FirstComeFirstServed;
};

/// Collects lanes, then builds the Map.
class MapBuilder {
 public:
  explicit MapBuilder(std::string source, MapBuildOptions options = {});

  /// Adds a lane. Lanes that cannot be built (too few points, degenerate bounds) are skipped at
  /// build() with an error naming lane.origin.
  void addLane(LaneSpec lane);
  /// Adds a stop or yield line that no rule names; build() attaches it to every lane whose
  /// centreline it crosses, and warns when it crosses none.
  void addStopLine(StopLineSpec line);
  /// Records a stop line that no rule references: it becomes a marking (Map::plainStopLines) and
  /// gives no lane a stop.
  void addPlainStopLine(PlainStopLine line);
  /// Records a loader's own warning or error so that it reaches the map's diagnostics.
  void warn(std::string message);
  void error(std::string message);

  /// Builds the map. Throws MapError when no lane could be built.
  Map build();

 private:
  std::string source_;
  MapBuildOptions options_;
  std::vector<LaneSpec> specs_;
  std::vector<StopLineSpec> free_stop_lines_;
  std::vector<PlainStopLine> plain_stop_lines_;
  MapDiagnostics diagnostics_;
};

}  // namespace interplay
