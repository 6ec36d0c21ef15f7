#pragma once
// Predictions: the common result type of every model (interactive, map-based, CTRV, CV), and the
// interface they share so that evaluations can treat them alike.

#include "interplay/types.hpp"

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace interplay {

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
