#include "interplay/kernels/action_bounds.hpp"

#include <algorithm>
#include <cmath>

namespace interplay::kernels {

namespace {

double speedLimitAt(const RouteProfile& r, double s) {
  const auto it = std::upper_bound(r.limit_s.begin(), r.limit_s.end(), s);
  const auto i = static_cast<std::size_t>(it - r.limit_s.begin());
  return r.limit_v[i == 0 ? 0 : i - 1];
}

// Position only (no heading, so no atan2) at arc length s: the pure-pursuit target.
void profilePositionAt(const RouteProfile& r, double s, double& x, double& y) {
  const double sc = std::clamp(s, 0.0, r.ps.back());
  const std::size_t i = profileSegmentAt(r, sc);
  const double len = r.ps[i + 1] - r.ps[i];
  const double t = len > 0.0 ? (sc - r.ps[i]) / len : 0.0;
  x = r.px[i] + t * (r.px[i + 1] - r.px[i]);
  y = r.py[i] + t * (r.py[i + 1] - r.py[i]);
}

}  // namespace

ActionBounds actionBounds(const ParticleStore& in, const SceneTables& tables, const PropagateParams& p,
                          std::size_t i, std::size_t n) {
  const ActionParams& ap = p.action;
  ActionBounds b;
  b.vehicle_max = ap.accel_max_mps2;
  const std::size_t idx = in.at(i, n);
  const std::uint16_t k = in.route[idx];
  if (k == ParticleStore::kNoRoute) {
    b.range = {ap.accel_min_mps2, ap.accel_max_mps2};
    return b;
  }
  const RouteProfile& r = tables.route(i, k);
  const double v = in.v[idx], s = in.route_s[idx];
  const double half = 0.5 * tables.length_m[i];
  const double front = s + half;

  const double v_lim = speedLimitAt(r, s);
  b.speed_limit = idmAcceleration(v, v_lim, kInf, 0.0, ap);
  for (std::size_t m = 0; m < r.limit_s.size(); ++m)
    if (r.limit_s[m] > front && r.limit_v[m] < v_lim)
      b.speed_limit = std::min(b.speed_limit, reachSpeedAtDistance(v, r.limit_v[m], r.limit_s[m] - front, ap));

  b.curvature = curvatureBound(r, v, s, ap);
  if (ap.curve_brake_max_mps2 > 0.0) b.curvature = std::max(b.curvature, -ap.curve_brake_max_mps2);

  // A stop line binds until the vehicle has come slowly to within stopped_distance of it (memoryless:
  // IDM towards a standing obstacle settles about d_d before it, inside that distance).
  for (double stop : r.stop_s) {
    const double d = stop - front;
    if (d > ap.stopped_distance_m) b.stop = std::min(b.stop, idmAcceleration(v, v_lim, d, 0.0, ap));
  }

  if (ap.interactions) {
    double lead_gap = kInf, lead_v = 0.0;
    const ManeuverBits bits = in.maneuver[idx];
    // Only related agents (a conflict or a shared part with one of their hypotheses) can bound this
    // one; the lists come from the tables, ascending, so the result equals the scan over all agents.
    const std::size_t q = tables.route_begin[i] + k;
    const bool listed = tables.related_begin.size() == tables.routes.size() + 1;
    const std::size_t count = listed ? tables.related_begin[q + 1] - tables.related_begin[q] : tables.agents;
    const std::uint8_t* list = listed ? tables.related.data() + tables.related_begin[q] : nullptr;
    for (std::size_t e = 0; e < count; ++e) {
      const std::size_t j = listed ? list[e] : e;
      if (j == i || !tables.active[j]) continue;
      const std::size_t jdx = in.at(j, n);
      const std::uint16_t kj = in.route[jdx];
      if (kj == ParticleStore::kNoRoute) continue;
      const PairSlice& slice = tables.pair(i, k, j, kj);
      const double sj = in.route_s[jdx], vj = in.v[jdx], half_j = 0.5 * tables.length_m[j];
      for (std::uint32_t f = 0; f < slice.follow_count; ++f) {
        const FollowEntry& fe = tables.follows[slice.follow_begin + f];
        if (sj < fe.other_begin || sj > fe.other_begin + (fe.own_end - fe.own_begin)) continue;
        const double own = fe.own_begin + (sj - fe.other_begin);
        if (own <= s) continue;
        const double gap = own - s - half - half_j;
        if (gap < lead_gap) {
          lead_gap = gap;
          lead_v = vj;
        }
      }
      for (std::uint32_t c = 0; c < slice.conflict_count; ++c) {
        const ConflictEntry& ce = tables.conflicts[slice.conflict_begin + c];
        if (ce.own_priority) continue;
        const double d_exit = ce.own_exit - (s - half);
        const double d_exit_j = ce.other_exit - (sj - half_j);
        if (d_exit <= 0.0) continue;
        const double d_entry = ce.own_entry - front;
        const double d_entry_j = ce.other_entry - (sj + half_j);
        bool before = false;
        const bool known = p.maneuver_known == nullptr || ((p.maneuver_known[i] >> j) & 1u) != 0;
        if (p.maneuvers && known) {
          before = ((bits >> j) & 1u) != 0;
        } else if (!ce.other_priority) {
          const double t_i = std::max(d_entry, 0.0) / std::max(v, 0.1);
          const double t_j = std::max(d_entry_j, 0.0) / std::max(vj, 0.1);
          before = t_i < t_j;
        }
        // Once the other has left, only an agent passing after it still keeps the time gap.
        if (d_exit_j <= 0.0 && (before || d_exit_j <= -vj * ap.conflict_time_gap_s)) continue;
        if (before) {
          b.conflict_min = std::max(b.conflict_min, passBeforeBound(v, d_exit, vj, d_entry_j, ap));
        } else {
          const double d_stop = std::min(ce.own_stop - front, d_entry);
          b.conflict_max = std::min(b.conflict_max, passAfterBound(v, d_entry, d_stop, vj, d_exit_j, ap));
        }
      }
    }
    if (lead_gap < kInf) b.preceding = idmAcceleration(v, v_lim, lead_gap, lead_v, ap);
  }

  b.range.max = std::min({b.vehicle_max, b.speed_limit, b.preceding, b.curvature, b.stop, b.conflict_max});
  b.range.min = std::max(ap.accel_min_mps2, b.conflict_min);

  // Lane keeping: pure pursuit towards a point ahead on the route centreline.
  const double lookahead = std::max(ap.lookahead_min_m, v * ap.lookahead_time_s);
  double tx = 0.0, ty = 0.0;
  profilePositionAt(r, s + lookahead, tx, ty);
  const double dx = tx - in.x[idx], dy = ty - in.y[idx];
  const double dist = std::sqrt(dx * dx + dy * dy);
  if (dist > 1e-6) {
    // sin(alpha) with alpha = atan2(dy, dx) - theta, without atan2: the cross product of the heading
    // and the unit vector to the target (sin is periodic, so alpha needs no wrapping).
    const double c = std::cos(in.theta[idx]), sn = std::sin(in.theta[idx]);
    const double curvature = 2.0 * ((c * dy - sn * dx) / dist) / dist;
    b.lane_keeping_yaw_rate = std::clamp(v * curvature, -ap.yaw_rate_max_rps, ap.yaw_rate_max_rps);
  }
  return b;
}

}  // namespace interplay::kernels
