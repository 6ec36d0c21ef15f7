#include "interplay/filter/scene_filter.hpp"

#include "interplay/error.hpp"
#include "interplay/filter/scene_tables_build.hpp"
#include "interplay/kernels/propagate.hpp"
#include "interplay/kernels/random.hpp"
#include "interplay/kernels/resample.hpp"
#include "interplay/kernels/weight.hpp"
#include "interplay/routing/lane_matching.hpp"
#include "interplay/routing/route_search.hpp"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <unordered_map>
#include <unordered_set>

namespace interplay {

namespace {

using kernels::ManeuverBits;
using kernels::ParticleStore;
using kernels::RandomPurpose;
using kernels::RandomStream;
using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

constexpr std::uint32_t kManeuverStream = 64;  // added to the slot: maneuver draws use their own streams
constexpr double kReinitMahalanobis2 = 100.0;  // every particle 10 sigma away: the agent is lost
constexpr std::size_t kMaxStepsPerUpdate = 1000;
constexpr double kHistory_m = 60.0;
constexpr double kLookahead_m = 120.0;  // how far ahead the action model sees conflicts and curves  // lanes driven this far behind an agent are dropped from its routes

struct AgentTrack {
  AgentId id = 0;
  std::size_t slot = 0;
  double last_seen_s = 0.0;
  Measurement z;
  bool on_map = false;
  bool initialised = false;
  std::vector<Route> routes;
  std::vector<LaneIndex> search_lanes;  // lanes the last route search started from
  std::vector<ManeuverBits> relevant;  // per route: agent slots it negotiates a passing order with
  ManeuverBits relevant_any = 0;
  std::uint64_t routes_version = 0;    // changes whenever `routes` does (tables are rebuilt then)
};

std::string idText(AgentId id) { return "agent " + std::to_string(id); }

struct PairHash {
  std::size_t operator()(const std::pair<ManeuverBits, ManeuverBits>& p) const {
    return std::hash<ManeuverBits>{}(p.first * 0x9e3779b97f4a7c15ull ^ (p.second + 0x7f4a7c15ull));
  }
};

}  // namespace

struct SceneFilter::Impl {
  std::shared_ptr<const Map> map;
  FilterConfig cfg;
  tbb::task_arena arena;
  ParticleStore store, scratch;
  kernels::SceneTables tables;
  std::vector<AgentTrack> agents;  // in order of first appearance
  std::vector<std::vector<Route>> extended;  // per slot: the route hypotheses extended for the tables
  std::vector<double> tables_key;            // what the tables were built from (see rebuildTables)
  std::uint64_t next_routes_version = 1;
  std::vector<std::uint8_t> slot_used;
  bool initialised = false;
  double t_last = 0.0;
  std::uint64_t step = 0;
  FilterDiagnostics diag;
  std::vector<std::uint32_t> ancestors;
  std::vector<AgentIntention> intentions;
  std::vector<Combination> combinations;             // built on demand from the groups below
  std::vector<CombinationState> combination_states;
  bool combinations_ready = true;
  // The joint groups of the last computeIntentions: per particle its key (3 words per agent) and
  // hash; groups as lists of particle indices; per group the moments and probability; the order.
  std::vector<std::uint64_t> joint_keys, joint_hash;
  std::vector<std::uint32_t> joint_members, joint_group_begin, joint_order;
  std::vector<double> joint_prob, joint_w;  // per group; per particle (the weights)
  // Where the grouped particles are: the store when computeIntentions ran; after resampling the
  // filter swaps them into `scratch`, which keeps them until the next update's propagation. The
  // moments of a combination are summed from there when it is built.
  const ParticleStore* joint_source = nullptr;
  std::vector<double> cos_theta, sin_theta;  // per store entry, computed once per computeIntentions

  Impl(std::shared_ptr<const Map> m, FilterConfig c)
      : map(std::move(m)), cfg(std::move(c)),
        arena(cfg.threads == 0 ? tbb::task_arena::automatic : static_cast<int>(cfg.threads)) {}

  std::size_t N() const { return cfg.particles; }

  AgentTrack* find(AgentId id) {
    for (auto& a : agents)
      if (a.id == id) return &a;
    return nullptr;
  }

  // ---- slots -------------------------------------------------------------------------------
  std::size_t allocateSlot() {
    for (std::size_t s = 0; s < slot_used.size(); ++s)
      if (!slot_used[s]) {
        slot_used[s] = 1;
        return s;
      }
    const std::size_t old = slot_used.size();
    if (old >= kernels::kMaxAgents)
      throw InputError("more than " + std::to_string(kernels::kMaxAgents) + " agents at once are not supported");
    const std::size_t cap = std::min<std::size_t>(kernels::kMaxAgents, std::max<std::size_t>(4, 2 * old));
    ParticleStore grown(cap, N());
    if (old > 0)
      for (std::size_t n = 0; n < N(); ++n) store.copyParticleTo(grown, n, n);
    store = std::move(grown);
    scratch.resize(cap, N());
    slot_used.resize(cap, 0);
    slot_used[old] = 1;
    return old;
  }

  // Frees the agent's slot and clears every other agent's passing order about it.
  void removeAgent(AgentId id) {
    const auto it = std::find_if(agents.begin(), agents.end(), [&](const AgentTrack& a) { return a.id == id; });
    if (it == agents.end()) throw InputError("SceneFilter: " + idText(id) + " is not tracked; nothing removed");
    const std::size_t slot = it->slot;
    slot_used[slot] = 0;
    for (std::size_t n = 0; n < N(); ++n)
      for (std::size_t k = 0; k < slot_used.size(); ++k) store.maneuver[store.at(k, n)] &= ~(ManeuverBits{1} << slot);
    for (AgentTrack& a : agents) a.relevant_any &= ~(ManeuverBits{1} << slot);
    agents.erase(it);
  }

  // ---- routes ------------------------------------------------------------------------------
  LaneMatchOptions matchOptions() const {
    LaneMatchOptions o;
    o.max_heading_error_rad = cfg.lane_match_heading_rad;
    o.lateral_margin_m = cfg.lane_match_margin_m;
    return o;
  }

  std::vector<Route> searchFor(const Measurement& z, std::vector<LaneMatch>& matches) const {
    matches = matchLanes(*map, {z.x, z.y}, z.theta, matchOptions());
    if (matches.empty()) return {};
    RouteSearchOptions opt;
    opt.horizon_m = cfg.route_horizon_m;
    opt.max_routes = 512;
    RouteSet rs = searchRoutes(*map, matches, opt);
    if (rs.routes.size() > 0xfffe) rs.routes.resize(0xfffe);
    return std::move(rs.routes);
  }

  // New route hypotheses are searched when the agent reaches a lane the last search did not start
  // from, or when its routes reach less than half the horizon ahead of it (unless they end the map).
  bool needsNewRoutes(const AgentTrack& a, const std::vector<LaneMatch>& matches) const {
    if (matches.empty()) return a.on_map;
    if (!a.on_map || a.routes.empty()) return true;
    const LaneMatch& best = matches.front();
    if (std::find(a.search_lanes.begin(), a.search_lanes.end(), best.lane) == a.search_lanes.end()) return true;
    for (const Route& r : a.routes) {
      const auto it = std::find(r.lanes.begin(), r.lanes.end(), best.lane);
      if (it == r.lanes.end()) continue;
      const double here = r.lane_start_s_m[static_cast<std::size_t>(it - r.lanes.begin())] + best.s_m;
      if (r.length() - here < 0.5 * cfg.route_horizon_m && !map->lane(r.lanes.back()).successors.empty()) return true;
    }
    return false;
  }

  // Particle route continuation (s_r): each particle's route goes to a uniformly drawn successor.
  // A successor keeps the lanes its predecessor already drove (up to kHistory_m behind the agent),
  // so a route hypothesis keeps its identity, and its probability its meaning, across junctions.
  void continueRoutes(AgentTrack& a, std::vector<Route> next) {
    const std::size_t slot = a.slot;
    std::vector<Route> merged;
    std::map<std::vector<LaneIndex>, std::uint16_t> index_of;
    auto entry = [&](std::vector<LaneIndex> lanes, double start_s) {
      auto it = index_of.find(lanes);
      if (it != index_of.end()) return it->second;
      const auto id = static_cast<std::uint16_t>(merged.size());
      index_of.emplace(lanes, id);
      merged.push_back(makeRoute(*map, std::move(lanes), start_s));
      return id;
    };
    std::vector<std::vector<std::uint16_t>> cand(a.routes.size());
    std::vector<std::vector<double>> offset(a.routes.size());
    std::vector<bool> covered(next.size(), false);
    for (std::size_t k = 0; k < a.routes.size(); ++k)
      for (std::size_t m = 0; m < next.size(); ++m) {
        if (!routeContinues(next[m], a.routes[k])) continue;
        const Route& old = a.routes[k];
        const auto pos = static_cast<std::size_t>(std::find(old.lanes.begin(), old.lanes.end(), next[m].lanes.front()) -
                                                  old.lanes.begin());
        const double here = old.lane_start_s_m[pos] + next[m].start_s_m;
        std::size_t trim = 0;
        while (trim < pos && old.lane_start_s_m[trim + 1] < here - kHistory_m) ++trim;
        std::vector<LaneIndex> lanes(old.lanes.begin() + static_cast<std::ptrdiff_t>(trim),
                                     old.lanes.begin() + static_cast<std::ptrdiff_t>(pos));
        lanes.insert(lanes.end(), next[m].lanes.begin(), next[m].lanes.end());
        const double shift = old.lane_start_s_m[trim];
        cand[k].push_back(entry(std::move(lanes), here - shift));
        offset[k].push_back(shift);
        covered[m] = true;
      }
    for (std::size_t m = 0; m < next.size(); ++m)
      if (!covered[m]) entry(next[m].lanes, next[m].start_s_m);
    std::size_t resets = 0;
    for (std::size_t n = 0; n < N(); ++n) {
      const std::size_t idx = store.at(slot, n);
      RandomStream rng(cfg.seed, RandomPurpose::Hypotheses, step, static_cast<std::uint32_t>(slot), static_cast<std::uint32_t>(n));
      const std::uint16_t k = store.route[idx];
      if (merged.empty()) {
        store.route[idx] = ParticleStore::kNoRoute;
        continue;
      }
      if (k != ParticleStore::kNoRoute && k < cand.size() && !cand[k].empty()) {
        const std::uint32_t pick = rng.below(static_cast<std::uint32_t>(cand[k].size()));
        store.route[idx] = cand[k][pick];
        store.route_s[idx] -= offset[k][pick];
        continue;
      }
      if (k != ParticleStore::kNoRoute) ++resets;
      const auto m = static_cast<std::uint16_t>(rng.below(static_cast<std::uint32_t>(merged.size())));
      store.route[idx] = m;
      store.route_s[idx] = merged[m].path.project({store.x[idx], store.y[idx]}).s_m;
    }
    diag.route_resets += resets;
    a.routes = std::move(merged);
    a.routes_version = next_routes_version++;
    a.on_map = !a.routes.empty();
  }

  // ---- tables and maneuvers ------------------------------------------------------------------
  // The action model looks further ahead than the route hypotheses (l_H): conflicts with an agent
  // still far from the junction matter while another waits for it. Each hypothesis is extended by
  // its straightest continuation to kLookahead_m ahead; arc lengths are unchanged.
  //
  // The tables (route profiles, pair relations, related-agents lists) only depend on the agents'
  // slots, route sets, sizes and whether they are initialised; when none of these changed since
  // the last build, the build is skipped (most steps: route sets change only at new lanes).
  void rebuildTables() {
    std::vector<double> key{static_cast<double>(slot_used.size())};
    for (const AgentTrack& a : agents)
      key.insert(key.end(), {static_cast<double>(a.slot), static_cast<double>(a.routes_version),
                             a.initialised ? 1.0 : 0.0, a.z.length_m});
    if (key == tables_key && tables.agents == slot_used.size()) return;
    tables_key = std::move(key);
    std::vector<detail::SlotRoutes> slots(slot_used.size());
    extended.assign(slot_used.size(), {});
    for (const AgentTrack& a : agents) {
      for (const Route& r : a.routes)
        extended[a.slot].push_back(extendRoute(*map, r, r.start_s_m + std::max(kLookahead_m, cfg.route_horizon_m)));
      slots[a.slot] = {a.initialised, a.z.length_m, &extended[a.slot]};
    }
    tables = detail::buildSceneTables(*map, slots, cfg.action);
  }

  // Which agents each agent negotiates a passing order with, per route (measured positions decide
  // which conflict areas are already passed).
  void updateRelevance() {
    // Measured arc length (rear) of every agent on each of its routes, projected once per step.
    std::vector<std::vector<double>> rear(agents.size());
    for (std::size_t q = 0; q < agents.size(); ++q)
      for (const Route& r : agents[q].routes)
        rear[q].push_back(r.path.project({agents[q].z.x, agents[q].z.y}).s_m - 0.5 * agents[q].z.length_m);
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
            }
          }
          if (rel) a.relevant[k] |= ManeuverBits{1} << b.slot;
        }
      }
    }
  }

  // s_m: bits that became relevant are drawn uniformly, unless the other agent already holds the
  // opposite order about this one (a pair's orders never contradict each other).
  void sampleNewManeuverBits(const std::vector<ManeuverBits>& before_any) {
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

  // ---- initialisation --------------------------------------------------------------------------
  // Draws agent a's state in particle n around its measurement, with a uniform route and uniform
  // passing orders (consistent with the other agents' orders about it).
  void initialiseParticle(const AgentTrack& a, std::size_t n, RandomPurpose purpose) {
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

  void initialiseAgent(AgentTrack& a, RandomPurpose purpose) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, N(), 64), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t n = r.begin(); n != r.end(); ++n) initialiseParticle(a, n, purpose);
    });
    a.initialised = true;
  }

  // ---- the step ------------------------------------------------------------------------------
  void validate(double t_s, std::span<const Measurement> ms) const {
    if (!std::isfinite(t_s)) throw InputError("update: time is not finite");
    checkMeasurements(ms, t_s, "update: ");
    if (initialised) {
      if (!(t_s > t_last))
        throw InputError("update: time " + std::to_string(t_s) + " s does not increase (last update at " +
                         std::to_string(t_last) + " s)");
      const double steps = (t_s - t_last) / cfg.action.dt_s;
      const double whole = std::round(steps);
      if (whole < 1.0 || std::abs(steps - whole) * cfg.action.dt_s > 1e-3)
        throw InputError("update: time step " + std::to_string(t_s - t_last) + " s is not a whole multiple of dt_s = " +
                         std::to_string(cfg.action.dt_s) + " s");
      if (whole > static_cast<double>(kMaxStepsPerUpdate))
        throw InputError("update: gap of " + std::to_string(t_s - t_last) + " s is more than " +
                         std::to_string(kMaxStepsPerUpdate) + " steps; start a new filter");
    }
  }

  void update(double t_s, std::span<const Measurement> ms) {
    validate(t_s, ms);
    const auto t_start = Clock::now();
    diag.notes.clear();
    diag.reinjected = 0;
    const std::size_t steps = initialised ? static_cast<std::size_t>(std::round((t_s - t_last) / cfg.action.dt_s)) : 0;
    arena.execute([&] { step_(t_s, ms, steps); });
    t_last = t_s;
    initialised = true;
    diag.time_s = t_s;
    diag.agents = agents.size();
    diag.particles = N();
    diag.ms_total = msSince(t_start);
  }

  void step_(double t_s, std::span<const Measurement> ms, std::size_t steps) {
    auto t0 = Clock::now();
    // Agents unmeasured for too long leave the scene.
    std::vector<AgentId> gone;
    for (const AgentTrack& a : agents)
      if (t_s - a.last_seen_s > cfg.agent_timeout_s + 1e-9) {
        gone.push_back(a.id);
        diag.notes.push_back(idText(a.id) + " removed after " + std::to_string(t_s - a.last_seen_s) + " s without measurement");
      }
    for (AgentId id : gone) removeAgent(id);

    // Route sets from this step's measurements; new agents get slots (initialised after propagation).
    std::vector<ManeuverBits> before_any(kernels::kMaxAgents, 0);
    for (const AgentTrack& a : agents) before_any[a.slot] = a.relevant_any;
    for (const Measurement& m : ms) {
      AgentTrack* a = find(m.id);
      std::vector<LaneMatch> matches;
      if (a == nullptr) {
        AgentTrack fresh;
        fresh.id = m.id;
        fresh.slot = allocateSlot();
        fresh.z = m;
        fresh.last_seen_s = t_s;
        fresh.routes = searchFor(m, matches);
        for (const Route& r : fresh.routes) fresh.search_lanes.push_back(r.lanes.front());
        fresh.on_map = !fresh.routes.empty();
        fresh.routes_version = next_routes_version++;
        agents.push_back(std::move(fresh));
        continue;
      }
      a->z = m;
      a->last_seen_s = t_s;
      matches = matchLanes(*map, {m.x, m.y}, m.theta, matchOptions());
      if (needsNewRoutes(*a, matches)) continue_routes_from(*a);
    }
    before_any.resize(slot_used.size());  // slots never exceed kMaxAgents
    rebuildTables();
    updateRelevance();
    sampleNewManeuverBits(before_any);
    diag.ms_hypotheses = msSince(t0);

    // Prediction: one transition per Delta T.
    t0 = Clock::now();
    kernels::PropagateParams pp;
    pp.action = cfg.action;
    pp.noise = {cfg.process_noise.x_m, cfg.process_noise.y_m, cfg.process_noise.theta_rad, cfg.process_noise.v_mps};
    pp.maneuvers = cfg.maneuvers;
    pp.seed = cfg.seed;
    for (std::size_t k = 0; k < steps; ++k) {
      ++step;
      pp.step = step;
      kernels::propagate(store, scratch, tables, pp);
      std::swap(store, scratch);
    }
    if (steps == 0) ++step;
    diag.step = step;
    diag.ms_propagate = msSince(t0);

    // New agents enter now, drawn around their first measurement.
    t0 = Clock::now();
    bool entered = false;
    for (AgentTrack& a : agents)
      if (!a.initialised) {
        initialiseAgent(a, RandomPurpose::Initialise);
        entered = true;
      }
    if (entered) rebuildTables();  // so that tables() marks the new agents active
    diag.ms_hypotheses += msSince(t0);

    // Weighting.
    t0 = Clock::now();
    std::vector<kernels::AgentMeasurement> z(slot_used.size());
    for (const AgentTrack& a : agents)
      if (a.last_seen_s == t_s) z[a.slot] = {a.z.x, a.z.y, a.z.theta, a.z.v, true};
    reinitialiseLostAgents(z);
    const kernels::MeasurementSigma sigma{cfg.measurement_noise.x_m, cfg.measurement_noise.y_m,
                                          cfg.measurement_noise.theta_rad, cfg.measurement_noise.v_mps};
    kernels::addMeasurementLogLikelihood(store, z, sigma);
    double total = kernels::normalizeLogWeights(store.log_weight);
    if (!std::isfinite(total)) {
      ++diag.weight_collapses;
      diag.notes.push_back("total weight was zero at t = " + std::to_string(t_s) +
                           " s; every measured agent re-initialised from its measurement");
      for (AgentTrack& a : agents)
        if (a.last_seen_s == t_s) initialiseAgent(a, RandomPurpose::Reinject);
      std::fill(store.log_weight.begin(), store.log_weight.end(), 0.0);
      total = kernels::normalizeLogWeights(store.log_weight);
    }
    diag.ess = kernels::effectiveSampleSize(store.log_weight);
    diag.ms_weight = msSince(t0);
    computeIntentions();

    // Resampling, then re-injection of particles drawn from the current measurements.
    t0 = Clock::now();
    ancestors.resize(N());
    RandomStream rs(cfg.seed, RandomPurpose::Resample, step, 0, 0);
    kernels::systematicResample(store.log_weight, 1.0 - rs.uniform(), ancestors);
    kernels::gatherParticles(store, ancestors, scratch);
    std::swap(store, scratch);
    joint_source = &scratch;  // the weighted particles the combinations are read from
    reinject(t_s);
    switchRoutes(t_s);
    diag.ms_resample = msSince(t0);
  }

  // Systematic resampling of the current particles to a new count; the agent 0xfffffffe stream of
  // the resampling purpose keeps it apart from the step's own resampling draw.
  void setParticleCount(std::size_t n) {
    if (n == 0) throw InputError("setParticleCount: the particle count must be positive");
    if (n > std::numeric_limits<std::uint32_t>::max())
      throw InputError("setParticleCount: " + std::to_string(n) + " particles are too many");
    if (n == N()) return;
    if (store.agents() == 0) {  // nothing tracked yet: the next agents are drawn with n particles
      cfg.particles = n;
      return;
    }
    std::vector<std::uint32_t> anc(n);
    RandomStream rs(cfg.seed, RandomPurpose::Resample, step, 0xfffffffeu, static_cast<std::uint32_t>(n));
    kernels::systematicResample(store.log_weight, 1.0 - rs.uniform(), anc);
    ParticleStore next(store.agents(), n);
    for (std::size_t k = 0; k < n; ++k) store.copyParticleTo(next, anc[k], k);
    std::fill(next.log_weight.begin(), next.log_weight.end(), -std::log(static_cast<double>(n)));
    store = std::move(next);
    scratch.resize(store.agents(), n);
    ancestors.resize(n);
    cfg.particles = n;
  }

  void continue_routes_from(AgentTrack& a) {
    std::vector<LaneMatch> matches;
    std::vector<Route> next = searchFor(a.z, matches);
    const bool was_on = a.on_map;
    a.search_lanes.clear();
    for (const Route& r : next) a.search_lanes.push_back(r.lanes.front());
    continueRoutes(a, std::move(next));
    if (was_on && !a.on_map) diag.notes.push_back(idText(a.id) + " left the map; tracked without routes");
    if (!was_on && a.on_map) diag.notes.push_back(idText(a.id) + " is on a lane again; routes drawn anew");
  }

  // An agent whose every particle is far from its measurement (Mahalanobis^2 > 100) is lost:
  // its particles are re-drawn from the measurement, and this is counted.
  void reinitialiseLostAgents(const std::vector<kernels::AgentMeasurement>& z) {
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

  void reinject(double t_s) {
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

  // Route rejuvenation: each measured agent's route in each particle is redrawn uniformly from its
  // hypotheses with probability route_switch_probability, so that a route hypothesis the particles
  // lost can come back when the evidence turns (off by default: the paper keeps routes fixed).
  void switchRoutes(double t_s) {
    const double p = cfg.route_switch_probability;
    if (p <= 0.0) return;
    for (const AgentTrack& a : agents) {
      if (a.last_seen_s != t_s || a.routes.size() < 2) continue;
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, N(), 256), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t n = r.begin(); n != r.end(); ++n) {
          RandomStream rng(cfg.seed, RandomPurpose::RouteSwitch, step, static_cast<std::uint32_t>(a.slot),
                           static_cast<std::uint32_t>(n));
          if (rng.uniform() >= p) continue;
          const std::size_t idx = store.at(a.slot, n);
          const auto k = static_cast<std::uint16_t>(rng.below(static_cast<std::uint32_t>(a.routes.size())));
          if (k == store.route[idx]) continue;
          store.route[idx] = k;
          store.route_s[idx] = a.routes[k].path.project({store.x[idx], store.y[idx]}).s_m;
        }
      });
    }
  }

  // ---- intentions ----------------------------------------------------------------------------
  std::vector<PassingOrder> orders(ManeuverBits mask, ManeuverBits bits) const {
    std::vector<PassingOrder> out;
    for (const AgentTrack& b : agents)
      if ((mask >> b.slot) & 1u) out.push_back({b.id, ((bits >> b.slot) & 1u) != 0});
    return out;
  }

  void computeIntentions() {
    // Element-wise work and per-agent marginals run in parallel; every sum still runs over the
    // particles in index order, so the results do not depend on the thread count.
    intentions.assign(agents.size(), AgentIntention{});
    joint_w.resize(N());
    std::vector<double>& w = joint_w;
    joint_source = &store;
    cos_theta.resize(store.theta.size());
    sin_theta.resize(store.theta.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, N(), 1024), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t n = r.begin(); n != r.end(); ++n) {
        w[n] = std::exp(store.log_weight[n]);
        for (const AgentTrack& a : agents) {
          const std::size_t idx = store.at(a.slot, n);
          cos_theta[idx] = std::cos(store.theta[idx]);
          sin_theta[idx] = std::sin(store.theta[idx]);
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
      for (std::size_t n = 0; n < N(); ++n) {
        const std::size_t idx = store.at(a.slot, n);
        const std::uint16_t k = store.route[idx];
        ManeuverBits mask = 0;
        if (k != ParticleStore::kNoRoute && k < pr.size()) {
          pr[k] += w[n];
          mask = a.relevant[k];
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
    });
    // The joint P(R, M) (eq. 1) and each combination's weighted moments. Particles are grouped by
    // their key (route, relevant mask, orders per agent) through a hash sort, not a map of vectors
    // (which allocated per combination: most of the step's time once K and N are large). Sums run
    // over each group's particles in index order and the groups are ordered by key, then stably by
    // probability, exactly as the map did, so the result is unchanged.
    const std::size_t A = agents.size(), W3 = 3 * A, n_total = N();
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
    std::sort(by_hash.begin(), by_hash.end(), [&](std::uint32_t a, std::uint32_t b) {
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
    // sort on probability, with the key compared only on ties.)
    std::sort(joint_order.begin(), joint_order.end(), [&](std::uint32_t a, std::uint32_t b) {
      if (joint_prob[a] != joint_prob[b]) return joint_prob[a] > joint_prob[b];
      const auto ka = keyOf(joint_members[joint_group_begin[a]]), kb = keyOf(joint_members[joint_group_begin[b]]);
      return std::lexicographical_compare(ka.begin(), ka.end(), kb.begin(), kb.end());
    });
    combinations_ready = false;
  }

  // One combination (R, M) and its state from group g.
  void buildCombination(std::uint32_t g, Combination* c, CombinationState& cs) const {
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
  void materialiseCombinations() {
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

  CombinationSelection select(double min_probability, std::size_t max_count) const {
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
};

void checkMeasurements(std::span<const Measurement> ms, double t_s, const std::string& context) {
  std::unordered_set<AgentId> seen;
  for (const Measurement& m : ms) {
    const std::string who = context + idText(m.id) + " at t = " + std::to_string(t_s) + " s";
    if (!std::isfinite(m.x) || !std::isfinite(m.y) || !std::isfinite(m.theta) || !std::isfinite(m.v))
      throw InputError(who + ": measurement has a non-finite value");
    if (m.v < 0.0) throw InputError(who + ": negative speed " + std::to_string(m.v));
    if (!(m.length_m > 0.0) || !(m.width_m > 0.0) || !std::isfinite(m.length_m) || !std::isfinite(m.width_m))
      throw InputError(who + ": vehicle size must be positive and finite");
    if (!seen.insert(m.id).second) throw InputError(who + ": measured twice in one update");
  }
}

SceneFilter::SceneFilter(std::shared_ptr<const Map> map, FilterConfig config) {
  if (!map) throw InputError("SceneFilter: no map");
  interplay::validate(config);
  impl_ = std::make_unique<Impl>(std::move(map), std::move(config));
}
SceneFilter::~SceneFilter() = default;
SceneFilter::SceneFilter(SceneFilter&&) noexcept = default;
SceneFilter& SceneFilter::operator=(SceneFilter&&) noexcept = default;

void SceneFilter::update(double t_s, std::span<const Measurement> measurements) { impl_->update(t_s, measurements); }
void SceneFilter::setParticleCount(std::size_t particles) { impl_->setParticleCount(particles); }
void SceneFilter::remove(AgentId id) {
  impl_->removeAgent(id);
  impl_->computeIntentions();
}
std::vector<AgentIntention> SceneFilter::intentions() const { return impl_->intentions; }
std::vector<Combination> SceneFilter::combinations() const {
  impl_->materialiseCombinations();
  return impl_->combinations;
}
const std::vector<CombinationState>& SceneFilter::combinationStates() const {
  impl_->materialiseCombinations();
  return impl_->combination_states;
}
CombinationSelection SceneFilter::selectCombinations(double min_probability, std::size_t max_count) const {
  return impl_->select(min_probability, max_count);
}
double SceneFilter::time() const {
  if (!impl_->initialised) throw InputError("SceneFilter: no update yet (predictions need a first update)");
  return impl_->t_last;
}
const FilterDiagnostics& SceneFilter::diagnostics() const { return impl_->diag; }
const FilterConfig& SceneFilter::config() const { return impl_->cfg; }
const Map& SceneFilter::map() const { return *impl_->map; }
const kernels::ParticleStore& SceneFilter::particles() const { return impl_->store; }
const kernels::SceneTables& SceneFilter::tables() const { return impl_->tables; }

const std::vector<Route>& SceneFilter::routes(AgentId id) const {
  for (const auto& a : impl_->agents)
    if (a.id == id) return a.routes;
  throw InputError("SceneFilter: " + idText(id) + " is not tracked");
}

std::optional<Measurement> SceneFilter::lastMeasurement(AgentId id) const {
  for (const auto& a : impl_->agents)
    if (a.id == id) return a.last_seen_s == impl_->t_last ? std::optional<Measurement>(a.z) : std::nullopt;
  throw InputError("SceneFilter: " + idText(id) + " is not tracked");
}

std::size_t SceneFilter::slot(AgentId id) const {
  for (const auto& a : impl_->agents)
    if (a.id == id) return a.slot;
  throw InputError("SceneFilter: " + idText(id) + " is not tracked");
}

}  // namespace interplay
