#include "interplay/eval/tracks.hpp"

#include "interplay/error.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <fstream>
#include <optional>
#include <sstream>
#include <string_view>
#include <unordered_map>

namespace interplay {

double TrackPoint::speed() const { return std::hypot(vx, vy); }

std::vector<TrajectoryPoint> Track::trajectory() const {
  std::vector<TrajectoryPoint> out;
  out.reserve(points.size());
  for (const TrackPoint& p : points) out.push_back({p.t_s(), p.x, p.y, p.psi_rad, p.speed()});
  return out;
}

namespace {

std::vector<std::string_view> splitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    std::string_view f = line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.remove_prefix(1);
    while (!f.empty() && (f.back() == ' ' || f.back() == '\t')) f.remove_suffix(1);
    fields.push_back(f);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

bool isNonVehicleType(std::string_view type) {
  return type == "pedestrian/bicycle" || type == "pedestrian" || type == "bicycle";
}

struct Row {
  std::string track;  // as written ("12", "P3")
  std::int64_t frame = 0;
  std::int64_t timestamp_ms = 0;
  std::string type;
  double x = 0, y = 0, vx = 0, vy = 0, psi = 0, length = 0, width = 0;
  std::size_t line = 0;
};

bool sameValues(const Row& a, const Row& b) {
  return a.track == b.track && a.frame == b.frame && a.timestamp_ms == b.timestamp_ms && a.type == b.type && a.x == b.x &&
         a.y == b.y && a.vx == b.vx && a.vy == b.vy && a.psi == b.psi && a.length == b.length && a.width == b.width;
}

class RowParser {
 public:
  RowParser(const std::string& name, std::string_view header_line) : name_(name) {
    const std::vector<std::string_view> names = splitFields(header_line);
    for (std::size_t i = 0; i < names.size(); ++i) {
      std::string n(names[i]);
      if (i == 0 && n.size() >= 3 && static_cast<unsigned char>(n[0]) == 0xEF) n = n.substr(3);  // UTF-8 BOM
      if (column_.count(n)) throw InputError(name_ + ":1: column '" + n + "' appears twice in the header");
      column_[n] = i;
    }
    count_ = names.size();
    const std::vector<std::string> common{"track_id", "frame_id", "timestamp_ms", "agent_type", "x", "y", "vx", "vy"};
    const std::vector<std::string> vehicle{"psi_rad", "length", "width"};
    for (const std::string& c : common)
      if (!column_.count(c))
        throw InputError(name_ + ":1: missing column '" + c +
                         "' (an INTERACTION track file has track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,"
                         "psi_rad,length,width)");
    std::size_t vehicle_columns = 0;
    for (const std::string& c : vehicle) vehicle_columns += column_.count(c);
    if (vehicle_columns != 0 && vehicle_columns != vehicle.size())
      for (const std::string& c : vehicle)
        if (!column_.count(c)) throw InputError(name_ + ":1: missing column '" + c + "' of a vehicle track file");
    vehicle_file_ = vehicle_columns == vehicle.size();
    std::vector<std::string> known = common;
    known.insert(known.end(), vehicle.begin(), vehicle.end());
    for (const auto& [n, i] : column_)
      if (std::find(known.begin(), known.end(), n) == known.end()) extra_.push_back(n);
    std::sort(extra_.begin(), extra_.end());
  }

  bool vehicleFile() const { return vehicle_file_; }
  const std::vector<std::string>& extraColumns() const { return extra_; }

  Row parse(std::string_view line, std::size_t line_no) const {
    const std::vector<std::string_view> f = splitFields(line);
    if (f.size() != count_)
      throw InputError(where(line_no) + ": " + std::to_string(f.size()) + " fields, the header has " +
                       std::to_string(count_));
    Row r;
    r.line = line_no;
    r.track = std::string(field(f, "track_id"));
    if (r.track.empty()) throw InputError(where(line_no) + ": column 'track_id' is empty");
    r.frame = integer(f, "frame_id", line_no);
    r.timestamp_ms = integer(f, "timestamp_ms", line_no);
    r.type = std::string(field(f, "agent_type"));
    r.x = number(f, "x", line_no);
    r.y = number(f, "y", line_no);
    r.vx = number(f, "vx", line_no);
    r.vy = number(f, "vy", line_no);
    if (vehicle_file_) {
      r.psi = number(f, "psi_rad", line_no);
      r.length = number(f, "length", line_no);
      r.width = number(f, "width", line_no);
    }
    return r;
  }

  std::string where(std::size_t line_no) const { return name_ + ":" + std::to_string(line_no); }

 private:
  std::string_view field(const std::vector<std::string_view>& f, const std::string& column) const {
    return f[column_.at(column)];
  }
  std::int64_t integer(const std::vector<std::string_view>& f, const std::string& column, std::size_t line_no) const {
    const std::string_view text = field(f, column);
    std::int64_t value = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc() || end != text.data() + text.size()) {
      // Some writers print whole numbers as "12.0".
      const double d = number(f, column, line_no);
      if (d != std::floor(d) || std::abs(d) > 9e15)
        throw InputError(where(line_no) + ": column '" + column + "': expected an integer, got '" + std::string(text) + "'");
      return static_cast<std::int64_t>(d);
    }
    return value;
  }
  double number(const std::vector<std::string_view>& f, const std::string& column, std::size_t line_no) const {
    const std::string_view text = field(f, column);
    double value = 0.0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (text.empty() || ec != std::errc() || end != text.data() + text.size())
      throw InputError(where(line_no) + ": column '" + column + "': expected a number, got '" + std::string(text) + "'");
    if (!std::isfinite(value))
      throw InputError(where(line_no) + ": column '" + column + "': value '" + std::string(text) + "' is not finite");
    return value;
  }

  std::string name_;
  std::unordered_map<std::string, std::size_t> column_;
  std::size_t count_ = 0;
  bool vehicle_file_ = false;
  std::vector<std::string> extra_;
};

}  // namespace

TrackFile parseTrackCsv(std::istream& in, const std::string& name) {
  TrackFile file;
  file.path = name;
  std::string line;
  std::size_t line_no = 0;
  std::optional<RowParser> parser;
  while (!parser && std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    if (line_no != 1) throw InputError(name + ":" + std::to_string(line_no) + ": the header must be the first line");
    parser.emplace(name, line);
  }
  if (!parser) throw InputError(name + ": empty file (expected a header line track_id,frame_id,...)");
  if (!parser->extraColumns().empty()) {
    std::string list;
    for (const std::string& c : parser->extraColumns()) list += (list.empty() ? "" : ", ") + c;
    file.warnings.push_back(name + ": columns ignored: " + list);
  }

  std::vector<Row> vehicle_rows;
  std::unordered_map<std::string, std::size_t> pedestrian_tracks;
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    Row r = parser->parse(line, line_no);
    ++rows;
    if (rows == 1) file.first_frame = file.last_frame = r.frame;
    file.first_frame = std::min(file.first_frame, r.frame);
    file.last_frame = std::max(file.last_frame, r.frame);
    if (!parser->vehicleFile() || isNonVehicleType(r.type)) {
      ++file.pedestrian_rows;
      ++pedestrian_tracks[r.track];
      continue;
    }
    if (!(r.length > 0.0) || !(r.width > 0.0))
      throw InputError(parser->where(line_no) + ": track " + r.track + ": length and width must be positive");
    vehicle_rows.push_back(std::move(r));
  }
  if (rows == 0) throw InputError(name + ": no rows after the header");
  file.pedestrian_tracks = pedestrian_tracks.size();
  file.vehicle_rows = vehicle_rows.size();

  // Timestamps: frame_id * period + a constant offset (INTERACTION: 100 ms per frame).
  std::optional<std::int64_t> offset;
  for (const Row& r : vehicle_rows) {
    // Checked arithmetic: a frame id or timestamp near the int64 range must be an error, not UB.
    std::int64_t scaled = 0, o = 0, drift = 0;
    if (__builtin_mul_overflow(r.frame, file.frame_period_ms, &scaled) || __builtin_sub_overflow(r.timestamp_ms, scaled, &o) ||
        (offset && __builtin_sub_overflow(o, *offset, &drift)))
      throw InputError(parser->where(r.line) + ": frame_id " + std::to_string(r.frame) + " or timestamp_ms " +
                       std::to_string(r.timestamp_ms) + " out of range");
    if (!offset) offset = o;
    if (std::llabs(o - *offset) > 1)
      throw InputError(parser->where(r.line) + ": timestamp_ms " + std::to_string(r.timestamp_ms) + " does not match frame_id " +
                       std::to_string(r.frame) + " (expected " + std::to_string(r.frame * file.frame_period_ms + *offset) +
                       ": 100 ms per frame, as on line " + std::to_string(vehicle_rows.front().line) + ")");
  }

  // Group by track; sort by frame where the file is not sorted.
  std::map<AgentId, std::vector<const Row*>> by_track;
  for (const Row& r : vehicle_rows) {
    AgentId id = 0;
    const auto [end, ec] = std::from_chars(r.track.data(), r.track.data() + r.track.size(), id);
    if (ec != std::errc() || end != r.track.data() + r.track.size())
      throw InputError(parser->where(r.line) + ": vehicle track_id '" + r.track + "' is not an integer");
    std::vector<const Row*>& rs = by_track[id];
    if (!rs.empty() && r.frame < rs.back()->frame) ++file.rows_out_of_order;
    rs.push_back(&r);
  }
  if (file.rows_out_of_order > 0)
    file.warnings.push_back(name + ": " + std::to_string(file.rows_out_of_order) +
                            " rows came after a later frame of their track; the tracks were sorted by frame");
  for (auto& [id, rs] : by_track) {
    std::stable_sort(rs.begin(), rs.end(), [](const Row* a, const Row* b) { return a->frame < b->frame; });
    Track t;
    t.id = id;
    t.agent_type = rs.front()->type;
    t.length_m = rs.front()->length;
    t.width_m = rs.front()->width;
    t.first_line = rs.front()->line;
    bool size_changed = false;
    // An exact copy of an earlier row (a duplicated row) is dropped and counted; the same frame
    // with other values is an error, as nothing says which row is right.
    std::erase_if(rs, [&, kept = static_cast<const Row*>(nullptr)](const Row* r) mutable {
      if (kept != nullptr && r->frame == kept->frame && sameValues(*r, *kept)) {
        ++file.duplicate_rows;
        if (file.first_duplicate_line == 0) file.first_duplicate_line = r->line;
        return true;
      }
      kept = r;
      return false;
    });
    for (std::size_t i = 0; i < rs.size(); ++i) {
      const Row& r = *rs[i];
      if (i > 0) {
        const Row& prev = *rs[i - 1];
        if (r.frame == prev.frame)
          throw InputError(parser->where(r.line) + ": track " + r.track + " has frame " + std::to_string(r.frame) +
                           " twice with different values (also on line " + std::to_string(prev.line) + ")");
        file.frame_gaps += static_cast<std::size_t>(r.frame - prev.frame - 1);
      }
      size_changed = size_changed || r.length != t.length_m || r.width != t.width_m;
      t.points.push_back({r.frame, r.timestamp_ms, r.x, r.y, r.vx, r.vy, r.psi});
    }
    if (size_changed)
      file.warnings.push_back(name + ":" + std::to_string(t.first_line) + ": track " + std::to_string(id) +
                              " changes its length or width; the first row's size is used");
    file.vehicles.push_back(std::move(t));
  }
  if (file.duplicate_rows > 0)
    file.warnings.push_back(name + ": " + std::to_string(file.duplicate_rows) +
                            " duplicate rows dropped (exact copies of an earlier row of the same track and frame; the first on line " +
                            std::to_string(file.first_duplicate_line) + ")");
  if (file.frame_gaps > 0)
    file.warnings.push_back(name + ": " + std::to_string(file.frame_gaps) +
                            " frames missing inside vehicle tracks (no measurement then)");
  return file;
}

TrackFile readTrackCsv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot be opened");
  return parseTrackCsv(in, path);
}

TrackFile windowTracks(const TrackFile& file, double from_s, double to_s) {
  auto ms = [](double s, std::int64_t unbounded) {
    return std::isfinite(s) ? static_cast<std::int64_t>(std::llround(s * 1000.0)) : unbounded;
  };
  const std::int64_t from_ms = ms(from_s, std::numeric_limits<std::int64_t>::min());
  const std::int64_t to_ms = ms(to_s, std::numeric_limits<std::int64_t>::max());
  TrackFile out = file;
  out.vehicles.clear();
  for (const Track& t : file.vehicles) {
    Track kept = t;
    std::erase_if(kept.points, [&](const TrackPoint& p) { return p.timestamp_ms < from_ms || p.timestamp_ms > to_ms; });
    if (!kept.points.empty()) out.vehicles.push_back(std::move(kept));
  }
  if (out.vehicles.empty()) {
    out.first_frame = out.last_frame = 0;
    return out;
  }
  out.first_frame = std::numeric_limits<std::int64_t>::max();
  out.last_frame = std::numeric_limits<std::int64_t>::min();
  for (const Track& t : out.vehicles) {
    out.first_frame = std::min(out.first_frame, t.points.front().frame_id);
    out.last_frame = std::max(out.last_frame, t.points.back().frame_id);
  }
  return out;
}

TrackFile sliceTracks(const TrackFile& file, double duration_s) {
  if (file.vehicles.empty()) return file;
  const TrackPoint& any = file.vehicles.front().points.front();
  const std::int64_t offset = any.timestamp_ms - any.frame_id * file.frame_period_ms;
  const double first_s = static_cast<double>(file.first_frame * file.frame_period_ms + offset) / 1000.0;
  return windowTracks(file, -std::numeric_limits<double>::infinity(), first_s + duration_s);
}

std::map<AgentId, std::vector<LaneId>> readSidecarRoutes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot be opened");
  std::stringstream buffer;
  buffer << in.rdbuf();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(buffer.str());
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path + ": not valid JSON: " + e.what());
  }
  if (!j.is_object() || !j.contains("tracks") || !j["tracks"].is_array())
    throw InputError(path + ": expected an object with a \"tracks\" array");
  std::map<AgentId, std::vector<LaneId>> routes;
  for (std::size_t i = 0; i < j["tracks"].size(); ++i) {
    const nlohmann::json& t = j["tracks"][i];
    const std::string where = path + ": /tracks/" + std::to_string(i);
    if (!t.is_object() || !t.contains("track_id") || !t["track_id"].is_number_integer() || !t.contains("route") ||
        !t["route"].is_array())
      throw InputError(where + ": expected {\"track_id\": integer, \"route\": [lane ids]}");
    std::vector<LaneId> lanes;
    for (const nlohmann::json& l : t["route"]) {
      if (!l.is_number_integer()) throw InputError(where + "/route: expected integer lane ids");
      lanes.push_back(l.get<LaneId>());
    }
    const AgentId id = t["track_id"].get<AgentId>();
    if (!routes.emplace(id, std::move(lanes)).second) throw InputError(where + ": track " + std::to_string(id) + " twice");
  }
  return routes;
}

}  // namespace interplay
