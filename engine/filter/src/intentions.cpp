// The scene filter's intentions: the joint P(R, M) (eq. 1), the marginals per agent, and the
// combinations with their weighted mean states (scene_filter_impl.hpp).

#include "scene_filter_impl.hpp"

#include "interplay/kernels/action_bounds.hpp"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <unordered_map>

namespace interplay {

namespace {

struct PairHash {
  std::size_t operator()(const std::pair<ManeuverBits, ManeuverBits>& p) const {
    return std::hash<ManeuverBits>{}(p.first * 0x9e3779b97f4a7c15ull ^ (p.second + 0x7f4a7c15ull));
  }
};

}  // namespace

std::vector<PassingOrder> SceneFilter::Impl::orders(ManeuverBits mask, ManeuverBits bits) const {
  std::vector<PassingOrder> out;
  for (const AgentTrack& b : agents)
    if ((mask >> b.slot) & 1u) out.push_back({b.id, ((bits >> b.slot) & 1u) != 0});
  return out;
}

static_assert(kernels::kBoundKinds == kInfluenceCount &&
                  static_cast<int>(kernels::BoundKind::conflict_before) == static_cast<int>(Influence::conflict_before) &&
                  static_cast<int>(kernels::BoundKind::curvature) == static_cast<int>(Influence::curvature),
              "kernels::BoundKind mirrors interplay::Influence");

void SceneFilter::Impl::computeIntentions() {
  // Element-wise work and per-agent marginals run in parallel; every sum still runs over the
  // particles in index order, so the results do not depend on the thread count.
  intentions.assign(agents.size(), AgentIntention{});
  // The store's own particle count, not the configured N: before the first agent (or after a
  // particle-count change made while no agent was tracked) the store is not yet sized for N, and an
  // update without measurements still computes (empty) intentions (found by fuzz_c_api).
  const std::size_t P = store.particles();
  joint_w.resize(P);
  std::vector<double>& w = joint_w;
  joint_source = &store;
  cos_theta.resize(store.theta.size());
  sin_theta.resize(store.theta.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, P, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t n = r.begin(); n != r.end(); ++n) {
      w[n] = std::exp(store.log_weight[n]);
      for (const AgentTrack& a : agents) {
        const std::size_t idx = store.at(a.slot, n);
        const double theta = store.theta[idx];  // one load: cos and sin become one sincos call
        cos_theta[idx] = std::cos(theta);
        sin_theta[idx] = std::sin(theta);
      }
    }
  });
  tbb::parallel_for(std::size_t{0}, agents.size(), [&](std::size_t qa) {
    const AgentTrack& a = agents[qa];
    AgentIntention& it = intentions[qa];
    it.id = a.id;
    it.on_map = a.on_map;
    std::vector<double> pr(a.routes.size(), 0.0);
    // Maneuver keys (mask, bits): a vector of sums with a hash index and a last-hit shortcut
    // instead of a tree map lookup per particle; then key order (as the map had) for the sort.
    std::vector<std::pair<std::pair<ManeuverBits, ManeuverBits>, double>> man;
    std::unordered_map<std::pair<ManeuverBits, ManeuverBits>, std::size_t, PairHash> man_index;
    std::size_t hit = 0;
    double sx = 0, sy = 0, sc = 0, ss = 0, sv = 0;
    std::array<double, kInfluenceCount> kind_w{}, kind_a{};
    for (std::size_t n = 0; n < P; ++n) {
      const std::size_t idx = store.at(a.slot, n);
      const std::size_t kind = std::min<std::size_t>(store.influence[idx], kInfluenceCount - 1);
      kind_w[kind] += w[n];
      kind_a[kind] += w[n] * store.accel[idx];
      const std::uint16_t k = store.route[idx];
      ManeuverBits mask = 0;
      if (k != ParticleStore::kNoRoute && k < pr.size()) {
        pr[k] += w[n];
        mask = k < a.relevant.size() ? a.relevant[k] : 0;  // relevance is set after the routes change
      }
      const std::pair<ManeuverBits, ManeuverBits> mkey{mask, store.maneuver[idx] & mask};
      if (hit >= man.size() || man[hit].first != mkey) {
        const auto [it_index, fresh] = man_index.try_emplace(mkey, man.size());
        if (fresh) man.push_back({mkey, 0.0});
        hit = it_index->second;
      }
      man[hit].second += w[n];
      sx += w[n] * store.x[idx];
      sy += w[n] * store.y[idx];
      sc += w[n] * cos_theta[idx];
      ss += w[n] * sin_theta[idx];
      sv += w[n] * store.v[idx];
    }
    for (std::size_t k = 0; k < a.routes.size(); ++k) {
      RouteBelief rb;
      for (LaneIndex l : a.routes[k].lanes) rb.lanes.push_back(map->lane(l).id);
      rb.probability = pr[k];
      it.routes.push_back(std::move(rb));
    }
    std::sort(man.begin(), man.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    for (const auto& [key, p] : man) it.maneuvers.push_back({orders(key.first, key.second), p});
    std::sort(it.maneuvers.begin(), it.maneuvers.end(),
              [](const ManeuverBelief& x, const ManeuverBelief& y) { return x.probability > y.probability; });
    it.mean_x = sx;
    it.mean_y = sy;
    it.mean_theta = std::atan2(ss, sc);
    it.mean_v = sv;
    for (std::size_t kind = 0; kind < kInfluenceCount; ++kind)
      if (kind_w[kind] > 0.0)
        it.influences.push_back({static_cast<Influence>(kind), kind_w[kind], kind_a[kind] / kind_w[kind]});
    std::stable_sort(it.influences.begin(), it.influences.end(),
                     [](const InfluenceShare& x, const InfluenceShare& y) { return x.share > y.share; });
  });
  // The joint P(R, M) (eq. 1) and each combination's weighted moments. Particles are grouped by
  // their key (route, relevant mask, orders per agent) through a hash sort, not a map of vectors
  // (which allocated per combination: most of the step's time once K and N are large). Sums run
  // over each group's particles in index order and the groups are ordered by key, then stably by
  // probability, exactly as the map did, so the result is unchanged.
  const std::size_t A = agents.size(), W3 = 3 * A, n_total = P;
  joint_keys.resize(n_total * W3);
  joint_hash.resize(n_total);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_total, 1024), [&](const tbb::blocked_range<std::size_t>& range) {
  for (std::size_t n = range.begin(); n != range.end(); ++n) {
    std::uint64_t* key = &joint_keys[n * W3];
    std::uint64_t h = 0x9e3779b97f4a7c15ull;
    for (std::size_t q = 0; q < A; ++q) {
      const AgentTrack& a = agents[q];
      const std::size_t idx = store.at(a.slot, n);
      const std::uint16_t k = store.route[idx];
      const ManeuverBits mask = (k != ParticleStore::kNoRoute && k < a.relevant.size()) ? a.relevant[k] : 0;
      key[3 * q] = k;
      key[3 * q + 1] = mask;
      key[3 * q + 2] = store.maneuver[idx] & mask;
      for (std::size_t e = 0; e < 3; ++e) {
        h ^= key[3 * q + e] + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
        h *= 0xff51afd7ed558ccdull;
      }
    }
    joint_hash[n] = h;
  }
  });
  auto keyOf = [&](std::size_t n) { return std::span<const std::uint64_t>(&joint_keys[n * W3], W3); };
  auto sameKey = [&](std::size_t a, std::size_t b) {
    return std::equal(&joint_keys[a * W3], &joint_keys[a * W3] + W3, &joint_keys[b * W3]);
  };
  std::vector<std::uint32_t> by_hash(n_total);
  for (std::size_t n = 0; n < n_total; ++n) by_hash[n] = static_cast<std::uint32_t>(n);
  // A strict total order (hash, then index), so the parallel sort's result is the one order
  // whatever the threads do; serial, it was a tenth of a step at N = 100 000.
  tbb::parallel_sort(by_hash.begin(), by_hash.end(), [&](std::uint32_t a, std::uint32_t b) {
    return joint_hash[a] != joint_hash[b] ? joint_hash[a] < joint_hash[b] : a < b;
  });
  // Groups: particle lists (ascending), split within equal-hash runs by the full key.
  joint_members.clear();
  joint_group_begin.clear();
  std::vector<std::uint32_t> rest;
  for (std::size_t r0 = 0; r0 < n_total;) {
    std::size_t r1 = r0 + 1;
    while (r1 < n_total && joint_hash[by_hash[r1]] == joint_hash[by_hash[r0]]) ++r1;
    rest.assign(by_hash.begin() + static_cast<std::ptrdiff_t>(r0), by_hash.begin() + static_cast<std::ptrdiff_t>(r1));
    while (!rest.empty()) {
      const std::uint32_t lead = rest.front();
      joint_group_begin.push_back(static_cast<std::uint32_t>(joint_members.size()));
      std::size_t kept = 0;
      for (std::uint32_t n : rest) {
        if (sameKey(n, lead)) joint_members.push_back(n);
        else rest[kept++] = n;
      }
      rest.resize(kept);
    }
    r0 = r1;
  }
  const std::size_t G = joint_group_begin.size();
  joint_group_begin.push_back(static_cast<std::uint32_t>(joint_members.size()));
  // Probabilities of every group (in particle order); the moments only for the combinations
  // that are built (see buildCombination).
  joint_prob.assign(G, 0.0);
  tbb::parallel_for(std::size_t{0}, G, [&](std::size_t g) {
    double p = 0.0;
    for (std::uint32_t e = joint_group_begin[g]; e < joint_group_begin[g + 1]; ++e) p += w[joint_members[e]];
    joint_prob[g] = p;
  });
  // Key order (what the map iterated), then most probable first; ties keep the key order.
  joint_order.resize(G);
  for (std::size_t g = 0; g < G; ++g) joint_order[g] = static_cast<std::uint32_t>(g);
  // (Probability descending, then key: the same total order as a key sort followed by a stable
  // sort on probability, with the key compared only on ties. Groups have distinct keys, so the
  // order is strict and total, and the parallel sort gives it for any thread count.)
  tbb::parallel_sort(joint_order.begin(), joint_order.end(), [&](std::uint32_t a, std::uint32_t b) {
    if (joint_prob[a] != joint_prob[b]) return joint_prob[a] > joint_prob[b];
    const auto ka = keyOf(joint_members[joint_group_begin[a]]), kb = keyOf(joint_members[joint_group_begin[b]]);
    return std::lexicographical_compare(ka.begin(), ka.end(), kb.begin(), kb.end());
  });
  combinations_ready = false;
}

// One combination (R, M) and its state from group g.
void SceneFilter::Impl::buildCombination(std::uint32_t g, Combination* c, CombinationState& cs) const {
  constexpr std::size_t kS = 10;  // per agent: w, wx, wy, wcos, wsin, wv, ws, wx2, wy2, wv2
  const std::size_t A = agents.size(), W3 = 3 * A;
  const std::uint64_t* k = &joint_keys[joint_members[joint_group_begin[g]] * W3];
  // The weighted moments over the group's particles, in particle order.
  const ParticleStore& src = *joint_source;
  const std::vector<double>& w = joint_w;
  std::vector<double> moments(kS * A, 0.0);
  for (std::uint32_t e = joint_group_begin[g]; e < joint_group_begin[g + 1]; ++e) {
    const std::size_t n = joint_members[e];
    for (std::size_t q = 0; q < A; ++q) {
      const std::size_t idx = src.at(agents[q].slot, n);
      double* m = &moments[kS * q];
      const double x = src.x[idx], y = src.y[idx], v = src.v[idx];
      m[0] += w[n];
      m[1] += w[n] * x;
      m[2] += w[n] * y;
      m[3] += w[n] * cos_theta[idx];
      m[4] += w[n] * sin_theta[idx];
      m[5] += w[n] * v;
      m[6] += w[n] * src.route_s[idx];
      m[7] += w[n] * x * x;
      m[8] += w[n] * y * y;
      m[9] += w[n] * v * v;
    }
  }
  const double* sums = moments.data();
  cs.probability = joint_prob[g];
  if (c != nullptr) c->probability = joint_prob[g];
  for (std::size_t q = 0; q < A; ++q) {
    CombinationState::Agent st;
    st.id = agents[q].id;
    st.slot = agents[q].slot;
    st.route = k[3 * q] == ParticleStore::kNoRoute ? -1 : static_cast<int>(k[3 * q]);
    st.mask = k[3 * q + 1];
    st.bits = k[3 * q + 2];
    if (c != nullptr) {
      Combination::Part part;
      part.agent = agents[q].id;
      part.route = st.route;
      part.orders = orders(k[3 * q + 1], k[3 * q + 2]);
      c->parts.push_back(std::move(part));
    }
    const double* m = sums + kS * q;
    const double W = m[0] > 0.0 ? m[0] : 1.0;
    st.x = m[1] / W;
    st.y = m[2] / W;
    st.theta = std::atan2(m[4], m[3]);
    st.v = m[5] / W;
    st.route_s = m[6] / W;
    st.var_pos_m2 = std::max(0.0, 0.5 * (m[7] / W - st.x * st.x + m[8] / W - st.y * st.y));
    st.var_v_m2ps2 = std::max(0.0, m[9] / W - st.v * st.v);
    cs.agents.push_back(st);
  }
}

// Builds combinations / combination_states from the groups on first use after an update (most
// callers of update() never read them, and with many agents they are large).
void SceneFilter::Impl::materialiseCombinations() {
  if (combinations_ready) return;
  combinations_ready = true;
  combinations.clear();
  combination_states.clear();
  combinations.reserve(joint_order.size());
  combination_states.reserve(joint_order.size());
  for (std::uint32_t g : joint_order) {
    Combination c;
    CombinationState cs;
    buildCombination(g, &c, cs);
    combinations.push_back(std::move(c));
    combination_states.push_back(std::move(cs));
  }
}

CombinationSelection SceneFilter::Impl::select(double min_probability, std::size_t max_count) const {
  CombinationSelection out;
  out.total = joint_order.size();
  for (std::uint32_t g : joint_order) {
    const bool keep = joint_prob[g] >= min_probability && (max_count == 0 || out.states.size() < max_count);
    if (!keep) {
      out.pruned_probability += joint_prob[g];
      continue;
    }
    CombinationState cs;
    buildCombination(g, nullptr, cs);
    out.states.push_back(std::move(cs));
  }
  return out;
}

}  // namespace interplay
