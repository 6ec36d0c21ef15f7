#pragma once
// Evaluation on recorded traffic (SPEC "Evaluation protocol"): replay track files through every
// model at once, predict every sample_period_s for every vehicle tracked long enough, and compare
// with what it actually did: ML-FDE, weighted RMSE (eq. 8), minADE@6, minFDE@6, INTERPRET miss rate,
// mixture NLL, and the route KL divergence (eq. 6) against the route hypothesis the vehicle actually
// drove, for all samples and for the interacting subset.
#include "interplay/eval/tracks.hpp"
#include "interplay/filter/config.hpp"
#include "interplay/map/map.hpp"
#include "interplay/predict/baselines.hpp"
#include "interplay/predict/prediction.hpp"
#include "interplay/routing/route.hpp"

#include <cstddef>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <vector>

namespace interplay {

/// How a vehicle's true future relates to its route hypotheses at one time.
struct RouteMatch {
  enum class Status {
    Determined,    ///< the future lies on some hypotheses and rules out at least one
    Ambiguous,     ///< the future is consistent with every hypothesis (e.g. standing, or one hypothesis)
    Unmatched,     ///< no hypothesis holds the future (lane change, U-turn, leaving the lanes)
    NoHypotheses,  ///< the vehicle was off the map: no route hypotheses
  };
  Status status = Status::NoHypotheses;
  std::vector<std::size_t> consistent;  ///< indices of the hypotheses the vehicle drives through
};
const char* toString(RouteMatch::Status status);

/// Knobs of the true-route matching.
struct RouteMatchOptions {
  double horizon_m = 30.0;        ///< l_H: how far along each hypothesis the future is checked
  double lateral_margin_m = 1.0;  ///< allowed beyond half the lane width from the centreline
};

/// The hypotheses whose lanes the vehicle actually drives through over the next l_H metres: a
/// hypothesis holds the future when every true position (future[0] = now, then later ones, to the
/// end of the truth) whose projection lies between now and min(now + l_H, end of the route) is
/// within half the lane width + margin of the route's centreline.
RouteMatch matchTrueRoute(const Map& map, std::span<const Route> hypotheses,
                          std::span<const TrajectoryPoint> future, const RouteMatchOptions& options = {});

/// The smallest distance between two polylines given by their points (m); infinity when either is
/// empty. A single point is a degenerate polyline.
double pathDistance(std::span<const TrajectoryPoint> a, std::span<const TrajectoryPoint> b);

/// Per-step and per-prediction progress of a replay.
struct EvalProgress {
  std::size_t frames_done = 0, frames_total = 0;
  std::size_t file = 0, files = 0;
};

/// Settings of an evaluation.
struct EvalOptions {
  std::vector<std::string> models{"interactive", "map-based", "ctrv", "cv"};
  std::vector<double> horizons_s{1.0, 2.0, 3.0, 5.0};
  /// The interactive model's configuration (its dt_s is the replay step for every model);
  /// "map-based" is the same with interactions off.
  FilterConfig filter;
  BaselineConfig baseline;              ///< CTRV and CV (dt_s is set to the filter's)
  double sample_period_s = 1.0;         ///< predictions every this many seconds
  double min_tracked_s = 1.0;           ///< a vehicle is sampled once tracked this long
  double interacting_distance_m = 3.0;  ///< the interacting subset's path distance
  std::size_t max_combinations = 0;     ///< rollouts per prediction of the scene models (0 = all)
  double min_probability = 0.0;         ///< combinations below this are not rolled out
  RouteMatchOptions route_match;        ///< horizon_m is set from filter.route_horizon_m
  /// True routes per file (same order as the files; empty map: none), e.g. from a simulator sidecar.
  std::vector<std::map<AgentId, std::vector<LaneId>>> true_routes;
  /// When set, the predictions of `interpret_model` are written here in the INTERPRET layout
  /// (one case per file and prediction time, sampled vehicles only, 3 s at 10 Hz).
  std::ostream* interpret_csv = nullptr;
  std::string interpret_model;          ///< default: the first model
  std::function<void(const EvalProgress&)> progress;
};

/// A mean over samples.
struct MeanStat {
  double sum = 0.0;
  std::size_t n = 0;
  void add(double v) { sum += v; ++n; }
  std::optional<double> mean() const;
};

/// The metrics of one model on one subset; per-horizon entries are in the order of the horizons.
struct MetricSet {
  std::size_t samples = 0;
  std::vector<MeanStat> ml_fde, wrmse, min_ade6, min_fde6, nll, miss;
  MeanStat route_kl;  ///< over samples with a determined true route (scene models only)
};

/// What one model did.
struct ModelReport {
  std::string name;
  MetricSet all, interacting;
  MeanStat update_ms, predict_ms;   ///< wall time of one update and of one prediction
  std::vector<double> update_ms_steps;  ///< every update (for percentiles)
  MeanStat combinations_rolled_out;     ///< per prediction (scene models)
  MeanStat pruned_probability;          ///< per prediction (scene models)
};

/// The whole evaluation.
struct EvalReport {
  std::vector<std::string> files;
  double step_s = 0.2;
  std::vector<double> horizons_s;
  std::vector<ModelReport> models;
  std::string runtime_model;          ///< whose updates the runtime figures time
  double ms_per_step_mean = 0.0, ms_per_step_p99 = 0.0, agents_per_step_mean = 0.0;
  std::size_t steps = 0;
  std::size_t samples = 0, interacting_samples = 0;
  std::size_t route_determined = 0, route_ambiguous = 0, route_unmatched = 0, route_no_hypotheses = 0;
  std::size_t sidecar_checked = 0, sidecar_agree = 0;  ///< samples with a true route given, matched to it
  std::size_t measurements = 0, measurements_off_map = 0;
  std::size_t vehicle_tracks = 0, pedestrian_tracks = 0;
  double wall_s = 0.0;
  std::vector<std::string> warnings;
};

/// Replays the files (each from its first frame, models reset in between) and evaluates. Throws
/// InputError for an unknown model, horizons that are not positive multiples of the step, a frame
/// period that does not divide the step, or no samples at all.
EvalReport evaluate(std::shared_ptr<const Map> map, const std::vector<TrackFile>& files, const EvalOptions& options);

/// The report as the JSON object of `interplay eval --json` (docs/eval.md).
std::string evalReportToJson(const EvalReport& report, int indent = 2);
/// The report as plain-text tables (all samples, interacting subset, runtime).
std::string evalReportTable(const EvalReport& report);

}  // namespace interplay
