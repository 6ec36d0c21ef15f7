#include "interplay/routing/route_relations.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <span>

namespace interplay {

namespace {

constexpr double kRuleReach_m = 50.0;  // a rule governs conflicts up to this far past its lane
constexpr double kGroupGap_m = 1.0;    // conflict pieces closer than this on both routes are one area

struct Candidate {
  RelationKind kind;
  double a0, a1, b0, b1;
  LaneIndex a_lane, b_lane;
};

// The rules of the nearest rule-carrying lane at or before route position k, looking back past the
// route's first lane through unique map predecessors.
std::span<const LaneRule> governingRules(const Map& map, const Route& r, std::size_t k, double entry_s) {
  for (std::size_t i = k + 1; i-- > 0;) {
    const Lane& lane = map.lanes()[r.lanes[i]];
    if (entry_s - r.lane_start_s_m[i + 1] > kRuleReach_m) break;
    if (!lane.rules.empty()) return lane.rules;
  }
  double back = entry_s;
  LaneIndex cur = r.lanes.front();
  for (int guard = 0; guard < 16; ++guard) {
    const Lane& lane = map.lanes()[cur];
    if (lane.predecessors.size() != 1) break;
    cur = lane.predecessors.front();
    if (back > kRuleReach_m) break;
    const Lane& pred = map.lanes()[cur];
    if (!pred.rules.empty()) return pred.rules;
    back += pred.length();
  }
  return {};
}

constexpr double kLeftTurn_rad = std::numbers::pi / 6.0;

// Heading change along a lane (positive = turning left).
double laneTurn(const Map& map, LaneIndex lane) {
  const Polyline& c = map.lane(lane).centerline;
  return wrapAngle(c.headingAt(c.length()) - c.headingAt(0.0));
}

bool hasRole(std::span<const LaneRule> rules, RuleRole role) {
  return std::any_of(rules.begin(), rules.end(), [&](const LaneRule& x) {
    return x.role == role && x.kind == RuleKind::RightOfWay;
  });
}

bool hasKind(std::span<const LaneRule> rules, RuleKind kind) {
  return std::any_of(rules.begin(), rules.end(), [&](const LaneRule& x) { return x.kind == kind; });
}

void decidePriority(const Map& map, const Route& a, const Route& b, ConflictArea& c) {
  const auto ra = governingRules(map, a, a.laneAt(c.a_entry_s_m), c.a_entry_s_m);
  const auto rb = governingRules(map, b, b.laneAt(c.b_entry_s_m), c.b_entry_s_m);
  if (hasKind(ra, RuleKind::TrafficLight) || hasKind(rb, RuleKind::TrafficLight)) {
    c.priority = ConflictPriority::None;
    c.source = PrioritySource::TrafficLight;
    return;
  }
  // A shared element decides first.
  for (const LaneRule& x : ra)
    for (const LaneRule& y : rb) {
      if (x.source_id != y.source_id) continue;
      c.rule_id = x.source_id;
      if (x.kind == RuleKind::AllWayStop) {
        c.priority = ConflictPriority::None;
        c.source = PrioritySource::AllWayStop;
        return;
      }
      if (x.role != y.role) {
        c.priority = x.role == RuleRole::Priority ? ConflictPriority::A : ConflictPriority::B;
        c.source = PrioritySource::MapRule;
        return;
      }
    }
  // A yield or stop obligation against an unregulated lane (or a priority lane) loses.
  const auto obliged = [](std::span<const LaneRule> rules) {
    return hasRole(rules, RuleRole::Yield) || hasKind(rules, RuleKind::AllWayStop) ||
           hasKind(rules, RuleKind::StopSign);
  };
  const bool a_yields = obliged(ra);
  const bool b_yields = obliged(rb);
  const bool a_priority = hasRole(ra, RuleRole::Priority);
  const bool b_priority = hasRole(rb, RuleRole::Priority);
  if (a_yields != b_yields && !(a_yields && a_priority) && !(b_yields && b_priority)) {
    c.priority = a_yields ? ConflictPriority::B : ConflictPriority::A;
    c.source = PrioritySource::MapRule;
    c.rule_id = (a_yields ? ra : rb).front().source_id;
    return;
  }
  if (a_priority != b_priority && !a_yields && !b_yields) {
    c.priority = a_priority ? ConflictPriority::A : ConflictPriority::B;
    c.source = PrioritySource::MapRule;
    c.rule_id = (a_priority ? ra : rb).front().source_id;
    return;
  }
  if (a_yields && b_yields && hasKind(ra, RuleKind::AllWayStop) && hasKind(rb, RuleKind::AllWayStop)) {
    c.priority = ConflictPriority::None;
    c.source = PrioritySource::AllWayStop;
    return;
  }
  if (a_priority && b_priority && !a_yields && !b_yields) {
    // Two priority lanes: a left turn gives way to oncoming traffic that does not turn left.
    const bool a_left = laneTurn(map, c.a_lane) > kLeftTurn_rad, b_left = laneTurn(map, c.b_lane) > kLeftTurn_rad;
    const double ha = a.path.headingAt(c.a_entry_s_m - 10.0), hb = b.path.headingAt(c.b_entry_s_m - 10.0);
    const bool oncoming = std::abs(wrapAngle(ha - hb)) > 0.75 * std::numbers::pi;
    if (oncoming && a_left != b_left) {
      c.priority = a_left ? ConflictPriority::B : ConflictPriority::A;
      c.source = PrioritySource::TurnRule;
      c.rule_id = 0;
      return;
    }
  }
  c.source = PrioritySource::Default;
  c.rule_id = 0;
  if (map.defaultRightOfWay() == DefaultRightOfWay::FirstComeFirstServed) {
    c.priority = ConflictPriority::None;
    return;
  }
  // Right before left: the agent whose approach lies on the other's right-hand side goes first.
  const Vec2 pa = a.path.pointAt(c.a_entry_s_m);
  const double ha = a.path.headingAt(c.a_entry_s_m);
  const Vec2 da(std::cos(ha), std::sin(ha));
  const Vec2 pb_before = b.path.pointAt(c.b_entry_s_m - 5.0);
  const double side = cross2(da, pb_before - pa);
  c.priority = side < 0.0 ? ConflictPriority::B : ConflictPriority::A;
}

bool touches(double x0, double x1, double y0, double y1) {
  return x0 <= y1 + kGroupGap_m && y0 <= x1 + kGroupGap_m;
}

}  // namespace

RouteRelation relateRoutes(const Map& map, const Route& a, const Route& b) {
  RouteRelation rel;
  const std::size_t na = a.lanes.size(), nb = b.lanes.size();
  std::vector<Candidate> cands;
  std::vector<RoutePart> diverging;

  // Identical runs, with the merges before them and the splits after them.
  for (std::size_t i = 0; i < na; ++i)
    for (std::size_t j = 0; j < nb; ++j) {
      if (a.lanes[i] != b.lanes[j]) continue;
      if (i > 0 && j > 0 && a.lanes[i - 1] == b.lanes[j - 1]) continue;  // inside a run
      std::size_t len = 0;
      while (i + len < na && j + len < nb && a.lanes[i + len] == b.lanes[j + len]) ++len;
      rel.parts.push_back({RelationKind::Identical, a.lane_start_s_m[i], a.lane_start_s_m[i + len],
                           b.lane_start_s_m[j], b.lane_start_s_m[j + len]});
      if (i > 0 && j > 0) {
        const double sa = a.lane_start_s_m[i], sb = b.lane_start_s_m[j];
        cands.push_back({RelationKind::Merging, sa, sa, sb, sb, a.lanes[i - 1], b.lanes[j - 1]});
      }
      if (i + len < na && j + len < nb) {
        const double sa = a.lane_start_s_m[i + len], sb = b.lane_start_s_m[j + len];
        diverging.push_back({RelationKind::Diverging, sa, sa, sb, sb});
      }
    }

  // Overlapping lane areas.
  for (std::size_t i = 0; i < na; ++i) {
    for (std::uint32_t idx : map.overlapsOf(a.lanes[i])) {
      const LaneOverlap& ov = map.overlaps()[idx];
      const bool a_first = ov.a == a.lanes[i];
      const LaneIndex other = a_first ? ov.b : ov.a;
      for (std::size_t j = 0; j < nb; ++j) {
        if (b.lanes[j] != other) continue;
        const double a0 = a.lane_start_s_m[i] + (a_first ? ov.a_entry_s_m : ov.b_entry_s_m);
        const double a1 = a.lane_start_s_m[i] + (a_first ? ov.a_exit_s_m : ov.b_exit_s_m);
        const double b0 = b.lane_start_s_m[j] + (a_first ? ov.b_entry_s_m : ov.a_entry_s_m);
        const double b1 = b.lane_start_s_m[j] + (a_first ? ov.b_exit_s_m : ov.a_exit_s_m);
        RelationKind kind = RelationKind::Crossing;
        if (ov.kind == OverlapKind::Diverging) {
          const bool split_elsewhere = i > 0 && j > 0 && a.lanes[i - 1] != b.lanes[j - 1];
          if (!split_elsewhere) {
            diverging.push_back({RelationKind::Diverging, a0, a1, b0, b1});
            continue;
          }
        } else if (ov.kind == OverlapKind::Merging) {
          const bool a_ends = i + 1 == na, b_ends = j + 1 == nb;
          const bool join = !a_ends && !b_ends && a.lanes[i + 1] == b.lanes[j + 1];
          if (join || a_ends || b_ends) kind = RelationKind::Merging;
        }
        cands.push_back({kind, a0, a1, b0, b1, a.lanes[i], b.lanes[j]});
      }
    }
  }

  // Pieces that touch on both routes form one conflict area.
  std::sort(cands.begin(), cands.end(), [](const Candidate& x, const Candidate& y) { return x.a0 < y.a0; });
  std::vector<Candidate> groups;
  for (const Candidate& c : cands) {
    auto g = std::find_if(groups.begin(), groups.end(), [&](const Candidate& x) {
      return touches(x.a0, x.a1, c.a0, c.a1) && touches(x.b0, x.b1, c.b0, c.b1);
    });
    if (g == groups.end()) {
      groups.push_back(c);
      continue;
    }
    if (c.a0 < g->a0) g->a_lane = c.a_lane;
    if (c.b0 < g->b0) g->b_lane = c.b_lane;
    g->a0 = std::min(g->a0, c.a0);
    g->a1 = std::max(g->a1, c.a1);
    g->b0 = std::min(g->b0, c.b0);
    g->b1 = std::max(g->b1, c.b1);
    if (c.kind == RelationKind::Merging) g->kind = RelationKind::Merging;
  }
  for (const Candidate& g : groups) {
    ConflictArea area;
    area.kind = g.kind;
    area.a_entry_s_m = g.a0;
    area.a_exit_s_m = g.a1;
    area.b_entry_s_m = g.b0;
    area.b_exit_s_m = g.b1;
    area.a_lane = g.a_lane;
    area.b_lane = g.b_lane;
    decidePriority(map, a, b, area);
    rel.conflicts.push_back(area);
  }

  // Diverging pieces that touch form one diverging part.
  std::sort(diverging.begin(), diverging.end(), [](const RoutePart& x, const RoutePart& y) { return x.a_begin_s_m < y.a_begin_s_m; });
  for (const RoutePart& d : diverging) {
    if (!rel.parts.empty() && rel.parts.back().kind == RelationKind::Diverging &&
        touches(rel.parts.back().a_begin_s_m, rel.parts.back().a_end_s_m, d.a_begin_s_m, d.a_end_s_m) &&
        touches(rel.parts.back().b_begin_s_m, rel.parts.back().b_end_s_m, d.b_begin_s_m, d.b_end_s_m)) {
      RoutePart& p = rel.parts.back();
      p.a_end_s_m = std::max(p.a_end_s_m, d.a_end_s_m);
      p.b_end_s_m = std::max(p.b_end_s_m, d.b_end_s_m);
      continue;
    }
    rel.parts.push_back(d);
  }
  std::sort(rel.parts.begin(), rel.parts.end(), [](const RoutePart& x, const RoutePart& y) { return x.a_begin_s_m < y.a_begin_s_m; });
  return rel;
}

}  // namespace interplay
