#pragma once
// The scene particle filter (paper Sec. IV): one particle is the whole scene, every agent's
// kinematic state, route and maneuver. update() runs one SIR step per Delta T; intentions() reads
// P(R, M) (eq. 1) and its marginals off the weighted particles.

#include "interplay/filter/config.hpp"
#include "interplay/kernels/particle_store.hpp"
#include "interplay/kernels/scene_tables.hpp"
#include "interplay/map/map.hpp"
#include "interplay/routing/route.hpp"
#include "interplay/types.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace interplay {

/// An agent's current action as measured: finite differences of its last two measurements.
struct MeasuredRates {
  bool valid = false;
  double accel_mps2 = 0.0;
  double yaw_rate_rps = 0.0;
};

/// Checks one update's measurements: finite values, speed >= 0, positive size, unique ids. Throws
/// InputError starting with `context` and naming the agent id and the time.
void checkMeasurements(std::span<const Measurement> measurements, double t_s, const std::string& context);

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

  /// Changes N for the following updates: the current particles are resampled systematically to
  /// the new count (deterministic: a function of the seed, the step and the new count only). The
  /// intentions and diagnostics stay those of the last update. Throws InputError for 0.
  void setParticleCount(std::size_t particles);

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
  /// The agent's measurement of the last update, or nullopt when it was not measured then. Throws
  /// InputError for an unknown id.
  std::optional<Measurement> lastMeasurement(AgentId id) const;
  /// The agent's acceleration and yaw rate from its last two measurements (finite differences over
  /// the time between them); valid = false when it was not measured in the last update or has only
  /// one measurement. Throws InputError for an unknown id.
  MeasuredRates measuredRates(AgentId id) const;
  /// Agent slot in the particle store. Throws InputError for an unknown id.
  std::size_t slot(AgentId id) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace interplay
