#pragma once
// The scene particle filter (paper Sec. IV): one particle is the whole scene, every agent's
// kinematic state, route and maneuver. update() runs one SIR step per Delta T; intentions() reads
// P(R, M) (eq. 1) and its marginals off the weighted particles.

#include "interplay/config.hpp"
#include "interplay/kernels/particle_store.hpp"
#include "interplay/kernels/scene_tables.hpp"
#include "interplay/map.hpp"
#include "interplay/routes.hpp"

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace interplay {

using AgentId = std::int64_t;

/// One measured agent at one time: centre position (m, map frame), heading (rad, CCW from +x),
/// speed (m/s, >= 0), box size (m).
struct Measurement {
  AgentId id = 0;
  double x = 0.0, y = 0.0, theta = 0.0, v = 0.0;
  double length_m = 4.5, width_m = 1.8;
};

/// Checks one update's measurements: finite values, speed >= 0, positive size, unique ids. Throws
/// InputError starting with `context` and naming the agent id and the time.
void checkMeasurements(std::span<const Measurement> measurements, double t_s, const std::string& context);

/// One route hypothesis of an agent with its probability.
struct RouteBelief {
  std::vector<LaneId> lanes;
  double probability = 0.0;
};

/// One passing order: the agent passes the other's conflict areas before (true) or after it.
struct PassingOrder {
  AgentId other = 0;
  bool before = false;
};

/// One maneuver hypothesis (a set of passing orders; empty = no conflict to negotiate).
struct ManeuverBelief {
  std::vector<PassingOrder> orders;
  double probability = 0.0;
};

/// An agent's marginal intentions.
struct AgentIntention {
  AgentId id = 0;
  bool on_map = true;                     ///< false: no lane matched; no route hypotheses
  std::vector<RouteBelief> routes;        ///< P(route), sums to 1 when on the map
  std::vector<ManeuverBelief> maneuvers;  ///< P(maneuver), sums to 1
  double mean_x = 0.0, mean_y = 0.0, mean_theta = 0.0, mean_v = 0.0;  ///< weighted mean state
};

/// One joint combination (R, M) present in the particle set and its probability (eq. 1).
struct Combination {
  struct Part {
    AgentId agent = 0;
    int route = -1;  ///< index into that agent's AgentIntention::routes, -1 when off the map
    std::vector<PassingOrder> orders;
  };
  std::vector<Part> parts;  ///< one per agent, in agent order of intentions()
  double probability = 0.0;
};

/// The weighted mean state of the particles of one combination (R, M), per agent: where the
/// rollout of that combination starts, and the spread it starts with.
struct CombinationState {
  double probability = 0.0;
  struct Agent {
    AgentId id = 0;
    std::size_t slot = 0;
    int route = -1;                  ///< index into the agent's route set, -1 off the map
    kernels::ManeuverBits mask = 0;  ///< which passing orders are hypotheses
    kernels::ManeuverBits bits = 0;  ///< the orders (bit j: passes before slot j)
    double x = 0.0, y = 0.0, theta = 0.0, v = 0.0, route_s = 0.0;
    double var_pos_m2 = 0.0;         ///< mean of the x and y variances
    double var_v_m2ps2 = 0.0;
  };
  std::vector<Agent> agents;  ///< in agent order of intentions()
};

/// The most probable combinations' states, without building the others (see selectCombinations).
struct CombinationSelection {
  std::vector<CombinationState> states;  ///< most probable first
  std::size_t total = 0;                 ///< combinations present in the particle set
  double pruned_probability = 0.0;       ///< probability mass of those not returned
};

/// What the last update did.
struct FilterDiagnostics {
  std::uint64_t step = 0;
  double time_s = 0.0;
  std::size_t agents = 0;
  std::size_t particles = 0;
  double ess = 0.0;                       ///< effective sample size before resampling
  std::size_t reinjected = 0;             ///< particles replaced by samples from the measurement
  std::size_t agent_reinitialisations = 0;///< agents whose particles were re-drawn (cumulative)
  std::size_t weight_collapses = 0;       ///< steps whose total weight was zero (cumulative)
  std::size_t route_resets = 0;           ///< particles whose route had no successor (cumulative)
  double ms_hypotheses = 0.0, ms_propagate = 0.0, ms_weight = 0.0, ms_resample = 0.0, ms_total = 0.0;
  std::vector<std::string> notes;         ///< recoveries of this step, in words
};

/// The filter. Not thread-safe: one caller thread per instance; it runs its parallel work on
/// config.threads worker threads (0 = all).
class SceneFilter {
 public:
  /// Throws InputError for an invalid configuration.
  SceneFilter(std::shared_ptr<const Map> map, FilterConfig config);
  ~SceneFilter();
  SceneFilter(SceneFilter&&) noexcept;
  SceneFilter& operator=(SceneFilter&&) noexcept;

  /// One filter update with all measurements of time t_s. The first call initialises. Later calls
  /// must be later by a whole number of Delta T (within 1 ms); each Delta T is one SIR step. Throws
  /// InputError (naming the agent id) for non-finite values, negative speed or size, duplicate ids,
  /// or a time that does not increase; the filter is unchanged then.
  void update(double t_s, std::span<const Measurement> measurements);

  /// Removes a tracked agent at once (e.g. the caller's tracker lost it), instead of waiting for
  /// the timeout. Throws InputError for an id that is not tracked.
  void remove(AgentId id);

  /// Marginal intentions of every tracked agent, in order of first appearance.
  std::vector<AgentIntention> intentions() const;
  /// Joint P(R, M) over the combinations present, most probable first.
  std::vector<Combination> combinations() const;
  /// The same combinations (same order) with their weighted mean states.
  const std::vector<CombinationState>& combinationStates() const;
  /// The states of the combinations (in the order of combinationStates()) with probability >=
  /// min_probability, at most max_count of them (0 = all): what a pruned prediction rolls out.
  /// Cheaper than combinationStates() when most combinations are pruned.
  CombinationSelection selectCombinations(double min_probability, std::size_t max_count) const;
  /// Time of the last update (s); throws InputError before the first update.
  double time() const;
  const FilterDiagnostics& diagnostics() const;
  const FilterConfig& config() const;
  const Map& map() const;

  /// Read access for tests, rollouts and benchmarks.
  const kernels::ParticleStore& particles() const;
  const kernels::SceneTables& tables() const;
  /// Route set of a tracked agent (empty when off the map). Throws InputError for an unknown id.
  const std::vector<Route>& routes(AgentId id) const;
  /// Agent slot in the particle store. Throws InputError for an unknown id.
  std::size_t slot(AgentId id) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace interplay
