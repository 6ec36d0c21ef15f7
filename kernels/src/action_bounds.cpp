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

}  // namespace

ActionBounds actionBounds(const ParticleStore& in, const SceneTables& tables, const PropagateParams& p,
                          std::size_t i, std::size_t n) {
  const double theta = in.theta[in.at(i, n)];
  return actionBounds(in, tables, p, i, n, std::cos(theta), std::sin(theta));
}

ActionBounds actionBounds(const ParticleStore& in, const SceneTables& tables, const PropagateParams& p,
                          std::size_t i, std::size_t n, double cos_theta, double sin_theta) {
  const ActionParams& ap = p.action;
  ActionBounds b;
  b.vehicle_max = ap.accel_max_mps2;
  const std::size_t idx = in.at(i, n);
  const std::uint16_t k = in.route[idx];
  if (k == ParticleStore::kNoRoute) {
    b.range = {ap.accel_min_mps2, ap.accel_max_mps2};
    return b;
  }
  b.has_route = true;
  const RouteProfile& r = tables.route(i, k);
  const double v = in.v[idx], s = in.route_s[idx];
  const double half = 0.5 * tables.length_m[i];
  const double front = s + half;

  // The desired speed: the limit times the drivers' factor (1 in the paper).
  const double factor = ap.desired_speed_factor;
  const double v_lim = speedLimitAt(r, s) * factor;
  b.speed_limit = idmAcceleration(v, v_lim, kInf, 0.0, ap);
  for (std::size_t m = 0; m < r.limit_s.size(); ++m)
    if (r.limit_s[m] > front && r.limit_v[m] * factor < v_lim) {
      const double ahead = reachSpeedAtDistance(v, r.limit_v[m] * factor, r.limit_s[m] - front, ap);
      if (ahead < b.speed_limit) {
        b.speed_limit = ahead;
        b.speed_limit_ahead = true;
        b.speed_limit_at = r.limit_s[m];
      }
    }

  b.curvature = curvatureBound(r, v, s, ap, &b.curvature_at);
  if (ap.curve_brake_max_mps2 > 0.0) b.curvature = std::max(b.curvature, -ap.curve_brake_max_mps2);

  // A stop line binds until the vehicle has come slowly to within stopped_distance of it (memoryless:
  // IDM towards a standing obstacle settles about d_d before it, inside that distance).
  const double stop_headway = stopLineHeadway(ap);
  for (double stop : r.stop_s) {
    const double d = stop - front;
    if (d > ap.stopped_distance_m) {
      const double bound = idmAcceleration(v, v_lim, d, 0.0, stop_headway, ap);
      if (bound < b.stop) {
        b.stop = bound;
        b.stop_at = stop;
      }
    }
  }

  if (ap.interactions) {
    double lead_gap = kInf, lead_v = 0.0;
    int lead_slot = -1;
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
          lead_slot = static_cast<int>(j);
        }
      }
      for (std::uint32_t c = 0; c < slice.conflict_count; ++c) {
        const ConflictEntry& ce = tables.conflicts[slice.conflict_begin + c];
        if (ce.own_priority) continue;
        const double gap_s = conflictTimeGap(ce.other_priority, ap);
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
          // The all-way stop's turn: an agent that still has to stop at its line (farther than
          // stopped_distance from it, as the stop line's bound counts) comes after one that has
          // stopped there or passed it. Otherwise first come, first served.
          const bool i_waits = ap.all_way_stop_turns && ce.own_line - front > ap.stopped_distance_m;
          const bool j_waits = ap.all_way_stop_turns && ce.other_line - (sj + half_j) > ap.stopped_distance_m;
          if (i_waits != j_waits) {
            before = j_waits;
          } else {
            const double t_i = std::max(d_entry, 0.0) / std::max(v, 0.1);
            const double t_j = std::max(d_entry_j, 0.0) / std::max(vj, 0.1);
            before = t_i < t_j;
          }
        } else if (ap.gap_acceptance) {
          // Yielding means not making the other brake: go first only with a clear gap.
          const double t_i_exit = std::max(d_exit, 0.0) / std::max(v, 0.1);
          const double t_j = std::max(d_entry_j, 0.0) / std::max(vj, 0.1);
          before = t_i_exit + gap_s < t_j;
        }
        // Once the other has left, only an agent passing after it still keeps the time gap.
        if (d_exit_j <= 0.0 && (before || d_exit_j <= -vj * gap_s)) continue;
        if (before) {
          const double bound = passBeforeBound(v, d_exit, vj, d_entry_j, gap_s, ap);
          if (bound > b.conflict_min) {
            b.conflict_min = bound;
            b.conflict_min_other = static_cast<int>(j);
            b.conflict_min_at = ce.own_entry;
          }
        } else {
          // At a merge, once the other is ahead when both are moved along their routes to the
          // merge point, it is a leader to follow through the merge (merge_following); before
          // that, and at a crossing, the agent keeps out of the area until the other has left it.
          const double merge_gap = ce.own_exit - front - (ce.other_exit - (sj - half_j));
          const double d_stop = std::min(ce.own_stop - front, d_entry);
          const double bound = ce.merge && ap.merge_following && merge_gap > 0.0
                                   ? idmAcceleration(v, v_lim, merge_gap, vj, ap)
                                   : passAfterBound(v, d_entry, d_stop, vj, d_exit_j, gap_s);
          if (bound < b.conflict_max) {
            b.conflict_max = bound;
            b.conflict_max_other = static_cast<int>(j);
            b.conflict_max_at = ce.own_entry;
          }
        }
      }
    }
    if (lead_gap < kInf) {
      b.preceding = idmAcceleration(v, v_lim, lead_gap, lead_v, ap);
      b.preceding_other = lead_slot;
    }
  }

  b.range.max = std::min({b.vehicle_max, b.speed_limit, b.preceding, b.curvature, b.stop, b.conflict_max});
  b.range.min = std::max(ap.accel_min_mps2, b.conflict_min);

  // Lane keeping: pure pursuit towards a point ahead on the route centreline, shifted sideways by
  // the agent's current lateral offset decayed over the look-ahead's time (lateral_offset_time_s;
  // 0: the centreline itself, the paper).
  const double lookahead = std::max(ap.lookahead_min_m, v * ap.lookahead_time_s);
  double tx = 0.0, ty = 0.0;
  if (ap.lateral_offset_time_s > 0.0) {
    const ProfileFrame here = profileFrameAt(r, s);
    const double offset = -(in.x[idx] - here.x) * here.uy + (in.y[idx] - here.y) * here.ux;
    const double t_ahead = lookahead / std::max(v, 0.5);
    const double kept = offset * std::exp(-t_ahead / ap.lateral_offset_time_s);
    const ProfileFrame ahead = profileFrameAt(r, s + lookahead);
    tx = ahead.x - kept * ahead.uy;
    ty = ahead.y + kept * ahead.ux;
  } else {
    profilePositionAt(r, s + lookahead, tx, ty);
  }
  const double dx = tx - in.x[idx], dy = ty - in.y[idx];
  const double dist2 = dx * dx + dy * dy;
  const double c = cos_theta, sn = sin_theta;
  b.heading_cos = c;
  b.heading_sin = sn;
  if (dist2 > 1e-12) {
    // Pure pursuit's 2 sin(alpha) / dist with alpha = atan2(dy, dx) - theta, without atan2 or a
    // square root: dist sin(alpha) is the cross product of the heading and the vector to the
    // target (sin is periodic, so alpha needs no wrapping).
    const double curvature = 2.0 * (c * dy - sn * dx) / dist2;
    b.lane_keeping_yaw_rate = std::clamp(v * curvature, -ap.yaw_rate_max_rps, ap.yaw_rate_max_rps);
  }
  return b;
}

namespace {
/// How far below the free-road term a stop-line or car-following bound must be to be named.
constexpr double kExplainMargin_mps2 = 0.05;
}  // namespace

Explanation explain(const ActionBounds& b, double accel, double offset) {
  Explanation e;
  e.accel = static_cast<float>(accel);
  const auto set = [&](BoundKind kind, double bound, int other, double at) {
    e.kind = kind;
    e.bound = static_cast<float>(bound);
    e.other = static_cast<std::int16_t>(other);
    e.at_s = static_cast<float>(at);
  };
  const double hi = b.range.max, lo = b.range.min;
  if (!b.has_route) {
    set(BoundKind::free, hi, -1, kNaN);
    return e;
  }
  // Raised to the lower bound: a passing-before order (or the vehicle's braking limit).
  if (lo > hi - offset && lo <= hi) {
    if (b.conflict_min == lo) set(BoundKind::conflict_before, lo, b.conflict_min_other, b.conflict_min_at);
    else set(BoundKind::vehicle_dynamics, lo, -1, kNaN);
    return e;
  }
  // The IDM laws towards a stop line and behind a leader contain the free-road term, so they are
  // never above it: they are named only where they lower the bound noticeably below it (a leader
  // 100 m ahead does not explain anything).
  const bool below_free = hi < b.speed_limit - kExplainMargin_mps2;
  if (b.stop == hi && below_free) set(BoundKind::stop_line, hi, -1, b.stop_at);
  else if (b.conflict_max == hi) set(BoundKind::conflict_after, hi, b.conflict_max_other, b.conflict_max_at);
  else if (b.preceding == hi && below_free) set(BoundKind::preceding, hi, b.preceding_other, kNaN);
  else if (b.curvature == hi) set(BoundKind::curvature, hi, -1, b.curvature_at);
  else if (b.speed_limit == hi || !below_free)
    set(b.speed_limit_ahead || b.speed_limit < 0.0 ? BoundKind::speed_limit : BoundKind::free, hi, -1, b.speed_limit_at);
  else set(b.vehicle_max == hi ? BoundKind::free : BoundKind::vehicle_dynamics, hi, -1, kNaN);
  return e;
}

}  // namespace interplay::kernels
