#pragma once
// The report of an evaluation (`interplay eval`): the metrics per model for all samples and the
// interacting subset, runtime, counts; as JSON (docs/eval.md) and as text tables.

#include "interplay/eval/breakdown.hpp"

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace interplay {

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
  /// What a uniform guess over the same hypotheses scores on the same samples: -log(k_true / k).
  MeanStat route_kl_uniform;
};

/// What one model did.
struct ModelReport {
  std::string name;
  MetricSet all, interacting;
  MeanStat update_ms, predict_ms;   ///< wall time of one update and of one prediction
  std::vector<double> update_ms_steps;  ///< every update (for percentiles)
  MeanStat combinations_rolled_out;     ///< per prediction (scene models)
  MeanStat pruned_probability;          ///< per prediction (scene models)
  /// The filter's health per update (scene models, updates with particles): ESS / N (the smallest
  /// block's with blocked resampling), whether it was below 0.1 N (1 or 0), and the agents of the
  /// largest resampling block.
  MeanStat ess_fraction, ess_below_tenth, largest_block_agents;
  RouteCalibration route_calibration;   ///< P(route) against the route driven (scene models, all samples)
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
  double agents_step_sum = 0.0;       ///< agents tracked, summed over the steps
  std::size_t samples = 0, interacting_samples = 0;
  std::size_t route_determined = 0, route_ambiguous = 0, route_unmatched = 0, route_no_hypotheses = 0;
  std::size_t sidecar_checked = 0, sidecar_agree = 0;  ///< samples with a true route given, matched to it
  std::size_t measurements = 0, measurements_off_map = 0;
  std::size_t vehicle_tracks = 0, pedestrian_tracks = 0;
  double wall_s = 0.0;
  /// Under mpirun (docs/cluster.md): what every rank did; empty for one process's evaluate().
  struct RankRuntime {
    int rank = 0;
    std::size_t files = 0, failed = 0;
    double cost = 0.0;    ///< the assigned length (track rows)
    double busy_s = 0.0;  ///< time in its files' evaluation
    std::size_t message_bytes = 0;  ///< what it sent to rank 0 (its files' parts)
  };
  std::vector<RankRuntime> ranks;
  /// Files that could not be evaluated ("FILE: error (rank R)"); a report with any is incomplete.
  std::vector<std::string> failed;
  std::vector<std::string> warnings;
  /// One row per sample and model when EvalOptions::breakdown is set (file, time, model, sample order).
  std::vector<BreakdownRow> breakdown;
};

/// The report as the JSON object of `interplay eval --json` (docs/eval.md).
std::string evalReportToJson(const EvalReport& report, int indent = 2);
/// The report as plain-text tables (all samples, interacting subset, runtime, route calibration).
std::string evalReportTable(const EvalReport& report);

}  // namespace interplay
