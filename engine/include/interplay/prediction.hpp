#pragma once
// Predictions: the common result type of every model (interactive, map-based, CTRV, CV), and the
// interface they share so that evaluations can treat them alike.

#include "interplay/map.hpp"
#include "interplay/scene_filter.hpp"

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace interplay {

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
};

/// All modes of one agent, most probable first. For the scene models a mode is one (route, passing
/// orders) of the agent: the combinations that agree on them are merged into it.
struct AgentPrediction {
  AgentId id = 0;
  std::vector<AgentMode> modes;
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
  std::optional<AgentId> ego;
  std::vector<TrajectoryPoint> ego_plan;
};

/// What every model offers: updates with measurements, predictions of the scene.
class Predictor {
 public:
  virtual ~Predictor() = default;
  virtual std::string name() const = 0;
  /// See SceneFilter::update; the same errors.
  virtual void update(double t_s, std::span<const Measurement> measurements) = 0;
  /// Forgets a tracked agent at once (e.g. its track ended), instead of waiting for the timeout.
  /// Throws InputError for an id that is not tracked.
  virtual void remove(AgentId id) = 0;
  /// Throws InputError before the first update, for a horizon <= 0 or not a multiple of dt, or for
  /// an ego id that is not tracked.
  virtual ScenePrediction predict(const PredictOptions& options) const = 0;
};

}  // namespace interplay
