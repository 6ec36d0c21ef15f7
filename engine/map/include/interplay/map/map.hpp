#pragma once
// The lane-level map model: lanes with geometry, connectivity, stop lines and right-of-way roles,
// and the pairs of lanes whose areas overlap. Built once by a MapBuilder (from OSM or JSON) and then
// immutable; lanes are addressed by dense LaneIndex, and carry their source id (OSM lanelet id).

#include "interplay/core/geometry.hpp"
#include "interplay/types.hpp"

#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace interplay {

using LaneIndex = std::uint32_t;  ///< dense index into Map::lanes()
inline constexpr LaneIndex kNoLane = std::numeric_limits<LaneIndex>::max();

/// What kind of traffic rule a lane takes part in.
enum class RuleKind {
  RightOfWay,    ///< Lanelet2 `right_of_way`: yield lanes give way to right-of-way lanes
  AllWayStop,    ///< Lanelet2 `all_way_stop`: every lane stops, then first come first served
  TrafficLight,  ///< signalised; the signal state is unknown to the map
  StopSign,      ///< a stop sign (Lanelet2 `traffic_sign` naming one): stop, then give way
};

/// A lane's role in a rule.
enum class RuleRole { Priority, Yield };

/// A rule a lane takes part in, with the arc length of its stop/yield line on this lane if any.
struct LaneRule {
  std::int64_t source_id = 0;  ///< regulatory element id in the source file
  RuleKind kind = RuleKind::RightOfWay;
  RuleRole role = RuleRole::Yield;
  std::optional<double> stop_s_m;  ///< where the lane's stop or yield line crosses it
};

/// A line across a lane where vehicles stop (stop sign, all-way stop) or give way.
struct StopLine {
  double s_m = 0.0;            ///< arc length along the lane's centreline
  std::int64_t source_id = 0;  ///< id of the line in the source file (OSM way id)
  bool must_stop = true;       ///< true: full stop required; false: yield line
};

/// A stop line of the source that no rule references: a road marking without a rule of its own.
struct PlainStopLine {
  std::int64_t source_id = 0;  ///< id of the line in the source file (OSM way id)
  std::vector<Vec2> line;
};

/// What to do at a conflict between two lanes when the map has no rule for it.
enum class DefaultRightOfWay {
  FirstComeFirstServed,  ///< neither has priority; the passing order is inferred (the default)
  RightBeforeLeft,       ///< the vehicle approaching from the right has priority
};

/// One lane (one Lanelet2 lanelet, in its direction of travel).
struct Lane {
  LaneId id = 0;
  std::string subtype = "road";
  /// Midline of the bounds. left and right are resampled so that vertex i of all three lines forms
  /// one cross-section of the lane.
  Polyline centerline;
  Polyline left;
  Polyline right;
  /// Closed outline, counter-clockwise: right bound forward, then left bound backward.
  std::vector<Vec2> polygon;
  double speed_limit_mps = 0.0;
  bool speed_limit_from_map = false;  ///< false when the map's default limit was used
  std::vector<LaneIndex> successors;
  std::vector<LaneIndex> predecessors;
  LaneIndex left_neighbor = kNoLane;   ///< same-direction lane sharing the left bound
  LaneIndex right_neighbor = kNoLane;  ///< same-direction lane sharing the right bound
  std::vector<StopLine> stop_lines;    ///< sorted by s_m
  std::vector<LaneRule> rules;

  double length() const { return centerline.length(); }
  /// Lane width at arc length s (distance between the bounds' cross-section points).
  double widthAt(double s_m) const;
  /// The bounds' cross-section at arc length s (clamped to the lane): {left point, right point}.
  std::pair<Vec2, Vec2> crossSectionAt(double s_m) const;
  /// The part of the lane between arc lengths s0 <= s1 (clamped) as a closed outline: the right
  /// bound forward, then the left bound backward.
  std::vector<Vec2> outline(double s0_m, double s1_m) const;
};

/// How the areas of two lanes overlap, judged from the lane graph.
enum class OverlapKind {
  Crossing,   ///< unrelated lanes whose areas intersect
  Merging,    ///< the lanes share a successor (they converge into it)
  Diverging,  ///< the lanes share a predecessor (they split from it)
};

/// A contiguous run where lane a's cross-sections touch lane b's area, and vice versa.
struct LaneOverlap {
  LaneIndex a = kNoLane;
  LaneIndex b = kNoLane;
  OverlapKind kind = OverlapKind::Crossing;
  double a_entry_s_m = 0.0, a_exit_s_m = 0.0;  ///< on lane a's centreline
  double b_entry_s_m = 0.0, b_exit_s_m = 0.0;  ///< on lane b's centreline
};

/// What loading and building a map found: repairs (warnings) and skipped parts (errors).
struct MapDiagnostics {
  std::vector<std::string> warnings;  ///< something was repaired or assumed; the map is usable
  std::vector<std::string> errors;    ///< something was skipped; the rest of the map is usable
};

/// An immutable lane map. Cheap to share by const reference; build it with MapBuilder.
class Map {
 public:
  const std::string& source() const { return source_; }
  std::span<const Lane> lanes() const { return lanes_; }
  std::size_t size() const { return lanes_.size(); }
  /// Throws InputError for an index out of range.
  const Lane& lane(LaneIndex index) const;
  /// Index of the lane with this source id, if any.
  std::optional<LaneIndex> find(LaneId id) const;
  /// Every overlap once, with a < b.
  std::span<const LaneOverlap> overlaps() const { return overlaps_; }
  /// Indices into overlaps() of the overlaps that involve this lane.
  std::span<const std::uint32_t> overlapsOf(LaneIndex index) const;
  /// Lanes without a predecessor, in index order.
  std::vector<LaneIndex> entryLanes() const;
  DefaultRightOfWay defaultRightOfWay() const { return default_rule_; }
  const MapDiagnostics& diagnostics() const { return diagnostics_; }
  const Box2& bounds() const { return bounds_; }
  /// Stop lines that no regulatory element references, by source id: markings that give no stop.
  std::span<const PlainStopLine> plainStopLines() const { return plain_stop_lines_; }

 private:
  friend class MapBuilder;
  std::string source_;
  std::vector<Lane> lanes_;
  std::unordered_map<LaneId, LaneIndex> by_id_;
  std::vector<LaneOverlap> overlaps_;
  std::vector<std::vector<std::uint32_t>> overlaps_of_;
  DefaultRightOfWay default_rule_ = DefaultRightOfWay::FirstComeFirstServed;
  MapDiagnostics diagnostics_;
  Box2 bounds_;
  std::vector<PlainStopLine> plain_stop_lines_;
};

}  // namespace interplay
