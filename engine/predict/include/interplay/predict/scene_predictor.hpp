#pragma once
// The paper's predictor: the scene filter for intentions, and for every route/maneuver combination
// present in its particles one multi-agent rollout from the combination's mean state, weighted by
// P(R, M). Combinations are independent and run in parallel. With interactions switched off in the
// configuration this is the map-based model.
//
// Busy scenes: the joint filter holds at most jointCapacity() agents at once. An agent that
// appears while it is full is predicted by lane-cv instead (AgentPrediction::fallback, counted in
// the diagnostics, one note the first time), first come first served: agents keep their place in
// the filter, and when a slot frees the waiting agents move into it in order of first appearance
// at their next measurement (docs/reliability.md).

#include "interplay/filter/config.hpp"
#include "interplay/filter/scene_filter.hpp"
#include "interplay/predict/prediction.hpp"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace interplay {

namespace detail {
struct SceneTablesCache;
}

/// Writes a combination's mean state into particle 0 of `start` (one particle, the filter's agent
/// slots) and which passing orders are hypotheses into `known` (one entry per slot): the start of
/// its rollout.
void loadRolloutStart(const CombinationState& cs, kernels::ParticleStore& start, std::vector<kernels::ManeuverBits>& known);

/// SceneFilter + rollouts behind the Predictor interface ("interactive" or "map-based"). Like the
/// filter, one caller thread per instance: predict() caches its rollout tables.
class ScenePredictor : public Predictor {
 public:
  /// Throws InputError for an invalid configuration.
  ScenePredictor(std::shared_ptr<const Map> map, FilterConfig config);

  /// Agents the joint filter holds at once (kernels::kMaxAgents).
  static std::size_t jointCapacity();

  std::string name() const override;
  /// Updates the filter with the measurements of its agents and the lane-cv fallback with the
  /// others. Throws InputError as SceneFilter::update; nothing changes then.
  void update(double t_s, std::span<const Measurement> measurements) override;
  /// Removes the agent from the filter or the fallback. Throws InputError for an unknown id.
  void remove(AgentId id) override;
  /// The filter's agents' rollouts, then the fallback agents' lane-cv modes (fallback = true).
  /// Throws InputError for an ego agent predicted by the fallback.
  ScenePrediction predict(const PredictOptions& options) const override;

  /// The joint filter (its agents only: intentions(), routes(), ... do not know fallback agents).
  const SceneFilter& filter() const { return filter_; }
  /// The filter's diagnostics of the last update with the fallback counts and notes.
  FilterDiagnostics diagnostics() const;
  /// True when the agent is tracked and predicted by the lane-cv fallback.
  bool isFallback(AgentId id) const;
  /// See SceneFilter::setParticleCount.
  void setParticleCount(std::size_t particles) { filter_.setParticleCount(particles); }

 private:
  ScenePrediction predictJoint(const PredictOptions& options) const;

  struct Tracked {
    AgentId id = 0;
    double last_s = 0.0;  ///< time of its last measurement
    bool joint = false;   ///< in the filter (else in the fallback)
  };
  std::shared_ptr<const Map> map_;
  SceneFilter filter_;
  std::vector<Tracked> tracked_;         ///< every agent, in order of first appearance
  std::unique_ptr<Predictor> fallback_;  ///< lane-cv, made when the filter is first full
  std::size_t fallback_total_ = 0, fallback_promotions_ = 0;
  std::size_t steps_without_update_ = 0, tracks_resumed_ = 0, duplicates_dropped_ = 0;
  std::optional<double> t_last_;         ///< of the last accepted update
  /// Agents that timed out in the last kResumeMemory_s seconds, with the time last measured: one
  /// that comes back with the same id counts as a resumed track.
  std::vector<Tracked> lost_;
  std::vector<std::string> notes_;       ///< this update's notes about the fallback
  bool warned_ = false;                  ///< the note about the first fallback agent was given
  /// The rollout tables of the last prediction and what they were built from (slots, route lanes,
  /// start positions, extension lengths): reused while the route sets stay the same.
  mutable std::vector<double> rollout_key_;
  mutable std::shared_ptr<const kernels::SceneTables> rollout_tables_;
  /// What those builds computed (route profiles, pair relations): a rebuild after one agent's
  /// route set changed computes only that agent's.
  mutable std::shared_ptr<detail::SceneTablesCache> rollout_cache_;
};

}  // namespace interplay
