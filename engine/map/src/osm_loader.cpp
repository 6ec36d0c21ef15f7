#include "interplay/map/osm_loader.hpp"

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
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <variant>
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

namespace {

constexpr double kMphToMps = 0.44704;
constexpr double kKmhToMps = 1.0 / 3.6;

using Tags = std::vector<std::pair<std::string_view, std::string_view>>;

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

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

/// "50", "50 km/h", "50kmh", "30mph", "15 mph", "10 m/s" in m/s; a bare number is km/h, the OSM
/// convention for speeds.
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

Tags readTags(const pugi::xml_node& element) {
  Tags tags;
  for (const pugi::xml_node tag : element.children("tag"))
    tags.emplace_back(tag.attribute("k").value(), tag.attribute("v").value());
  return tags;
}

bool isDrivableSubtype(std::string_view subtype) {
  return subtype == "road" || subtype == "highway" || subtype == "play_street" ||
         subtype == "emergency_lane" || subtype == "bus_lane";
}

std::string countsText(const std::map<std::string, int>& counts) {
  std::string out;
  for (const auto& [name, count] : counts) {
    if (!out.empty()) out += ", ";
    out += name + " " + std::to_string(count);
  }
  return out;
}

double polylineLength(const std::vector<Vec2>& points) {
  double length = 0.0;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) length += (points[i + 1] - points[i]).norm();
  return length;
}

Vec2 pointAtHalfLength(const std::vector<Vec2>& points) {
  double remaining = 0.5 * polylineLength(points);
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    const double length = (points[i + 1] - points[i]).norm();
    if (remaining <= length && length > 0.0)
      return points[i] + (remaining / length) * (points[i + 1] - points[i]);
    remaining -= length;
  }
  return points.back();
}

/// Signed distance of p from the polyline's nearest segment, positive on its left.
double lateralOffset(const std::vector<Vec2>& line, const Vec2& p) {
  double best = std::numeric_limits<double>::infinity(), lateral = 0.0;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const Vec2 ab = line[i + 1] - line[i];
    const double len2 = ab.squaredNorm();
    if (len2 <= 0.0) continue;
    const double t = std::clamp((p - line[i]).dot(ab) / len2, 0.0, 1.0);
    const double d = (line[i] + t * ab - p).norm();
    if (d < best) {
      best = d;
      lateral = cross2(ab, p - line[i]) >= 0.0 ? d : -d;
    }
  }
  return lateral;
}

double pointSegmentDistance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

bool segmentsCross(const Vec2& a0, const Vec2& a1, const Vec2& b0, const Vec2& b1) {
  const double d1 = cross2(a1 - a0, b0 - a0), d2 = cross2(a1 - a0, b1 - a0);
  const double d3 = cross2(b1 - b0, a0 - b0), d4 = cross2(b1 - b0, a1 - b0);
  return ((d1 > 0.0) != (d2 > 0.0)) && ((d3 > 0.0) != (d4 > 0.0));
}

double pointLineDistance(const Vec2& p, const std::vector<Vec2>& line) {
  if (line.size() == 1) return (p - line.front()).norm();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < line.size(); ++i)
    best = std::min(best, pointSegmentDistance(p, line[i], line[i + 1]));
  return best;
}

double lineLineDistance(const std::vector<Vec2>& a, const std::vector<Vec2>& b) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < a.size(); ++i)
    for (std::size_t j = 0; j + 1 < b.size(); ++j)
      if (segmentsCross(a[i], a[i + 1], b[j], b[j + 1])) return 0.0;
  for (const Vec2& p : a) best = std::min(best, pointLineDistance(p, b));
  for (const Vec2& p : b) best = std::min(best, pointLineDistance(p, a));
  return best;
}

struct Way {
  std::vector<Vec2> points;
  std::vector<std::int64_t> node_ids;  // of the points, for joining ways at shared nodes
  std::string_view type;
  std::string_view subtype;
};

struct Member {
  std::string_view type;  // "node", "way" or "relation"
  std::int64_t ref = 0;
  std::string_view role;
};

struct Relation {
  std::int64_t id = 0;
  Tags tags;
  std::vector<Member> members;
};

/// One direction of travel over a lanelet: the lanelet itself or, for one_way=no, its reverse.
struct Direction {
  LaneSpec spec;
  Vec2 end{0.0, 0.0};  // where its stop line would be: the end of its right bound
};

struct Lanelet {
  std::int64_t id = 0;
  std::vector<Direction> directions;  // [0] forward, [1] reverse when two-way
  std::vector<Vec2> left;             // raw, as in the file
  std::vector<Vec2> right;
  std::optional<double> tagged_speed_mps;
  std::vector<std::int64_t> element_refs;  // regulatory_element members, deduplicated
};

/// Whether a rule's line means a full stop: the builder's default for the rule kind, or (for
/// right_of_way) whether the line is drawn as a stop line.
enum class StopKind { KindDefault, IfDrawnAsStopLine };

/// A candidate ref line of a rule, by way id.
struct RefLine {
  std::int64_t way_id = 0;
  const Way* way = nullptr;
};

class OsmParser {
 public:
  OsmParser(std::string source, const OsmLoadOptions& options)
      : source_(std::move(source)), options_(options), builder_(source_, options.build) {}

  Map parse(const std::string& text) {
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
    addFreeStopLines();
    return finish();
  }

 private:
  std::string at(std::string_view kind, std::int64_t id) const {
    return source_ + ": " + std::string(kind) + " " + std::to_string(id) + ": ";
  }

  void readNodes(const std::vector<pugi::xml_node>& elements) {
    struct RawNode {
      std::int64_t id = 0;
      std::optional<double> lat, lon, x, y;
      bool has_latlon_attributes = false;
    };
    std::vector<RawNode> raw;
    raw.reserve(elements.size());
    bool all_local = true;
    std::size_t without_local = 0;
    for (const pugi::xml_node& element : elements) {
      const pugi::xml_attribute id_attribute = element.attribute("id");
      const std::optional<std::int64_t> id = parseId(id_attribute.value());
      if (!id) {
        builder_.error(source_ + ": node with id '" + std::string(id_attribute.value()) +
                       "' is not an integer id; node skipped");
        continue;
      }
      RawNode node;
      node.id = *id;
      const pugi::xml_attribute lat = element.attribute("lat"), lon = element.attribute("lon");
      node.has_latlon_attributes = lat && lon;
      node.lat = parseNumber(lat.value());
      node.lon = parseNumber(lon.value());
      for (const pugi::xml_node tag : element.children("tag")) {
        const std::string_view key = tag.attribute("k").value();
        if (key == "local_x")
          node.x = parseNumber(tag.attribute("v").value());
        else if (key == "local_y")
          node.y = parseNumber(tag.attribute("v").value());
      }
      if (!node.x || !node.y) {
        all_local = false;
        ++without_local;
      }
      raw.push_back(node);
    }
    const bool use_local = options_.prefer_local_xy && all_local && !raw.empty();
    if (options_.prefer_local_xy && without_local > 0 && without_local < raw.size())
      builder_.warn(source_ + ": " + std::to_string(without_local) + " of " +
                    std::to_string(raw.size()) +
                    " nodes have no numeric local_x/local_y; using lat/lon for all nodes");

    std::optional<UtmProjector> projector;
    if (!use_local) projector.emplace(options_.origin_lat_deg, options_.origin_lon_deg);
    nodes_.reserve(raw.size());
    for (const RawNode& node : raw) {
      Vec2 p;
      if (use_local) {
        p = Vec2(*node.x, *node.y);
      } else {
        if (!node.lat || !node.lon) {
          builder_.error(at("node", node.id) +
                         (node.has_latlon_attributes
                              ? "lat/lon is not numeric; node skipped"
                              : "no lat/lon attributes (and no local_x/local_y on every node); "
                                "node skipped"));
          continue;
        }
        try {
          p = projector->forward(*node.lat, *node.lon);
        } catch (const InputError& e) {
          // Every further node would fail the same way: the origin does not suit the map.
          throw InputError(at("node", node.id) + e.what());
        }
      }
      if (!nodes_.emplace(node.id, p).second)
        builder_.warn(at("node", node.id) + "duplicate node id; the first one is kept");
    }
  }

  void readWays(const std::vector<pugi::xml_node>& elements) {
    ways_.reserve(elements.size());
    for (const pugi::xml_node& element : elements) {
      const std::optional<std::int64_t> id = parseId(element.attribute("id").value());
      if (!id) {
        builder_.error(source_ + ": way with id '" + std::string(element.attribute("id").value()) +
                       "' is not an integer id; way skipped");
        continue;
      }
      Way way;
      std::vector<std::string> missing;
      for (const pugi::xml_node nd : element.children("nd")) {
        const std::optional<std::int64_t> ref = parseId(nd.attribute("ref").value());
        const auto found = ref ? nodes_.find(*ref) : nodes_.end();
        if (found == nodes_.end()) {
          std::string name = ref ? std::to_string(*ref) : std::string(nd.attribute("ref").value());
          missing.push_back(std::move(name));
        } else {
          way.points.push_back(found->second);
          way.node_ids.push_back(*ref);
        }
      }
      for (const pugi::xml_node tag : element.children("tag")) {
        const std::string_view key = tag.attribute("k").value();
        if (key == "type")
          way.type = tag.attribute("v").value();
        else if (key == "subtype")
          way.subtype = tag.attribute("v").value();
      }
      if (!missing.empty()) {
        std::string list;
        for (std::size_t i = 0; i < missing.size() && i < 5; ++i)
          list += (i ? ", " : "") + missing[i];
        if (missing.size() > 5) list += ", ...";
        builder_.warn(at("way", *id) + std::to_string(missing.size()) +
                      (missing.size() == 1 ? " node is" : " nodes are") + " missing (" + list +
                      "); dropped from the way" +
                      (way.points.size() < 2 ? "; fewer than two points remain, way skipped" : ""));
      }
      if (!ways_.emplace(*id, std::move(way)).second)
        builder_.warn(at("way", *id) + "duplicate way id; the first one is kept");
    }
  }

  void readRelations(const std::vector<pugi::xml_node>& elements) {
    relations_.reserve(elements.size());
    for (const pugi::xml_node& element : elements) {
      const std::optional<std::int64_t> id = parseId(element.attribute("id").value());
      if (!id) {
        builder_.error(source_ + ": relation with id '" +
                       std::string(element.attribute("id").value()) +
                       "' is not an integer id; relation skipped");
        continue;
      }
      Relation relation;
      relation.id = *id;
      relation.tags = readTags(element);
      for (const pugi::xml_node member : element.children("member")) {
        const std::optional<std::int64_t> ref = parseId(member.attribute("ref").value());
        if (!ref) {
          builder_.warn(at("relation", *id) + "member ref '" +
                        std::string(member.attribute("ref").value()) +
                        "' is not an integer id; member ignored");
          continue;
        }
        relation.members.push_back(
            {member.attribute("type").value(), *ref, member.attribute("role").value()});
      }
      if (relation_index_.count(*id) != 0) {
        builder_.warn(at("relation", *id) + "duplicate relation id; the first one is kept");
        continue;
      }
      relation_index_.emplace(*id, relations_.size());
      relations_.push_back(std::move(relation));
    }
  }

  struct Bound {
    std::vector<Vec2> points;
    std::int64_t way_id = 0;
  };

  /// The bound of the given role, or an error message saying why there is none. Editors such as
  /// JOSM (the INTERACTION originals) split a bound into several ways listed with the same role;
  /// they are joined in order at their shared end nodes, each way turned as needed.
  std::variant<Bound, std::string> bound(const Relation& relation, std::string_view role) {
    const std::string name = std::string(role) + " bound";
    std::vector<std::pair<std::int64_t, const Way*>> pieces;
    for (const Member& member : relation.members) {
      if (member.role != role) continue;
      if (member.type != "way")
        return name + " member " + std::to_string(member.ref) + " is a " +
               std::string(member.type) + ", expected a way";
      const auto way = ways_.find(member.ref);
      if (way == ways_.end()) return name + " way " + std::to_string(member.ref) + " is missing";
      if (way->second.points.size() < 2)
        return name + " way " + std::to_string(member.ref) + " has " +
               std::to_string(way->second.points.size()) +
               " usable point(s), expected at least two";
      pieces.emplace_back(member.ref, &way->second);
    }
    if (pieces.empty()) return "no " + name + " member";

    Bound result;
    result.points = pieces.front().second->points;
    std::vector<std::int64_t> ids = pieces.front().second->node_ids;
    double longest = polylineLength(result.points);
    result.way_id = pieces.front().first;
    for (std::size_t k = 1; k < pieces.size(); ++k) {
      const Way& next = *pieces[k].second;
      // Try both directions of the next way, and of the first one while only it is joined.
      bool joined = false;
      for (int flip_chain = 0; flip_chain < (k == 1 ? 2 : 1) && !joined; ++flip_chain) {
        if (flip_chain) {
          std::reverse(result.points.begin(), result.points.end());
          std::reverse(ids.begin(), ids.end());
        }
        if (next.node_ids.front() == ids.back()) {
          result.points.insert(result.points.end(), next.points.begin() + 1, next.points.end());
          ids.insert(ids.end(), next.node_ids.begin() + 1, next.node_ids.end());
          joined = true;
        } else if (next.node_ids.back() == ids.back()) {
          result.points.insert(result.points.end(), next.points.rbegin() + 1, next.points.rend());
          ids.insert(ids.end(), next.node_ids.rbegin() + 1, next.node_ids.rend());
          joined = true;
        }
      }
      if (!joined) {
        if (k == 1) {  // undo the trial flip
          std::reverse(result.points.begin(), result.points.end());
          std::reverse(ids.begin(), ids.end());
        }
        // No shared node: join the nearest ends across the gap.
        double best = std::numeric_limits<double>::infinity();
        int best_case = 0;
        for (int c = 0; c < (k == 1 ? 4 : 2); ++c) {
          const Vec2& tail = (c & 2) ? result.points.front() : result.points.back();
          const Vec2& head = (c & 1) ? next.points.back() : next.points.front();
          if ((tail - head).norm() < best) {
            best = (tail - head).norm();
            best_case = c;
          }
        }
        if (best_case & 2) {
          std::reverse(result.points.begin(), result.points.end());
          std::reverse(ids.begin(), ids.end());
        }
        if (best_case & 1) {
          result.points.insert(result.points.end(), next.points.rbegin(), next.points.rend());
          ids.insert(ids.end(), next.node_ids.rbegin(), next.node_ids.rend());
        } else {
          result.points.insert(result.points.end(), next.points.begin(), next.points.end());
          ids.insert(ids.end(), next.node_ids.begin(), next.node_ids.end());
        }
        std::ostringstream gap;
        gap.precision(3);
        gap << best;
        builder_.warn(at("lanelet", relation.id) + name + " ways " +
                      std::to_string(pieces[k - 1].first) + " and " +
                      std::to_string(pieces[k].first) + " share no end node; joined across " +
                      gap.str() + " m");
      }
      // The bound is known by its main way, so that lanelets sharing it still match.
      const double length = polylineLength(next.points);
      if (length > longest) {
        longest = length;
        result.way_id = pieces[k].first;
      }
    }
    return result;
  }

  void readLanelets() {
    std::map<std::string, int> skipped_subtypes;
    for (const Relation& relation : relations_) {
      if (findTag(relation.tags, "type") != std::string_view("lanelet")) continue;
      const std::string_view subtype = findTag(relation.tags, "subtype").value_or("road");
      if (!isDrivableSubtype(subtype)) {
        ++skipped_subtypes[std::string(subtype)];
        ignored_lanelets_.insert(relation.id);
        continue;
      }
      ++drivable_lanelets_;
      auto left = bound(relation, "left");
      auto right = bound(relation, "right");
      const std::string* problem = std::get_if<std::string>(&left);
      if (!problem) problem = std::get_if<std::string>(&right);
      if (problem) {
        builder_.error(at("lanelet", relation.id) + *problem + "; lanelet skipped");
        ignored_lanelets_.insert(relation.id);
        continue;
      }

      Lanelet lanelet;
      lanelet.id = relation.id;
      const std::int64_t left_id = std::get<Bound>(left).way_id;
      const std::int64_t right_id = std::get<Bound>(right).way_id;
      lanelet.left = std::move(std::get<Bound>(left).points);
      lanelet.right = std::move(std::get<Bound>(right).points);
      if (const auto speed = findTag(relation.tags, "speed_limit")) {
        lanelet.tagged_speed_mps = parseSpeedMps(*speed);
        if (!lanelet.tagged_speed_mps)
          builder_.warn(at("lanelet", relation.id) + "speed_limit '" + std::string(*speed) +
                        "' is not a speed (expected e.g. \"50\", \"50 km/h\", \"30mph\"); ignored");
      }
      for (const Member& member : relation.members)
        if (member.role == "regulatory_element" &&
            std::find(lanelet.element_refs.begin(), lanelet.element_refs.end(), member.ref) ==
                lanelet.element_refs.end())
          lanelet.element_refs.push_back(member.ref);

      bool one_way = true;
      if (const auto value = findTag(relation.tags, "one_way")) {
        if (*value == "no" || *value == "false" || *value == "0")
          one_way = false;
        else if (*value != "yes" && *value != "true" && *value != "1")
          builder_.warn(at("lanelet", relation.id) + "one_way '" + std::string(*value) +
                        "' is neither yes nor no; taken as yes");
      }

      Direction forward;
      forward.spec.id = relation.id;
      forward.spec.subtype = std::string(subtype);
      forward.spec.left = lanelet.left;
      forward.spec.right = lanelet.right;
      forward.spec.left_bound_id = left_id;
      forward.spec.right_bound_id = right_id;
      forward.spec.origin = source_ + ": lanelet " + std::to_string(relation.id);
      // Where the builder will see this lane end: it puts the left bound on the left, whatever
      // the ways' own directions, so the lane runs along its right way only when the (aligned)
      // left way lies to the left of it.
      std::vector<Vec2> aligned_left = lanelet.left;
      {
        const Vec2 &lf = aligned_left.front(), &lb = aligned_left.back();
        const Vec2 &rf = lanelet.right.front(), &rb = lanelet.right.back();
        if ((lf - rb).norm() + (lb - rf).norm() < (lf - rf).norm() + (lb - rb).norm())
          std::reverse(aligned_left.begin(), aligned_left.end());
      }
      const bool follows_right =
          lateralOffset(lanelet.right, pointAtHalfLength(aligned_left)) >= 0.0;
      forward.end = follows_right ? lanelet.right.back() : lanelet.right.front();
      lanelet.directions.push_back(std::move(forward));
      if (!one_way) {
        // The exact reverse of the forward lane as the builder will orient it, so that neither a
        // reversed way nor a lanelet drawn against its ways makes two lanes in one direction.
        Direction reverse;
        reverse.spec.id = -relation.id;
        reverse.spec.subtype = std::string(subtype);
        reverse.spec.left = lanelet.right;
        reverse.spec.right = aligned_left;
        if (follows_right) {
          std::reverse(reverse.spec.left.begin(), reverse.spec.left.end());
          std::reverse(reverse.spec.right.begin(), reverse.spec.right.end());
        }
        // The same way ids: the builder then treats the two directions as sharing their bounds
        // (no overlap between them) and, by heading, not as neighbours.
        reverse.spec.left_bound_id = right_id;
        reverse.spec.right_bound_id = left_id;
        reverse.spec.origin =
            source_ + ": lanelet " + std::to_string(relation.id) + " (reverse direction)";
        reverse.end = reverse.spec.right.back();
        lanelet.directions.push_back(std::move(reverse));
      }
      lanelet_index_.emplace(relation.id, lanelets_.size());
      lanelets_.push_back(std::move(lanelet));
    }
    if (!skipped_subtypes.empty()) {
      int total = 0;
      for (const auto& [name, count] : skipped_subtypes) total += count;
      builder_.warn(source_ + ": skipped " + std::to_string(total) +
                    " non-drivable lanelet(s) by subtype: " + countsText(skipped_subtypes));
    }
  }

  Lanelet* findLanelet(std::int64_t id) {
    const auto found = lanelet_index_.find(id);
    return found == lanelet_index_.end() ? nullptr : &lanelets_[found->second];
  }

  /// Ref lines of an element that are usable ways; warns about the others.
  std::vector<RefLine> refLines(const Relation& element) {
    std::vector<RefLine> lines;
    for (const Member& member : element.members) {
      if (member.role != "ref_line") continue;
      const auto way = ways_.find(member.ref);
      if (member.type != "way" || way == ways_.end() || way->second.points.size() < 2) {
        builder_.warn(at("regulatory element", element.id) + "ref_line way " +
                      std::to_string(member.ref) +
                      " is missing or has fewer than two points; "
                      "ignored");
        continue;
      }
      lines.push_back({member.ref, &way->second});
      used_lines_.insert(member.ref);
    }
    return lines;
  }

  /// How well a ref line fits a direction of a lanelet: first whether it touches the lane at all
  /// (distance to both bounds), then how near it is to the lane's end.
  std::pair<double, double> fit(const RefLine& line, const Lanelet& lanelet,
                                const Direction& direction) const {
    const double touch = lineLineDistance(line.way->points, lanelet.left) +
                         lineLineDistance(line.way->points, lanelet.right);
    return {touch, pointLineDistance(direction.end, line.way->points)};
  }

  /// A ref line far from the lanelet belongs to the element's other lanelets (Lanelet2 lets one
  /// right_of_way element carry the lines of several); this lanelet then has no line of its own.
  static bool usableFit(const std::pair<double, double>& score) {
    constexpr double kMaxBoundDistanceSum_m = 6.0;
    return score.first <= kMaxBoundDistanceSum_m;
  }

  static bool betterFit(const std::pair<double, double>& a, const std::pair<double, double>& b) {
    constexpr double kTouchTolerance_m = 0.5;
    if (std::abs(a.first - b.first) > kTouchTolerance_m) return a.first < b.first;
    return a.second < b.second;
  }

  /// Gives a rule to a lanelet. With a line, only the direction whose end is nearer to it gets the
  /// rule (the other direction of a two-way lanelet drives away from the line).
  void addRule(Lanelet& lanelet, std::int64_t element_id, RuleKind kind, RuleRole role,
               const std::vector<RefLine>& candidates, StopKind stop_kind) {
    std::size_t target = 0;
    const RefLine* chosen = nullptr;
    std::pair<double, double> best{std::numeric_limits<double>::infinity(),
                                   std::numeric_limits<double>::infinity()};
    for (const RefLine& line : candidates)
      for (std::size_t d = 0; d < lanelet.directions.size(); ++d) {
        const auto score = fit(line, lanelet, lanelet.directions[d]);
        if (!usableFit(score)) continue;
        if (!chosen || betterFit(score, best)) {
          chosen = &line;
          target = d;
          best = score;
        }
      }
    for (std::size_t d = 0; d < lanelet.directions.size(); ++d) {
      if (chosen && d != target) continue;
      LaneSpec& spec = lanelet.directions[d].spec;
      const bool duplicate = std::any_of(spec.rules.begin(), spec.rules.end(),
                                         [&](const auto& r) { return r.source_id == element_id; });
      if (duplicate) continue;
      LaneRuleSpec rule;
      rule.source_id = element_id;
      rule.kind = kind;
      rule.role = role;
      if (chosen) {
        rule.stop_line = chosen->way->points;
        rule.stop_line_id = chosen->way_id;
        if (stop_kind == StopKind::IfDrawnAsStopLine)
          rule.must_stop = chosen->way->type == "stop_line";
      }
      spec.rules.push_back(std::move(rule));
    }
  }

  void warnMissingLanelet(const Relation& element, std::int64_t lanelet_id, std::string_view role) {
    if (ignored_lanelets_.count(lanelet_id) != 0) return;  // non-drivable or already reported
    builder_.warn(at("regulatory element", element.id) + "lanelet " + std::to_string(lanelet_id) +
                  " (role " + std::string(role) + ") is missing; ignored");
  }

  void applyRightOfWay(const Relation& element, bool all_way_stop,
                       const std::vector<std::int64_t>& referencing) {
    const std::vector<RefLine> lines = refLines(element);
    const RuleKind kind = all_way_stop ? RuleKind::AllWayStop : RuleKind::RightOfWay;
    std::vector<std::pair<Lanelet*, RuleRole>> members;
    // Position of each yield lanelet among the element's yield members, missing ones included,
    // so that a dropped lanelet does not shift the pairing with the ref lines.
    std::unordered_map<const Lanelet*, std::size_t> yield_position;
    std::size_t yield_members = 0;
    for (const Member& member : element.members) {
      if (member.role != "right_of_way" && member.role != "yield") continue;
      const RuleRole role = member.role == "yield" ? RuleRole::Yield : RuleRole::Priority;
      if (role == RuleRole::Yield) ++yield_members;
      Lanelet* lanelet = member.type == "relation" ? findLanelet(member.ref) : nullptr;
      if (!lanelet) {
        warnMissingLanelet(element, member.ref, member.role);
        continue;
      }
      const bool listed = std::any_of(members.begin(), members.end(),
                                      [&](const auto& m) { return m.first == lanelet; });
      if (listed) {
        builder_.warn(at("regulatory element", element.id) + "lanelet " +
                      std::to_string(member.ref) +
                      " is listed more than once; the first role is kept");
        continue;
      }
      members.emplace_back(lanelet, role);
      if (role == RuleRole::Yield) yield_position.emplace(lanelet, yield_members - 1);
    }
    for (const std::int64_t id : referencing) {
      const bool listed = std::any_of(members.begin(), members.end(),
                                      [&](const auto& m) { return m.first->id == id; });
      if (!listed)
        builder_.warn(at("lanelet", id) + "references " +
                      std::string(all_way_stop ? "all_way_stop" : "right_of_way") + " element " +
                      std::to_string(element.id) +
                      " but has no right_of_way or yield role in it; rule ignored");
    }

    // Lanelet2 pairs an all-way stop's ref lines with its yield lanelets by position.
    const bool by_order = all_way_stop && !lines.empty() && lines.size() == yield_members;
    if (all_way_stop && !lines.empty() && !by_order)
      builder_.warn(at("regulatory element", element.id) + "all_way_stop has " +
                    std::to_string(lines.size()) + " ref_line(s) for " +
                    std::to_string(yield_members) +
                    " yield lanelet(s), expected one each; lines matched by proximity");
    // Simple, documented rule: a right_of_way line is a full stop when it is drawn as a stop line.
    const StopKind stop_kind = all_way_stop ? StopKind::KindDefault : StopKind::IfDrawnAsStopLine;
    for (const auto& [lanelet, role] : members) {
      if (role == RuleRole::Priority) {
        addRule(*lanelet, element.id, kind, role, {}, stop_kind);
        continue;
      }
      std::vector<RefLine> candidates = lines;
      if (by_order) {
        const RefLine& paired = lines[yield_position.at(lanelet)];
        const bool fits =
            std::any_of(lanelet->directions.begin(), lanelet->directions.end(),
                        [&](const Direction& d) { return usableFit(fit(paired, *lanelet, d)); });
        if (fits)
          candidates = {paired};
        else
          builder_.warn(at("regulatory element", element.id) + "ref_line way " +
                        std::to_string(paired.way_id) + ", paired by position with lanelet " +
                        std::to_string(lanelet->id) + ", lies away from it; matched by proximity");
      }
      addRule(*lanelet, element.id, kind, role, candidates, stop_kind);
    }
  }

  void applyTrafficLight(const Relation& element, const std::vector<std::int64_t>& referencing) {
    const std::vector<RefLine> lines = refLines(element);
    for (const std::int64_t id : referencing)
      addRule(*findLanelet(id), element.id, RuleKind::TrafficLight, RuleRole::Yield, lines,
              StopKind::KindDefault);
  }

  void applySpeedLimit(const Relation& element, const std::vector<std::int64_t>& referencing) {
    std::optional<double> speed;
    std::string tried;
    for (const char* key : {"sign_type", "limit", "speed_limit"})
      if (const auto value = findTag(element.tags, key)) {
        speed = parseSpeedMps(*value);
        if (speed) break;
        tried += std::string(tried.empty() ? "" : ", ") + key + "=" + std::string(*value);
      }
    if (!speed)
      for (const Member& member : element.members) {
        if (member.role != "refers" || member.type != "way") continue;
        const auto way = ways_.find(member.ref);
        if (way == ways_.end()) continue;
        speed = parseSpeedMps(way->second.subtype);
        if (speed) break;
        tried += std::string(tried.empty() ? "" : ", ") + "traffic sign " +
                 std::string(way->second.subtype) + " (way " + std::to_string(member.ref) + ")";
      }
    if (!speed) {
      builder_.warn(
          at("speed_limit element", element.id) + "no readable speed (" +
          (tried.empty() ? std::string("no sign_type, limit or speed_limit tag") : tried) +
          "); its lanelets keep the default speed limit");
      return;
    }
    for (const std::int64_t id : referencing) {
      Lanelet& lanelet = *findLanelet(id);
      if (lanelet.tagged_speed_mps) continue;  // the lanelet's own tag is more specific
      for (Direction& direction : lanelet.directions) {
        auto& limit = direction.spec.speed_limit_mps;
        limit = limit ? std::min(*limit, *speed) : *speed;
      }
    }
  }

  void applyRegulatoryElements() {
    std::unordered_map<std::int64_t, std::vector<std::int64_t>> referencing;
    for (const Lanelet& lanelet : lanelets_)
      for (const std::int64_t ref : lanelet.element_refs) {
        const auto found = relation_index_.find(ref);
        if (found == relation_index_.end() || findTag(relations_[found->second].tags, "type") !=
                                                  std::string_view("regulatory_element")) {
          builder_.warn(at("lanelet", lanelet.id) + "regulatory element " + std::to_string(ref) +
                        (found == relation_index_.end() ? " is missing"
                                                        : " is not a regulatory_element relation") +
                        "; ignored");
          continue;
        }
        referencing[ref].push_back(lanelet.id);
      }
    for (Lanelet& lanelet : lanelets_)
      for (Direction& direction : lanelet.directions)
        direction.spec.speed_limit_mps = lanelet.tagged_speed_mps;

    std::map<std::string, int> ignored;
    static const std::vector<std::int64_t> kNone;
    for (const Relation& element : relations_) {
      if (findTag(element.tags, "type") != std::string_view("regulatory_element")) continue;
      const std::string_view subtype = findTag(element.tags, "subtype").value_or("(no subtype)");
      const auto refs = referencing.find(element.id);
      const std::vector<std::int64_t>& lanes = refs == referencing.end() ? kNone : refs->second;
      if (subtype == "right_of_way")
        applyRightOfWay(element, false, lanes);
      else if (subtype == "all_way_stop")
        applyRightOfWay(element, true, lanes);
      else if (subtype == "traffic_light")
        applyTrafficLight(element, lanes);
      else if (subtype == "speed_limit")
        applySpeedLimit(element, lanes);
      else
        ++ignored[std::string(subtype)];
    }
    if (!ignored.empty()) {
      int total = 0;
      for (const auto& [name, count] : ignored) total += count;
      builder_.warn(source_ + ": ignored " + std::to_string(total) +
                    " regulatory element(s) of unsupported subtypes: " + countsText(ignored));
    }
  }

  void addFreeStopLines() {
    std::vector<std::int64_t> ids;
    for (const auto& [id, way] : ways_)
      if (way.type == "stop_line" && used_lines_.count(id) == 0) ids.push_back(id);
    std::sort(ids.begin(), ids.end());  // deterministic order, whatever the hash map does
    for (const std::int64_t id : ids) {
      const Way& way = ways_.at(id);
      if (way.points.size() < 2) {
        builder_.warn(at("stop line way", id) + "fewer than two usable points; ignored");
        continue;
      }
      builder_.addStopLine({id, way.points, true});
    }
  }

  Map finish() {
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

  std::string source_;
  OsmLoadOptions options_;
  MapBuilder builder_;
  std::unordered_map<std::int64_t, Vec2> nodes_;
  std::unordered_map<std::int64_t, Way> ways_;
  std::vector<Relation> relations_;
  std::unordered_map<std::int64_t, std::size_t> relation_index_;
  std::vector<Lanelet> lanelets_;
  std::unordered_map<std::int64_t, std::size_t> lanelet_index_;
  std::unordered_set<std::int64_t> ignored_lanelets_;  // non-drivable or skipped with an error
  std::unordered_set<std::int64_t> used_lines_;        // ways that are some rule's ref_line
  std::size_t drivable_lanelets_ = 0;
};

}  // namespace

Map parseOsmMap(const std::string& xml_text, const std::string& source_name,
                const OsmLoadOptions& options) {
  return OsmParser(source_name, options).parse(xml_text);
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
