#pragma once
// interplay's own small JSON map format (documented in docs/map_format.md), used for the built-in
// maps and for test maps.

#include "interplay/map/map.hpp"
#include "interplay/map/map_builder.hpp"

#include <string>
#include <string_view>
#include <vector>

namespace interplay {

/// Loads a JSON map file. Throws MapError naming the file (and the lane id or JSON path) when the
/// file is unreadable, not valid JSON, or does not follow the format.
Map loadJsonMap(const std::string& path, const MapBuildOptions& options = {});

/// The same from JSON text in memory; `source_name` stands for the file in messages.
Map parseJsonMap(std::string_view json_text, const std::string& source_name,
                 const MapBuildOptions& options = {});

/// Names of the built-in maps ("intersection4", "tjunction", "roundabout"); the first is the default.
std::vector<std::string> builtinMapNames();

/// The JSON text of a built-in map. Throws InputError for an unknown name, listing the known ones.
std::string_view builtinMapJson(std::string_view name);

/// Builds a built-in map.
Map loadBuiltinMap(std::string_view name, const MapBuildOptions& options = {});

}  // namespace interplay
