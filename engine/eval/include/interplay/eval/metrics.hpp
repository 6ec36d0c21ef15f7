#pragma once
// Prediction and intention metrics: the paper's (route KL divergence eq. 6, weighted RMSE eq. 8,
// mixture likelihood) and the field's standard ones (ML-FDE, minADE@K, minFDE@K, INTERPRET miss
// rate). Every metric takes a prediction made at t0 and the true trajectory at absolute times, and
// returns nullopt when the truth does not reach t0 + horizon.

#include "interplay/predict/prediction.hpp"

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

namespace interplay {

/// Final displacement error of the most probable mode at t0 + horizon (m).
std::optional<double> mlFde(const AgentPrediction& prediction, std::span<const TrajectoryPoint> truth, double t0_s,
                            double horizon_s);

/// Smallest average displacement error over the K most probable modes, averaged over the mode's
/// points in (t0, t0 + horizon] (m).
std::optional<double> minAde(const AgentPrediction& prediction, std::span<const TrajectoryPoint> truth, double t0_s,
                             double horizon_s, std::size_t k = 6);

/// Smallest final displacement error at t0 + horizon over the K most probable modes (m).
std::optional<double> minFde(const AgentPrediction& prediction, std::span<const TrajectoryPoint> truth, double t0_s,
                             double horizon_s, std::size_t k = 6);

/// INTERPRET miss thresholds for a ground-truth speed v (m/s) at the horizon: lateral 1 m;
/// longitudinal 1 m below 1.4 m/s, 1 + (v - 1.4) / 9.6 m up to 11 m/s, 2 m above.
struct MissThreshold {
  double lateral_m = 1.0;
  double longitudinal_m = 1.0;
};
MissThreshold interpretMissThreshold(double v_mps);

/// INTERPRET miss at t0 + horizon: a mode misses when its error, in the frame of the true heading
/// at the horizon, exceeds either threshold (speed = the true speed at the horizon); the sample is a
/// miss (true) when all of the K most probable modes miss.
std::optional<bool> isMiss(const AgentPrediction& prediction, std::span<const TrajectoryPoint> truth, double t0_s,
                           double horizon_s, std::size_t k = 6);

/// The most probable mode (the first of equal ones), or nullptr for a prediction without modes.
const AgentMode* mostProbableMode(const AgentPrediction& prediction);

/// The most probable mode's error at t0 + horizon in the frame of the true heading there (as the
/// miss rate's frame): along it (+: the prediction is ahead of the truth) and across it (+: left of
/// it), in m; nullopt when the truth or the mode does not reach the horizon.
struct FrameError {
  double along_m = 0.0;
  double across_m = 0.0;
};
std::optional<FrameError> mlErrorInTruthFrame(const AgentPrediction& prediction, std::span<const TrajectoryPoint> truth,
                                              double t0_s, double horizon_s);

/// Paper eq. 8 for one agent at t0 + horizon: sqrt(sum_m P_m |x_m - z|^2), with the mode
/// probabilities renormalised to sum 1 (m).
std::optional<double> weightedRmse(const AgentPrediction& prediction, std::span<const TrajectoryPoint> truth,
                                   double t0_s, double horizon_s);

/// Negative log-likelihood of the true position at t0 + horizon under the mixture of isotropic
/// Gaussians sum_m P_m N(z; x_m, sigma_m^2 I) (probabilities renormalised; sigma floored at
/// sigma_floor_m), in nats.
std::optional<double> mixtureNll(const AgentPrediction& prediction, std::span<const TrajectoryPoint> truth,
                                 double t0_s, double horizon_s, double sigma_floor_m = 0.1);

/// Paper eq. 6 against a one-hot truth: -log max(P(true route), floor). The floor (default 1e-3)
/// keeps a zero estimate finite: the divergence is then at most log(1000) = 6.9 nats.
double routeKl(std::span<const double> route_probabilities, std::size_t true_route, double floor = 1e-3);

/// The q-quantile (0..1) of the values with linear interpolation between order statistics (q = 0.5:
/// the median; 0.99: the p99 of run times); 0 for no values.
double quantile(std::vector<double> values, double q);

}  // namespace interplay
