#pragma once
// The plain value types of interplay's public API: measurements in, intentions, predictions and
// diagnostics out. Standard library only, so that embedding code (engine.hpp, the C ABI, the
// Python module) sees no Eigen, TBB or kernel header.
//
// Units and frames, everywhere: positions in metres in the map's frame (the frame of the map
// file: local_x/local_y, or UTM around the load origin for lat/lon maps; INTERACTION tracks agree
// with their maps at origin (0, 0)), headings in radians counter-clockwise from +x, speeds in m/s,
// times in seconds on the caller's clock.

#include "interplay/export.h"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace interplay {

using LaneId = std::int64_t;   ///< id in the source file (OSM lanelet id, JSON lane id)
using AgentId = std::int64_t;  ///< the caller's id of a tracked agent

/// One measured agent at one time: centre position (m, map frame), heading (rad, CCW from +x),
/// speed (m/s, >= 0), box size (m).
struct Measurement {
  AgentId id = 0;
  double x = 0.0, y = 0.0, theta = 0.0, v = 0.0;
  double length_m = 4.5, width_m = 1.8;
};

/// The influence of the action model whose bound decided an agent's acceleration (paper Table I):
/// the tightest upper bound when the action is capped, the binding lower bound when it is raised.
enum class Influence : std::uint8_t {
  free = 0,          ///< nothing binds below the vehicle's comfortable acceleration a_d
  vehicle_dynamics,  ///< the vehicle's own acceleration/braking limits
  speed_limit,       ///< the speed limit (IDM free-road term) or a lower limit ahead
  curvature,         ///< the curve speed of a point ahead on the route
  stop_line,         ///< a stop line (stop sign, all-way stop, red light)
  preceding,         ///< the agent ahead on the same lanes (IDM car following)
  conflict_after,    ///< a conflict area where this agent passes after the other (it yields)
  conflict_before,   ///< a conflict area where this agent passes before the other (it hurries)
};
inline constexpr std::size_t kInfluenceCount = 8;

/// Lower-case name of an influence ("free", "vehicle_dynamics", ...).
INTERPLAY_API const char* toString(Influence influence);

/// Why one action was taken: the binding influence, the mean acceleration taken (m/s^2), the
/// binding bound's value, and, where the influence has one, the other agent and the arc length
/// along the agent's route (m from its route start) of the point that bound (curve, stop line,
/// conflict area entry).
struct ActionExplanation {
  Influence influence = Influence::free;
  double accel_mps2 = 0.0;
  double bound_mps2 = 0.0;
  std::optional<AgentId> other{};
  double at_route_s_m = std::nan("");  ///< NaN when the influence has no point
};

/// The share of the particles (probability mass) whose action an influence bound, with the mean
/// acceleration those particles took.
struct InfluenceShare {
  Influence influence = Influence::free;
  double share = 0.0;
  double mean_accel_mps2 = 0.0;
};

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
  /// What bound the filter's actions for this agent in the last update, by probability mass, most
  /// binding first (empty for models without an action model).
  std::vector<InfluenceShare> influences;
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

/// Where one agent's route evidence came from in the last update's blocked resampling
/// (FilterConfig::blocked_resampling): its route marginal before the weights, weighted by the
/// likelihood of its own measurement only, and by its block's (its own and the block's other
/// agents' measurements), the one it was resampled by. `block` minus `own` is what the other agents'
/// measurements said about this agent's route through the passing orders they share.
struct RouteEvidence {
  AgentId id = 0;
  std::size_t block_agents = 1;  ///< agents in its block (1: own and block are the same)
  /// Per route, in the order of AgentIntention::routes; each sums to 1.
  std::vector<double> prior, own, block;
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
  /// Agents predicted by the lane-cv fallback after this update: the joint filter holds at most
  /// kMaxAgents (64) at once, later vehicles wait outside it (docs/reliability.md).
  std::size_t fallback_agents = 0;
  std::size_t fallback_total = 0;         ///< agents that were ever predicted by the fallback (cumulative)
  std::size_t fallback_promotions = 0;    ///< fallback agents moved into the joint filter when a slot freed (cumulative)
  // Recoveries from faults in the measurements (cumulative; docs/reliability.md):
  std::size_t steps_without_update = 0;   ///< Delta T steps predicted through without an update (frames missing)
  std::size_t tracks_resumed = 0;         ///< agents back with the same id after they had timed out (drawn anew)
  std::size_t duplicates_dropped = 0;     ///< measurements dropped as exact copies of another in the same update
  /// Blocked resampling (FilterConfig::blocked_resampling): blocks resampled this step and agents in
  /// the largest; ess is then the smallest block's. 1 and all agents for joint resampling.
  std::size_t resampling_blocks = 0;
  std::size_t largest_block_agents = 0;
  /// Blocked resampling only: per measured agent with routes, where its route evidence came from
  /// this step (empty with joint resampling).
  std::vector<RouteEvidence> route_evidence;
  double ms_hypotheses = 0.0, ms_propagate = 0.0, ms_weight = 0.0, ms_resample = 0.0, ms_total = 0.0;
  std::vector<std::string> notes;         ///< recoveries of this step, in words
};

/// A predicted (or true) state at an absolute time: centre position (m), heading (rad), speed (m/s).
struct TrajectoryPoint {
  double t_s = 0.0;
  double x = 0.0, y = 0.0, theta = 0.0, v = 0.0;
};

/// One agent's future in one mode: points at t0 + k dt for k = 1..H (t0 itself is not included),
/// each with an isotropic positional standard deviation for likelihood metrics.
struct AgentMode {
  double probability = 0.0;
  std::vector<TrajectoryPoint> points;
  std::vector<double> sigma_m;     ///< same length as points
  std::vector<LaneId> route;       ///< lanes of the mode's route (empty for map-free models)
  std::vector<PassingOrder> orders;///< the mode's passing orders (empty when none)
  bool left_map = false;           ///< the rollout ran past the end of its route (map-free there)
  /// Per point (same length as points, or empty for models without an action model): why the
  /// rollout took the action that led to it.
  std::vector<ActionExplanation> explanation;
  /// Longitudinal variant of the mode ("" when the model has none; "nominal", "slow", "fast",
  /// with 5 or 7 speed variants also "slower", "faster", "slowest", "fastest"; "waits" for a
  /// standing agent): each route/maneuver mode is split into variants that together span how fast
  /// the agent may go, each with its share of the mode's probability (predict/mode_variants.hpp).
  std::string variant;
};

/// All modes of one agent, most probable first. For the scene models a mode is one (route, passing
/// orders) of the agent: the combinations that agree on them are merged into it.
struct AgentPrediction {
  AgentId id = 0;
  std::vector<AgentMode> modes;
  /// True when the agent is beyond the joint filter's capacity (more than 64 agents at once) and
  /// its modes come from the lane-cv model (constant speed along each route) instead of the scene
  /// model; it is then in no SceneMode and has no intentions.
  bool fallback = false;
};

/// One joint combination (R, M) and every agent's trajectory in it.
struct SceneMode {
  double probability = 0.0;
  std::vector<AgentId> agents;                         ///< agent order of trajectories
  std::vector<std::vector<TrajectoryPoint>> trajectories;
  std::vector<std::uint8_t> left_map;                  ///< per agent
};

/// A prediction of the whole scene from time t0.
struct ScenePrediction {
  std::string model;
  double t0_s = 0.0;
  double dt_s = 0.2;
  double horizon_s = 0.0;
  std::vector<SceneMode> combinations;   ///< most probable first
  std::vector<AgentPrediction> agents;   ///< per agent, most probable mode first
  std::size_t combinations_total = 0;    ///< present in the particle set before pruning
  double pruned_probability = 0.0;       ///< probability mass of combinations not rolled out

  /// The agent's prediction, or nullptr.
  const AgentPrediction* agent(AgentId id) const;
};

/// Options of a prediction request.
struct PredictOptions {
  double horizon_s = 10.0;        ///< T: a positive whole multiple of the model's dt
  double min_probability = 0.0;   ///< combinations below this are not rolled out (their mass is reported)
  std::size_t max_combinations = 0;  ///< keep only the most probable M combinations (0 = all)
  /// Condition on one agent's known future (e.g. the ego vehicle's plan): its trajectory is fixed to
  /// these points (at the model's steps; linear interpolation in between, held after the last) and
  /// the other agents react to it.
  std::optional<AgentId> ego{};
  std::vector<TrajectoryPoint> ego_plan{};
};

}  // namespace interplay
