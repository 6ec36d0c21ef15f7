#include "interplay/kernels/propagate.hpp"

#include "interplay/kernels/action_bounds.hpp"
#include "interplay/kernels/random_batch.hpp"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace interplay::kernels {

namespace {

double wrap(double a) {
  // Fast path: std::remainder is slow and returns its argument unchanged inside (-pi, pi).
  if (a > -std::numbers::pi && a < std::numbers::pi) return a;
  a = std::remainder(a, 2.0 * std::numbers::pi);
  return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}

constexpr std::size_t kGrain = 64;
constexpr unsigned kDraws = 6;  // normals per agent-particle update

}  // namespace

namespace {

// The one lookup behind profilePointAt, profileFrameAt and profilePositionAt: the segment at the
// clamped arc length, the fraction along it and its direction.
struct SegmentPoint {
  std::size_t i;
  double t, dx, dy;
};

SegmentPoint segmentPointAt(const RouteProfile& r, double s) {
  const double sc = std::clamp(s, 0.0, r.ps.back());
  const std::size_t i = profileSegmentAt(r, sc);
  const double len = r.ps[i + 1] - r.ps[i];
  return {i, len > 0.0 ? (sc - r.ps[i]) / len : 0.0, r.px[i + 1] - r.px[i], r.py[i + 1] - r.py[i]};
}

}  // namespace

ProfilePoint profilePointAt(const RouteProfile& r, double s) {
  const SegmentPoint p = segmentPointAt(r, s);
  return {r.px[p.i] + p.t * p.dx, r.py[p.i] + p.t * p.dy, std::atan2(p.dy, p.dx)};
}

ProfileFrame profileFrameAt(const RouteProfile& r, double s) {
  const SegmentPoint p = segmentPointAt(r, s);
  const double norm = std::sqrt(p.dx * p.dx + p.dy * p.dy);
  return {r.px[p.i] + p.t * p.dx, r.py[p.i] + p.t * p.dy, norm > 0.0 ? p.dx / norm : 1.0, norm > 0.0 ? p.dy / norm : 0.0};
}

void profilePositionAt(const RouteProfile& r, double s, double& x, double& y) {
  const SegmentPoint p = segmentPointAt(r, s);
  x = r.px[p.i] + p.t * p.dx;
  y = r.py[p.i] + p.t * p.dy;
}

double profileProject(const RouteProfile& r, double x, double y, double s_lo, double s_hi) {
  // One binary search; then the segments up to the one holding s_hi (segmentAt(s_hi) is the last
  // segment whose start is <= s_hi, clamped to the last segment).
  const std::size_t i0 = profileSegmentAt(r, s_lo), last = r.ps.size() - 2;
  const bool indexed = r.inv_len2.size() == last + 1;
  double best_d2 = kInf, best_s = r.ps[i0];
  for (std::size_t i = i0; i <= last && (i == i0 || r.ps[i] <= s_hi); ++i) {
    const double ax = r.px[i], ay = r.py[i];
    const double dx = r.px[i + 1] - ax, dy = r.py[i + 1] - ay;
    const double dot = (x - ax) * dx + (y - ay) * dy;
    double t = 0.0;
    if (indexed) {
      t = std::clamp(dot * r.inv_len2[i], 0.0, 1.0);
    } else {
      const double len2 = dx * dx + dy * dy;
      t = len2 > 0.0 ? std::clamp(dot / len2, 0.0, 1.0) : 0.0;
    }
    const double qx = ax + t * dx - x, qy = ay + t * dy - y;
    const double d2 = qx * qx + qy * qy;
    if (d2 < best_d2) {
      best_d2 = d2;
      best_s = r.ps[i] + t * (r.ps[i + 1] - r.ps[i]);
    }
  }
  return best_s;
}

void propagate(const ParticleStore& in, ParticleStore& out, const SceneTables& tables, const PropagateParams& p) {
  const std::size_t N = in.particles(), K = in.agents();
  const ActionParams& ap = p.action;
  const double offset = ap.sampling_sigma_factor * ap.sigma_accel_mps2;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, N, kGrain), [&](const tbb::blocked_range<std::size_t>& range) {
    // The six normals of every update of this range, drawn for all its particles at once per
    // agent (vectorised; random_batch.hpp): z[d][n - n0] is draw d of particle n, in the order
    // acceleration, yaw rate, then the process noise of x, y, theta, v.
    alignas(64) float z[kDraws][kGrain];
    for (std::size_t n0 = range.begin(); n0 < range.end(); n0 += kGrain) {
      const std::size_t n1 = std::min(range.end(), n0 + kGrain);
      for (std::size_t n = n0; n != n1; ++n) out.log_weight[n] = in.log_weight[n];
      for (std::size_t i = 0; i < K; ++i) {
        if (!tables.active[i]) {
          for (std::size_t n = n0; n != n1; ++n) {
            const std::size_t idx = in.at(i, n);
            out.route[idx] = in.route[idx];
            out.maneuver[idx] = in.maneuver[idx];
            in.copyEntryTo(out, idx, idx);
          }
          continue;
        }
        const DrawKey key{p.seed, RandomPurpose::Propagate, p.step, static_cast<std::uint32_t>(i)};
        normalBatch(key, static_cast<std::uint32_t>(n0), static_cast<std::uint32_t>(n1 - n0), kDraws, &z[0][0], kGrain);
        for (std::size_t n = n0; n != n1; ++n) {
          const std::size_t idx = in.at(i, n), l = n - n0;
          out.route[idx] = in.route[idx];
          out.maneuver[idx] = in.maneuver[idx];
          const std::uint16_t k = in.route[idx];
          double a = 0.0, yaw = 0.0;
          const Kinematics here{in.x[idx], in.y[idx], in.theta[idx], in.v[idx]};
          Kinematics moved;
          if (k == ParticleStore::kNoRoute) {
            out.influence[idx] = 0;
            a = std::clamp(ap.sigma_accel_mps2 * z[0][l], ap.accel_min_mps2, ap.accel_max_mps2);
            yaw = in.yaw_rate[idx] + ap.sigma_yaw_rate_rps * z[1][l];
            moved = integrate(here, a, yaw, ap.dt_s);
          } else {
            const ActionBounds b = actionBounds(in, tables, p, i, n);
            const double mean = meanAccelerationWithOffset(b.range, offset, ap);
            out.influence[idx] = static_cast<std::uint8_t>(explain(b, mean, offset).kind);
            a = std::clamp(mean + ap.sigma_accel_mps2 * z[0][l], ap.accel_min_mps2, ap.accel_max_mps2);
            yaw = b.lane_keeping_yaw_rate + ap.sigma_yaw_rate_rps * z[1][l];
            moved = integrateTurned(here, b.heading_cos, b.heading_sin, a, yaw, ap.dt_s);
          }
          const double nx = moved.x + p.noise.x * z[2][l];
          const double ny = moved.y + p.noise.y * z[3][l];
          const double nth = wrap(moved.theta + p.noise.theta * z[4][l]);
          const double nv = std::max(0.0, moved.v + p.noise.v * z[5][l]);
          out.x[idx] = nx;
          out.y[idx] = ny;
          out.theta[idx] = nth;
          out.v[idx] = nv;
          out.accel[idx] = a;
          out.yaw_rate[idx] = yaw;
          if (k != ParticleStore::kNoRoute) {
            const RouteProfile& r = tables.route(i, k);
            const double s = in.route_s[idx];
            const double mx = nx - in.x[idx], my = ny - in.y[idx];
            const double moved_m = std::sqrt(mx * mx + my * my);
            out.route_s[idx] = profileProject(r, nx, ny, s - moved_m - 2.0, s + moved_m + 2.0);
          } else {
            out.route_s[idx] = 0.0;
          }
        }
      }
    }
  });
}

}  // namespace interplay::kernels
