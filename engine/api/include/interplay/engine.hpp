#pragma once
// interplay's stable embedding API: one Engine per scene (a map, the scene filter and the
// predictor), plain value types in and out (types.hpp). Standard library only: no Eigen, TBB or
// internal header reaches the embedding code, and the internals can change behind the pimpl.
// docs/embedding.md has the whole contract; the short of it:
//
// - Units and frames: metres in the map's frame, radians counter-clockwise from +x, m/s, seconds
//   on the caller's clock (types.hpp).
// - Ownership: every result is returned by value and owned by the caller; the Engine owns its map
//   (shared with the caller when constructed from a loaded Map).
// - Threads: one Engine per caller thread. update(), remove() and setTimeBudget() must not overlap
//   with any other call on the same Engine; the const queries (intentions(), combinations(),
//   predict(), diagnostics(), time(), info(), timeBudget()) may run concurrently with each other
//   on one Engine. A call that breaks this is detected and rejected, not undefined: it throws
//   InputError ("... overlaps ...") without touching the Engine, and the call it overlapped
//   completes normally (two overlapping calls may both be rejected). Engines share nothing, so
//   different threads may drive different Engines at once.
// - Parallel work runs inside the Engine's own tbb::task_arena with EngineOptions::threads
//   workers, so the embedding application decides how many cores it gives away.
// - Errors: every method throws interplay::Error (a std::runtime_error) with a one-line message
//   naming the file, key, agent id or time involved; the Engine is unchanged after a throw.

#include "interplay/types.hpp"

#include <cstddef>
#include <memory>
#include <span>
#include <string>

namespace interplay {

class Map;  // internal (map.hpp); an Engine can share one loaded map with others

/// How to build an Engine.
struct EngineOptions {
  /// The map: "builtin:NAME" (intersection4, tjunction, roundabout), a Lanelet2 .osm file or an
  /// interplay .json map file (docs/map_format.md).
  std::string map = "builtin:intersection4";
  /// UTM origin for lat/lon (OSM) maps; INTERACTION's convention is (0, 0).
  double origin_lat_deg = 0.0, origin_lon_deg = 0.0;
  /// Filter configuration as JSON text (docs/config.md), e.g. {"preset": "paper", "seed": 7};
  /// empty = the "paper" preset. Unknown keys are errors naming the key.
  std::string config_json{};
  /// The same from a file (used when config_json is empty; empty = none).
  std::string config_file{};
  /// Worker threads of the Engine's task arena; -1 = the configuration's "threads" (0 = all cores).
  int threads = -1;
  /// Latency budget per update in milliseconds; 0 = off (the default). See setTimeBudget().
  double time_budget_ms = 0.0;
  /// The smallest particle count the budget may lower N to.
  std::size_t min_particles = 100;
  /// The model: "interactive" (the default), "map-based" (the same with interactions off), or a
  /// baseline: "lane-cv" (constant speed along every route of the map, one mode per route), "ctrv",
  /// "cv". The baselines have no particles: intentions(), combinations() and diagnostics() throw
  /// InputError for them, and a time budget is refused.
  std::string model = "interactive";
};

/// Values of an Engine fixed at construction (and the current N).
struct EngineInfo {
  std::string model;                  ///< EngineOptions::model
  std::string preset;                 ///< the configuration's preset name
  std::string config_json;            ///< the whole configuration as JSON (every key)
  std::size_t configured_particles = 0;  ///< N of the configuration (0 for the baselines)
  std::size_t particles = 0;          ///< N now (lower than configured while the budget is active; 0 for the baselines)
  unsigned threads = 0;               ///< arena threads (0 = all cores)
  double dt_s = 0.2;                  ///< Delta T: updates come a whole multiple of it apart
  std::size_t map_lanes = 0;
};

/// The engine: scene filter (intentions) and interactive predictor (rollouts) on one map, or one of
/// the baselines in its place (EngineOptions::model).
class INTERPLAY_API Engine {
 public:
  /// Loads the map and the configuration. Throws interplay::Error (MapError, InputError) with the
  /// file, key or value at fault (an unknown model names the known ones).
  explicit Engine(const EngineOptions& options);
  /// The same on an already loaded map (options.map is ignored); throws InputError for a null map.
  Engine(std::shared_ptr<const Map> map, const EngineOptions& options);
  ~Engine();
  Engine(Engine&&) noexcept;
  Engine& operator=(Engine&&) noexcept;
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  /// One update with every measurement of time t_s. The first call initialises; later calls must
  /// be later by a whole multiple of dt_s (each dt_s is one filter step). Agents not measured for
  /// more than agent_timeout_s (config, default 1 s) are dropped. Throws InputError naming the
  /// agent id and time for non-finite values, negative speed or size, two different measurements
  /// of one id, or a time that does not increase; the Engine is unchanged then. An exact copy of a
  /// measurement is dropped and counted (diagnostics().duplicates_dropped). Vehicles beyond the
  /// joint filter's 64 at once are predicted by lane-cv (AgentPrediction::fallback).
  void update(double t_s, std::span<const Measurement> measurements);
  /// Drops a tracked agent at once. Throws InputError for an id that is not tracked.
  void remove(AgentId id);

  /// Marginal intentions (route and maneuver probabilities, mean state) of every agent in the
  /// joint filter (not the lane-cv fallback agents), in order of first appearance.
  std::vector<AgentIntention> intentions() const;
  /// Joint P(R, M) over the combinations present, most probable first.
  std::vector<Combination> combinations() const;
  /// Rollouts of every (pruned) combination from the time of the last update. Throws InputError
  /// before the first update, for a horizon that is not a positive multiple of dt_s, or an
  /// unknown ego id.
  ScenePrediction predict(const PredictOptions& options = {}) const;

  /// What the last update did, with its wall time per phase (ms_total, ms_propagate, ...).
  FilterDiagnostics diagnostics() const;
  /// Time of the last update (s). Throws InputError before the first update.
  double time() const;
  EngineInfo info() const;
  /// The map the Engine runs on (for the internal API; map.hpp).
  const Map& map() const;
  std::shared_ptr<const Map> sharedMap() const;

  /// Latency control: when an update's wall time exceeds budget_ms, N is lowered for the
  /// following updates in proportion (to 90 % of what would have fitted, never below
  /// min_particles); after updates that take less than half the budget N grows back by a quarter,
  /// up to the configured N. 0 switches it off and restores the configured N at once.
  /// While active, results depend on the machine's timing and are not reproducible bit for bit.
  /// Throws InputError for a negative or non-finite budget or min_particles 0.
  void setTimeBudget(double budget_ms, std::size_t min_particles = 100);
  double timeBudget() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// interplay's version, "MAJOR.MINOR.PATCH".
INTERPLAY_API const char* version();

}  // namespace interplay
