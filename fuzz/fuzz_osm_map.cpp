// libFuzzer target: Lanelet2 OSM text through the OSM loader and the map builder. Any input must
// give a Map or an interplay::Error; a crash, a sanitizer report, a hang or a leak is a bug.
#include "interplay/error.hpp"
#include "interplay/map/osm_loader.hpp"

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const interplay::Map map = interplay::parseOsmMap(text, "fuzz.osm");
    std::size_t points = 0;
    for (const auto& lane : map.lanes()) points += lane.centerline.size();
    if (map.size() > 0 && points == 0) __builtin_trap();  // a lane without a centreline is garbage
  } catch (const interplay::Error&) {
  }
  return 0;
}
