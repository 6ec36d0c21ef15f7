#include "interplay/map/map_io.hpp"

#include "interplay/error.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/map/osm_loader.hpp"

#include <algorithm>
#include <filesystem>

namespace interplay {

namespace {

bool endsWith(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  return std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(),
                    [](char a, char b) { return a == std::tolower(static_cast<unsigned char>(b)); });
}

}  // namespace

Map loadMap(const std::string& spec, const MapLoadOptions& options) {
  const std::string prefix = "builtin:";
  if (spec.rfind(prefix, 0) == 0) return loadBuiltinMap(spec.substr(prefix.size()), options.build);
  const auto names = builtinMapNames();
  if (std::find(names.begin(), names.end(), spec) != names.end() && !std::filesystem::exists(spec))
    return loadBuiltinMap(spec, options.build);
  if (endsWith(spec, ".osm")) {
    OsmLoadOptions o;
    o.origin_lat_deg = options.origin_lat_deg;
    o.origin_lon_deg = options.origin_lon_deg;
    o.build = options.build;
    return loadOsmMap(spec, o);
  }
  if (endsWith(spec, ".json")) return loadJsonMap(spec, options.build);
  throw MapError(spec + ": unknown map kind (expected a .osm or .json file, or builtin:NAME with NAME one of " +
                 [&] {
                   std::string s;
                   for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
                   return s;
                 }() +
                 ")");
}

}  // namespace interplay
