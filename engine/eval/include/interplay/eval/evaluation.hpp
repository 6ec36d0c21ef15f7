#pragma once
// Evaluation on recorded traffic (SPEC "Evaluation protocol"): replay track files through every
// model at once, predict every sample_period_s for every vehicle tracked long enough, and compare
// with what it actually did: ML-FDE, weighted RMSE (eq. 8), minADE@6, minFDE@6, INTERPRET miss rate,
// mixture NLL, and the route KL divergence (eq. 6) against the route hypothesis the vehicle actually
// drove, for all samples and for the interacting subset.
#include "interplay/eval/eval_report.hpp"
#include "interplay/eval/replay_observer.hpp"
#include "interplay/eval/tracks.hpp"
#include "interplay/eval/true_route.hpp"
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
#include <string_view>
#include <vector>

namespace interplay {

/// Per-step and per-prediction progress of a replay.
struct EvalProgress {
  std::size_t frames_done = 0, frames_total = 0;
  std::size_t file = 0, files = 0;
};

/// Settings of an evaluation.
struct EvalOptions {
  std::vector<std::string> models{"interactive", "map-based", "lane-cv", "ctrv", "cv"};
  std::vector<double> horizons_s{1.0, 2.0, 3.0, 5.0};
  /// The interactive model's configuration (its dt_s is the replay step for every model);
  /// "map-based" is the same with interactions off.
  FilterConfig filter;
  BaselineConfig baseline;              ///< CTRV, CV and lane-cv's CV (dt_s is set to the filter's)
  LaneCvConfig lane_cv;                 ///< route_horizon_m is set from filter.route_horizon_m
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
  /// Keep one BreakdownRow per sample and model in EvalReport::breakdown (`--breakdown`).
  bool breakdown = false;
  std::function<void(const EvalProgress&)> progress;
  /// Sees every step and prediction of the replay (e.g. `interplay view`); nullptr: none.
  ReplayObserver* observer = nullptr;
};

/// The checks of evaluate() that do not depend on the files (the configuration, the models, the
/// horizons and sample period against the step); throws InputError.
void checkEvalOptions(const EvalOptions& options);

/// Replays the files (each from its first frame, models reset in between) and evaluates. Throws
/// InputError for an unknown model, horizons that are not positive multiples of the step, a frame
/// period that does not divide the step, or no samples at all.
EvalReport evaluate(std::shared_ptr<const Map> map, const std::vector<TrackFile>& files, const EvalOptions& options);

// An evaluation put together from parts, one per file, computed anywhere (`interplay eval` under
// mpirun, docs/cluster.md). evaluate() is exactly: a frame, evaluateFile() of every file merged
// into it in file order with mergeEvalReport(), and finishEvalReport(); so parts computed in other
// processes and merged in the same order give bit-identical metrics.

/// An empty report of the options' models and horizons (what parts are merged into).
EvalReport evalReportFrame(const EvalOptions& options);
/// One file's part: its sums and counts (no means, no p99; wall_s its own). `file_index` picks its
/// true routes (options.true_routes[file_index], when there) and is what options.progress and the
/// observer see as the file; progress counts this file's frames only. Throws InputError as
/// evaluate() does, and when options.interpret_csv is set (the INTERPRET cases are numbered across
/// files: use evaluate()).
EvalReport evaluateFile(std::shared_ptr<const Map> map, const TrackFile& file, const EvalOptions& options, std::size_t file_index);
/// Adds a part (of the same models, horizons and step) to `total`: sums, counts, files, warnings,
/// runtime samples and breakdown rows. Throws Error for a part of another shape.
void mergeEvalReport(EvalReport& total, const EvalReport& part);
/// The figures derived from the sums (runtime mean and p99, agents per step, the off-map warning).
/// Throws InputError when there is no sample at all.
void finishEvalReport(EvalReport& report, const EvalOptions& options);
/// A part as bytes (CBOR) and back, losslessly (every double bit for bit), to send it between
/// processes. parseEvalPart throws Error naming `what` for bytes that are not a part.
std::string serialiseEvalPart(const EvalReport& part);
EvalReport parseEvalPart(std::string_view bytes, const std::string& what);

}  // namespace interplay
