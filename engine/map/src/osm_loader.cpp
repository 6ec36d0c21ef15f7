#include "interplay/map/osm_loader.hpp"

#include "osm_parser.hpp"

#include "interplay/error.hpp"

#include <GeographicLib/Constants.hpp>
#include <GeographicLib/UTMUPS.hpp>
#include <pugixml.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <sstream>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace interplay {

namespace {

std::string formatDegrees(double lat_deg, double lon_deg) {
  std::ostringstream out;
  out.precision(10);
  out << "(" << lat_deg << ", " << lon_deg << ")";
  return out.str();
}

}  // namespace

UtmProjector::UtmProjector(double origin_lat_deg, double origin_lon_deg) {
  if (!std::isfinite(origin_lat_deg) || !std::isfinite(origin_lon_deg) ||
      std::abs(origin_lat_deg) > 90.0)
    throw InputError("UTM projection origin " + formatDegrees(origin_lat_deg, origin_lon_deg) +
                     " is not a valid latitude/longitude in degrees");
  try {
    zone_ = GeographicLib::UTMUPS::StandardZone(origin_lat_deg, origin_lon_deg);
    int zone = 0;
    double x = 0.0, y = 0.0, gamma = 0.0, k = 0.0;
    GeographicLib::UTMUPS::Forward(origin_lat_deg, origin_lon_deg, zone, north_, x, y, gamma, k,
                                   zone_);
    origin_ = Vec2(x, y);
  } catch (const GeographicLib::GeographicErr& e) {
    throw InputError("UTM projection origin " + formatDegrees(origin_lat_deg, origin_lon_deg) +
                     " cannot be projected: " + e.what());
  }
}

Vec2 UtmProjector::forward(double lat_deg, double lon_deg) const {
  if (!std::isfinite(lat_deg) || !std::isfinite(lon_deg) || std::abs(lat_deg) > 90.0)
    throw InputError("latitude/longitude " + formatDegrees(lat_deg, lon_deg) +
                     " is not a valid position in degrees");
  int zone = 0;
  bool north = true;
  double x = 0.0, y = 0.0, gamma = 0.0, k = 0.0;
  try {
    // Forcing the origin's zone keeps one metric frame for the whole map; GeographicLib accepts
    // points outside the zone as long as the easting stays within [0, 1000] km (about 3.5 degrees
    // of longitude past the zone edge at mid latitudes), which covers any map near its origin.
    GeographicLib::UTMUPS::Forward(lat_deg, lon_deg, zone, north, x, y, gamma, k, zone_);
  } catch (const GeographicLib::GeographicErr& e) {
    throw InputError("latitude/longitude " + formatDegrees(lat_deg, lon_deg) +
                     " is too far from the projection origin to use its UTM zone " +
                     std::to_string(zone_) + " (" + e.what() + "); choose an origin near the map");
  }
  if (north != north_) {
    // UTM northings jump by 10000 km at the equator; continue the origin's hemisphere instead so
    // that a map straddling the equator stays continuous. Polar (UPS) frames do not continue.
    if (zone_ == GeographicLib::UTMUPS::UPS)
      throw InputError("latitude/longitude " + formatDegrees(lat_deg, lon_deg) +
                       " lies in the other polar projection than the origin");
    const double shift = GeographicLib::UTMUPS::UTMShift();
    y += north ? shift : -shift;
  }
  return Vec2(x, y) - origin_;
}

namespace osm {

namespace {

constexpr double kMphToMps = 0.44704;
constexpr double kKmhToMps = 1.0 / 3.6;

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

}  // namespace

std::optional<std::int64_t> parseId(std::string_view text) {
  text = trim(text);
  std::int64_t value = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || ptr != text.data() + text.size() || text.empty()) return std::nullopt;
  return value;
}

std::optional<double> parseNumber(std::string_view text) {
  text = trim(text);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || ptr != text.data() + text.size() || text.empty() ||
      !std::isfinite(value))
    return std::nullopt;
  return value;
}

std::optional<double> parseSpeedMps(std::string_view text) {
  text = trim(text);
  std::size_t n = 0;
  while (n < text.size() && (std::isdigit(static_cast<unsigned char>(text[n])) || text[n] == '.'))
    ++n;
  const std::optional<double> value = parseNumber(text.substr(0, n));
  if (!value || *value <= 0.0) return std::nullopt;
  std::string unit;
  for (const char c : text.substr(n))
    if (!std::isspace(static_cast<unsigned char>(c)))
      unit.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  if (unit.empty() || unit == "kmh" || unit == "km/h" || unit == "kph") return *value * kKmhToMps;
  if (unit == "mph") return *value * kMphToMps;
  if (unit == "m/s" || unit == "mps") return *value;
  return std::nullopt;
}

std::optional<std::string_view> findTag(const Tags& tags, std::string_view key) {
  for (const auto& [k, v] : tags)
    if (k == key) return v;
  return std::nullopt;
}

std::string countsText(const std::map<std::string, int>& counts) {
  std::string out;
  for (const auto& [name, count] : counts) {
    if (!out.empty()) out += ", ";
    out += name + " " + std::to_string(count);
  }
  return out;
}

Map OsmParser::parse(const std::string& text) {
  pugi::xml_document doc;
  const pugi::xml_parse_result result = doc.load_buffer(text.data(), text.size());
  if (!result) {
    const auto offset = static_cast<std::size_t>(
        std::clamp<std::ptrdiff_t>(result.offset, 0, static_cast<std::ptrdiff_t>(text.size())));
    const auto prefix = std::string_view(text).substr(0, offset);
    const std::size_t line =
        1 + static_cast<std::size_t>(std::count(prefix.begin(), prefix.end(), '\n'));
    const std::size_t line_start = prefix.rfind('\n');
    const std::size_t column =
        line_start == std::string_view::npos ? offset + 1 : offset - line_start;
    throw MapError(source_ + ":" + std::to_string(line) + ":" + std::to_string(column) +
                   ": malformed XML: " + result.description());
  }
  const pugi::xml_node root = doc.document_element();
  if (!root) throw MapError(source_ + ": no XML element found; expected an <osm> document");
  if (std::strcmp(root.name(), "osm") != 0)
    throw MapError(source_ + ": root element is <" + std::string(root.name()) +
                   ">, expected <osm>; not an OSM map");

  std::vector<pugi::xml_node> node_elements, way_elements, relation_elements;
  for (const pugi::xml_node child : root.children()) {
    const char* name = child.name();
    if (std::strcmp(name, "node") == 0)
      node_elements.push_back(child);
    else if (std::strcmp(name, "way") == 0)
      way_elements.push_back(child);
    else if (std::strcmp(name, "relation") == 0)
      relation_elements.push_back(child);
  }
  readNodes(node_elements);
  readWays(way_elements);
  readRelations(relation_elements);
  readLanelets();
  applyRegulatoryElements();
  addPlainStopLines();
  return finish();
}

std::string OsmParser::at(std::string_view kind, std::int64_t id) const {
  return source_ + ": " + std::string(kind) + " " + std::to_string(id) + ": ";
}

Map OsmParser::finish() {
  std::size_t lanes = 0;
  for (Lanelet& lanelet : lanelets_)
    for (Direction& direction : lanelet.directions) {
      builder_.addLane(std::move(direction.spec));
      ++lanes;
    }
  if (lanes == 0) {
    if (drivable_lanelets_ > 0)
      throw MapError(source_ + ": none of its " + std::to_string(drivable_lanelets_) +
                     " drivable lanelets could be read (missing or broken bounds)");
    throw MapError(source_ +
                   ": no drivable lanelet (type=lanelet with subtype road, highway, "
                   "play_street, emergency_lane or bus_lane)");
  }
  return builder_.build();
}

}  // namespace osm

Map parseOsmMap(const std::string& xml_text, const std::string& source_name,
                const OsmLoadOptions& options) {
  return osm::OsmParser(source_name, options).parse(xml_text);
}

Map loadOsmMap(const std::string& path, const OsmLoadOptions& options) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw MapError("cannot read OSM map " + path + ": it is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MapError("cannot read OSM map " + path + ": " + std::strerror(errno));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw MapError("cannot read OSM map " + path + ": read error");
  return parseOsmMap(text, std::filesystem::path(path).filename().string(), options);
}

}  // namespace interplay
