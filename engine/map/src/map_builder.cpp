#include "interplay/map/map_builder.hpp"

#include "interplay/error.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

namespace interplay {

namespace {

std::string fmt(double v, int precision = 2) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(precision);
  os << v;
  return os.str();
}

std::string laneName(const LaneSpec& spec) {
  return spec.origin.empty() ? "lane " + std::to_string(spec.id) : spec.origin;
}

std::vector<Vec2> dedup(const std::vector<Vec2>& pts) {
  std::vector<Vec2> out;
  for (const Vec2& p : pts)
    if (out.empty() || (p - out.back()).norm() > 1e-9) out.push_back(p);
  return out;
}

// Lateral side of `probe` relative to `line` (positive = left), using the middle of the probe.
double sideOf(const Polyline& line, const Polyline& probe) {
  return line.project(probe.pointAt(0.5 * probe.length())).lateral_m;
}

struct BuiltGeometry {
  Polyline centerline, left, right;
  std::vector<Vec2> polygon;
};

// The longest lane bound accepted (see buildGeometry).
constexpr double kMaxBoundLength_m = 50'000.0;

// Orients and resamples the bounds so that vertex i of left, right and centreline is one
// cross-section. Repairs are reported through `warn`; returns nullopt (after `fail`) if unusable.
template <class Warn, class Fail>
std::optional<BuiltGeometry> buildGeometry(const LaneSpec& spec, double step_m, Warn&& warn, Fail&& fail) {
  for (const auto* bound : {&spec.left, &spec.right})
    for (const Vec2& p : *bound)
      if (!p.allFinite()) {
        fail("has a non-finite bound point; lane skipped");
        return std::nullopt;
      }
  const std::vector<Vec2> left_pts = dedup(spec.left), right_pts = dedup(spec.right);
  if (left_pts.size() < 2 || right_pts.size() < 2) {
    fail("needs at least two distinct points per bound (left " + std::to_string(left_pts.size()) +
         ", right " + std::to_string(right_pts.size()) + "); lane skipped");
    return std::nullopt;
  }
  Polyline left(left_pts), right(right_pts);
  // The left bound lies on the left of the direction of travel; the ways' own directions are not
  // reliable in published maps (recorded traffic on INTERACTION maps confirms this reading).
  const double same = (left.front() - right.front()).norm() + (left.back() - right.back()).norm();
  const double flipped = (left.front() - right.back()).norm() + (left.back() - right.front()).norm();
  if (flipped < same) {
    const Polyline left_inv = left.reversed();
    if (sideOf(right, left_inv) >= 0.0) {
      left = left_inv;
      warn("has its bounds in opposite directions (bowtie); left bound inverted to follow the right bound");
    } else {
      right = right.reversed();
      warn("has its bounds in opposite directions (bowtie); right bound inverted to follow the left bound");
    }
  } else if (sideOf(right, left) < 0.0) {
    left = left.reversed();
    right = right.reversed();
    warn("has both bounds drawn against its direction of travel (left bound on the right); lanelet reversed");
  }
  const double longest = std::max(left.length(), right.length());
  if (longest > kMaxBoundLength_m) {
    // A lanelet of intersection maps is metres to a few hundred metres long; one of hundreds of
    // kilometres is a coordinate error (found by fuzz_osm_map: a node 5 degrees off made a bound of
    // 1110 km, resampled to millions of points), and its outline would take minutes to check.
    fail("has a bound of " + std::to_string(static_cast<long long>(longest / 1000.0)) + " km, longer than " +
         std::to_string(static_cast<long long>(kMaxBoundLength_m / 1000.0)) +
         " km (a coordinate far off?); lane skipped");
    return std::nullopt;
  }
  const auto n = static_cast<std::size_t>(std::max(2.0, std::ceil(longest / step_m) + 1.0));
  const std::vector<Vec2> L = left.resample(n), R = right.resample(n);
  std::vector<Vec2> l2, r2, c2;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 c = 0.5 * (L[i] + R[i]);
    if (!c2.empty() && (c - c2.back()).norm() <= 1e-6) continue;
    c2.push_back(c);
    l2.push_back(L[i]);
    r2.push_back(R[i]);
  }
  if (c2.size() < 2) {
    fail("has a degenerate centreline (bounds collapse to a point); lane skipped");
    return std::nullopt;
  }
  BuiltGeometry g;
  g.centerline = Polyline(c2);
  // Bounds may touch (a taper), so keep them aligned with the centreline vertex by vertex.
  auto aligned = [](std::vector<Vec2> pts) {
    for (std::size_t i = 1; i < pts.size(); ++i)
      if ((pts[i] - pts[i - 1]).norm() <= 1e-9) pts[i] += Vec2(1e-7 * static_cast<double>(i), 0.0);
    return Polyline(std::move(pts));
  };
  g.left = aligned(l2);
  g.right = aligned(r2);
  std::vector<Vec2> poly;
  for (const Vec2& p : r2)
    if (poly.empty() || (p - poly.back()).norm() > 1e-6) poly.push_back(p);
  for (auto it = l2.rbegin(); it != l2.rend(); ++it)
    if ((*it - poly.back()).norm() > 1e-6 && (*it - poly.front()).norm() > 1e-6) poly.push_back(*it);
  if (polygonSelfIntersects(poly)) warn("has a self-intersecting outline (bounds cross each other)");
  g.polygon = std::move(poly);
  return g;
}

// Arc length of a line across the lane: its crossing with the centreline, else the projection
// of its middle when it lies within `max_dist` of the lane.
std::optional<double> placeLine(const Lane& lane, const std::vector<Vec2>& line, double max_dist) {
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const double s = firstCrossing(lane.centerline, line[i], line[i + 1]);
    if (s >= 0.0) return s;
  }
  if (line.empty()) return std::nullopt;
  Vec2 mid = Vec2::Zero();
  for (const Vec2& p : line) mid += p;
  mid /= static_cast<double>(line.size());
  const PolylineProjection pr = lane.centerline.project(mid);
  if (pr.distance_m <= max_dist) return pr.s_m;
  return std::nullopt;
}

bool crossesCenterline(const Lane& lane, const std::vector<Vec2>& line) {
  for (std::size_t i = 0; i + 1 < line.size(); ++i)
    if (firstCrossing(lane.centerline, line[i], line[i + 1]) >= 0.0) return true;
  return false;
}

bool contains(const std::vector<LaneIndex>& v, LaneIndex x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

bool shareAny(const std::vector<LaneIndex>& a, const std::vector<LaneIndex>& b) {
  return std::any_of(a.begin(), a.end(), [&](LaneIndex x) { return contains(b, x); });
}

// Cross-section of `lane` at arc length s, shrunk at both ends so that lanes that merely touch
// (shared bounds, shared end cross-sections) do not count as overlapping.
std::pair<Vec2, Vec2> crossSection(const Lane& lane, double s, double inset_m) {
  const auto& cs = lane.centerline.arcLengths();
  const std::size_t i = lane.centerline.segmentAt(s);
  const double len = cs[i + 1] - cs[i];
  const double t = len > 0.0 ? std::clamp((s - cs[i]) / len, 0.0, 1.0) : 0.0;
  const auto& L = lane.left.points();
  const auto& R = lane.right.points();
  Vec2 l = L[i] + t * (L[i + 1] - L[i]);
  Vec2 r = R[i] + t * (R[i + 1] - R[i]);
  const Vec2 d = l - r;
  const double w = d.norm();
  if (w > 2.0 * inset_m) {
    l -= d / w * inset_m;
    r += d / w * inset_m;
  } else {
    const Vec2 m = 0.5 * (l + r);
    l = r = m;
  }
  return {l, r};
}

constexpr double kInset_m = 0.1;
constexpr double kEndLineOffset_m = 0.5;  // a rule's line without geometry: this far before the lane end
constexpr double kEndInset_m = 0.05;

// b_area indexes b.polygon: a lane pair tests up to a's vertex count (times the bisection)
// cross-sections against b's outline, which is quadratic with the plain segmentTouchesPolygon.
bool sectionTouches(const Lane& a, double s, const Lane& b, const PolygonIndex& b_area) {
  const auto [l, r] = crossSection(a, s, kInset_m);
  Box2 box;
  box.extend(l);
  box.extend(r);
  if (!box.intersects(b.centerline.bounds(), 0.5 * b.widthAt(0.0) + 10.0)) return false;
  if ((l - r).norm() == 0.0) return pointInPolygon(b.polygon, l);
  return b_area.touchesSegment(l, r);
}

// Intervals of a's arc length whose cross-sections touch b's area, refined by bisection.
std::vector<std::pair<double, double>> touchRuns(const Lane& a, const Lane& b, const PolygonIndex& b_area) {
  const double L = a.length();
  const double s_lo = std::min(kEndInset_m, 0.25 * L), s_hi = L - s_lo;
  std::vector<double> samples;
  for (double s : a.centerline.arcLengths()) samples.push_back(std::clamp(s, s_lo, s_hi));
  std::vector<std::pair<double, double>> runs;
  auto refine = [&](double out_s, double in_s) {
    for (int k = 0; k < 8; ++k) {
      const double mid = 0.5 * (out_s + in_s);
      (sectionTouches(a, mid, b, b_area) ? in_s : out_s) = mid;
    }
    return in_s;
  };
  bool inside = false;
  double start = 0.0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const bool now = sectionTouches(a, samples[k], b, b_area);
    if (now && !inside) start = k == 0 ? samples[0] : refine(samples[k - 1], samples[k]);
    if (!now && inside) runs.emplace_back(start, refine(samples[k], samples[k - 1]));
    inside = now;
  }
  if (inside) runs.emplace_back(start, samples.back());
  return runs;
}

Vec2 midPoint(const Lane& lane, const std::pair<double, double>& run) {
  return lane.centerline.pointAt(0.5 * (run.first + run.second));
}

}  // namespace

MapBuilder::MapBuilder(std::string source, MapBuildOptions options)
    : source_(std::move(source)), options_(options) {}

void MapBuilder::addLane(LaneSpec lane) { specs_.push_back(std::move(lane)); }
void MapBuilder::addStopLine(StopLineSpec line) { free_stop_lines_.push_back(std::move(line)); }
void MapBuilder::addPlainStopLine(PlainStopLine line) { plain_stop_lines_.push_back(std::move(line)); }
void MapBuilder::warn(std::string message) { diagnostics_.warnings.push_back(std::move(message)); }
void MapBuilder::error(std::string message) { diagnostics_.errors.push_back(std::move(message)); }

Map MapBuilder::build() {
  Map map;
  map.source_ = source_;
  map.default_rule_ = options_.default_rule;
  std::vector<const LaneSpec*> kept;

  for (const LaneSpec& spec : specs_) {
    const std::string name = laneName(spec);
    if (map.by_id_.count(spec.id) != 0) {
      error(name + ": duplicate lane id " + std::to_string(spec.id) + "; later lane skipped");
      continue;
    }
    auto g = buildGeometry(
        spec, options_.resample_step_m, [&](const std::string& m) { warn(name + ": " + m); },
        [&](const std::string& m) { error(name + ": " + m); });
    if (!g) continue;
    Lane lane;
    lane.id = spec.id;
    lane.subtype = spec.subtype;
    lane.centerline = std::move(g->centerline);
    lane.left = std::move(g->left);
    lane.right = std::move(g->right);
    lane.polygon = std::move(g->polygon);
    lane.speed_limit_from_map = spec.speed_limit_mps.has_value();
    lane.speed_limit_mps = spec.speed_limit_mps.value_or(options_.default_speed_limit_mps);
    if (!(lane.speed_limit_mps > 0.0) || !std::isfinite(lane.speed_limit_mps)) {
      warn(name + ": speed limit " + fmt(lane.speed_limit_mps) + " m/s is not positive; default used");
      lane.speed_limit_mps = options_.default_speed_limit_mps;
      lane.speed_limit_from_map = false;
    }
    map.by_id_[lane.id] = static_cast<LaneIndex>(map.lanes_.size());
    map.lanes_.push_back(std::move(lane));
    kept.push_back(&spec);
  }
  if (map.lanes_.empty()) throw MapError(source_ + ": no usable lane in the map");
  const auto n = static_cast<LaneIndex>(map.lanes_.size());
  auto& lanes = map.lanes_;

  // Connectivity: explicit successors, then lanes whose start cross-section equals our end.
  auto connect = [&](LaneIndex a, LaneIndex b) {
    if (a != b && !contains(lanes[a].successors, b)) lanes[a].successors.push_back(b);
  };
  for (LaneIndex i = 0; i < n; ++i)
    for (LaneId succ : kept[i]->successors) {
      if (auto j = map.find(succ)) connect(i, *j);
      else
        error(laneName(*kept[i]) + ": successor " + std::to_string(succ) + " is not a lane of the map; ignored");
    }
  if (options_.derive_successors) {
    for (LaneIndex a = 0; a < n; ++a) {
      const Vec2 al = lanes[a].left.back(), ar = lanes[a].right.back();
      for (LaneIndex b = 0; b < n; ++b) {
        if (a == b) continue;
        if ((lanes[b].left.front() - al).norm() <= options_.connect_tolerance_m &&
            (lanes[b].right.front() - ar).norm() <= options_.connect_tolerance_m)
          connect(a, b);
      }
    }
    // Gap repair: a lane that leads nowhere, ending right where another lane starts, in its direction.
    for (LaneIndex a = 0; a < n; ++a) {
      if (!lanes[a].successors.empty()) continue;
      const Vec2 al = lanes[a].left.back(), ar = lanes[a].right.back();
      const double ha = lanes[a].centerline.headingAt(lanes[a].length());
      LaneIndex best = kNoLane;
      double best_gap = options_.gap_repair_tolerance_m;
      for (LaneIndex b = 0; b < n; ++b) {
        if (a == b) continue;
        const double gap = std::max((lanes[b].left.front() - al).norm(), (lanes[b].right.front() - ar).norm());
        const double dh = std::abs(wrapAngle(lanes[b].centerline.headingAt(0.0) - ha));
        if (gap <= best_gap && dh < std::numbers::pi / 6.0) {
          best_gap = gap;
          best = b;
        }
      }
      if (best != kNoLane) {
        connect(a, best);
        warn(laneName(*kept[a]) + ": ends " + fmt(best_gap) + " m from the start of lane " +
             std::to_string(lanes[best].id) + " without sharing its points; connected as successor");
      }
    }
  }
  for (LaneIndex a = 0; a < n; ++a)
    for (LaneIndex b : lanes[a].successors) lanes[b].predecessors.push_back(a);
  for (auto& lane : lanes) std::sort(lane.predecessors.begin(), lane.predecessors.end());

  // Neighbours: same-direction lanes sharing a bound.
  for (LaneIndex a = 0; a < n; ++a) {
    if (kept[a]->left_bound_id == 0) continue;
    for (LaneIndex b = 0; b < n; ++b) {
      if (a == b || kept[b]->right_bound_id != kept[a]->left_bound_id) continue;
      const double dh = wrapAngle(lanes[a].centerline.headingAt(0.5 * lanes[a].length()) -
                                  lanes[b].centerline.headingAt(0.5 * lanes[b].length()));
      if (std::abs(dh) < std::numbers::pi / 2.0) {
        lanes[a].left_neighbor = b;
        lanes[b].right_neighbor = a;
      }
    }
  }

  // Rules and stop lines.
  for (LaneIndex i = 0; i < n; ++i) {
    Lane& lane = lanes[i];
    const double reach = lane.widthAt(lane.length()) + 3.0;
    for (const LaneRuleSpec& rs : kept[i]->rules) {
      LaneRule rule{rs.source_id, rs.kind, rs.role, std::nullopt};
      const bool must_stop =
          rs.must_stop.value_or(rs.kind == RuleKind::AllWayStop || rs.kind == RuleKind::StopSign);
      if (rs.stop_line.empty() && rs.line_at_end) {
        rule.stop_s_m = std::max(0.0, lane.length() - kEndLineOffset_m);
        lane.stop_lines.push_back({*rule.stop_s_m, rs.source_id, must_stop});
      } else if (!rs.stop_line.empty()) {
        rule.stop_s_m = placeLine(lane, rs.stop_line, reach);
        if (!rule.stop_s_m)
          warn(laneName(*kept[i]) + ": stop line of rule " + std::to_string(rs.source_id) +
               " lies away from the lane; rule kept without a stop position");
        else
          lane.stop_lines.push_back({*rule.stop_s_m, rs.stop_line_id != 0 ? rs.stop_line_id : rs.source_id,
                                     must_stop});
      }
      lane.rules.push_back(rule);
    }
    for (const StopLineSpec& sl : kept[i]->stop_lines) {
      if (auto s = placeLine(lane, sl.line, reach)) lane.stop_lines.push_back({*s, sl.source_id, sl.must_stop});
      else
        warn(laneName(*kept[i]) + ": stop line " + std::to_string(sl.source_id) + " lies away from the lane; ignored");
    }
  }
  for (const StopLineSpec& sl : free_stop_lines_) {
    bool placed = false;
    for (Lane& lane : lanes) {
      if (!crossesCenterline(lane, sl.line)) continue;
      const auto s = placeLine(lane, sl.line, 0.0);
      const bool dup = std::any_of(lane.stop_lines.begin(), lane.stop_lines.end(),
                                   [&](const StopLine& x) { return x.source_id == sl.source_id; });
      if (s && !dup) lane.stop_lines.push_back({*s, sl.source_id, sl.must_stop});
      placed = true;
    }
    if (!placed)
      warn(source_ + ": stop line " + std::to_string(sl.source_id) + " crosses no lane; ignored");
  }
  for (Lane& lane : lanes)
    std::sort(lane.stop_lines.begin(), lane.stop_lines.end(),
              [](const StopLine& x, const StopLine& y) { return x.s_m < y.s_m; });

  // Overlaps between lane areas.
  map.overlaps_of_.assign(n, {});
  std::vector<std::optional<PolygonIndex>> areas(n);  // built when a lane is first tested
  const auto area = [&](LaneIndex i) -> const PolygonIndex& {
    if (!areas[i]) areas[i].emplace(lanes[i].polygon);
    return *areas[i];
  };
  for (LaneIndex a = 0; a < n; ++a) {
    for (LaneIndex b = a + 1; b < n; ++b) {
      const Lane& la = lanes[a];
      const Lane& lb = lanes[b];
      if (!la.centerline.bounds().intersects(lb.centerline.bounds(), 8.0)) continue;
      if (contains(la.successors, b) || contains(lb.successors, a)) continue;
      if (la.left_neighbor == b || la.right_neighbor == b) continue;
      const auto& ka = *kept[a];
      const auto& kb = *kept[b];
      const auto shares = [](std::int64_t x, std::int64_t y) { return x != 0 && x == y; };
      if (shares(ka.left_bound_id, kb.left_bound_id) || shares(ka.left_bound_id, kb.right_bound_id) ||
          shares(ka.right_bound_id, kb.left_bound_id) || shares(ka.right_bound_id, kb.right_bound_id))
        continue;
      const auto runs_a = touchRuns(la, lb, area(b));
      if (runs_a.empty()) continue;
      const auto runs_b = touchRuns(lb, la, area(a));
      if (runs_b.empty()) continue;
      OverlapKind kind = OverlapKind::Crossing;
      if (shareAny(la.successors, lb.successors)) kind = OverlapKind::Merging;
      else if (shareAny(la.predecessors, lb.predecessors)) kind = OverlapKind::Diverging;
      for (const auto& ra : runs_a) {
        const Vec2 ma = midPoint(la, ra);
        const auto rb = *std::min_element(runs_b.begin(), runs_b.end(), [&](const auto& x, const auto& y) {
          return (midPoint(lb, x) - ma).norm() < (midPoint(lb, y) - ma).norm();
        });
        const auto idx = static_cast<std::uint32_t>(map.overlaps_.size());
        map.overlaps_.push_back({a, b, kind, ra.first, ra.second, rb.first, rb.second});
        map.overlaps_of_[a].push_back(idx);
        map.overlaps_of_[b].push_back(idx);
      }
    }
  }

  std::sort(plain_stop_lines_.begin(), plain_stop_lines_.end(),
            [](const PlainStopLine& x, const PlainStopLine& y) { return x.source_id < y.source_id; });
  map.plain_stop_lines_ = std::move(plain_stop_lines_);
  for (const Lane& lane : lanes) map.bounds_.extend(lane.centerline.bounds());
  map.diagnostics_ = std::move(diagnostics_);
  return map;
}

}  // namespace interplay
