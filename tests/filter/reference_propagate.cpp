#include "reference_propagate.hpp"

#include "interplay/kernels/random_batch.hpp"
#include "interplay/routing/route_relations.hpp"

#include <algorithm>
#include <cmath>

namespace interplay::test {

using namespace interplay::kernels;

kernels::ActionBounds referenceBounds(const ParticleStore& in, const ReferenceScene& scene, const PropagateParams& p,
                                      std::size_t i, std::size_t n) {
  const ActionParams& ap = p.action;
  ActionBounds b;
  b.vehicle_max = ap.accel_max_mps2;
  const std::size_t idx = in.at(i, n);
  if (in.route[idx] == ParticleStore::kNoRoute) {
    b.range = {ap.accel_min_mps2, ap.accel_max_mps2};
    return b;
  }
  const Map& map = *scene.map;
  const Route& r = scene.routes[i][in.route[idx]];
  const double v = in.v[idx], s = in.route_s[idx], half = 0.5 * scene.length_m[i];
  // The desired speed is the limit scaled by the drivers' factor, everywhere the limit is used.
  const double v_lim = r.speedLimitAt(map, s) * ap.desired_speed_factor;
  b.speed_limit = idmAcceleration(v, v_lim, kInf, 0.0, ap);
  for (std::size_t k = 0; k < r.lanes.size(); ++k) {
    const double lim = map.lane(r.lanes[k]).speed_limit_mps * ap.desired_speed_factor;
    if (r.lane_start_s_m[k] > s + half && lim < v_lim)
      b.speed_limit = std::min(b.speed_limit, reachSpeedAtDistance(v, lim, r.lane_start_s_m[k] - s - half, ap));
  }
  double v_max = 0.0;
  for (LaneIndex l : r.lanes) v_max = std::max(v_max, map.lane(l).speed_limit_mps * ap.desired_speed_factor);
  for (double x = 0.0; x <= r.length(); x += 1.0) {
    if (x < s) continue;
    const double lo = std::max(0.0, x - 0.5 * ap.curvature_window_m), hi = std::min(r.length(), x + 0.5 * ap.curvature_window_m);
    const double kappa = std::abs(wrapAngle(r.path.headingAt(hi) - r.path.headingAt(lo))) / (hi - lo);
    const double v_rho = curvatureSpeed(kappa, ap);
    if (v_rho < v_max) b.curvature = std::min(b.curvature, reachSpeedAtDistance(v, v_rho, x - s, ap));
  }
  if (ap.curve_brake_max_mps2 > 0.0) b.curvature = std::max(b.curvature, -ap.curve_brake_max_mps2);
  for (const RouteStop& st : r.stops) {
    const double d = st.s_m - s - half;
    if (st.must_stop && d > ap.stopped_distance_m) {
      // The stop line's own headway, when set (slowly: a copy of the parameters with T_d replaced).
      ActionParams stop_ap = ap;
      if (ap.stop_line_time_headway_s >= 0.0) stop_ap.idm_time_headway_s = ap.stop_line_time_headway_s;
      b.stop = std::min(b.stop, idmAcceleration(v, v_lim, d, 0.0, stop_ap));
    }
  }
  if (ap.interactions) {
    double gap_min = kInf, v_lead = 0.0;
    for (std::size_t j = 0; j < scene.routes.size(); ++j) {
      const std::size_t jdx = in.at(j, n);
      if (j == i || !scene.active[j] || in.route[jdx] == ParticleStore::kNoRoute) continue;
      const Route& rj = scene.routes[j][in.route[jdx]];
      const RouteRelation rel = relateRoutes(map, r, rj);
      const double sj = in.route_s[jdx], vj = in.v[jdx], half_j = 0.5 * scene.length_m[j];
      for (const RoutePart& part : rel.parts) {
        if (part.kind != RelationKind::Identical) continue;
        if (sj < part.b_begin_s_m || sj > part.b_begin_s_m + (part.a_end_s_m - part.a_begin_s_m)) continue;
        const double own = part.a_begin_s_m + sj - part.b_begin_s_m;
        if (own > s && own - s - half - half_j < gap_min) {
          gap_min = own - s - half - half_j;
          v_lead = vj;
        }
      }
      for (const ConflictArea& c : rel.conflicts) {
        if (c.priority == ConflictPriority::A) continue;
        // The other (B) has right of way: the yield gap, where one is set.
        const double gap =
            c.priority == ConflictPriority::B && ap.yield_time_gap_s >= 0.0 ? ap.yield_time_gap_s : ap.conflict_time_gap_s;
        const double d_exit = c.a_exit_s_m - (s - half), d_exit_j = c.b_exit_s_m - (sj - half_j);
        if (d_exit <= 0.0) continue;
        const double d_entry = c.a_entry_s_m - (s + half), d_entry_j = c.b_entry_s_m - (sj + half_j);
        bool before;
        if (p.maneuvers) before = ((in.maneuver[idx] >> j) & 1u) != 0;
        else if (c.priority == ConflictPriority::B) before = false;
        else before = std::max(d_entry, 0.0) / std::max(v, 0.1) < std::max(d_entry_j, 0.0) / std::max(vj, 0.1);
        if (d_exit_j <= 0.0 && (before || d_exit_j <= -vj * gap)) continue;
        if (before) {
          b.conflict_min = std::max(b.conflict_min, passBeforeBound(v, d_exit, vj, d_entry_j, gap, ap));
        } else {
          double stop = c.a_entry_s_m;
          for (const RouteStop& st : r.stops)
            if (st.s_m <= c.a_entry_s_m + 0.5 && st.s_m >= c.a_entry_s_m - 15.0) stop = std::min(st.s_m, c.a_entry_s_m);
          // A merge with merge_following: the other, once ahead at the merge point, is a leader.
          const double merge_gap = (c.a_exit_s_m - (s + half)) - (c.b_exit_s_m - (sj - half_j));
          if (c.kind == RelationKind::Merging && ap.merge_following && merge_gap > 0.0)
            b.conflict_max = std::min(b.conflict_max, idmAcceleration(v, v_lim, merge_gap, vj, ap));
          else
            b.conflict_max = std::min(b.conflict_max,
                                      passAfterBound(v, d_entry, std::min(stop - s - half, d_entry), vj, d_exit_j, gap));
        }
      }
    }
    if (gap_min < kInf) b.preceding = idmAcceleration(v, v_lim, gap_min, v_lead, ap);
  }
  b.range.max = std::min({b.vehicle_max, b.speed_limit, b.preceding, b.curvature, b.stop, b.conflict_max});
  b.range.min = std::max(ap.accel_min_mps2, b.conflict_min);
  const double lookahead = std::max(ap.lookahead_min_m, v * ap.lookahead_time_s);
  Vec2 target = r.path.pointAt(s + lookahead);
  if (ap.lateral_offset_time_s > 0.0) {
    // The signed offset from the centreline (left positive), decayed over the look-ahead's time,
    // shifts the target along the centreline's left normal there.
    const Vec2 here = r.path.pointAt(s);
    const double h = r.path.headingAt(s), h_ahead = r.path.headingAt(s + lookahead);
    const Vec2 rel = Vec2(in.x[idx], in.y[idx]) - here;
    const double offset = -rel.x() * std::sin(h) + rel.y() * std::cos(h);
    const double kept = offset * std::exp(-(lookahead / std::max(v, 0.5)) / ap.lateral_offset_time_s);
    target += kept * Vec2(-std::sin(h_ahead), std::cos(h_ahead));
  }
  const Vec2 to = target - Vec2(in.x[idx], in.y[idx]);
  if (to.norm() > 1e-6) {
    const double alpha = wrapAngle(std::atan2(to.y(), to.x()) - in.theta[idx]);
    b.lane_keeping_yaw_rate = std::clamp(v * 2.0 * std::sin(alpha) / to.norm(), -ap.yaw_rate_max_rps, ap.yaw_rate_max_rps);
  }
  return b;
}

void referencePropagate(const ParticleStore& in, ParticleStore& out, const ReferenceScene& scene, const PropagateParams& p) {
  const ActionParams& ap = p.action;
  for (std::size_t n = 0; n < in.particles(); ++n) {
    out.log_weight[n] = in.log_weight[n];
    for (std::size_t i = 0; i < in.agents(); ++i) {
      const std::size_t idx = in.at(i, n);
      out.route[idx] = in.route[idx];
      out.maneuver[idx] = in.maneuver[idx];
      if (!scene.active[i]) {
        in.copyEntryTo(out, idx, idx);
        continue;
      }
      // The same six draws as the kernel (the batched normals of this one particle, drawn alone).
      float z[6];
      normalBatch(DrawKey{p.seed, RandomPurpose::Propagate, p.step, static_cast<std::uint32_t>(i)},
                  static_cast<std::uint32_t>(n), 1, 6, z, 1);
      double a, yaw;
      if (in.route[idx] == ParticleStore::kNoRoute) {
        a = ap.sigma_accel_mps2 * z[0];
        yaw = in.yaw_rate[idx] + ap.sigma_yaw_rate_rps * z[1];
      } else {
        const ActionBounds b = referenceBounds(in, scene, p, i, n);
        ActionParams sampling = ap;
        sampling.sigma_accel_mps2 = ap.sampling_sigma_factor * ap.sigma_accel_mps2;
        a = meanAcceleration(b.range, sampling) + ap.sigma_accel_mps2 * z[0];
        yaw = b.lane_keeping_yaw_rate + ap.sigma_yaw_rate_rps * z[1];
      }
      a = std::clamp(a, ap.accel_min_mps2, ap.accel_max_mps2);
      const Kinematics k = integrate({in.x[idx], in.y[idx], in.theta[idx], in.v[idx]}, a, yaw, ap.dt_s);
      out.x[idx] = k.x + p.noise.x * z[2];
      out.y[idx] = k.y + p.noise.y * z[3];
      out.theta[idx] = wrapAngle(k.theta + p.noise.theta * z[4]);
      out.v[idx] = std::max(0.0, k.v + p.noise.v * z[5]);
      out.accel[idx] = a;
      out.yaw_rate[idx] = yaw;
      out.route_s[idx] = in.route[idx] == ParticleStore::kNoRoute
                             ? 0.0
                             : scene.routes[i][in.route[idx]].path.project({out.x[idx], out.y[idx]}).s_m;
    }
  }
}

}  // namespace interplay::test
