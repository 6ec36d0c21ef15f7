#pragma once
// The breakdown of an evaluation (`interplay eval --breakdown FILE.csv`): one row per sample and
// model with the sample's circumstances (speed and acceleration at t0, whether the most probable
// mode took the true route, the influence that bound its first second, P of the true route) and
// its errors along and across the true direction of travel; the summary of those rows by speed
// band, binding influence and route correctness; and the calibration of predicted route
// probabilities against the routes actually driven.

#include "interplay/predict/mode_variants.hpp"  // kStandingSpeed_mps: the same "standing" as the predictions'
#include "interplay/predict/prediction.hpp"
#include "interplay/types.hpp"

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace interplay {

/// The speed band of a speed at t0: "standing" (< 0.5 m/s), "<4", "4-8", ">=8" (m/s).
const char* speedBand(double speed_mps);

/// The influence that bound the first `window_s` seconds of a mode: the one that binds the most of
/// the mode's points with t in (t0, t0 + window] (ties: the one that binds first); nullopt when the
/// mode has no explanation (models without an action model) or no point in the window. Throws
/// InputError when the explanation is neither empty nor one per point.
std::optional<Influence> bindingInfluence(const AgentMode& mode, double t0_s, double window_s = 1.0);

/// Uniform guess over an agent's k route hypotheses, k_true of them consistent with the truth:
/// -log(k_true / k) nats. Throws InputError unless 0 < k_true <= k.
double uniformRouteKl(std::size_t k_true, std::size_t k);

/// Speed at t0 (|v| of the recording at the point at t0) and acceleration there: the central
/// difference of the speed over the neighbouring recorded points, (v[i+1] - v[i-1]) / (t[i+1] -
/// t[i-1]) (0.2 s at 10 Hz without gaps); one-sided at a track's first or last point; nullopt
/// for a track of one point. nullopt as a whole when the truth has no point at t0.
struct KinematicsAtT0 {
  double speed_mps = 0.0;
  std::optional<double> accel_mps2;
};
std::optional<KinematicsAtT0> kinematicsAt(std::span<const TrajectoryPoint> truth, double t0_s);

/// One sample of one model.
struct BreakdownRow {
  std::string file;
  std::string model;
  AgentId track = 0;
  double t0_s = 0.0;
  double speed_mps = 0.0;
  std::optional<double> accel_mps2;
  bool interacting = false;
  /// Route hypotheses k and those consistent with the truth (0, 0 unless the true route is determined).
  std::size_t routes = 0, routes_true = 0;
  std::optional<double> p_true_route;     ///< P of the consistent hypotheses (determined samples, scene models)
  std::optional<bool> ml_route_true;      ///< the most probable mode's route is a consistent one (same)
  std::optional<Influence> binding_1s;    ///< bindingInfluence of the most probable mode
  /// Per horizon (in the report's order): ML-FDE, and the ML error along (+: ahead of the truth) and
  /// across (+: left of it) the true heading at the horizon; nullopt where the truth or the mode ends.
  std::vector<std::optional<double>> ml_fde, along_m, across_m;
};

/// The row of a sample: what the prediction and the truth (the whole recorded track) say. The
/// route fields are left for the caller (they need the route hypotheses). Throws InputError when
/// the truth has no point at t0.
BreakdownRow breakdownRow(const AgentPrediction& prediction, std::span<const TrajectoryPoint> truth, double t0_s,
                          std::span<const double> horizons_s);

/// Sets the route fields of a row from the agent's route beliefs (probabilities by hypothesis) and
/// the hypotheses consistent with the truth (a determined match).
void setRouteFields(BreakdownRow& row, const AgentPrediction& prediction, std::span<const RouteBelief> routes,
                    std::span<const std::size_t> consistent);

/// The rows as CSV (header line first; columns in docs/eval.md).
std::string breakdownCsv(std::span<const BreakdownRow> rows, std::span<const double> horizons_s);

/// Means over one group of rows.
struct BreakdownGroup {
  std::size_t samples = 0;
  struct Mean {
    double sum = 0.0;
    std::size_t n = 0;
  };
  std::vector<Mean> ml_fde, along, along_abs, across_abs;  ///< per horizon
  Mean p_true_route;
};

/// The summary of one model's rows: groups by speed band ("standing", "<4", "4-8", ">=8"), by the
/// binding influence of the first second (toString(Influence), "none" without explanation) and by
/// route correctness ("true", "wrong", "undetermined"); keys in that order, groups without rows
/// left out (speed bands: always all four).
struct BreakdownSummary {
  std::string model;
  std::vector<std::pair<std::string, BreakdownGroup>> speed_band, binding_influence, route;
};
std::vector<BreakdownSummary> summarizeBreakdown(std::span<const BreakdownRow> rows, std::span<const std::string> models,
                                                 std::size_t horizons);

/// Calibration of predicted route probabilities: (sample, hypothesis) pairs of determined samples
/// binned by predicted P (bin b holds [b/B, (b+1)/B), the last one includes 1), with the mean
/// predicted P and how many of them were driven (consistent with the truth).
struct RouteCalibration {
  struct Bin {
    double p_sum = 0.0;
    std::size_t pairs = 0, driven = 0;
  };
  std::vector<Bin> bins = std::vector<Bin>(10);
  /// Adds one determined sample: P per hypothesis and the consistent hypotheses.
  void add(std::span<const RouteBelief> routes, std::span<const std::size_t> consistent);
  std::size_t pairs() const;
};

}  // namespace interplay
