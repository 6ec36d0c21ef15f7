#include "interplay/routing/route.hpp"

#include "interplay/error.hpp"

#include <algorithm>
#include <cmath>

namespace interplay {

namespace {

double turning(const Lane& lane) {
  return std::abs(wrapAngle(lane.centerline.headingAt(lane.length()) - lane.centerline.headingAt(0.0)));
}

}  // namespace

std::size_t Route::laneAt(double s_m) const {
  if (lanes.empty()) return 0;
  const auto it = std::upper_bound(lane_start_s_m.begin(), lane_start_s_m.end() - 1, s_m);
  const auto k = static_cast<std::size_t>(it - lane_start_s_m.begin());
  return std::min(k == 0 ? 0 : k - 1, lanes.size() - 1);
}

double Route::speedLimitAt(const Map& map, double s_m) const {
  return map.lane(lanes[laneAt(s_m)]).speed_limit_mps;
}

Route makeRoute(const Map& map, std::vector<LaneIndex> lanes, double start_s_m) {
  if (lanes.empty()) throw InputError(map.source() + ": a route needs at least one lane");
  Route r;
  std::vector<Vec2> pts;
  double s = 0.0;
  for (std::size_t k = 0; k < lanes.size(); ++k) {
    const Lane& lane = map.lane(lanes[k]);
    if (k > 0) {
      const Lane& prev = map.lane(lanes[k - 1]);
      if (std::find(prev.successors.begin(), prev.successors.end(), lanes[k]) == prev.successors.end())
        throw InputError(map.source() + ": lane " + std::to_string(lane.id) + " does not follow lane " +
                         std::to_string(prev.id) + "; not a route");
    }
    r.lane_start_s_m.push_back(s);
    for (const StopLine& sl : lane.stop_lines) r.stops.push_back({s + sl.s_m, sl.must_stop, sl.source_id, lanes[k]});
    pts = concatenate(pts, lane.centerline.points());
    s += lane.length();
  }
  r.lane_start_s_m.push_back(s);
  r.path = Polyline(std::move(pts));
  // Joints of lanes that do not meet exactly change the joined length a little; rescale so that the
  // lane starts agree with the path's own arc length.
  const double scale = r.path.length() / s;
  for (double& x : r.lane_start_s_m) x *= scale;
  for (RouteStop& st : r.stops) st.s_m *= scale;
  r.start_s_m = std::clamp(start_s_m, 0.0, map.lane(lanes.front()).length()) * scale;
  r.lanes = std::move(lanes);
  return r;
}

bool routeContinues(const Route& next, const Route& prev) {
  if (next.lanes.empty() || prev.lanes.empty()) return false;
  const auto it = std::find(prev.lanes.begin(), prev.lanes.end(), next.lanes.front());
  if (it == prev.lanes.end()) return false;
  const auto k = static_cast<std::size_t>(it - prev.lanes.begin());
  for (std::size_t i = 0; k + i < prev.lanes.size() && i < next.lanes.size(); ++i)
    if (prev.lanes[k + i] != next.lanes[i]) return false;
  return true;
}

Route extendRoute(const Map& map, const Route& route, double min_length_m) {
  std::vector<LaneIndex> lanes = route.lanes;
  double length = route.length();
  for (int guard = 0; guard < 64 && length < min_length_m; ++guard) {
    const Lane& last = map.lane(lanes.back());
    if (last.successors.empty()) break;
    LaneIndex best = last.successors.front();
    for (LaneIndex s : last.successors)
      if (turning(map.lane(s)) < turning(map.lane(best))) best = s;
    lanes.push_back(best);
    length += map.lane(best).length();
  }
  if (lanes.size() == route.lanes.size()) return route;
  return makeRoute(map, std::move(lanes), route.start_s_m);
}

}  // namespace interplay
