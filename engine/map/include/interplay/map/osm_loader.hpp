#pragma once
// Lanelet2 OSM maps as the INTERACTION dataset and the Lanelet2 project write them.

#include "interplay/map/map.hpp"
#include "interplay/map/map_builder.hpp"

#include <string>

namespace interplay {

/// Projects WGS84 lat/lon to a local metric frame: UTM(lat, lon) - UTM(origin), both in the UTM
/// zone of the origin (the Lanelet2 UtmProjector convention; origin (0, 0) gives INTERACTION's
/// coordinates, zone 31).
class UtmProjector {
 public:
  UtmProjector(double origin_lat_deg, double origin_lon_deg);
  /// Throws InputError for coordinates outside the projection's domain.
  Vec2 forward(double lat_deg, double lon_deg) const;
  int zone() const { return zone_; }

 private:
  int zone_ = 31;
  bool north_ = true;
  Vec2 origin_{0.0, 0.0};
};

/// Options of the OSM loader.
struct OsmLoadOptions {
  double origin_lat_deg = 0.0;
  double origin_lon_deg = 0.0;
  /// Use the nodes' local_x/local_y tags instead of lat/lon when every node has them.
  bool prefer_local_xy = true;
  MapBuildOptions build;
};

/// Loads a Lanelet2 OSM file. Throws MapError (one line naming the file) for an unreadable or
/// malformed file, a file that is not OSM, or one with no usable lanelet; everything else it repairs
/// or skips is listed in the map's diagnostics with the file name and the OSM id. Throws InputError
/// (naming the file and the node) when a node is too far from the origin for the origin's UTM zone.
///
/// What it reads:
/// - Lanes: `type=lanelet` relations of subtype road (also when untagged), highway, play_street,
///   emergency_lane or bus_lane, with their `left`/`right` way members, passed to the builder as
///   drawn (it orients them). A bound listed as several ways (as JOSM-drawn maps do) is joined at
///   the shared end nodes and known by the id of its longest way. Other subtypes are skipped with
///   one warning.
/// - `one_way=no` (the default is yes): a second lane for the opposite direction with id -id,
///   bounds swapped and reversed (bound ids swapped, so the two directions share their bounds).
///   A rule with a stop line goes to the direction whose end is nearer that line; a rule without
///   one, and the speed limit, go to both.
/// - Speed: the lanelet's `speed_limit` tag ("50" = km/h, "50 km/h", "30mph", "10 m/s"), else its
///   `speed_limit` regulatory elements (`sign_type`, `limit` or `speed_limit` tag, else the
///   `refers` traffic sign's subtype if that reads as a speed; the lowest of several).
/// - Rules (regulatory elements, whether the lanelet lists the element or the element lists the
///   lanelet), each with source_id = the element id:
///   - `right_of_way`: role right_of_way -> Priority, yield -> Yield. Each yield lane gets the
///     ref_line that fits it best (crossing its bounds, then nearest its end; none when every line
///     lies away from it). The line is a full stop exactly when its way is tagged
///     `type=stop_line`, else a yield line.
///   - `all_way_stop`: every listed lane gets AllWayStop (yield -> Yield, right_of_way ->
///     Priority); ref_lines pair with the yield lanelets by position as in Lanelet2, or by fit,
///     with a warning, when the counts differ.
///   - `traffic_light`: the lanelets that list it get TrafficLight, role Yield, with its ref_line.
///   - Other subtypes are ignored with one warning.
/// - `type=stop_line` ways that no rule uses: free stop lines (full stop).
Map loadOsmMap(const std::string& path, const OsmLoadOptions& options = {});

/// The same from OSM text in memory; `source_name` stands for the file in messages.
Map parseOsmMap(const std::string& xml_text, const std::string& source_name,
                const OsmLoadOptions& options = {});

}  // namespace interplay
