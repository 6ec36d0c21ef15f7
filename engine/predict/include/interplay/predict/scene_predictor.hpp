#pragma once
// The paper's predictor: the scene filter for intentions, and for every route/maneuver combination
// present in its particles one multi-agent rollout from the combination's mean state, weighted by
// P(R, M). Combinations are independent and run in parallel. With interactions switched off in the
// configuration this is the map-based model.

#include "interplay/filter/config.hpp"
#include "interplay/filter/scene_filter.hpp"
#include "interplay/predict/prediction.hpp"

#include <memory>
#include <string>

namespace interplay {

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

  std::string name() const override;
  void update(double t_s, std::span<const Measurement> measurements) override;
  void remove(AgentId id) override { filter_.remove(id); }
  ScenePrediction predict(const PredictOptions& options) const override;

  const SceneFilter& filter() const { return filter_; }
  /// See SceneFilter::setParticleCount.
  void setParticleCount(std::size_t particles) { filter_.setParticleCount(particles); }

 private:
  std::shared_ptr<const Map> map_;
  SceneFilter filter_;
  /// The rollout tables of the last prediction and what they were built from (slots, route lanes,
  /// start positions, extension lengths): reused while the route sets stay the same.
  mutable std::vector<double> rollout_key_;
  mutable std::shared_ptr<const kernels::SceneTables> rollout_tables_;
};

}  // namespace interplay
