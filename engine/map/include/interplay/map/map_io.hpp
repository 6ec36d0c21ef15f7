#pragma once
// One entry point for every map source: Lanelet2 OSM files, interplay JSON files, built-in maps.

#include "interplay/map/map.hpp"
#include "interplay/map/map_builder.hpp"

#include <string>

namespace interplay {

/// Options for loadMap.
struct MapLoadOptions {
  double origin_lat_deg = 0.0;  ///< UTM origin for OSM maps (INTERACTION convention: 0, 0)
  double origin_lon_deg = 0.0;
  MapBuildOptions build;
};

/// Loads `spec`: "builtin:NAME" or a bare built-in name, a path ending in .osm, or a path ending in
/// .json. Throws MapError (or InputError for an unknown built-in) with a one-line reason.
Map loadMap(const std::string& spec, const MapLoadOptions& options = {});

}  // namespace interplay
