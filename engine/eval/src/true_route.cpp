#include "interplay/eval/true_route.hpp"

#include "interplay/error.hpp"

#include <algorithm>

namespace interplay {

const char* toString(RouteMatch::Status status) {
  switch (status) {
    case RouteMatch::Status::Determined: return "determined";
    case RouteMatch::Status::Ambiguous: return "ambiguous";
    case RouteMatch::Status::Unmatched: return "unmatched";
    case RouteMatch::Status::NoHypotheses: return "no_hypotheses";
  }
  return "?";
}

RouteMatch matchTrueRoute(const Map& map, std::span<const Route> hypotheses, std::span<const TrajectoryPoint> future,
                          const RouteMatchOptions& options) {
  RouteMatch out;
  if (hypotheses.empty()) return out;
  if (future.empty()) throw InputError("matchTrueRoute: the true future is empty");
  for (std::size_t h = 0; h < hypotheses.size(); ++h) {
    const Route& route = hypotheses[h];
    const PolylineProjection now = route.path.project(Vec2(future[0].x, future[0].y));
    const double s_end = std::min(now.s_m + options.horizon_m, route.length());
    bool holds = true;
    for (const TrajectoryPoint& p : future) {
      const PolylineProjection q = route.path.project(Vec2(p.x, p.y));
      if (q.s_m >= s_end - 1e-6) break;  // beyond what this hypothesis says
      const std::size_t k = route.laneAt(q.s_m);
      const double half_width = 0.5 * map.lane(route.lanes[k]).widthAt(q.s_m - route.lane_start_s_m[k]);
      if (q.distance_m > half_width + options.lateral_margin_m) {
        holds = false;
        break;
      }
    }
    if (holds) out.consistent.push_back(h);
  }
  if (out.consistent.empty()) out.status = RouteMatch::Status::Unmatched;
  else if (out.consistent.size() == hypotheses.size()) out.status = RouteMatch::Status::Ambiguous;
  else out.status = RouteMatch::Status::Determined;
  return out;
}

}  // namespace interplay
