// libFuzzer target: INTERACTION track CSV through the track reader. Any input must give a
// TrackFile whose tracks are ordered and finite, or an interplay::Error.
#include "interplay/error.hpp"
#include "interplay/eval/tracks.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const interplay::TrackFile file = interplay::parseTrackCsv(in, "fuzz.csv");
    for (std::size_t i = 1; i < file.vehicles.size(); ++i)
      if (!(file.vehicles[i - 1].id < file.vehicles[i].id)) __builtin_trap();  // documented: ordered by id
    for (const auto& track : file.vehicles) {
      if (track.points.empty()) __builtin_trap();
      for (std::size_t k = 0; k < track.points.size(); ++k) {
        const auto& p = track.points[k];
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.psi_rad)) __builtin_trap();
        if (k > 0 && !(track.points[k - 1].frame_id < p.frame_id)) __builtin_trap();  // sorted, no duplicate
      }
    }
  } catch (const interplay::Error&) {
  }
  return 0;
}
