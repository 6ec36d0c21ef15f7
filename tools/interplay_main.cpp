// interplay: command-line front end of the interaction-aware prediction engine.

#include "interplay/error.hpp"
#include "interplay/json_map.hpp"
#include "interplay/map_io.hpp"
#include "interplay/map_report.hpp"
#include "interplay/svg.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

namespace {

struct MapCommand {
  std::string map;
  std::string origin;
  bool json = false;
  std::string svg;
  bool force = false;
  double horizon_m = 30.0;
};

std::pair<double, double> parseOrigin(const std::string& text) {
  std::istringstream is(text);
  double lat = 0.0, lon = 0.0;
  char comma = 0;
  if (!(is >> lat >> comma >> lon) || comma != ',' || !(is >> std::ws).eof() || !std::isfinite(lat) ||
      !std::isfinite(lon) || std::abs(lat) > 90.0 || std::abs(lon) > 180.0)
    throw interplay::InputError("--origin '" + text + "': expected LAT,LON in degrees, e.g. 0,0 or 49.0,8.4");
  return {lat, lon};
}

void writeFileOnce(const std::string& path, const std::string& content, bool force) {
  if (!force && std::filesystem::exists(path))
    throw interplay::InputError(path + ": exists; not overwritten (pass --force to replace it)");
  std::ofstream out(path, std::ios::binary);
  if (!out) throw interplay::InputError(path + ": cannot be written");
  out << content;
  if (!out) throw interplay::InputError(path + ": write failed");
}

int runMap(const MapCommand& cmd) {
  interplay::MapLoadOptions options;
  if (!cmd.origin.empty()) std::tie(options.origin_lat_deg, options.origin_lon_deg) = parseOrigin(cmd.origin);
  if (!(cmd.horizon_m > 0.0) || !std::isfinite(cmd.horizon_m))
    throw interplay::InputError("--horizon must be a positive number of metres");
  const std::string spec = cmd.map.empty() ? "builtin:" + interplay::builtinMapNames().front() : cmd.map;
  const auto t0 = std::chrono::steady_clock::now();
  const interplay::Map map = interplay::loadMap(spec, options);
  const auto t1 = std::chrono::steady_clock::now();
  interplay::RouteSearchOptions routes;
  routes.horizon_m = cmd.horizon_m;
  interplay::MapSummary summary = interplay::summarizeMap(map, routes);
  summary.load_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  if (!cmd.svg.empty()) writeFileOnce(cmd.svg, interplay::mapToSvg(map), cmd.force);
  if (cmd.json) {
    std::cout << interplay::toJson(summary) << "\n";
  } else {
    std::cout << interplay::toText(summary);
    if (!cmd.svg.empty()) std::cout << "  drawing          " << cmd.svg << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "interplay: interaction-aware probabilistic behaviour prediction for urban intersections and\n"
      "roundabouts (after Schulz et al., IROS 2018)."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "interplay 0.1.0");

  MapCommand map_cmd;
  CLI::App* map = app.add_subcommand(
      "map", "Load a map (Lanelet2 OSM, interplay JSON or built-in), check it and summarise lanes, conflicts,\n"
             "routes and rules; optionally draw it as SVG.");
  std::string builtin_list;
  for (const auto& n : interplay::builtinMapNames()) builtin_list += (builtin_list.empty() ? "" : ", ") + n;
  map->add_option("--map", map_cmd.map,
                  "Map file (.osm or .json) or builtin:NAME (" + builtin_list + "); default builtin:" +
                      interplay::builtinMapNames().front());
  map->add_option("--origin", map_cmd.origin,
                  "LAT,LON origin of the UTM projection for OSM maps (default 0,0, the INTERACTION convention)");
  map->add_option("--horizon", map_cmd.horizon_m, "Route search horizon l_H in metres (default 30)");
  map->add_flag("--json", map_cmd.json, "Print one JSON object instead of text");
  map->add_option("--svg", map_cmd.svg, "Draw lanes, conflict areas and stop/yield lines to this SVG file");
  map->add_flag("--force", map_cmd.force, "Overwrite the --svg file if it exists");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (*map) return runMap(map_cmd);
  } catch (const interplay::Error& e) {
    std::cerr << "interplay: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "interplay: unexpected error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
