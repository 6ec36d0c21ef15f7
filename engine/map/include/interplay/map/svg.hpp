#pragma once
// Drawing a map as SVG so that a person can check lanes, conflict areas and rules by eye.

#include "interplay/map/map.hpp"

#include <string>

namespace interplay {

/// What to draw.
struct SvgOptions {
  double pixels_per_m = 4.0;
  bool lane_ids = true;       ///< write each lane's id at its middle
  bool conflicts = true;      ///< crossing (red) and merging (blue) lane-pair overlaps
  bool stop_lines = true;     ///< stop lines (red) and yield lines (orange, dashed)
};

/// The map as a standalone SVG document (north up).
std::string mapToSvg(const Map& map, const SvgOptions& options = {});

}  // namespace interplay
