// The regulatory elements: right_of_way, all_way_stop, traffic_light, traffic_sign (stop signs) and
// speed_limit, their ref lines fitted to the lanelets they govern, and the stop lines no rule uses
// (plain markings). The decisions are in docs/model.md ("Rules from a Lanelet2 map").

#include "osm_parser.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

namespace interplay::osm {

namespace {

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

}  // namespace

bool isStopSign(std::string_view sign_type) {
  std::string lower;
  for (const char c : sign_type)
    if (!std::isspace(static_cast<unsigned char>(c)))
      lower.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  // Autoware's subtype, the plain word, the US (MUTCD R1-1) and German (Zeichen 206) sign codes.
  return lower == "stop_sign" || lower == "stop" || lower == "usr1-1" || lower == "de206";
}

/// Ref lines of an element that are usable ways; warns about the others.
std::vector<RefLine> OsmParser::refLines(const Relation& element) {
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
std::pair<double, double> OsmParser::fit(const RefLine& line, const Lanelet& lanelet,
                                         const Direction& direction) const {
  const double touch = lineLineDistance(line.way->points, lanelet.left) +
                       lineLineDistance(line.way->points, lanelet.right);
  return {touch, pointLineDistance(direction.end, line.way->points)};
}

/// A ref line far from the lanelet belongs to the element's other lanelets (Lanelet2 lets one
/// right_of_way element carry the lines of several); this lanelet then has no line of its own.
bool OsmParser::usableFit(const std::pair<double, double>& score) {
  constexpr double kMaxBoundDistanceSum_m = 6.0;
  return score.first <= kMaxBoundDistanceSum_m;
}

bool OsmParser::betterFit(const std::pair<double, double>& a, const std::pair<double, double>& b) {
  constexpr double kTouchTolerance_m = 0.5;
  if (std::abs(a.first - b.first) > kTouchTolerance_m) return a.first < b.first;
  return a.second < b.second;
}

/// Gives a rule to a lanelet. With a line, only the direction whose end is nearer to it gets the
/// rule (the other direction of a two-way lanelet drives away from the line).
void OsmParser::addRule(Lanelet& lanelet, std::int64_t element_id, RuleKind kind, RuleRole role,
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
    if (stop_kind == StopKind::Never) rule.must_stop = false;
    if (chosen) {
      rule.stop_line = chosen->way->points;
      rule.stop_line_id = chosen->way_id;
      if (stop_kind == StopKind::IfDrawnAsStopLine)
        rule.must_stop = chosen->way->type == "stop_line";
    } else {
      // Lanelet2: a rule without a ref_line (of this lanelet) has its line at the lanelet's end.
      rule.line_at_end = role == RuleRole::Yield;
    }
    spec.rules.push_back(std::move(rule));
  }
}

void OsmParser::warnMissingLanelet(const Relation& element, std::int64_t lanelet_id, std::string_view role) {
  if (ignored_lanelets_.count(lanelet_id) != 0) return;  // non-drivable or already reported
  builder_.warn(at("regulatory element", element.id) + "lanelet " + std::to_string(lanelet_id) +
                " (role " + std::string(role) + ") is missing; ignored");
}

void OsmParser::applyRightOfWay(const Relation& element, bool all_way_stop,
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
    if (all_way_stop && role == RuleRole::Priority) {
      // Lanelet2 refuses an all_way_stop with right_of_way lanelets: every lanelet of it yields.
      builder_.warn(at("regulatory element", element.id) + "lanelet " +
                    std::to_string(member.ref) +
                    " has the role right_of_way, which an all_way_stop cannot have; the lanelet "
                    "takes no part in it");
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
  // A fallback element holds only when its primary rule (the lights) is out of order, which the
  // map cannot know: its lines are yield lines, never mandatory stops.
  const bool fallback = findTag(element.tags, "fallback") == std::string_view("yes");
  const StopKind stop_kind = fallback       ? StopKind::Never
                             : all_way_stop ? StopKind::KindDefault
                                            : StopKind::IfDrawnAsStopLine;
  for (const auto& member : members) {
    // Named copies, not a structured binding: C++20 lets a lambda capture a binding, Clang 14 does not.
    const auto& lanelet = member.first;
    const RuleRole role = member.second;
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

void OsmParser::applyTrafficLight(const Relation& element, const std::vector<std::int64_t>& referencing) {
  const std::vector<RefLine> lines = refLines(element);
  for (const std::int64_t id : referencing)
    addRule(*findLanelet(id), element.id, RuleKind::TrafficLight, RuleRole::Yield, lines,
            StopKind::KindDefault);
}

/// The sign of a traffic_sign element as Lanelet2 reads it: the subtype of its first `refers`
/// way, else its `sign_type` tag. Empty when it has neither.
std::string OsmParser::signType(const Relation& element) const {
  for (const Member& member : element.members) {
    if (member.role != "refers" || member.type != "way") continue;
    const auto way = ways_.find(member.ref);
    if (way != ways_.end() && !way->second.subtype.empty()) return std::string(way->second.subtype);
    break;
  }
  return std::string(findTag(element.tags, "sign_type").value_or(""));
}

bool OsmParser::applyTrafficSign(const Relation& element, const std::vector<std::int64_t>& referencing) {
  // Lanelet2 reads the sign's subtype first; some writers put the kind only in sign_type (and a
  // national code on the sign), so either naming a stop sign makes one.
  const std::string sign = signType(element);
  const std::string_view sign_type = findTag(element.tags, "sign_type").value_or("");
  if (!isStopSign(sign) && !isStopSign(sign_type)) return false;
  if (referencing.empty()) {
    builder_.warn(at("traffic_sign element", element.id) + "stop sign " + sign +
                  " is referenced by no lanelet; ignored");
    return true;
  }
  const std::vector<RefLine> lines = refLines(element);
  for (const std::int64_t id : referencing)
    addRule(*findLanelet(id), element.id, RuleKind::StopSign, RuleRole::Yield, lines,
            StopKind::KindDefault);
  return true;
}

void OsmParser::applySpeedLimit(const Relation& element, const std::vector<std::int64_t>& referencing) {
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

void OsmParser::applyRegulatoryElements() {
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
    else if (subtype == "traffic_sign") {
      if (!applyTrafficSign(element, lanes)) {
        const std::string sign = signType(element);
        ++ignored["traffic_sign (" + (sign.empty() ? std::string("no sign type") : sign) + ")"];
      }
    } else
      ++ignored[std::string(subtype)];
  }
  if (!ignored.empty()) {
    int total = 0;
    for (const auto& [name, count] : ignored) total += count;
    builder_.warn(source_ + ": ignored " + std::to_string(total) +
                  " regulatory element(s) of unsupported subtypes: " + countsText(ignored));
  }
}

void OsmParser::addPlainStopLines() {
  std::vector<std::int64_t> ids;
  for (const auto& [id, way] : ways_)
    if (way.type == "stop_line" && used_lines_.count(id) == 0) ids.push_back(id);
  if (ids.empty()) return;
  std::sort(ids.begin(), ids.end());  // deterministic order, whatever the hash map does
  std::string listed;
  for (const std::int64_t id : ids) {
    listed += (listed.empty() ? "" : ", ") + std::to_string(id);
    builder_.addPlainStopLine({id, ways_.at(id).points});
  }
  builder_.warn(source_ + ": " + std::to_string(ids.size()) +
                " stop line(s) referenced by no supported regulatory element are plain markings "
                "and give no stop (ways " +
                listed + ")");
}

}  // namespace interplay::osm
