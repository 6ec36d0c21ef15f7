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

kernels::SceneTables buildSceneTables(const Map& map, const std::vector<SlotRoutes>& slots,
                                      const kernels::ActionParams& params) {
  kernels::SceneTables t;
  const std::size_t K = slots.size();
  t.agents = K;
  t.active.assign(K, 0);
  t.length_m.assign(K, 4.5);
  t.route_begin.assign(K, 0);
  t.route_count.assign(K, 0);
  for (std::size_t i = 0; i < K; ++i) {
    t.active[i] = slots[i].active ? 1 : 0;
    t.length_m[i] = slots[i].length_m;
    t.route_begin[i] = static_cast<std::uint32_t>(t.routes.size());
    if (slots[i].routes == nullptr) continue;
    t.route_count[i] = static_cast<std::uint16_t>(slots[i].routes->size());
    for (const Route& r : *slots[i].routes) t.routes.push_back(makeRouteProfile(map, r, params));
  }
  // Quick rejection: two routes can only relate (identical, merging, diverging or crossing parts)
  // when one drives a lane of the other or a lane overlapping one of the other's lanes. Most route
  // pairs of a large scene do not, and skip relateRoutes.
  std::vector<std::vector<LaneIndex>> lanes_of, touch_of;
  for (std::size_t i = 0; i < K; ++i) {
    if (slots[i].routes == nullptr) continue;
    for (const Route& r : *slots[i].routes) {
      std::vector<LaneIndex> lanes = r.lanes, touch = r.lanes;
      for (LaneIndex l : r.lanes)
        for (std::uint32_t idx : map.overlapsOf(l)) {
          const LaneOverlap& ov = map.overlaps()[idx];
          touch.push_back(ov.a == l ? ov.b : ov.a);
        }
      std::sort(lanes.begin(), lanes.end());
      std::sort(touch.begin(), touch.end());
      lanes_of.push_back(std::move(lanes));
      touch_of.push_back(std::move(touch));
    }
  }
  auto mayRelate = [&](std::size_t qa, std::size_t qb) {
    const auto& a = touch_of[qa];
    const auto& b = lanes_of[qb];
    std::size_t x = 0, y = 0;
    while (x < a.size() && y < b.size()) {
      if (a[x] == b[y]) return true;
      if (a[x] < b[y]) ++x;
      else ++y;
    }
    return false;
  };
  t.pair_begin.assign(K * K, 0);
  for (std::size_t i = 0; i < K; ++i) {
    for (std::size_t j = 0; j < K; ++j) {
      t.pair_begin[i * K + j] = static_cast<std::uint32_t>(t.pairs.size());
      if (i == j || t.route_count[i] == 0 || t.route_count[j] == 0) continue;
      const auto& ri = *slots[i].routes;
      const auto& rj = *slots[j].routes;
      for (std::size_t ka = 0; ka < ri.size(); ++ka) {
        const Route& a = ri[ka];
        for (std::size_t kb = 0; kb < rj.size(); ++kb) {
          const Route& b = rj[kb];
          kernels::PairSlice slice;
          slice.conflict_begin = static_cast<std::uint32_t>(t.conflicts.size());
          slice.follow_begin = static_cast<std::uint32_t>(t.follows.size());
          if (!mayRelate(t.route_begin[i] + ka, t.route_begin[j] + kb)) {
            t.pairs.push_back(slice);
            continue;
          }
          const RouteRelation rel = relateRoutes(map, a, b);
          slice.conflict_begin = static_cast<std::uint32_t>(t.conflicts.size());
          for (const ConflictArea& c : rel.conflicts) {
            kernels::ConflictEntry e;
            e.own_entry = c.a_entry_s_m;
            e.own_exit = c.a_exit_s_m;
            e.other_entry = c.b_entry_s_m;
            e.other_exit = c.b_exit_s_m;
            e.own_priority = c.priority == ConflictPriority::A;
            e.other_priority = c.priority == ConflictPriority::B;
            e.own_stop = c.a_entry_s_m;
            for (const RouteStop& st : a.stops)
              if (st.s_m <= c.a_entry_s_m + 0.5 && st.s_m >= c.a_entry_s_m - kYieldReach_m) {
                e.own_stop = std::min(st.s_m, c.a_entry_s_m);
                if (st.must_stop) e.own_line = std::max(e.own_line, st.s_m);
              }
            for (const RouteStop& st : b.stops)
              if (st.must_stop && st.s_m <= c.b_entry_s_m + 0.5 && st.s_m >= c.b_entry_s_m - kYieldReach_m)
                e.other_line = std::max(e.other_line, st.s_m);
            t.conflicts.push_back(e);
          }
          slice.conflict_count = static_cast<std::uint32_t>(t.conflicts.size()) - slice.conflict_begin;
          slice.follow_begin = static_cast<std::uint32_t>(t.follows.size());
          for (const RoutePart& part : rel.parts)
            if (part.kind == RelationKind::Identical)
              t.follows.push_back({part.a_begin_s_m, part.a_end_s_m, part.b_begin_s_m});
          slice.follow_count = static_cast<std::uint32_t>(t.follows.size()) - slice.follow_begin;
          t.pairs.push_back(slice);
        }
      }
    }
  }
  kernels::finalizeSceneTables(t, params);
  return t;
}

}  // namespace interplay::detail
