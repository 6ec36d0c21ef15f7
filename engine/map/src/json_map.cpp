#include "interplay/map/json_map.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "interplay/error.hpp"

namespace interplay::detail {
// Defined in the builtin_maps_data.cpp that engine/CMakeLists.txt generates from engine/maps/.
struct BuiltinMapText {
  std::string_view name;
  std::string_view json;
};
extern const BuiltinMapText kBuiltinMaps[];
extern const int kBuiltinMapCount;
}  // namespace interplay::detail

namespace interplay {
namespace {

using nlohmann::json;

/// Pieces of one path closer than this are joined; farther apart they are a mistake in the file.
constexpr double kJoinTolerance_m = 0.01;
constexpr double kArcMaxStep_m = 1.0;
constexpr double kArcMaxStep_deg = 5.0;
/// "end" stop lines sit this far before the lane end, so that they cross the lane's own centreline
/// and not the successor's.
constexpr double kEndLineInset_m = 0.5;

/// Where in the document a value sits: a JSON pointer, and the lane or rule it belongs to.
struct Where {
  std::string pointer;
  std::string owner;  ///< "lane 12", "rule 900", or empty at the top level

  Where at(std::string_view key) const { return {pointer + "/" + std::string(key), owner}; }
  Where at(std::size_t index) const { return {pointer + "/" + std::to_string(index), owner}; }
  Where owned(std::string by) const { return {pointer, std::move(by)}; }
};

std::string describe(const json& j) {
  std::string text = j.dump();
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  return text + " (" + j.type_name() + ")";
}

/// Reads one document; every message starts with the source name, so errors point at the file.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const Where& where, const std::string& what) const {
    std::string message = source_ + ": ";
    if (!where.owner.empty()) message += where.owner + ": ";
    message += what;
    if (!where.pointer.empty()) message += " (at " + where.pointer + ")";
    throw MapError(message);
  }

  void requireObject(const json& j, const Where& where, std::string_view what) const {
    if (!j.is_object()) fail(where, std::string(what) + " must be an object, got " + describe(j));
  }

  void checkKeys(const json& j, const Where& where, std::string_view what,
                 std::initializer_list<std::string_view> allowed) const {
    requireObject(j, where, what);
    for (const auto& item : j.items()) {
      if (std::find(allowed.begin(), allowed.end(), item.key()) != allowed.end()) continue;
      std::string list;
      for (std::string_view key : allowed) list += (list.empty() ? "" : ", ") + std::string(key);
      fail(where.at(item.key()),
           "unknown key '" + item.key() + "' in " + std::string(what) + "; expected one of: " + list);
    }
  }

  const json& require(const json& object, std::string_view key, const Where& where,
                      std::string_view what) const {
    const auto it = object.find(key);
    if (it == object.end()) fail(where, std::string(what) + " needs the key '" + std::string(key) + "'");
    return *it;
  }

  double number(const json& j, const Where& where) const {
    if (!j.is_number()) fail(where, "expected a number, got " + describe(j));
    const double value = j.get<double>();
    if (!std::isfinite(value)) fail(where, "expected a finite number");
    return value;
  }

  double positive(const json& j, const Where& where, std::string_view what) const {
    const double value = number(j, where);
    if (!(value > 0.0)) fail(where, std::string(what) + " must be positive, got " + j.dump());
    return value;
  }

  bool boolean(const json& j, const Where& where) const {
    if (!j.is_boolean()) fail(where, "expected true or false, got " + describe(j));
    return j.get<bool>();
  }

  std::string string(const json& j, const Where& where) const {
    if (!j.is_string()) fail(where, "expected a string, got " + describe(j));
    return j.get<std::string>();
  }

  std::int64_t integer(const json& j, const Where& where, std::string_view what) const {
    if (j.is_number_unsigned() &&
        j.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
      fail(where, std::string(what) + " " + j.dump() + " is too large");
    if (!j.is_number_integer()) fail(where, std::string(what) + " must be an integer, got " + describe(j));
    return j.get<std::int64_t>();
  }

  const json& array(const json& j, const Where& where, std::string_view what) const {
    if (!j.is_array()) fail(where, std::string(what) + " must be an array, got " + describe(j));
    return j;
  }

  Vec2 point(const json& j, const Where& where) const {
    if (!j.is_array() || j.size() != 2) fail(where, "a point must be [x, y], got " + describe(j));
    return {number(j[0], where.at(0)), number(j[1], where.at(1))};
  }

  std::vector<Vec2> points(const json& j, const Where& where, std::string_view what) const {
    array(j, where, what);
    std::vector<Vec2> out;
    out.reserve(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) out.push_back(point(j[i], where.at(i)));
    return out;
  }

  std::vector<LaneId> ids(const json& j, const Where& where, std::string_view what) const {
    array(j, where, what);
    std::vector<LaneId> out;
    for (std::size_t i = 0; i < j.size(); ++i) {
      const LaneId id = integer(j[i], where.at(i), "a lane id");
      if (std::find(out.begin(), out.end(), id) != out.end())
        fail(where.at(i), std::string(what) + " lists lane " + std::to_string(id) + " twice");
      out.push_back(id);
    }
    return out;
  }

 private:
  std::string source_;
};

/// A sampled path with its exact unit tangent at every point, so that offsetting it keeps the width
/// exact on arcs and the bounds of consecutive lanes meet where their centrelines meet. At a corner
/// the offset runs along the mean normal, lengthened (mitred) so that the bounds stay parallel to
/// the segments on either side.
struct SampledPath {
  std::vector<Vec2> points;
  std::vector<Vec2> tangents;
  std::vector<double> offset_scale;
};

/// Mitre factor for a corner between unit directions a and b with mean direction m; capped so that
/// a hairpin does not throw the bounds far out.
double mitre(const Vec2& a, const Vec2& m) {
  constexpr double kMaxMitre = 2.0;
  return 1.0 / std::max(a.dot(m), 1.0 / kMaxMitre);
}

SampledPath linePiece(const Reader& reader, std::vector<Vec2> raw, const Where& where) {
  SampledPath path;
  for (const Vec2& p : raw)
    if (path.points.empty() || (p - path.points.back()).norm() > 1e-9) path.points.push_back(p);
  if (path.points.size() < 2)
    reader.fail(where, "a path needs at least 2 distinct points, got " + std::to_string(path.points.size()));
  const std::size_t n = path.points.size();
  path.tangents.resize(n);
  path.offset_scale.assign(n, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 in = i > 0 ? Vec2((path.points[i] - path.points[i - 1]).normalized()) : Vec2::Zero();
    const Vec2 out = i + 1 < n ? Vec2((path.points[i + 1] - path.points[i]).normalized()) : Vec2::Zero();
    const Vec2 sum = in + out;
    if (sum.norm() < 1e-6) reader.fail(where.at(i), "the path turns back on itself at this point");
    path.tangents[i] = sum.normalized();
    if (i > 0 && i + 1 < n) path.offset_scale[i] = mitre(in, path.tangents[i]);
  }
  return path;
}

SampledPath arcPiece(const Reader& reader, const json& j, const Where& where) {
  reader.checkKeys(j, where, "an arc", {"center", "radius", "from_deg", "to_deg"});
  const Vec2 center = reader.point(reader.require(j, "center", where, "an arc"), where.at("center"));
  const double radius =
      reader.positive(reader.require(j, "radius", where, "an arc"), where.at("radius"), "the arc radius");
  const double from_deg = reader.number(reader.require(j, "from_deg", where, "an arc"), where.at("from_deg"));
  const double to_deg = reader.number(reader.require(j, "to_deg", where, "an arc"), where.at("to_deg"));
  const double sweep_deg = to_deg - from_deg;
  if (sweep_deg == 0.0 || std::abs(sweep_deg) > 360.0)
    reader.fail(where,
                "an arc must sweep more than 0 and at most 360 degrees, got " + std::to_string(sweep_deg));
  const double sweep_rad = sweep_deg * std::numbers::pi / 180.0;
  const double steps = std::max({std::ceil(std::abs(sweep_rad) * radius / kArcMaxStep_m),
                                 std::ceil(std::abs(sweep_deg) / kArcMaxStep_deg), 1.0});
  const auto n = static_cast<std::size_t>(steps);
  const double direction = sweep_deg > 0.0 ? 1.0 : -1.0;
  SampledPath path;
  path.points.reserve(n + 1);
  path.tangents.reserve(n + 1);
  path.offset_scale.assign(n + 1, 1.0);
  for (std::size_t i = 0; i <= n; ++i) {
    // From degrees at every sample, so that quarter turns land exactly on the axes.
    const double angle_deg = i == n ? to_deg : from_deg + sweep_deg * static_cast<double>(i) / steps;
    const double angle = angle_deg * std::numbers::pi / 180.0;
    const Vec2 radial(std::cos(angle), std::sin(angle));
    path.points.push_back(center + radius * radial);
    path.tangents.push_back(direction * Vec2(-radial.y(), radial.x()));
  }
  return path;
}

/// Appends b to a; b must start where a ends. A line's end point and direction are exact where an
/// arc's are rounded in the file, so at a line/arc joint with (nearly) equal tangents the line's
/// point and tangent win; otherwise the joint gets the mean tangent.
void append(const Reader& reader, SampledPath& a, bool a_is_line, const SampledPath& b, bool b_is_line,
            const Where& where) {
  if (a.points.empty()) {
    a = b;
    return;
  }
  const double gap = (b.points.front() - a.points.back()).norm();
  if (gap > kJoinTolerance_m) {
    std::ostringstream text;
    text << "this piece starts " << gap << " m from where the previous one ends (" << a.points.back().x()
         << ", " << a.points.back().y() << "); pieces must join within " << kJoinTolerance_m << " m";
    reader.fail(where, text.str());
  }
  const Vec2 ta = a.tangents.back();
  const Vec2 tb = b.tangents.front();
  const Vec2 sum = ta + tb;
  if (sum.norm() < 1e-6) reader.fail(where, "the path turns back on itself where this piece starts");
  constexpr double kNearlyTangent = 0.03;  // about 2 degrees
  const bool tangent = std::abs(cross2(ta, tb)) < kNearlyTangent && ta.dot(tb) > 0.0;
  if (tangent && a_is_line != b_is_line) {
    if (b_is_line) {
      a.points.back() = b.points.front();
      a.tangents.back() = tb;
    }
  } else {
    a.tangents.back() = sum.normalized();
    a.offset_scale.back() = mitre(ta, a.tangents.back());
  }
  a.points.insert(a.points.end(), b.points.begin() + 1, b.points.end());
  a.tangents.insert(a.tangents.end(), b.tangents.begin() + 1, b.tangents.end());
  a.offset_scale.insert(a.offset_scale.end(), b.offset_scale.begin() + 1, b.offset_scale.end());
}

/// A PATH: a list of points, or a list of {"line": POINTS} / {"arc": {...}} pieces.
SampledPath path(const Reader& reader, const json& j, const Where& where, std::string_view what) {
  reader.array(j, where, what);
  if (j.empty()) reader.fail(where, std::string(what) + " needs at least 2 points, got none");
  if (j.front().is_array()) return linePiece(reader, reader.points(j, where, what), where);
  SampledPath out;
  bool last_is_line = false;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const Where piece_where = where.at(i);
    const json& piece = j[i];
    if (!piece.is_object())
      reader.fail(piece_where,
                  std::string(what) + " mixes points and pieces; use either [[x, y], ...] or pieces only");
    reader.checkKeys(piece, piece_where, "a path piece", {"line", "arc"});
    if (piece.size() != 1)
      reader.fail(piece_where, "a path piece is either {\"line\": ...} or {\"arc\": ...}, not both");
    const bool is_line = piece.contains("line");
    SampledPath sampled =
        is_line ? linePiece(reader, reader.points(piece["line"], piece_where.at("line"), "a line"),
                            piece_where.at("line"))
                : arcPiece(reader, piece["arc"], piece_where.at("arc"));
    append(reader, out, last_is_line, sampled, is_line, piece_where);
    last_is_line = is_line;
  }
  return out;
}

/// Offsets the centreline by half the width to either side; arcs shrink to nothing on the inside
/// when the width reaches their diameter, which is refused.
std::pair<std::vector<Vec2>, std::vector<Vec2>> offsetBounds(const Reader& reader, const SampledPath& centre,
                                                             double width_m, const Where& where) {
  std::vector<Vec2> left, right;
  left.reserve(centre.points.size());
  right.reserve(centre.points.size());
  for (std::size_t i = 0; i < centre.points.size(); ++i) {
    const Vec2 normal = centre.offset_scale[i] * Vec2(-centre.tangents[i].y(), centre.tangents[i].x());
    left.push_back(centre.points[i] + 0.5 * width_m * normal);
    right.push_back(centre.points[i] - 0.5 * width_m * normal);
  }
  for (std::size_t i = 0; i + 1 < centre.points.size(); ++i) {
    const Vec2 step = centre.points[i + 1] - centre.points[i];
    if ((left[i + 1] - left[i]).dot(step) <= 0.0 || (right[i + 1] - right[i]).dot(step) <= 0.0) {
      std::ostringstream text;
      text << "the lane is too wide (" << width_m << " m) for how sharply its centerline turns near ("
           << centre.points[i].x() << ", " << centre.points[i].y() << "); a bound would run backwards";
      reader.fail(where, text.str());
    }
  }
  return {std::move(left), std::move(right)};
}

/// Point at distance d before the end of a polyline (its start when it is shorter).
Vec2 pointBeforeEnd(const std::vector<Vec2>& line, double d_m) {
  double remaining = d_m;
  for (std::size_t i = line.size() - 1; i > 0; --i) {
    const Vec2 segment = line[i - 1] - line[i];
    const double length = segment.norm();
    if (length >= remaining && length > 0.0) return line[i] + segment * (remaining / length);
    remaining -= length;
  }
  return line.front();
}

double polylineLength(const std::vector<Vec2>& line) {
  double length = 0.0;
  for (std::size_t i = 1; i < line.size(); ++i) length += (line[i] - line[i - 1]).norm();
  return length;
}

/// A line across the lane near its end, from bound to bound. The right bound gives the direction
/// of travel (as the builder will orient it), so a reversed left bound is turned round first.
std::vector<Vec2> endLine(const LaneSpec& lane) {
  std::vector<Vec2> left = lane.left;
  const std::vector<Vec2>& right = lane.right;
  const double same = (left.front() - right.front()).norm() + (left.back() - right.back()).norm();
  const double crossed = (left.back() - right.front()).norm() + (left.front() - right.back()).norm();
  if (crossed < same) std::reverse(left.begin(), left.end());
  const double length = std::min(polylineLength(left), polylineLength(right));
  const double inset = std::min(kEndLineInset_m, 0.25 * length);
  return {pointBeforeEnd(left, inset), pointBeforeEnd(right, inset)};
}

struct LaneEntry {
  LaneSpec spec;
  Where where;
};

class Document {
 public:
  Document(const Reader& reader, std::string source) : reader_(reader), source_(std::move(source)) {}

  void readLanes(const json& lanes, const Where& where) {
    reader_.array(lanes, where, "'lanes'");
    if (lanes.empty()) reader_.fail(where, "'lanes' is empty; a map needs at least one lane");
    for (std::size_t i = 0; i < lanes.size(); ++i) readLane(lanes[i], where.at(i));
    for (const LaneEntry& entry : lanes_) {
      for (std::size_t k = 0; k < entry.spec.successors.size(); ++k) {
        const LaneId successor = entry.spec.successors[k];
        if (!by_id_.contains(successor))
          reader_.fail(entry.where.at("successors").at(k),
                       "successor " + std::to_string(successor) + " is not a lane of this map");
        if (successor == entry.spec.id)
          reader_.fail(entry.where.at("successors").at(k), "a lane cannot be its own successor");
      }
    }
  }

  void readRules(const json& rules, const Where& where) {
    reader_.array(rules, where, "'rules'");
    std::set<std::int64_t> seen;
    for (std::size_t i = 0; i < rules.size(); ++i) {
      const json& rule = rules[i];
      const Where rule_where = where.at(i);
      reader_.requireObject(rule, rule_where, "a rule");
      const std::int64_t id = reader_.integer(reader_.require(rule, "id", rule_where, "a rule"),
                                              rule_where.at("id"), "the rule id");
      const Where owned = rule_where.owned("rule " + std::to_string(id));
      if (!seen.insert(id).second) reader_.fail(owned.at("id"), "duplicate rule id " + std::to_string(id));
      const std::string type =
          reader_.string(reader_.require(rule, "type", owned, "a rule"), owned.at("type"));
      if (type == "right_of_way") {
        readRightOfWay(rule, id, owned);
      } else if (type == "all_way_stop") {
        readAllWayStop(rule, id, owned);
      } else {
        reader_.fail(owned.at("type"),
                     "unknown rule type '" + type + "'; expected right_of_way or all_way_stop");
      }
    }
  }

  void readFreeStopLines(const json& lines, const Where& where) {
    reader_.array(lines, where, "'stop_lines'");
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const Where line_where = where.at(i);
      reader_.requireObject(lines[i], line_where, "a stop line");
      StopLineSpec spec;
      spec.source_id = reader_.integer(reader_.require(lines[i], "id", line_where, "a stop line"),
                                       line_where.at("id"), "the stop line id");
      const Where owned = line_where.owned("stop line " + std::to_string(spec.source_id));
      reader_.checkKeys(lines[i], owned, "a stop line", {"id", "line", "must_stop"});
      spec.line = stopLineGeometry(reader_.require(lines[i], "line", owned, "a stop line"), owned.at("line"));
      if (lines[i].contains("must_stop"))
        spec.must_stop = reader_.boolean(lines[i]["must_stop"], owned.at("must_stop"));
      free_stop_lines_.push_back(std::move(spec));
    }
  }

  Map build(const MapBuildOptions& options) {
    MapBuilder builder(source_, options);
    for (LaneEntry& entry : lanes_) builder.addLane(std::move(entry.spec));
    for (StopLineSpec& line : free_stop_lines_) builder.addStopLine(std::move(line));
    return builder.build();
  }

 private:
  void readLane(const json& lane, const Where& where) {
    reader_.requireObject(lane, where, "a lane");
    LaneSpec spec;
    spec.id = reader_.integer(reader_.require(lane, "id", where, "a lane"), where.at("id"), "the lane id");
    const Where owned = where.owned("lane " + std::to_string(spec.id));
    reader_.checkKeys(lane, owned, "a lane",
                      {"id", "subtype", "speed_limit_mps", "successors", "centerline", "width_m", "left",
                       "right", "left_bound_id", "right_bound_id"});
    if (const auto it = by_id_.find(spec.id); it != by_id_.end())
      reader_.fail(owned.at("id"), "duplicate lane id " + std::to_string(spec.id) + ", first used at " +
                                       lanes_[it->second].where.pointer);
    spec.origin = source_ + ": lane " + std::to_string(spec.id);
    if (lane.contains("subtype")) spec.subtype = reader_.string(lane["subtype"], owned.at("subtype"));
    if (lane.contains("speed_limit_mps"))
      spec.speed_limit_mps =
          reader_.positive(lane["speed_limit_mps"], owned.at("speed_limit_mps"), "the speed limit");
    if (lane.contains("successors"))
      spec.successors = reader_.ids(lane["successors"], owned.at("successors"), "'successors'");
    if (lane.contains("left_bound_id"))
      spec.left_bound_id = reader_.integer(lane["left_bound_id"], owned.at("left_bound_id"), "a bound id");
    if (lane.contains("right_bound_id"))
      spec.right_bound_id = reader_.integer(lane["right_bound_id"], owned.at("right_bound_id"), "a bound id");

    const bool has_centre = lane.contains("centerline") || lane.contains("width_m");
    const bool has_bounds = lane.contains("left") || lane.contains("right");
    if (has_centre && has_bounds)
      reader_.fail(owned, "give either 'centerline' and 'width_m' or 'left' and 'right', not both");
    if (!has_centre && !has_bounds)
      reader_.fail(owned, "a lane needs geometry: 'centerline' and 'width_m', or 'left' and 'right'");
    if (has_centre) {
      const SampledPath centre =
          path(reader_, reader_.require(lane, "centerline", owned, "a lane with 'width_m'"),
               owned.at("centerline"), "'centerline'");
      const double width =
          reader_.positive(reader_.require(lane, "width_m", owned, "a lane with 'centerline'"),
                           owned.at("width_m"), "the lane width");
      auto [left, right] = offsetBounds(reader_, centre, width, owned.at("centerline"));
      spec.left = std::move(left);
      spec.right = std::move(right);
    } else {
      spec.left = path(reader_, reader_.require(lane, "left", owned, "a lane with 'right'"), owned.at("left"),
                       "'left'")
                      .points;
      spec.right = path(reader_, reader_.require(lane, "right", owned, "a lane with 'left'"),
                        owned.at("right"), "'right'")
                       .points;
    }
    by_id_.emplace(spec.id, lanes_.size());
    lanes_.push_back({std::move(spec), owned});
  }

  LaneEntry& laneOf(LaneId id, const Where& where) {
    const auto it = by_id_.find(id);
    if (it == by_id_.end()) reader_.fail(where, "lane " + std::to_string(id) + " is not a lane of this map");
    return lanes_[it->second];
  }

  std::vector<Vec2> stopLineGeometry(const json& j, const Where& where) const {
    std::vector<Vec2> line = reader_.points(j, where, "a stop line");
    if (line.size() < 2) reader_.fail(where, "a stop line needs at least 2 points");
    return line;
  }

  /// The stop lines of one rule by lane id: "end" or {"line": [...], "must_stop": bool}.
  struct RuleLine {
    std::vector<Vec2> line;  ///< empty for "end": computed from the lane
    bool must_stop = false;
  };
  std::unordered_map<LaneId, RuleLine> readRuleLines(const json& j, const Where& where,
                                                     bool must_stop_default,
                                                     const std::vector<LaneId>& rule_lanes) {
    reader_.requireObject(j, where, "'stop_lines'");
    std::unordered_map<LaneId, RuleLine> out;
    for (const auto& item : j.items()) {
      const Where line_where = where.at(item.key());
      const std::string& key = item.key();
      LaneId id = 0;
      const auto [end, status] = std::from_chars(key.data(), key.data() + key.size(), id);
      if (status != std::errc() || end != key.data() + key.size())
        reader_.fail(line_where, "the keys of 'stop_lines' are lane ids, got '" + item.key() + "'");
      if (std::find(rule_lanes.begin(), rule_lanes.end(), id) == rule_lanes.end())
        reader_.fail(line_where, "lane " + item.key() + " has a stop line but is not part of this rule");
      RuleLine rule_line;
      rule_line.must_stop = must_stop_default;
      const json& value = item.value();
      if (value.is_string()) {
        if (value.get<std::string>() != "end")
          reader_.fail(line_where,
                       "a stop line is \"end\" or {\"line\": [[x, y], [x, y]]}, got " + value.dump());
      } else {
        reader_.checkKeys(value, line_where, "a stop line", {"line", "must_stop"});
        rule_line.line = stopLineGeometry(reader_.require(value, "line", line_where, "a stop line"),
                                          line_where.at("line"));
        if (value.contains("must_stop"))
          rule_line.must_stop = reader_.boolean(value["must_stop"], line_where.at("must_stop"));
      }
      out.emplace(id, std::move(rule_line));
    }
    return out;
  }

  void attach(LaneId lane_id, const Where& where, std::int64_t rule_id, RuleKind kind, RuleRole role,
              const RuleLine* line) {
    LaneSpec& lane = laneOf(lane_id, where).spec;
    LaneRuleSpec rule;
    rule.source_id = rule_id;
    rule.kind = kind;
    rule.role = role;
    if (line != nullptr) {
      rule.stop_line = line->line.empty() ? endLine(lane) : line->line;
      rule.must_stop = line->must_stop;
    }
    lane.rules.push_back(std::move(rule));
  }

  void readRightOfWay(const json& rule, std::int64_t id, const Where& where) {
    reader_.checkKeys(rule, where, "a right_of_way rule", {"id", "type", "priority", "yield", "stop_lines"});
    const std::vector<LaneId> priority = reader_.ids(
        reader_.require(rule, "priority", where, "a right_of_way rule"), where.at("priority"), "'priority'");
    const std::vector<LaneId> yield = reader_.ids(
        reader_.require(rule, "yield", where, "a right_of_way rule"), where.at("yield"), "'yield'");
    if (priority.empty() || yield.empty())
      reader_.fail(where, "a right_of_way rule needs at least one priority and one yield lane");
    for (std::size_t i = 0; i < yield.size(); ++i)
      if (std::find(priority.begin(), priority.end(), yield[i]) != priority.end())
        reader_.fail(where.at("yield").at(i),
                     "lane " + std::to_string(yield[i]) + " is both a priority and a yield lane");
    std::vector<LaneId> all = priority;
    all.insert(all.end(), yield.begin(), yield.end());
    for (std::size_t i = 0; i < priority.size(); ++i) laneOf(priority[i], where.at("priority").at(i));
    for (std::size_t i = 0; i < yield.size(); ++i) laneOf(yield[i], where.at("yield").at(i));
    const auto lines = rule.contains("stop_lines")
                           ? readRuleLines(rule["stop_lines"], where.at("stop_lines"), false, all)
                           : std::unordered_map<LaneId, RuleLine>{};
    const auto lineOf = [&](LaneId lane) {
      const auto it = lines.find(lane);
      return it == lines.end() ? nullptr : &it->second;
    };
    for (std::size_t i = 0; i < priority.size(); ++i)
      attach(priority[i], where.at("priority").at(i), id, RuleKind::RightOfWay, RuleRole::Priority,
             lineOf(priority[i]));
    for (std::size_t i = 0; i < yield.size(); ++i)
      attach(yield[i], where.at("yield").at(i), id, RuleKind::RightOfWay, RuleRole::Yield, lineOf(yield[i]));
  }

  void readAllWayStop(const json& rule, std::int64_t id, const Where& where) {
    reader_.checkKeys(rule, where, "an all_way_stop rule", {"id", "type", "lanes", "stop_lines"});
    const std::vector<LaneId> lanes = reader_.ids(
        reader_.require(rule, "lanes", where, "an all_way_stop rule"), where.at("lanes"), "'lanes'");
    if (lanes.size() < 2) reader_.fail(where, "an all_way_stop rule needs at least two lanes");
    for (std::size_t i = 0; i < lanes.size(); ++i) laneOf(lanes[i], where.at("lanes").at(i));
    const auto lines = rule.contains("stop_lines")
                           ? readRuleLines(rule["stop_lines"], where.at("stop_lines"), true, lanes)
                           : std::unordered_map<LaneId, RuleLine>{};
    const RuleLine at_end{{}, true};
    for (std::size_t i = 0; i < lanes.size(); ++i) {
      const auto it = lines.find(lanes[i]);
      attach(lanes[i], where.at("lanes").at(i), id, RuleKind::AllWayStop, RuleRole::Yield,
             it == lines.end() ? &at_end : &it->second);
    }
  }

  const Reader& reader_;
  std::string source_;
  std::vector<LaneEntry> lanes_;
  std::unordered_map<LaneId, std::size_t> by_id_;
  std::vector<StopLineSpec> free_stop_lines_;
};

/// nlohmann keeps the last of two equal keys silently; a repeated key in a hand-written map is a
/// mistake, so the parse callback refuses it, naming where it is.
class DuplicateKeyGuard {
 public:
  explicit DuplicateKeyGuard(const Reader& reader) : reader_(reader) {}

  bool operator()(int /*depth*/, json::parse_event_t event, const json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
        frames_.push_back({false, 0, {}, {}});
        break;
      case json::parse_event_t::array_start:
        frames_.push_back({true, 0, {}, {}});
        break;
      case json::parse_event_t::key: {
        Frame& top = frames_.back();
        top.key = parsed.get<std::string>();
        if (!top.keys.insert(top.key).second)
          reader_.fail({pointer(), {}}, "duplicate key '" + top.key + "'");
        break;
      }
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        frames_.pop_back();
        elementDone();
        break;
      case json::parse_event_t::value:
        elementDone();
        break;
    }
    return true;
  }

 private:
  struct Frame {
    bool is_array;
    std::size_t index;
    std::string key;
    std::set<std::string> keys;
  };

  void elementDone() {
    if (!frames_.empty() && frames_.back().is_array) ++frames_.back().index;
  }

  std::string pointer() const {
    std::string out;
    for (const Frame& frame : frames_)
      out += "/" + (frame.is_array ? std::to_string(frame.index) : frame.key);
    return out;
  }

  const Reader& reader_;
  std::vector<Frame> frames_;
};

/// Line and column of the first occurrence of a token, for errors nlohmann reports without one.
std::string locate(std::string_view text, std::string_view token) {
  const std::size_t at = text.find(token);
  if (token.empty() || at == std::string_view::npos) return {};
  const std::size_t line = 1 + static_cast<std::size_t>(std::count(
                                   text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
  const std::size_t line_start = text.rfind('\n', at);
  const std::size_t column = line_start == std::string_view::npos ? at + 1 : at - line_start;
  return " at line " + std::to_string(line) + ", column " + std::to_string(column);
}

json parseDocument(std::string_view text, const Reader& reader, const std::string& source) {
  try {
    DuplicateKeyGuard guard(reader);
    return json::parse(
        text.begin(), text.end(),
        [&guard](int depth, json::parse_event_t event, json& parsed) { return guard(depth, event, parsed); });
  } catch (const json::parse_error& e) {
    throw MapError(source + ": not valid JSON (byte " + std::to_string(e.byte) + "): " + e.what());
  } catch (const json::out_of_range& e) {
    // Number overflow: nlohmann names the literal but not where it is.
    const std::string what = e.what();
    std::string where;
    if (const std::size_t open = what.find('\''), close = what.rfind('\'');
        open != std::string::npos && close > open)
      where = locate(text, std::string_view(what).substr(open + 1, close - open - 1));
    throw MapError(source + ": not a finite number" + where + ": " + what);
  } catch (const json::exception& e) {
    throw MapError(source + ": not valid JSON: " + e.what());
  }
}

}  // namespace

Map parseJsonMap(std::string_view json_text, const std::string& source_name, const MapBuildOptions& options) {
  const Reader reader(source_name);
  const json document = parseDocument(json_text, reader, source_name);
  const Where top{"", ""};
  reader.checkKeys(document, top, "the map",
                   {"format", "version", "name", "description", "default_speed_limit_mps",
                    "default_right_of_way", "derive_successors", "lanes", "rules", "stop_lines"});
  const auto format = document.find("format");
  if (format == document.end() || !format->is_string() || format->get<std::string>() != "interplay-map")
    reader.fail(top.at("format"), "not an interplay map: expected \"format\": \"interplay-map\"" +
                                      (format == document.end() ? std::string(", found no 'format'")
                                                                : ", got " + format->dump()));
  const json& version = reader.require(document, "version", top, "the map");
  if (reader.integer(version, top.at("version"), "the version") != 1)
    reader.fail(top.at("version"),
                "unsupported version " + version.dump() + "; this program reads version 1");
  if (document.contains("name")) reader.string(document["name"], top.at("name"));
  if (document.contains("description")) reader.string(document["description"], top.at("description"));

  MapBuildOptions build = options;
  // The file's connectivity is explicit unless it asks for derivation.
  build.derive_successors = false;
  if (document.contains("derive_successors"))
    build.derive_successors = reader.boolean(document["derive_successors"], top.at("derive_successors"));
  if (document.contains("default_speed_limit_mps"))
    build.default_speed_limit_mps = reader.positive(document["default_speed_limit_mps"],
                                                    top.at("default_speed_limit_mps"), "the speed limit");
  if (document.contains("default_right_of_way")) {
    const std::string rule = reader.string(document["default_right_of_way"], top.at("default_right_of_way"));
    if (rule == "first_come_first_served") {
      build.default_rule = DefaultRightOfWay::FirstComeFirstServed;
    } else if (rule == "right_before_left") {
      build.default_rule = DefaultRightOfWay::RightBeforeLeft;
    } else {
      reader.fail(top.at("default_right_of_way"),
                  "unknown default_right_of_way '" + rule +
                      "'; expected first_come_first_served or right_before_left");
    }
  }

  Document map(reader, source_name);
  map.readLanes(reader.require(document, "lanes", top, "the map"), top.at("lanes"));
  if (document.contains("rules")) map.readRules(document["rules"], top.at("rules"));
  if (document.contains("stop_lines")) map.readFreeStopLines(document["stop_lines"], top.at("stop_lines"));
  return map.build(build);
}

Map loadJsonMap(const std::string& path, const MapBuildOptions& options) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw MapError(path + ": cannot open the map file");
  std::ostringstream text;
  text << file.rdbuf();
  if (file.bad()) throw MapError(path + ": cannot read the map file");
  return parseJsonMap(text.str(), path, options);
}

std::vector<std::string> builtinMapNames() {
  std::vector<std::string> names;
  for (int i = 0; i < detail::kBuiltinMapCount; ++i) names.emplace_back(detail::kBuiltinMaps[i].name);
  return names;
}

std::string_view builtinMapJson(std::string_view name) {
  for (int i = 0; i < detail::kBuiltinMapCount; ++i)
    if (detail::kBuiltinMaps[i].name == name) return detail::kBuiltinMaps[i].json;
  std::string known;
  for (const std::string& n : builtinMapNames()) known += (known.empty() ? "" : ", ") + n;
  throw InputError("unknown built-in map '" + std::string(name) + "'; the built-in maps are: " + known);
}

Map loadBuiltinMap(std::string_view name, const MapBuildOptions& options) {
  return parseJsonMap(builtinMapJson(name), "builtin:" + std::string(name), options);
}

}  // namespace interplay
