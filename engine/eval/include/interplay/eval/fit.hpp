#pragma once
// `interplay fit`: the model's parameters estimated from recorded traffic (docs/fit.md).
//
// Every vehicle's route is taken in hindsight (the route hypothesis it actually drove, as the
// route KL of eval decides it), the passing orders at conflict areas from who actually entered
// first, and every other vehicle's state from the recording. Given those, the action model's
// influences are deterministic functions of the parameters, and the recorded accelerations and
// yaw rates have a likelihood under the filter's action distribution N(mu(theta), sigma). The fit:
//  1. action:   a_d, b_d, T_d, d_d, desired_speed_factor, a_lat, conflict and yield time gaps, sigma_a and the
//               sampling factor by maximum likelihood of the recorded accelerations (Nelder-Mead in
//               log space, standard errors from the Hessian's diagonal);
//  2. lane keeping: lookahead_time, lookahead_min, lateral_offset_time and sigma_thetadot by
//               maximum likelihood of the recorded yaw rates;
//  3. continuity: the time constants with which the residuals (recorded minus model action) decay,
//               from their lag-one autocorrelation (an Ornstein-Uhlenbeck residual, whose expected
//               future is exactly the rollouts' relaxation), and the spread of the persistent part
//               (the mean residual over 3 s windows) for the longitudinal mode variants;
//  4. standing: the rate at which standing vehicles start (exponential waiting time with censoring);
//  5. process noise: Q_x/Q_y from the position residuals of the kinematics under the recorded action;
//  6. replay grids (optional): one parameter at a time chosen over a grid of values by the ML-FDE at
//               3 s of filter replays of the files, everything else kept; for what the one-step
//               likelihood of stage 1 cannot see (how early braking starts, several steps ahead);
//  7. tempering: the likelihood power by the route log score (route KL) of filter replays of the
//               files. With R fixed, the power is the same as fitting an effective R = R / sqrt(power).
// Deterministic: no random draws outside the filter replays, which use the configuration's seed.

#include "interplay/eval/tracks.hpp"
#include "interplay/filter/config.hpp"
#include "interplay/map/map.hpp"
#include "interplay/types.hpp"

#include <array>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace interplay {

/// One recording and its map.
struct FitFile {
  std::shared_ptr<const Map> map;
  TrackFile tracks;
};

/// A parameter chosen by filter replays (stage 6): its configuration key (JSON pointer, as in the
/// report, e.g. "/action/idm_time_headway_s") and the values tried besides the current one.
struct ReplayGrid {
  std::string key;
  std::vector<double> values;
};

struct FitOptions {
  FilterConfig start;                        ///< the starting point (and everything not fitted)
  std::size_t max_evaluations = 400;         ///< per Nelder-Mead stage
  std::vector<double> likelihood_powers{1.0, 0.3, 0.1, 0.03, 0.01};  ///< empty: keep start's power
  double filter_duration_s = 60.0;           ///< seconds of each file replayed per power or grid value (0: all)
  /// Stage 6, in order: each key is set to the grid value (or the value it had) whose replays have
  /// the lowest mean ML-FDE at 3 s. Empty: no such stage.
  std::vector<ReplayGrid> replay_grids;
  /// Progress: stage name and a fraction in [0, 1] of that stage.
  std::function<void(const std::string&, double)> progress;
  /// A fit spread over processes (`interplay fit` under mpirun, docs/cluster.md): each holds some
  /// of the files, `file_indices` their places among all files (empty: 0, 1, ...), and `combine`
  /// sums the files' contributions over every process. Its rows are this process's files, each
  /// its index and then `width` values; it returns the sums over all files of all processes,
  /// added in file order (as fit_detail::sumRowsInFileOrder does for one process), the same on
  /// every process. Every sum of the fit (the likelihoods at every simplex point, the influences,
  /// the residual statistics, the tempering's replays) is such a sum, so the fitted parameters
  /// equal one process's. Empty: this process has every file.
  std::vector<std::size_t> file_indices;
  std::function<std::vector<double>(const std::vector<double>& rows, std::size_t width)> combine;
};

/// One fitted parameter: its configuration key (JSON path), start and fitted value, standard error
/// (NaN when not available).
struct FitParameter {
  std::string key;
  double before = 0.0, value = 0.0, std_error = 0.0;
};

/// One stage of the fit and its log-likelihood (sum over its samples) before and after.
struct FitStage {
  std::string name;
  std::size_t samples = 0;
  double loglik_before = 0.0, loglik_after = 0.0;
  std::size_t evaluations = 0;
  std::vector<FitParameter> parameters;
  std::string note;
};

/// How much an influence explains: the samples whose action it bound, their mean log-likelihood
/// and mean residual (recorded minus model acceleration), with the start and the fitted parameters.
struct InfluenceFit {
  Influence influence = Influence::free;
  std::size_t samples_before = 0, samples_after = 0;
  double loglik_before = 0.0, loglik_after = 0.0;      ///< mean per sample
  double residual_before = 0.0, residual_after = 0.0;  ///< mean, m/s^2
};

/// What the filter replays of all files scored with one configuration.
struct ReplayScore {
  double route_kl = 0.0;        ///< mean over determined samples of all replayed files
  double ml_fde_1s = 0.0, ml_fde_3s = 0.0, ml_fde_5s = 0.0;
  std::size_t samples = 0;         ///< samples with a route KL
  std::size_t predictions_3s = 0;  ///< predictions scored at 3 s
};

/// One point of the tempering grid.
struct PowerScore : ReplayScore {
  double power = 1.0;
};

/// One point of a replay grid (stage 6); `current` marks the value the parameter had before.
struct GridScore : ReplayScore {
  std::string key;
  double value = 0.0;
  bool current = false;
};

struct FitReport {
  FilterConfig config;  ///< the fitted configuration
  std::vector<std::string> files;
  std::size_t vehicle_steps = 0, samples = 0, samples_without_route = 0;
  std::vector<FitStage> stages;
  std::array<InfluenceFit, kInfluenceCount> influences{};
  std::vector<PowerScore> powers;
  std::vector<GridScore> grid;
  std::vector<std::string> notes;
};

/// Throws InputError, naming the key, when a replay grid of the options could not be replayed from
/// their start: a key that is no real number of the configuration, a value the configuration or
/// the replays do not accept, or the tempering's own key while tempering is on. fitModel checks
/// this before any stage; a caller can check it before reading the files.
void checkReplayGrids(const FitOptions& options);

/// Fits the model to the files. Throws InputError when the files hold no usable samples.
FitReport fitModel(const std::vector<FitFile>& files, const FitOptions& options);

/// The report as JSON (the fitted configuration under "config").
std::string fitReportJson(const FitReport& report, int indent = 2);

/// The report as text tables for the terminal.
std::string fitReportText(const FitReport& report);

namespace fit_detail {

/// The value of a real-valued configuration key (a JSON pointer into toJson(config), as the
/// report's keys are written, e.g. "/action/idm_time_headway_s"). Throws InputError naming the key
/// when it is not one.
double configValue(const FilterConfig& config, const std::string& key);

/// The configuration with that key set to `value` (validated; InputError when it is not valid).
FilterConfig withConfigValue(const FilterConfig& config, const std::string& key, double value);

/// Minimises f from x0 with the Nelder-Mead simplex (reflection 1, expansion 2, contraction 1/2,
/// shrink 1/2), initial simplex x0 + step e_i, until the spread of the simplex values is below
/// tolerance or max_evaluations is reached. Deterministic. Returns the best point; evaluations
/// receives the number of calls.
/// The sums over rows of (file index, `width` values), added in increasing file index (rows of
/// one index in their order). Throws Error when rows.size() is not a multiple of width + 1.
std::vector<double> sumRowsInFileOrder(const std::vector<double>& rows, std::size_t width);

std::vector<double> nelderMead(const std::function<double(const std::vector<double>&)>& f, std::vector<double> x0,
                               double step, std::size_t max_evaluations, double tolerance, std::size_t& evaluations);

}  // namespace fit_detail

}  // namespace interplay
