// The scene filter's particles drawn from measurements: new agents, lost agents, re-injection
// (scene_filter_impl.hpp).

#include "scene_filter_impl.hpp"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace interplay {

namespace {

constexpr double kReinitMahalanobis2 = 100.0;  // every particle 10 sigma away: the agent is lost

}  // namespace

// Draws agent a's state in particle n around its measurement, with a uniform route and uniform
// passing orders (consistent with the other agents' orders about it).
void SceneFilter::Impl::initialiseParticle(const AgentTrack& a, std::size_t n, RandomPurpose purpose) {
  RandomStream rng(cfg.seed, purpose, step, static_cast<std::uint32_t>(a.slot), static_cast<std::uint32_t>(n));
  const std::size_t idx = store.at(a.slot, n);
  const StateSigma& s0 = cfg.initial_noise;
  store.x[idx] = a.z.x + rng.normal(0.0, s0.x_m);
  store.y[idx] = a.z.y + rng.normal(0.0, s0.y_m);
  store.theta[idx] = wrapAngle(a.z.theta + rng.normal(0.0, s0.theta_rad));
  store.v[idx] = std::max(0.0, a.z.v + rng.normal(0.0, s0.v_mps));
  store.accel[idx] = 0.0;
  store.yaw_rate[idx] = 0.0;
  if (a.routes.empty()) {
    store.route[idx] = ParticleStore::kNoRoute;
    store.route_s[idx] = 0.0;
  } else {
    const auto k = static_cast<std::uint16_t>(rng.below(static_cast<std::uint32_t>(a.routes.size())));
    store.route[idx] = k;
    store.route_s[idx] = a.routes[k].path.project({store.x[idx], store.y[idx]}).s_m;
  }
  ManeuverBits bits = 0;
  for (const AgentTrack& b : agents) {
    if (((a.relevant_any >> b.slot) & 1u) == 0) continue;
    bool before = rng.uniform() < 0.5;
    if (((b.relevant_any >> a.slot) & 1u) != 0 && b.initialised)
      before = ((store.maneuver[store.at(b.slot, n)] >> a.slot) & 1u) == 0;
    if (before) bits |= ManeuverBits{1} << b.slot;
  }
  store.maneuver[idx] = bits;
}

void SceneFilter::Impl::initialiseAgent(AgentTrack& a, RandomPurpose purpose) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, N(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t n = r.begin(); n != r.end(); ++n) initialiseParticle(a, n, purpose);
  });
  a.initialised = true;
}

// An agent whose every particle is far from its measurement (Mahalanobis^2 > 100) is lost:
// its particles are re-drawn from the measurement, and this is counted.
void SceneFilter::Impl::reinitialiseLostAgents(const std::vector<kernels::AgentMeasurement>& z) {
  const StateSigma& r = cfg.measurement_noise;
  for (AgentTrack& a : agents) {
    if (!z[a.slot].present) continue;
    double best = kernels::kInf;
    for (std::size_t n = 0; n < N(); ++n) {
      const std::size_t idx = store.at(a.slot, n);
      const double dx = (store.x[idx] - a.z.x) / r.x_m, dy = (store.y[idx] - a.z.y) / r.y_m;
      const double dt = wrapAngle(store.theta[idx] - a.z.theta) / r.theta_rad, dv = (store.v[idx] - a.z.v) / r.v_mps;
      const double d2 = dx * dx + dy * dy + dt * dt + dv * dv;
      best = std::min(best, std::isfinite(d2) ? d2 : kernels::kInf);
    }
    if (best > kReinitMahalanobis2) {
      initialiseAgent(a, RandomPurpose::Reinject);
      ++diag.agent_reinitialisations;
      diag.notes.push_back(idText(a.id) + " re-initialised from its measurement: no particle was within 10 sigma");
    }
  }
}

void SceneFilter::Impl::reinject(double t_s) {
  if (cfg.reinjection_probability <= 0.0) return;
  std::size_t count = 0;
  for (std::size_t n = 0; n < N(); ++n) {
    RandomStream rng(cfg.seed, RandomPurpose::Reinject, step, 0xffffffffu, static_cast<std::uint32_t>(n));
    if (rng.uniform() >= cfg.reinjection_probability) continue;
    ++count;
    for (const AgentTrack& a : agents)
      if (a.last_seen_s == t_s) initialiseParticle(a, n, RandomPurpose::Reinject);
  }
  diag.reinjected = count;
}

}  // namespace interplay
