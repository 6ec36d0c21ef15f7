#include "interplay/kernels/rollout.hpp"

#include "interplay/kernels/action_bounds.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <string>

namespace interplay::kernels {

RolloutResult rollout(const ParticleStore& start, ParticleStore& scratch, const SceneTables& tables,
                      const PropagateParams& params, std::size_t steps, std::span<const FixedPlan> fixed) {
  ParticleStore cur = start;  // one particle: a small copy
  return rolloutFrom(cur, scratch, tables, params, steps, fixed);
}

RolloutResult rolloutFrom(ParticleStore& cur, ParticleStore& scratch, const SceneTables& tables,
                          const PropagateParams& params, std::size_t steps, std::span<const FixedPlan> fixed) {
  const std::size_t K = cur.agents();
  if (K > kMaxAgents)
    throw std::invalid_argument("rollout: " + std::to_string(K) + " agents, at most " + std::to_string(kMaxAgents));
  RolloutResult out;
  out.steps = steps;
  out.states.resize(K * steps);
  out.left_route.assign(K, 0);
  out.explanation.assign(K * steps, Explanation{});
  const ActionParams& ap = params.action;
  const double offset = ap.rollout_sigma_factor * ap.sigma_accel_mps2;
  // The agents' action at the start, towards which nothing relaxes: it fades out.
  std::array<double, kMaxAgents> start_accel{}, start_yaw{};
  // Each agent's heading cosine and sine, carried from one step's integrateTurned to the next
  // step's lane keeping (a rotation per step, no sincos); valid[i] = 0: from the heading.
  std::array<double, kMaxAgents> heading_cos{}, heading_sin{};
  std::array<std::uint8_t, kMaxAgents> valid{};
  for (std::size_t i = 0; i < K; ++i) {
    const double a0 = cur.accel[cur.at(i, 0)], w0 = cur.yaw_rate[cur.at(i, 0)];
    start_accel[i] = std::isfinite(a0) ? std::clamp(a0, ap.accel_min_mps2, ap.accel_max_mps2) : 0.0;
    start_yaw[i] = std::isfinite(w0) ? std::clamp(w0, -ap.yaw_rate_max_rps, ap.yaw_rate_max_rps) : 0.0;
  }
  for (std::size_t k = 1; k <= steps; ++k) {
    const double t = static_cast<double>(k - 1) * ap.dt_s;
    const double keep_a = ap.rollout_accel_relax_s > 0.0 ? std::exp(-t / ap.rollout_accel_relax_s) : 0.0;
    const double keep_w = ap.rollout_yaw_relax_s > 0.0 ? std::exp(-t / ap.rollout_yaw_relax_s) : 0.0;
    for (std::size_t i = 0; i < K; ++i) {
      const std::size_t q = cur.at(i, 0);
      cur.copyEntryTo(scratch, q, q);
      if (!tables.active[i]) continue;
      const FixedPlan* plan = nullptr;
      for (const FixedPlan& f : fixed)
        if (f.slot == i) plan = &f;
      Kinematics next;
      double a = 0.0, yaw = 0.0;
      if (plan != nullptr && !plan->states.empty()) {
        next = plan->states[std::min(k, plan->states.size()) - 1];
      } else if (cur.route[q] == ParticleStore::kNoRoute) {
        next = integrate({cur.x[q], cur.y[q], cur.theta[q], cur.v[q]}, 0.0, 0.0, ap.dt_s);
      } else {
        if (valid[i] == 0) {
          heading_cos[i] = std::cos(cur.theta[q]);
          heading_sin[i] = std::sin(cur.theta[q]);
        }
        const ActionBounds b = actionBounds(cur, tables, params, i, 0, heading_cos[i], heading_sin[i]);
        const double model_a = meanAccelerationWithOffset(b.range, offset, ap);
        a = keep_a > 0.0 ? model_a + keep_a * (start_accel[i] - model_a) : model_a;
        yaw = keep_w > 0.0 ? b.lane_keeping_yaw_rate + keep_w * (start_yaw[i] - b.lane_keeping_yaw_rate)
                           : b.lane_keeping_yaw_rate;
        out.explanation[i * steps + k - 1] = explain(b, a, offset);
        next = integrateTurned({cur.x[q], cur.y[q], cur.theta[q], cur.v[q]}, b.heading_cos, b.heading_sin, a, yaw,
                               ap.dt_s, heading_cos[i], heading_sin[i]);
        valid[i] = 1;
      }
      if (plan != nullptr || cur.route[q] == ParticleStore::kNoRoute) valid[i] = 0;
      scratch.x[q] = next.x;
      scratch.y[q] = next.y;
      // std::remainder is slow and leaves (-pi, pi) unchanged.
      scratch.theta[q] = std::abs(next.theta) < std::numbers::pi ? next.theta : std::remainder(next.theta, 2.0 * std::numbers::pi);
      scratch.v[q] = std::max(0.0, next.v);
      scratch.accel[q] = a;
      scratch.yaw_rate[q] = yaw;
      if (cur.route[q] != ParticleStore::kNoRoute) {
        const RouteProfile& r = tables.route(i, cur.route[q]);
        const double s = cur.route_s[q];
        const double mx = next.x - cur.x[q], my = next.y - cur.y[q];
        const double moved = std::sqrt(mx * mx + my * my);
        const double s_new = profileProject(r, next.x, next.y, s - moved - 2.0, s + moved + 2.0);
        scratch.route_s[q] = s_new;
        if (s_new >= r.length - 1e-6 && plan == nullptr) {
          scratch.route[q] = ParticleStore::kNoRoute;
          out.left_route[i] = 1;
        }
      }
      out.states[i * steps + k - 1] = {scratch.x[q], scratch.y[q], scratch.theta[q], scratch.v[q]};
    }
    std::swap(cur, scratch);
  }
  return out;
}

}  // namespace interplay::kernels
