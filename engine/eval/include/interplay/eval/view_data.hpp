#pragma once
// The data of the replay page of `interplay view` (docs/view.md): the map, every track, and what
// each model believed and predicted during a replay by evaluate(), as one JSON object per track
// file. The page itself (HTML, script, style) is the program's (tools/view/).

#include "interplay/eval/replay_observer.hpp"
#include "interplay/map/map.hpp"

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace interplay {

/// What goes on the page besides the replay itself.
struct ViewOptions {
  std::vector<std::string> models;              ///< the replay's models, as in EvalOptions::models
  double step_s = 0.2;                          ///< the replay step (the filter's dt_s)
  double every_s = 1.0;                         ///< the prediction period (EvalOptions::sample_period_s)
  double horizon_s = 3.0;                       ///< predicted points kept per mode, to this horizon
  std::vector<double> error_horizons_s{1.0, 2.0, 3.0};  ///< ML-FDE and minFDE@6 at these horizons
  double min_mode_probability = 0.01;           ///< less probable modes are not kept (their mass is)
  std::size_t max_modes = 8;                    ///< at most this many modes per agent and prediction
  std::size_t max_maneuvers = 6;                ///< at most this many maneuvers per agent and prediction,
                                                ///< none below half the modes' minimum probability
  std::string map_name;                         ///< shown on the page, e.g. the map file's name
};

/// Records a replay for the page: give it to EvalOptions::observer. At the end of every file's
/// replay it hands the page data (one JSON object) to the sink. Throws InputError from the
/// constructor for no models, a non-positive step, period or horizon.
class ViewRecorder final : public ReplayObserver {
 public:
  using PageSink = std::function<void(std::size_t file, const std::string& page_json)>;
  ViewRecorder(std::shared_ptr<const Map> map, ViewOptions options, PageSink sink);
  ~ViewRecorder() override;
  ViewRecorder(const ViewRecorder&) = delete;
  ViewRecorder& operator=(const ViewRecorder&) = delete;

  void beginFile(std::size_t index, const TrackFile& file) override;
  void updated(double t_s, std::span<const Predictor* const> models) override;
  void predicted(std::size_t model, const Predictor& predictor, const ScenePrediction& prediction) override;
  void endFile(std::size_t index) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Whether two route hypotheses (lane ids) are the same route at different times: the lanes they
/// both hold come in the same order with no other lane between them (one may have dropped lanes
/// behind the agent or grown ahead of it). The page draws such routes as one line over time.
bool routesContinue(const std::vector<LaneId>& earlier, const std::vector<LaneId>& later);

}  // namespace interplay
