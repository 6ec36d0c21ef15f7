#pragma once
// The scene filter behind SceneFilter's pimpl, shared by the files of its implementation (internal
// to the filter module; neither installed nor on another module's include path):
// - scene_filter.cpp: agent slots, the SIR step and the particle count;
// - route_hypotheses.cpp: route hypotheses (search, continuation s_r, rejuvenation) and the tables
//   built from them;
// - maneuvers.cpp: maneuver hypotheses: the passing orders each agent negotiates, new ones drawn
//   (s_m);
// - initialisation.cpp: particles drawn from measurements: new agents, lost agents, re-injection;
// - intentions.cpp: P(R, M) (eq. 1), the marginal intentions and the combinations with their states.

#include "interplay/filter/scene_filter.hpp"
#include "interplay/filter/scene_tables_build.hpp"
#include "interplay/kernels/particle_store.hpp"
#include "interplay/kernels/random.hpp"
#include "interplay/kernels/scene_tables.hpp"
#include "interplay/kernels/weight.hpp"
#include "interplay/routing/lane_matching.hpp"

#include <oneapi/tbb/task_arena.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace interplay {

// What the filter's one source file once kept in an unnamed namespace.
namespace scene_filter_detail {

using kernels::ManeuverBits;
using kernels::ParticleStore;
using kernels::RandomPurpose;
using kernels::RandomStream;

struct AgentTrack {
  AgentId id = 0;
  std::size_t slot = 0;
  double last_seen_s = 0.0;
  Measurement z;
  Measurement z_prev;         // the measurement before z, when prev_seen_s >= 0
  double prev_seen_s = -1.0;
  bool on_map = false;
  bool initialised = false;
  std::vector<Route> routes;
  std::vector<LaneIndex> search_lanes;  // lanes the last route search started from
  std::vector<ManeuverBits> relevant;  // per route: agent slots it negotiates a passing order with
  ManeuverBits relevant_any = 0;
  std::uint64_t routes_version = 0;    // changes whenever `routes` does (tables are rebuilt then)
};

std::string idText(AgentId id);

}  // namespace scene_filter_detail

// As the unnamed namespace did, for the implementation's files only (this header is private).
using namespace scene_filter_detail;

struct SceneFilter::Impl {
  std::shared_ptr<const Map> map;
  FilterConfig cfg;
  tbb::task_arena arena;
  ParticleStore store, scratch;
  kernels::SceneTables tables;
  std::vector<AgentTrack> agents;  // in order of first appearance
  std::vector<std::vector<Route>> extended;  // per slot: the route hypotheses extended for the tables
  std::vector<std::uint64_t> extended_version;  // per slot: the routes_version `extended` was made from
  detail::SceneTablesCache tables_cache;     // profiles and pair relations of the last build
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
  // Blocked resampling: per agent slot its row of ancestors (K * N), and one block's log weights.
  std::vector<std::uint32_t> agent_ancestors;
  std::vector<double> block_log_w;
  // recordRouteEvidence: log weights, and the block's, the prior's and one agent's own weights.
  std::vector<double> evidence_log_w, evidence_w_block, evidence_w_prior, evidence_w_own;
  // nestOwnDraws: the particles sorted by their orders, each one's class, the joint draw, and one
  // uniform per class.
  std::vector<std::uint32_t> nested_order, nested_class, nested_joint;
  std::vector<double> nested_u;

  Impl(std::shared_ptr<const Map> m, FilterConfig c)
      : map(std::move(m)), cfg(std::move(c)),
        arena(cfg.threads == 0 ? tbb::task_arena::automatic : static_cast<int>(cfg.threads)) {}

  std::size_t N() const { return cfg.particles; }

  AgentTrack* find(AgentId id) {
    for (auto& a : agents)
      if (a.id == id) return &a;
    return nullptr;
  }

  // scene_filter.cpp: agent slots, the SIR step and the particle count.
  std::size_t allocateSlot();
  void removeAgent(AgentId id);
  void validate(double t_s, std::span<const Measurement> ms) const;
  void update(double t_s, std::span<const Measurement> ms);
  void step_(double t_s, std::span<const Measurement> ms, std::size_t steps);
  void setParticleCount(std::size_t n);
  // Weighting and resampling: of whole-scene particles (the paper), or per block of agents.
  void weightAndResampleJoint(double t_s, const std::vector<kernels::AgentMeasurement>& z,
                              const kernels::MeasurementSigma& sigma);
  void weightAndResampleBlocked(double t_s, const std::vector<kernels::AgentMeasurement>& z,
                                const kernels::MeasurementSigma& sigma);
  std::vector<std::vector<std::uint32_t>> resamplingBlocks() const;
  void recordRouteEvidence(const std::vector<std::uint32_t>& block, const std::vector<kernels::AgentMeasurement>& z,
                           const kernels::MeasurementSigma& sigma);
  void nestOwnDraws(const std::vector<std::uint32_t>& block, const std::vector<kernels::AgentMeasurement>& z,
                    const kernels::MeasurementSigma& sigma);

  // route_hypotheses.cpp: route hypotheses (search, continuation s_r, rejuvenation) and the tables.
  LaneMatchOptions matchOptions() const;
  std::vector<Route> searchFor(const Measurement& z, std::vector<LaneMatch>& matches) const;
  bool needsNewRoutes(const AgentTrack& a, const std::vector<LaneMatch>& matches) const;
  void continueRoutes(AgentTrack& a, std::vector<Route> next);
  void continue_routes_from(AgentTrack& a);
  void switchRoutes(double t_s);
  void rebuildTables();

  // maneuvers.cpp: maneuver hypotheses, the passing orders each agent negotiates (s_m).
  void updateRelevance();
  void sampleNewManeuverBits(const std::vector<ManeuverBits>& before_any);

  // initialisation.cpp: particles drawn from measurements: new agents, lost agents, re-injection.
  void initialiseParticle(const AgentTrack& a, std::size_t n, RandomPurpose purpose);
  void initialiseAgent(AgentTrack& a, RandomPurpose purpose);
  void reinitialiseLostAgents(const std::vector<kernels::AgentMeasurement>& z);
  void reinject(double t_s);

  // intentions.cpp: P(R, M) (eq. 1), the marginal intentions, the combinations and their states.
  std::vector<PassingOrder> orders(ManeuverBits mask, ManeuverBits bits) const;
  void computeIntentions();
  void buildCombination(std::uint32_t g, Combination* c, CombinationState& cs) const;
  void materialiseCombinations();
  CombinationSelection select(double min_probability, std::size_t max_count) const;
};

}  // namespace interplay
