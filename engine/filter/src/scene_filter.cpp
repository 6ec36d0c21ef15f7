#include "interplay/filter/scene_filter.hpp"

#include "scene_filter_impl.hpp"

#include "interplay/core/geometry.hpp"
#include "interplay/error.hpp"
#include "interplay/kernels/propagate.hpp"
#include "interplay/kernels/resample.hpp"
#include "interplay/kernels/weight.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <unordered_set>

namespace interplay {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

constexpr std::size_t kMaxStepsPerUpdate = 1000;

}  // namespace

std::string scene_filter_detail::idText(AgentId id) { return "agent " + std::to_string(id); }

std::size_t SceneFilter::Impl::allocateSlot() {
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
void SceneFilter::Impl::removeAgent(AgentId id) {
  const auto it = std::find_if(agents.begin(), agents.end(), [&](const AgentTrack& a) { return a.id == id; });
  if (it == agents.end()) throw InputError("SceneFilter: " + idText(id) + " is not tracked; nothing removed");
  const std::size_t slot = it->slot;
  slot_used[slot] = 0;
  for (std::size_t n = 0; n < N(); ++n)
    for (std::size_t k = 0; k < slot_used.size(); ++k) store.maneuver[store.at(k, n)] &= ~(ManeuverBits{1} << slot);
  for (AgentTrack& a : agents) a.relevant_any &= ~(ManeuverBits{1} << slot);
  agents.erase(it);
}

void SceneFilter::Impl::validate(double t_s, std::span<const Measurement> ms) const {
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

void SceneFilter::Impl::update(double t_s, std::span<const Measurement> ms) {
  validate(t_s, ms);
  const auto t_start = Clock::now();
  diag.notes.clear();
  diag.route_evidence.clear();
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

void SceneFilter::Impl::step_(double t_s, std::span<const Measurement> ms, std::size_t steps) {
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
    a->z_prev = a->z;
    a->prev_seen_s = a->last_seen_s;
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
  // With a maneuver horizon, orders count only where negotiated; the rest follows the map's rule.
  std::vector<ManeuverBits> known;
  if (cfg.maneuver_horizon_s > 0.0) {
    known.assign(slot_used.size(), 0);
    for (const AgentTrack& a : agents) known[a.slot] = a.relevant_any;
    pp.maneuver_known = known.data();
  }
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

  // Nothing tracked yet (updates without measurements before the first agent): no particles to
  // weight or resample; the (empty) intentions are still current (found by fuzz_c_api).
  if (store.particles() == 0) {
    diag.ess = 0.0;
    computeIntentions();
    return;
  }

  // Weighting and resampling, then re-injection of particles drawn from the current measurements.
  std::vector<kernels::AgentMeasurement> z(slot_used.size());
  for (const AgentTrack& a : agents)
    if (a.last_seen_s == t_s) z[a.slot] = {a.z.x, a.z.y, a.z.theta, a.z.v, true};
  reinitialiseLostAgents(z);
  const kernels::MeasurementSigma sigma{cfg.measurement_noise.x_m, cfg.measurement_noise.y_m,
                                        cfg.measurement_noise.theta_rad, cfg.measurement_noise.v_mps};
  if (cfg.blocked_resampling) weightAndResampleBlocked(t_s, z, sigma);
  else weightAndResampleJoint(t_s, z, sigma);
  t0 = Clock::now();
  reinject(t_s);
  switchRoutes(t_s);
  diag.ms_resample += msSince(t0);
}

// The paper's SIR step: every particle weighted by the product of all agents' likelihoods, the
// intentions read from the weighted particles, then systematic resampling of whole scenes.
void SceneFilter::Impl::weightAndResampleJoint(double t_s, const std::vector<kernels::AgentMeasurement>& z,
                                               const kernels::MeasurementSigma& sigma) {
  auto t0 = Clock::now();
  kernels::addMeasurementLogLikelihood(store, z, sigma, cfg.likelihood_power);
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
  diag.resampling_blocks = 1;
  diag.largest_block_agents = agents.size();
  diag.ms_weight = msSince(t0);
  computeIntentions();

  t0 = Clock::now();
  ancestors.resize(N());
  RandomStream rs(cfg.seed, RandomPurpose::Resample, step, 0, 0);
  kernels::systematicResample(store.log_weight, 1.0 - rs.uniform(), ancestors);
  kernels::gatherParticles(store, ancestors, scratch);
  std::swap(store, scratch);
  joint_source = &scratch;  // the weighted particles the combinations are read from
  diag.ms_resample = msSince(t0);
}

// The blocks of blocked resampling: the connected components of the mutual maneuver relevance (two
// agents that each negotiate a passing order with the other hold bits that must stay consistent,
// so they are resampled together, and transitively), each in slot order, the blocks ordered by
// their first slot. Where only one of two agents negotiates (the other has right of way), only
// it holds a bit: the two may be resampled apart.
std::vector<std::vector<std::uint32_t>> SceneFilter::Impl::resamplingBlocks() const {
  const std::size_t K = slot_used.size();
  std::vector<std::uint32_t> parent(K);
  for (std::size_t k = 0; k < K; ++k) parent[k] = static_cast<std::uint32_t>(k);
  const auto root = [&](std::uint32_t k) {
    while (parent[k] != k) k = parent[k] = parent[parent[k]];
    return k;
  };
  for (const AgentTrack& a : agents)
    for (const AgentTrack& b : agents)
      if (((a.relevant_any >> b.slot) & 1u) && ((b.relevant_any >> a.slot) & 1u)) {
        const std::uint32_t ra = root(static_cast<std::uint32_t>(a.slot)), rb = root(static_cast<std::uint32_t>(b.slot));
        parent[std::max(ra, rb)] = std::min(ra, rb);  // the smaller slot is the root: order is by first slot
      }
  std::vector<std::uint8_t> tracked(K, 0);
  for (const AgentTrack& a : agents) tracked[a.slot] = 1;
  std::vector<std::vector<std::uint32_t>> blocks;
  std::vector<std::size_t> block_of(K, SIZE_MAX);
  for (std::uint32_t k = 0; k < K; ++k) {
    if (!tracked[k]) continue;
    const std::uint32_t r = root(k);
    if (block_of[r] == SIZE_MAX) {
      block_of[r] = blocks.size();
      blocks.emplace_back();
    }
    blocks[block_of[r]].push_back(k);
  }
  return blocks;
}

// Blocked resampling: each block of agents is weighted by its own agents' likelihoods and resampled
// on its own (its own systematic draw), so that its agents' ESS does not fall with the number of
// other agents in the scene. The intentions are then read from the resampled, equally weighted
// particles (the blocks' weights differ, so no single weight per particle exists).
void SceneFilter::Impl::weightAndResampleBlocked(double t_s, const std::vector<kernels::AgentMeasurement>& z,
                                                 const kernels::MeasurementSigma& sigma) {
  auto t0 = Clock::now();
  const std::size_t n = N(), K = store.agents();
  agent_ancestors.resize(K * n);
  for (std::size_t k = 0; k < K; ++k)
    for (std::size_t p = 0; p < n; ++p) agent_ancestors[k * n + p] = static_cast<std::uint32_t>(p);
  block_log_w.resize(n);
  const std::vector<std::vector<std::uint32_t>> blocks = resamplingBlocks();
  diag.resampling_blocks = 0;
  diag.largest_block_agents = 0;
  diag.ess = static_cast<double>(n);
  double ms_resample = 0.0;
  for (const std::vector<std::uint32_t>& block : blocks) {
    bool measured = false;
    for (const std::uint32_t k : block) measured = measured || z[k].present;
    if (!measured) continue;  // nothing to weight by: the block's particles stay as they are
    ++diag.resampling_blocks;
    diag.largest_block_agents = std::max(diag.largest_block_agents, block.size());
    kernels::blockLogWeights(store, z, sigma, cfg.likelihood_power, block, block_log_w);
    const bool collapsed = !std::isfinite(kernels::normalizeLogWeights(block_log_w));
    if (collapsed) {
      ++diag.weight_collapses;
      std::string who;
      for (AgentTrack& a : agents)
        if (std::find(block.begin(), block.end(), a.slot) != block.end() && a.last_seen_s == t_s) {
          initialiseAgent(a, RandomPurpose::Reinject);
          who += (who.empty() ? "" : ", ") + idText(a.id);
        }
      diag.notes.push_back("total weight of the block of " + who + " was zero at t = " + std::to_string(t_s) +
                           " s; its measured agents re-initialised from their measurements");
      std::fill(block_log_w.begin(), block_log_w.end(), 0.0);
      kernels::normalizeLogWeights(block_log_w);
    }
    diag.ess = std::min(diag.ess, kernels::effectiveSampleSize(block_log_w));
    if (cfg.route_evidence) recordRouteEvidence(block, z, sigma);
    const auto t1 = Clock::now();
    // The block's own draw: the agent key of the first slot, offset so that it never meets the
    // joint resampling's stream (agent 0) or the particle-count change's (0xfffffffe).
    RandomStream rs(cfg.seed, RandomPurpose::Resample, step, 0x40000000u + block.front(), 0);
    kernels::systematicResample(block_log_w, 1.0 - rs.uniform(),
                                std::span<std::uint32_t>(agent_ancestors.data() + std::size_t{block.front()} * n, n));
    for (std::size_t i = 1; i < block.size(); ++i)
      std::copy_n(agent_ancestors.begin() + static_cast<std::ptrdiff_t>(std::size_t{block.front()} * n), n,
                  agent_ancestors.begin() + static_cast<std::ptrdiff_t>(std::size_t{block[i]} * n));
    if (cfg.nested_resampling && block.size() > 1 && !collapsed) nestOwnDraws(block, z, sigma);
    ms_resample += msSince(t1);
  }
  const auto t2 = Clock::now();
  kernels::gatherAgentParticles(store, agent_ancestors, scratch);
  std::swap(store, scratch);
  ms_resample += msSince(t2);
  diag.ms_weight = msSince(t0) - ms_resample;
  computeIntentions();
  // The combinations are read from a copy: re-injection and route switching change the store next.
  const auto t3 = Clock::now();
  scratch = store;
  joint_source = &scratch;
  diag.ms_resample = ms_resample + msSince(t3);
}

// Nested resampling of a block (cfg.nested_resampling), after its joint draw: the joint draw has
// chosen each new particle's passing orders among the block's agents (its class: the agents'
// relevant order bits about each other) by the block's likelihood. Each measured agent's route and
// state are then redrawn by its own likelihood among the particles of the same class, so that a
// partner's measurement weighs on the orders but not on this agent's route. Within a class the
// new particles, in index order, take the class's own systematic draw in index order (one uniform
// per agent and class), so that where an agent's own weights equal the block's the draw stays close
// to the joint one. Orders stay consistent: every agent's ancestor lies in the same class.
void SceneFilter::Impl::nestOwnDraws(const std::vector<std::uint32_t>& block,
                                     const std::vector<kernels::AgentMeasurement>& z,
                                     const kernels::MeasurementSigma& sigma) {
  const std::size_t n = N(), m = block.size();
  ManeuverBits block_mask = 0;
  for (const std::uint32_t slot : block) block_mask |= ManeuverBits{1} << slot;
  std::vector<ManeuverBits> mask(m, 0);
  for (std::size_t i = 0; i < m; ++i)
    for (const AgentTrack& a : agents)
      if (a.slot == block[i]) mask[i] = a.relevant_any & block_mask;
  // The classes: particles sorted by their order bits (then by index), numbered in that order.
  const auto bits = [&](std::uint32_t p, std::size_t i) { return store.maneuver[store.at(block[i], p)] & mask[i]; };
  const auto differ = [&](std::uint32_t p, std::uint32_t q) {
    for (std::size_t i = 0; i < m; ++i)
      if (bits(p, i) != bits(q, i)) return true;
    return false;
  };
  nested_order.resize(n);
  for (std::size_t p = 0; p < n; ++p) nested_order[p] = static_cast<std::uint32_t>(p);
  std::sort(nested_order.begin(), nested_order.end(), [&](std::uint32_t p, std::uint32_t q) {
    for (std::size_t i = 0; i < m; ++i)
      if (bits(p, i) != bits(q, i)) return bits(p, i) < bits(q, i);
    return p < q;
  });
  nested_class.resize(n);
  std::uint32_t classes = 0;
  for (std::size_t r = 0; r < n; ++r) {
    if (r == 0 || differ(nested_order[r], nested_order[r - 1])) ++classes;
    nested_class[nested_order[r]] = classes - 1;
  }
  if (classes == n) return;  // every class a single particle: the joint draw is the only one
  // The joint draw, shared by the block's rows; each measured agent's row is redrawn from it.
  nested_joint.assign(agent_ancestors.begin() + static_cast<std::ptrdiff_t>(std::size_t{block.front()} * n),
                      agent_ancestors.begin() + static_cast<std::ptrdiff_t>(std::size_t{block.front()} * n + n));
  nested_u.resize(classes);
  evidence_log_w.resize(n);
  for (const std::uint32_t slot : block) {
    if (!z[slot].present) continue;
    const std::uint32_t own[1] = {slot};
    kernels::blockLogWeights(store, z, sigma, cfg.likelihood_power, own, evidence_log_w);
    for (std::uint32_t c = 0; c < classes; ++c)
      nested_u[c] = 1.0 - RandomStream(cfg.seed, RandomPurpose::Resample, step, 0x60000000u + slot, c).uniform();
    kernels::nestedSystematicResample(nested_class, nested_joint, evidence_log_w, nested_u,
                                      std::span<std::uint32_t>(agent_ancestors.data() + std::size_t{slot} * n, n));
  }
}

// Diagnostics of blocked resampling: each measured agent's route marginal before the weights,
// under its own likelihood only, and under its block's normalised weights (block_log_w). Agents
// with one route get {1} without any work; the block's weights are exponentiated once.
void SceneFilter::Impl::recordRouteEvidence(const std::vector<std::uint32_t>& block,
                                            const std::vector<kernels::AgentMeasurement>& z,
                                            const kernels::MeasurementSigma& sigma) {
  const std::size_t n = N();
  // Per route of agent a: the sum of w over its particles, normalised (w: weights, not logs).
  const auto marginal = [&](const AgentTrack& a, const std::vector<double>& w) {
    std::vector<double> m(a.routes.size(), 0.0);
    for (std::size_t p = 0; p < n; ++p) {
      const std::uint16_t k = store.route[store.at(a.slot, p)];
      if (k < m.size()) m[k] += w[p];
    }
    double sum = 0.0;
    for (double x : m) sum += x;
    if (sum > 0.0)
      for (double& x : m) x /= sum;
    return m;
  };
  // Normalised log weights to weights; false (and w untouched) when their total is zero.
  const auto weights = [&](std::vector<double>& log_w, std::vector<double>& w) {
    if (!std::isfinite(kernels::normalizeLogWeights(log_w))) return false;
    w.resize(n);
    for (std::size_t p = 0; p < n; ++p) w[p] = std::exp(log_w[p]);
    return true;
  };
  evidence_log_w.resize(n);
  bool have_block = false, have_prior = false;
  for (const std::uint32_t slot : block) {
    if (!z[slot].present) continue;
    const AgentTrack* a = nullptr;
    for (const AgentTrack& t : agents)
      if (t.slot == slot) a = &t;
    if (a == nullptr || a->routes.empty()) continue;
    RouteEvidence e;
    e.id = a->id;
    e.block_agents = block.size();
    if (a->routes.size() == 1) {
      e.prior = e.own = e.block = {1.0};
      diag.route_evidence.push_back(std::move(e));
      continue;
    }
    if (!have_block) {
      evidence_w_block.resize(n);
      for (std::size_t p = 0; p < n; ++p) evidence_w_block[p] = std::exp(block_log_w[p]);
      std::copy_n(store.log_weight.begin(), n, evidence_log_w.begin());  // the weights before
      have_prior = weights(evidence_log_w, evidence_w_prior);
      have_block = true;
    }
    e.block = marginal(*a, evidence_w_block);
    e.prior = have_prior ? marginal(*a, evidence_w_prior)
                         : std::vector<double>(a->routes.size(), 1.0 / static_cast<double>(a->routes.size()));
    if (block.size() == 1) {
      e.own = e.block;
    } else {
      const std::uint32_t own[1] = {slot};
      kernels::blockLogWeights(store, z, sigma, cfg.likelihood_power, own, evidence_log_w);
      e.own = weights(evidence_log_w, evidence_w_own) ? marginal(*a, evidence_w_own) : e.prior;
    }
    diag.route_evidence.push_back(std::move(e));
  }
}

// Systematic resampling of the current particles to a new count; the agent 0xfffffffe stream of
// the resampling purpose keeps it apart from the step's own resampling draw.
void SceneFilter::Impl::setParticleCount(std::size_t n) {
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

MeasuredRates SceneFilter::measuredRates(AgentId id) const {
  for (const auto& a : impl_->agents) {
    if (a.id != id) continue;
    MeasuredRates r;
    if (a.last_seen_s != impl_->t_last || a.prev_seen_s < 0.0) return r;
    const double dt = a.last_seen_s - a.prev_seen_s;
    if (!(dt > 0.0)) return r;
    r.valid = true;
    r.accel_mps2 = (a.z.v - a.z_prev.v) / dt;
    r.yaw_rate_rps = wrapAngle(a.z.theta - a.z_prev.theta) / dt;
    return r;
  }
  throw InputError("SceneFilter: " + idText(id) + " is not tracked");
}

std::size_t SceneFilter::slot(AgentId id) const {
  for (const auto& a : impl_->agents)
    if (a.id == id) return a.slot;
  throw InputError("SceneFilter: " + idText(id) + " is not tracked");
}

}  // namespace interplay
