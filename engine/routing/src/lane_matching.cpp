#include "interplay/routing/lane_matching.hpp"

#include <algorithm>
#include <cmath>

namespace interplay {

std::vector<LaneMatch> matchLanes(const Map& map, const Vec2& position, double heading_rad,
                                  const LaneMatchOptions& options) {
  std::vector<LaneMatch> out;
  if (!position.allFinite() || !std::isfinite(heading_rad)) return out;
  for (LaneIndex i = 0; i < map.size(); ++i) {
    const Lane& lane = map.lanes()[i];
    if (!lane.centerline.bounds().contains(position, 0.5 * lane.widthAt(0.0) + lane.widthAt(lane.length()) +
                                                         options.lateral_margin_m))
      continue;
    const PolylineProjection pr = lane.centerline.project(position);
    const bool inside = pointInPolygon(lane.polygon, position);
    // Beyond either end the projection clamps; such a position is not on this lane.
    const bool beyond_end = pr.distance_m > std::abs(pr.lateral_m) + 1e-6;
    const bool near = !beyond_end && std::abs(pr.lateral_m) <= 0.5 * lane.widthAt(pr.s_m) + options.lateral_margin_m;
    if (!inside && !near) continue;
    const double dh = wrapAngle(heading_rad - lane.centerline.headingAt(pr.s_m));
    if (std::abs(dh) > options.max_heading_error_rad) continue;
    out.push_back({i, pr.s_m, pr.lateral_m, dh, inside});
  }
  // At a joint both the lane being left and its successor match; keep the successor.
  std::vector<LaneMatch> kept;
  for (const LaneMatch& m : out) {
    const Lane& lane = map.lanes()[m.lane];
    const bool leaving = m.s_m >= lane.length() - 0.25 &&
                         std::any_of(out.begin(), out.end(), [&](const LaneMatch& o) {
                           return std::find(lane.successors.begin(), lane.successors.end(), o.lane) !=
                                  lane.successors.end();
                         });
    if (!leaving) kept.push_back(m);
  }
  auto score = [](const LaneMatch& m) { return std::abs(m.lateral_m) + 2.0 * std::abs(m.heading_error_rad); };
  std::stable_sort(kept.begin(), kept.end(), [&](const LaneMatch& a, const LaneMatch& b) { return score(a) < score(b); });
  return kept;
}

}  // namespace interplay
