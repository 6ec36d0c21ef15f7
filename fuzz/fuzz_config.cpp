// libFuzzer target: filter configuration JSON (docs/config.md). Any input must give a valid
// configuration or an interplay::Error; an accepted configuration must survive a round trip
// through toJson unchanged.
#include "interplay/error.hpp"
#include "interplay/filter/config.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::string json;
  try {
    const interplay::FilterConfig c = interplay::parseFilterConfig(text, "fuzz.json");
    interplay::validate(c);
    json = interplay::toJson(c);
  } catch (const interplay::Error&) {
    return 0;
  }
  // What was accepted and written must read back as the same configuration.
  const interplay::FilterConfig again = interplay::parseFilterConfig(json, "round trip");
  if (interplay::toJson(again) != json) __builtin_trap();
  return 0;
}
