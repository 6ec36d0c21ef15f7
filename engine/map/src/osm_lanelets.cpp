// Lanelets from their left and right bound ways, one LaneSpec per direction of travel.

#include "osm_parser.hpp"

#include <algorithm>
#include <limits>
#include <sstream>

namespace interplay::osm {

namespace {

bool isDrivableSubtype(std::string_view subtype) {
  return subtype == "road" || subtype == "highway" || subtype == "play_street" ||
         subtype == "emergency_lane" || subtype == "bus_lane";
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

}  // namespace

/// The bound of the given role, or an error message saying why there is none. Editors such as
/// JOSM (the INTERACTION originals) split a bound into several ways listed with the same role;
/// they are joined in order at their shared end nodes, each way turned as needed.
std::variant<OsmParser::Bound, std::string> OsmParser::bound(const Relation& relation,
                                                             std::string_view role) {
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

void OsmParser::readLanelets() {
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

Lanelet* OsmParser::findLanelet(std::int64_t id) {
  const auto found = lanelet_index_.find(id);
  return found == lanelet_index_.end() ? nullptr : &lanelets_[found->second];
}

}  // namespace interplay::osm
