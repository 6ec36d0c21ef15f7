#pragma once
// A small map of the filter tests: two straight roads crossing at the origin at an all-way stop.

#include "interplay/map/json_map.hpp"
#include "interplay/map/map.hpp"

namespace interplay::test {

/// Lanes 1 -> 2 -> 3 eastbound along y = 0 and 4 -> 5 -> 6 northbound along x = 0; lanes 1 and 4
/// end at the stop lines (x = -5 and y = -5), and lanes 2 and 5 cross in the middle.
inline Map allWayStopCrossing() {
  return parseJsonMap(R"({"format": "interplay-map", "version": 1, "lanes": [
      {"id": 1, "successors": [2], "centerline": [[-80, 0], [-5, 0]], "width_m": 3.5},
      {"id": 2, "successors": [3], "centerline": [[-5, 0], [5, 0]], "width_m": 3.5},
      {"id": 3, "centerline": [[5, 0], [120, 0]], "width_m": 3.5},
      {"id": 4, "successors": [5], "centerline": [[0, -80], [0, -5]], "width_m": 3.5},
      {"id": 5, "successors": [6], "centerline": [[0, -5], [0, 5]], "width_m": 3.5},
      {"id": 6, "centerline": [[0, 5], [0, 120]], "width_m": 3.5}],
    "rules": [{"id": 900, "type": "all_way_stop", "lanes": [1, 4]}]})",
                      "all_way_stop_test");
}

}  // namespace interplay::test
