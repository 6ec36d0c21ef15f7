#pragma once
// Measurement likelihood weighting of every particle.

#include "interplay/kernels/particle_store.hpp"

#include <cstdint>
#include <span>

namespace interplay::kernels {

/// One agent's measurement z = [x, y, theta, v]; present = false for agents not measured this step.
struct AgentMeasurement {
  double x = 0.0, y = 0.0, theta = 0.0, v = 0.0;
  bool present = false;
};

/// Measurement noise standard deviations R = diag(sx^2, sy^2, stheta^2, sv^2).
struct MeasurementSigma {
  double x = 15.0, y = 15.0, theta = 3.14, v = 15.0;
};

/// log N(z | state, R) for one agent, with the normalisation constants (heading difference wrapped
/// to (-pi, pi]). -inf instead of NaN when the state or measurement is not finite.
double measurementLogLikelihood(double x, double y, double theta, double v, const AgentMeasurement& z,
                                const MeasurementSigma& sigma);

/// Adds, for every particle, the log-likelihood of every present measurement (z has one entry per
/// agent slot of the store) to its log weight. Parallel over particles; each particle's sum runs
/// over agents in slot order, so the result does not depend on the thread count. A particle whose
/// state is not finite gets -inf (log weights never become NaN). Throws std::invalid_argument when
/// z.size() != store.agents() or a sigma is not positive and finite.
/// `power` in (0, 1] tempers the likelihood (adds power * log-likelihood): a misspecified action
/// model makes the full likelihood of a whole scene too sharp for the particle set (1: the paper).
void addMeasurementLogLikelihood(ParticleStore& store, std::span<const AgentMeasurement> z,
                                 const MeasurementSigma& sigma, double power = 1.0);

/// The weights of one block of blocked resampling: out[p] = store.log_weight[p] + power * (sum of
/// the log-likelihoods of the present measurements of the agents in `slots`, in the order given).
/// The store is not changed. With every slot in order it is what addMeasurementLogLikelihood adds.
/// Throws std::invalid_argument like addMeasurementLogLikelihood, and when out.size() != N or a
/// slot is out of range.
void blockLogWeights(const ParticleStore& store, std::span<const AgentMeasurement> z, const MeasurementSigma& sigma,
                     double power, std::span<const std::uint32_t> slots, std::span<double> out);

}  // namespace interplay::kernels
