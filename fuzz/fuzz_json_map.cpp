// libFuzzer target: the JSON map format (docs/map_format.md) through the parser and the map
// builder. Any input must give a Map or an interplay::Error.
#include "interplay/error.hpp"
#include "interplay/map/json_map.hpp"

#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const interplay::Map map = interplay::parseJsonMap(text, "fuzz.json");
    std::size_t points = 0;
    for (const auto& lane : map.lanes()) points += lane.centerline.size();
    if (map.size() > 0 && points == 0) __builtin_trap();
  } catch (const interplay::Error&) {
  }
  return 0;
}
