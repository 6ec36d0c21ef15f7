#include "interplay/kernels/rollout.hpp"

#include "interplay/kernels/action_bounds.hpp"

#include <cmath>
#include <numbers>

namespace interplay::kernels {

RolloutResult rollout(const ParticleStore& start, ParticleStore& scratch, const SceneTables& tables,
                      const PropagateParams& params, std::size_t steps, std::span<const FixedPlan> fixed) {
  const std::size_t K = start.agents();
  RolloutResult out;
  out.steps = steps;
  out.states.resize(K * steps);
  out.left_route.assign(K, 0);
  ParticleStore cur = start;  // one particle: a small copy
  const ActionParams& ap = params.action;
  ActionParams mean_params = ap;
  mean_params.sigma_accel_mps2 = ap.rollout_sigma_factor * ap.sigma_accel_mps2;
  for (std::size_t k = 1; k <= steps; ++k) {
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
        const ActionBounds b = actionBounds(cur, tables, params, i, 0);
        a = meanAcceleration(b.range, mean_params);
        yaw = b.lane_keeping_yaw_rate;
        next = integrate({cur.x[q], cur.y[q], cur.theta[q], cur.v[q]}, a, yaw, ap.dt_s);
      }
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
