// The scene filter's maneuver hypotheses: which passing orders each agent negotiates, and the
// orders drawn for new ones, consistent per pair (s_m) (scene_filter_impl.hpp).

#include "scene_filter_impl.hpp"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>

namespace interplay {

namespace {

constexpr std::uint32_t kManeuverStream = 64;  // added to the slot: maneuver draws use their own streams

}  // namespace

// Which agents each agent negotiates a passing order with, per route (measured positions decide
// which conflict areas are already passed).
void SceneFilter::Impl::updateRelevance() {
  // Measured arc length (rear) of every agent on each of its routes, projected once per step.
  std::vector<std::vector<double>> rear(agents.size());
  for (std::size_t q = 0; q < agents.size(); ++q)
    for (const Route& r : agents[q].routes)
      rear[q].push_back(r.path.project({agents[q].z.x, agents[q].z.y}).s_m - 0.5 * agents[q].z.length_m);
  const double horizon = cfg.maneuver_horizon_s;
  for (std::size_t qa = 0; qa < agents.size(); ++qa) {
    AgentTrack& a = agents[qa];
    a.relevant.assign(a.routes.size(), 0);
    if (!cfg.maneuvers || !cfg.action.interactions) continue;
    for (std::size_t k = 0; k < a.routes.size(); ++k) {
      for (std::size_t qb = 0; qb < agents.size(); ++qb) {
        const AgentTrack& b = agents[qb];
        if (qa == qb || b.routes.empty()) continue;
        bool rel = false;
        for (std::size_t kj = 0; kj < b.routes.size() && !rel; ++kj) {
          const kernels::PairSlice& slice = tables.pair(a.slot, k, b.slot, kj);
          for (std::uint32_t c = 0; c < slice.conflict_count && !rel; ++c) {
            const kernels::ConflictEntry& e = tables.conflicts[slice.conflict_begin + c];
            rel = !e.own_priority && rear[qa][k] < e.own_exit && rear[qb][kj] < e.other_exit;
            if (rel && horizon > 0.0) {
              const double front_a = rear[qa][k] + a.z.length_m, front_b = rear[qb][kj] + b.z.length_m;
              rel = (e.own_entry - front_a) <= horizon * std::max(a.z.v, 1.0) &&
                    (e.other_entry - front_b) <= horizon * std::max(b.z.v, 1.0);
            }
          }
        }
        if (rel) a.relevant[k] |= ManeuverBits{1} << b.slot;
      }
    }
  }
}

// s_m: bits that became relevant are drawn uniformly, unless the other agent already holds the
// opposite order about this one (a pair's orders never contradict each other).
void SceneFilter::Impl::sampleNewManeuverBits(const std::vector<ManeuverBits>& before_any) {
  std::vector<ManeuverBits> fresh(slot_used.size(), 0), known(slot_used.size(), 0);
  std::vector<std::uint8_t> ready(slot_used.size(), 0);
  for (AgentTrack& a : agents) {
    a.relevant_any = 0;
    for (ManeuverBits r : a.relevant) a.relevant_any |= r;
    // Agents entering this step draw their orders when they are initialised.
    if (!a.initialised) continue;
    ready[a.slot] = 1;
    fresh[a.slot] = a.relevant_any & ~before_any[a.slot];
    known[a.slot] = before_any[a.slot];
  }
  const std::size_t K = slot_used.size();
  bool any = false;
  for (ManeuverBits f : fresh) any = any || f != 0;
  if (!any) return;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, N(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t n = r.begin(); n != r.end(); ++n) {
      for (std::size_t i = 0; i < K; ++i) {
        if (fresh[i] == 0) continue;
        RandomStream rng(cfg.seed, RandomPurpose::Hypotheses, step, static_cast<std::uint32_t>(kManeuverStream + i),
                         static_cast<std::uint32_t>(n));
        ManeuverBits& bits = store.maneuver[store.at(i, n)];
        for (std::size_t j = 0; j < K; ++j) {
          if (((fresh[i] >> j) & 1u) == 0) continue;
          const bool coin = rng.uniform() < 0.5;
          const bool j_knows_i =
              ready[j] && (((known[j] >> i) & 1u) != 0 || (((fresh[j] >> i) & 1u) != 0 && j < i));
          bool before = coin;
          if (j_knows_i) before = ((store.maneuver[store.at(j, n)] >> i) & 1u) == 0;
          if (before) bits |= ManeuverBits{1} << j;
          else bits &= ~(ManeuverBits{1} << j);
        }
      }
    }
  });
}

}  // namespace interplay
