#include "interplay/eval/metrics.hpp"

#include "interplay/core/geometry.hpp"
#include "interplay/error.hpp"
#include "interplay/predict/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <string>
#include <vector>

namespace interplay {

namespace {

// The true state at the horizon for the miss frame. Headings are interpolated along the shorter arc
// so that samples at +179 deg and -179 deg give 180 deg, not 0 deg.
struct TruthState {
  Vec2 position{0.0, 0.0};
  double theta = 0.0;
  double v = 0.0;
};

std::optional<TruthState> truthStateAt(std::span<const TrajectoryPoint> trajectory, double t_s) {
  const auto b = bracketAt(trajectory, t_s);
  if (!b) return std::nullopt;
  const TrajectoryPoint& p = trajectory[b->i];
  const TrajectoryPoint& q = trajectory[b->j];
  TruthState s;
  s.position = positionOf(trajectory, *b);
  s.theta = wrapAngle(p.theta + b->f * wrapAngle(q.theta - p.theta));
  s.v = (1.0 - b->f) * p.v + b->f * q.v;
  return s;
}

std::string agentLabel(const AgentPrediction& prediction) {
  return "agent " + std::to_string(prediction.id);
}

// Probabilities serve as sort keys and weights: a NaN would break the strict weak ordering of the
// sort, and a negative weight would make the RMSE or the mixture meaningless, so both are errors.
void checkPrediction(const AgentPrediction& prediction) {
  for (std::size_t m = 0; m < prediction.modes.size(); ++m) {
    const double p = prediction.modes[m].probability;
    if (!std::isfinite(p) || p < 0.0) {
      throw InputError("metrics: " + agentLabel(prediction) + " mode " + std::to_string(m) +
                       " has probability " + std::to_string(p) + "; expected a finite value >= 0");
    }
  }
}

void checkTimes(double t0_s, double horizon_s) {
  if (!std::isfinite(t0_s)) throw InputError("metrics: prediction time t0 must be finite");
  if (!std::isfinite(horizon_s) || horizon_s <= 0.0) {
    throw InputError("metrics: horizon " + std::to_string(horizon_s) + " s; expected a finite value > 0");
  }
}

void checkK(std::size_t k) {
  if (k == 0) throw InputError("metrics: K must be at least 1");
}

// Indices of the K most probable modes. The contract says modes come most probable first, but a
// stable sort costs nothing at these sizes and keeps ties in the order the model gave them.
std::vector<std::size_t> topModes(const AgentPrediction& prediction, std::size_t k) {
  std::vector<std::size_t> order(prediction.modes.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return prediction.modes[a].probability > prediction.modes[b].probability;
  });
  if (order.size() > k) order.resize(k);
  return order;
}

std::optional<double> finalError(const AgentMode& mode, const Vec2& truth_position, double t_s) {
  const auto x = positionAt(mode.points, t_s);
  if (!x) return std::nullopt;
  return (*x - truth_position).norm();
}

// Mean error over the mode's own samples in (t0, t0 + horizon]; samples the truth does not reach
// (it may start after t0 + dt for an agent that appeared late) are left out rather than guessed.
std::optional<double> averageError(const AgentMode& mode, std::span<const TrajectoryPoint> truth, double t0_s,
                                   double t_end_s) {
  if (!positionAt(mode.points, t_end_s)) return std::nullopt;
  double sum = 0.0;
  std::size_t count = 0;
  for (const TrajectoryPoint& p : mode.points) {
    if (p.t_s <= t0_s + kTrajectoryTimeTolerance_s || p.t_s > t_end_s + kTrajectoryTimeTolerance_s) continue;
    const auto z = positionAt(truth, p.t_s);
    if (!z) continue;
    sum += (Vec2(p.x, p.y) - *z).norm();
    ++count;
  }
  if (count == 0) return std::nullopt;
  return sum / static_cast<double>(count);
}

double sigmaAt(const AgentPrediction& prediction, std::size_t mode_index, const TimeBracket& b) {
  const AgentMode& mode = prediction.modes[mode_index];
  if (mode.sigma_m.size() != mode.points.size()) {
    throw InputError("metrics: " + agentLabel(prediction) + " mode " + std::to_string(mode_index) + " has " +
                     std::to_string(mode.sigma_m.size()) + " sigma values for " +
                     std::to_string(mode.points.size()) + " points; expected one per point");
  }
  return (1.0 - b.f) * mode.sigma_m[b.i] + b.f * mode.sigma_m[b.j];
}

}  // namespace

std::optional<double> mlFde(const AgentPrediction& prediction, std::span<const TrajectoryPoint> truth, double t0_s,
                            double horizon_s) {
  // ML-FDE is minFDE over the single most probable mode; if that mode stops short of the horizon
  // there is no ML error to report (falling back to the next mode would be a different metric).
  return minFde(prediction, truth, t0_s, horizon_s, 1);
}

std::optional<double> minAde(const AgentPrediction& prediction, std::span<const TrajectoryPoint> truth, double t0_s,
                             double horizon_s, std::size_t k) {
  checkTimes(t0_s, horizon_s);
  checkK(k);
  checkPrediction(prediction);
  const double t_end = t0_s + horizon_s;
  if (!positionAt(truth, t_end)) return std::nullopt;
  std::optional<double> best;
  for (const std::size_t m : topModes(prediction, k)) {
    const auto e = averageError(prediction.modes[m], truth, t0_s, t_end);
    if (e && (!best || *e < *best)) best = e;
  }
  return best;
}

std::optional<double> minFde(const AgentPrediction& prediction, std::span<const TrajectoryPoint> truth, double t0_s,
                             double horizon_s, std::size_t k) {
  checkTimes(t0_s, horizon_s);
  checkK(k);
  checkPrediction(prediction);
  const double t_end = t0_s + horizon_s;
  const auto z = positionAt(truth, t_end);
  if (!z) return std::nullopt;
  std::optional<double> best;
  for (const std::size_t m : topModes(prediction, k)) {
    const auto e = finalError(prediction.modes[m], *z, t_end);
    if (e && (!best || *e < *best)) best = e;
  }
  return best;
}

MissThreshold interpretMissThreshold(double v_mps) {
  if (std::isnan(v_mps)) throw InputError("metrics: miss threshold for a NaN speed");
  MissThreshold th;
  if (v_mps < 1.4) {
    th.longitudinal_m = 1.0;
  } else if (v_mps <= 11.0) {
    th.longitudinal_m = 1.0 + (v_mps - 1.4) / 9.6;
  } else {
    th.longitudinal_m = 2.0;
  }
  return th;
}

std::optional<bool> isMiss(const AgentPrediction& prediction, std::span<const TrajectoryPoint> truth, double t0_s,
                           double horizon_s, std::size_t k) {
  checkTimes(t0_s, horizon_s);
  checkK(k);
  checkPrediction(prediction);
  const double t_end = t0_s + horizon_s;
  const auto z = truthStateAt(truth, t_end);
  if (!z) return std::nullopt;
  const MissThreshold th = interpretMissThreshold(z->v);
  const Vec2 along(std::cos(z->theta), std::sin(z->theta));
  const Vec2 across(-along.y(), along.x());
  bool any_mode = false;
  for (const std::size_t m : topModes(prediction, k)) {
    const auto x = positionAt(prediction.modes[m].points, t_end);
    if (!x) continue;
    any_mode = true;
    const Vec2 e = *x - z->position;
    const double longitudinal = std::abs(e.dot(along));
    const double lateral = std::abs(e.dot(across));
    // Strict: an error exactly at a threshold is still a hit, as in the INTERPRET definition.
    const bool mode_misses = lateral > th.lateral_m || longitudinal > th.longitudinal_m;
    if (!mode_misses) return false;
  }
  if (!any_mode) return std::nullopt;
  return true;
}

const AgentMode* mostProbableMode(const AgentPrediction& prediction) {
  checkPrediction(prediction);
  const std::vector<std::size_t> top = topModes(prediction, 1);
  return top.empty() ? nullptr : &prediction.modes[top.front()];
}

std::optional<FrameError> mlErrorInTruthFrame(const AgentPrediction& prediction, std::span<const TrajectoryPoint> truth,
                                              double t0_s, double horizon_s) {
  checkTimes(t0_s, horizon_s);
  const AgentMode* mode = mostProbableMode(prediction);
  if (!mode) return std::nullopt;
  const double t_end = t0_s + horizon_s;
  const auto z = truthStateAt(truth, t_end);
  const auto x = positionAt(mode->points, t_end);
  if (!z || !x) return std::nullopt;
  const Vec2 along(std::cos(z->theta), std::sin(z->theta));
  const Vec2 e = *x - z->position;
  return FrameError{e.dot(along), e.dot(Vec2(-along.y(), along.x()))};
}

std::optional<double> weightedRmse(const AgentPrediction& prediction, std::span<const TrajectoryPoint> truth,
                                   double t0_s, double horizon_s) {
  checkTimes(t0_s, horizon_s);
  checkPrediction(prediction);
  const double t_end = t0_s + horizon_s;
  const auto z = positionAt(truth, t_end);
  if (!z) return std::nullopt;
  // Renormalise over the modes that reach the horizon, so that a model which pruned or truncated
  // some modes is judged on the distribution it actually predicts there.
  double mass = 0.0;
  double weighted_sq = 0.0;
  for (const AgentMode& mode : prediction.modes) {
    const auto x = positionAt(mode.points, t_end);
    if (!x) continue;
    mass += mode.probability;
    weighted_sq += mode.probability * (*x - *z).squaredNorm();
  }
  if (!(mass > 0.0)) return std::nullopt;
  return std::sqrt(weighted_sq / mass);
}

std::optional<double> mixtureNll(const AgentPrediction& prediction, std::span<const TrajectoryPoint> truth,
                                 double t0_s, double horizon_s, double sigma_floor_m) {
  checkTimes(t0_s, horizon_s);
  checkPrediction(prediction);
  if (!std::isfinite(sigma_floor_m) || sigma_floor_m <= 0.0) {
    throw InputError("metrics: sigma floor " + std::to_string(sigma_floor_m) + " m; expected a finite value > 0");
  }
  const double t_end = t0_s + horizon_s;
  const auto z = positionAt(truth, t_end);
  if (!z) return std::nullopt;
  // log(p_m N(z; x_m, s^2 I)) per mode, combined by log-sum-exp: a truth many sigmas away from every
  // mode underflows exp() to 0 in linear space, but its NLL is large and finite.
  std::vector<double> log_terms;
  double mass = 0.0;
  for (std::size_t m = 0; m < prediction.modes.size(); ++m) {
    const AgentMode& mode = prediction.modes[m];
    const auto b = bracketAt(mode.points, t_end);
    if (!b) continue;
    const double sigma = std::max(sigmaAt(prediction, m, *b), sigma_floor_m);
    mass += mode.probability;
    if (mode.probability <= 0.0) continue;  // contributes nothing; log(0) would poison the maximum
    const double d2 = (positionOf(mode.points, *b) - *z).squaredNorm();
    const double s2 = sigma * sigma;
    log_terms.push_back(std::log(mode.probability) - std::log(2.0 * std::numbers::pi * s2) - d2 / (2.0 * s2));
  }
  if (!(mass > 0.0) || log_terms.empty()) return std::nullopt;
  const double top = *std::max_element(log_terms.begin(), log_terms.end());
  double sum = 0.0;
  for (const double l : log_terms) sum += std::exp(l - top);
  return -(top + std::log(sum) - std::log(mass));
}

double routeKl(std::span<const double> route_probabilities, std::size_t true_route, double floor) {
  if (true_route >= route_probabilities.size()) {
    throw InputError("routeKl: true route " + std::to_string(true_route) + " out of range; there are " +
                     std::to_string(route_probabilities.size()) + " route probabilities");
  }
  for (std::size_t j = 0; j < route_probabilities.size(); ++j) {
    const double p = route_probabilities[j];
    if (!std::isfinite(p) || p < 0.0) {
      throw InputError("routeKl: route " + std::to_string(j) + " has probability " + std::to_string(p) +
                       "; expected a finite value >= 0");
    }
  }
  if (!std::isfinite(floor) || floor <= 0.0) {
    throw InputError("routeKl: floor " + std::to_string(floor) + "; expected a finite value > 0");
  }
  // With a one-hot truth, sum_j r_GT,j log(r_GT,j / P_j) keeps only the true route's term. The
  // estimate is taken as given (not renormalised): mass the model lost to pruned hypotheses counts
  // against it, as it would in the paper's particle estimate.
  return -std::log(std::max(route_probabilities[true_route], floor));
}

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (pos - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

}  // namespace interplay
