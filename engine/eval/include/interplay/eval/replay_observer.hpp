#pragma once
// A watcher of the replay in evaluate(): sees every model after every step and every prediction it
// makes, e.g. to record them for the page of `interplay view` (view_data.hpp).

#include "interplay/eval/tracks.hpp"
#include "interplay/predict/prediction.hpp"

#include <cstddef>
#include <span>

namespace interplay {

/// Called by evaluate() on the replay's thread, in replay order. The references are valid only
/// during the call.
class ReplayObserver {
 public:
  virtual ~ReplayObserver() = default;
  /// The replay of files[index] starts, with fresh models.
  virtual void beginFile(std::size_t index, const TrackFile& file) = 0;
  /// Every model (in EvalOptions::models order) has been updated with the measurements of t_s.
  virtual void updated(double t_s, std::span<const Predictor* const> models) = 0;
  /// Model `model` (index into EvalOptions::models) predicted the scene at a sample time.
  virtual void predicted(std::size_t model, const Predictor& predictor, const ScenePrediction& prediction) = 0;
  /// The replay of files[index] ended.
  virtual void endFile(std::size_t index) = 0;
};

}  // namespace interplay
