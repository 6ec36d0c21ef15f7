#include "interplay/routing/route_search.hpp"

#include <algorithm>
#include <deque>
#include <set>

namespace interplay {

RouteSet searchRoutes(const Map& map, LaneIndex start_lane, double start_s_m, const RouteSearchOptions& options) {
  RouteSet out;
  const Lane& first = map.lane(start_lane);
  struct Partial {
    std::vector<LaneIndex> lanes;
    double ahead_m;  // distance covered ahead of the start position
  };
  std::deque<Partial> queue;
  queue.push_back({{start_lane}, first.length() - std::clamp(start_s_m, 0.0, first.length())});
  while (!queue.empty()) {
    Partial p = std::move(queue.front());
    queue.pop_front();
    const Lane& last = map.lanes()[p.lanes.back()];
    if (p.ahead_m >= options.horizon_m || last.successors.empty()) {
      if (out.routes.size() >= options.max_routes) {
        out.truncated = true;
        break;
      }
      out.routes.push_back(makeRoute(map, std::move(p.lanes), start_s_m));
      continue;
    }
    for (LaneIndex next : last.successors) {
      Partial q{p.lanes, p.ahead_m + map.lanes()[next].length()};
      q.lanes.push_back(next);
      queue.push_back(std::move(q));
    }
    if (queue.size() > 64 * options.max_routes) {
      out.truncated = true;
      break;
    }
  }
  return out;
}

RouteSet searchRoutes(const Map& map, const std::vector<LaneMatch>& matches, const RouteSearchOptions& options) {
  RouteSet out;
  std::set<std::vector<LaneIndex>> seen;
  for (const LaneMatch& m : matches) {
    RouteSet one = searchRoutes(map, m.lane, m.s_m, options);
    out.truncated = out.truncated || one.truncated;
    for (Route& r : one.routes)
      if (seen.insert(r.lanes).second) out.routes.push_back(std::move(r));
  }
  return out;
}

}  // namespace interplay
