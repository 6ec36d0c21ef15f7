#pragma once
// A small map of the filter and simulator tests: two straight roads crossing at the origin at an all-way stop.

#include "interplay/map/json_map.hpp"
#include "interplay/map/map.hpp"

#include <string>

namespace interplay::test {

/// Lanes 1 -> 2 -> 3 eastbound along y = 0 and 4 -> 5 -> 6 northbound along x = 0; lanes 1 and 4
/// end at the stop lines (x = -5 and y = -5), and lanes 2 and 5 cross in the middle. The approach
/// lanes start at -approach_m, the exit lanes end at exit_m. With right_turn, lane 1 also turns
/// right into lane 7 (crossing lane 5's start) and on south along lane 8, to -approach_m.
inline Map allWayStopCrossing(int approach_m = 80, int exit_m = 120, bool right_turn = false) {
  const std::string a = std::to_string(-approach_m), e = std::to_string(exit_m);
  const std::string turn = right_turn ? R"(
      {"id": 7, "successors": [8], "centerline": [[-5, 0], [-2, -1], [-1, -5]], "width_m": 3.5},
      {"id": 8, "centerline": [[-1, -5], [-1, )" + a + R"(]], "width_m": 3.5},)"
                                      : "";
  return parseJsonMap(R"({"format": "interplay-map", "version": 1, "lanes": [
      {"id": 1, "successors": )" + std::string(right_turn ? "[2, 7]" : "[2]") + R"(, "centerline": [[)" + a + R"(, 0], [-5, 0]], "width_m": 3.5},)" + turn + R"(
      {"id": 2, "successors": [3], "centerline": [[-5, 0], [5, 0]], "width_m": 3.5},
      {"id": 3, "centerline": [[5, 0], [)" + e + R"(, 0]], "width_m": 3.5},
      {"id": 4, "successors": [5], "centerline": [[0, )" + a + R"(], [0, -5]], "width_m": 3.5},
      {"id": 5, "successors": [6], "centerline": [[0, -5], [0, 5]], "width_m": 3.5},
      {"id": 6, "centerline": [[0, 5], [0, )" + e + R"(]], "width_m": 3.5}],
    "rules": [{"id": 900, "type": "all_way_stop", "lanes": [1, 4]}]})",
                      "all_way_stop_test");
}

}  // namespace interplay::test
