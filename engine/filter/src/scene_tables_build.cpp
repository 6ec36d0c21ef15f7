#include "interplay/filter/scene_tables_build.hpp"

#include "interplay/routing/route_relations.hpp"

#include <algorithm>
#include <cmath>

namespace interplay::detail {

namespace {

constexpr double kCurvatureStep_m = 1.0;
constexpr double kYieldReach_m = 15.0;      // a stop/yield line this far before an area is where one waits

}  // namespace

kernels::RouteProfile makeRouteProfile(const Map& map, const Route& route, const kernels::ActionParams& params) {
  kernels::RouteProfile p;
  const auto& pts = route.path.points();
  const auto& s = route.path.arcLengths();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    p.px.push_back(pts[i].x());
    p.py.push_back(pts[i].y());
    p.ps.push_back(s[i]);
  }
  p.length = route.length();
  double v_max = 0.0;
  for (std::size_t k = 0; k < route.lanes.size(); ++k) {
    const double v = map.lane(route.lanes[k]).speed_limit_mps;
    v_max = std::max(v_max, v);
    if (!p.limit_v.empty() && p.limit_v.back() == v) continue;
    p.limit_s.push_back(k == 0 ? -kernels::kInf : route.lane_start_s_m[k]);
    p.limit_v.push_back(v);
  }
  // Curvature from the heading change over a window, which is robust to small kinks at lane joints.
  const double half = 0.5 * params.curvature_window_m;
  for (double x = 0.0; x <= route.length(); x += kCurvatureStep_m) {
    const double h0 = route.path.headingAt(std::max(0.0, x - half));
    const double h1 = route.path.headingAt(std::min(route.length(), x + half));
    const double span = std::min(route.length(), x + half) - std::max(0.0, x - half);
    if (span <= 0.0) continue;
    p.kappa_s.push_back(x);
    p.kappa.push_back(std::abs(wrapAngle(h1 - h0)) / span);
  }
  p.limit_v_max = v_max;
  kernels::refreshCurveSpeeds(p, params);
  for (const RouteStop& st : route.stops)
    if (st.must_stop) p.stop_s.push_back(st.s_m);
  return p;
}

namespace {

// The quick rejection's lane lists of a route: its lanes, and its lanes with every lane that
// overlaps one of them, each sorted.
void relationLanes(const Map& map, const Route& r, std::vector<LaneIndex>& lanes, std::vector<LaneIndex>& touch) {
  lanes = r.lanes;
  touch = r.lanes;
  for (LaneIndex l : r.lanes)
    for (std::uint32_t idx : map.overlapsOf(l)) {
      const LaneOverlap& ov = map.overlaps()[idx];
      touch.push_back(ov.a == l ? ov.b : ov.a);
    }
  std::sort(lanes.begin(), lanes.end());
  std::sort(touch.begin(), touch.end());
}

// Quick rejection: two routes can only relate (identical, merging, diverging or crossing parts)
// when one drives a lane of the other or a lane overlapping one of the other's lanes. Most route
// pairs of a large scene do not, and skip relateRoutes.
bool mayRelate(const std::vector<LaneIndex>& touch_a, const std::vector<LaneIndex>& lanes_b) {
  std::size_t x = 0, y = 0;
  while (x < touch_a.size() && y < lanes_b.size()) {
    if (touch_a[x] == lanes_b[y]) return true;
    if (touch_a[x] < lanes_b[y]) ++x;
    else ++y;
  }
  return false;
}

// The conflict areas and shared parts of route a against route b, as the kernels read them.
void relatePair(const Map& map, const Route& a, const Route& b, std::vector<kernels::ConflictEntry>& conflicts,
                std::vector<kernels::FollowEntry>& follows) {
  const RouteRelation rel = relateRoutes(map, a, b);
  for (const ConflictArea& c : rel.conflicts) {
    kernels::ConflictEntry e;
    e.own_entry = c.a_entry_s_m;
    e.own_exit = c.a_exit_s_m;
    e.other_entry = c.b_entry_s_m;
    e.other_exit = c.b_exit_s_m;
    e.own_priority = c.priority == ConflictPriority::A;
    e.other_priority = c.priority == ConflictPriority::B;
    e.own_stop = c.a_entry_s_m;
    e.merge = c.kind == RelationKind::Merging;
    for (const RouteStop& st : a.stops)
      if (st.s_m <= c.a_entry_s_m + 0.5 && st.s_m >= c.a_entry_s_m - kYieldReach_m) {
        e.own_stop = std::min(st.s_m, c.a_entry_s_m);
        if (st.must_stop) e.own_line = std::max(e.own_line, st.s_m);
      }
    for (const RouteStop& st : b.stops)
      if (st.must_stop && st.s_m <= c.b_entry_s_m + 0.5 && st.s_m >= c.b_entry_s_m - kYieldReach_m)
        e.other_line = std::max(e.other_line, st.s_m);
    conflicts.push_back(e);
  }
  for (const RoutePart& part : rel.parts)
    if (part.kind == RelationKind::Identical) follows.push_back({part.a_begin_s_m, part.a_end_s_m, part.b_begin_s_m});
}

template <class Map_>
void dropUnused(Map_& m, std::uint64_t build) {
  for (auto it = m.begin(); it != m.end();) it = it->second.used == build ? std::next(it) : m.erase(it);
}

}  // namespace

kernels::SceneTables buildSceneTables(const Map& map, const std::vector<SlotRoutes>& slots,
                                      const kernels::ActionParams& params, SceneTablesCache* cache) {
  if (cache != nullptr) {
    if (cache->map != &map || !(cache->params == params)) {
      cache->routes.clear();
      cache->pairs.clear();
      cache->map = &map;
      cache->params = params;
    }
    ++cache->build;
    cache->route_hits = cache->route_misses = cache->pair_hits = cache->pair_misses = 0;
  }
  kernels::SceneTables t;
  const std::size_t K = slots.size();
  t.agents = K;
  t.active.assign(K, 0);
  t.length_m.assign(K, 4.5);
  t.route_begin.assign(K, 0);
  t.route_count.assign(K, 0);
  // Per route of the tables: the quick rejection's lane lists, and its id in the cache.
  std::vector<std::vector<LaneIndex>> lanes_of, touch_of;
  std::vector<std::uint32_t> id_of;
  for (std::size_t i = 0; i < K; ++i) {
    t.active[i] = slots[i].active ? 1 : 0;
    t.length_m[i] = slots[i].length_m;
    t.route_begin[i] = static_cast<std::uint32_t>(t.routes.size());
    if (slots[i].routes == nullptr) continue;
    t.route_count[i] = static_cast<std::uint16_t>(slots[i].routes->size());
    for (const Route& r : *slots[i].routes) {
      if (cache == nullptr) {
        t.routes.push_back(makeRouteProfile(map, r, params));
        lanes_of.emplace_back();
        touch_of.emplace_back();
        relationLanes(map, r, lanes_of.back(), touch_of.back());
        continue;
      }
      auto [it, fresh] = cache->routes.try_emplace(SceneTablesCache::RouteKey{r.lanes, r.start_s_m});
      SceneTablesCache::CachedRoute& c = it->second;
      if (fresh) {
        c.id = cache->next_id++;
        c.profile = makeRouteProfile(map, r, params);
        relationLanes(map, r, c.lanes_sorted, c.touch_sorted);
        ++cache->route_misses;
      } else {
        ++cache->route_hits;
      }
      c.used = cache->build;
      t.routes.push_back(c.profile);
      lanes_of.push_back(c.lanes_sorted);
      touch_of.push_back(c.touch_sorted);
      id_of.push_back(c.id);
    }
  }
  t.pair_begin.assign(K * K, 0);
  for (std::size_t i = 0; i < K; ++i) {
    for (std::size_t j = 0; j < K; ++j) {
      t.pair_begin[i * K + j] = static_cast<std::uint32_t>(t.pairs.size());
      if (i == j || t.route_count[i] == 0 || t.route_count[j] == 0) continue;
      const auto& ri = *slots[i].routes;
      const auto& rj = *slots[j].routes;
      for (std::size_t ka = 0; ka < ri.size(); ++ka) {
        const std::size_t qa = t.route_begin[i] + ka;
        for (std::size_t kb = 0; kb < rj.size(); ++kb) {
          const std::size_t qb = t.route_begin[j] + kb;
          kernels::PairSlice slice;
          slice.conflict_begin = static_cast<std::uint32_t>(t.conflicts.size());
          slice.follow_begin = static_cast<std::uint32_t>(t.follows.size());
          if (mayRelate(touch_of[qa], lanes_of[qb])) {
            if (cache == nullptr) {
              relatePair(map, ri[ka], rj[kb], t.conflicts, t.follows);
            } else {
              auto [it, fresh] = cache->pairs.try_emplace({id_of[qa], id_of[qb]});
              SceneTablesCache::CachedPair& c = it->second;
              if (fresh) {
                relatePair(map, ri[ka], rj[kb], c.conflicts, c.follows);
                ++cache->pair_misses;
              } else {
                ++cache->pair_hits;
              }
              c.used = cache->build;
              t.conflicts.insert(t.conflicts.end(), c.conflicts.begin(), c.conflicts.end());
              t.follows.insert(t.follows.end(), c.follows.begin(), c.follows.end());
            }
          }
          slice.conflict_count = static_cast<std::uint32_t>(t.conflicts.size()) - slice.conflict_begin;
          slice.follow_count = static_cast<std::uint32_t>(t.follows.size()) - slice.follow_begin;
          t.pairs.push_back(slice);
        }
      }
    }
  }
  if (cache != nullptr) {
    dropUnused(cache->routes, cache->build);
    dropUnused(cache->pairs, cache->build);
  }
  kernels::finalizeSceneTables(t, params);
  return t;
}

}  // namespace interplay::detail
