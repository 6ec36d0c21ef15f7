// Measurement likelihood weighting.
//
// The per-particle sum runs over agent slots in slot order and each particle is written by exactly
// one task, so the result does not depend on the thread count. Both entry points share one inline
// density routine, so the parallel kernel is bit-identical to a scalar loop over
// measurementLogLikelihood.

#include "interplay/kernels/weight.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace interplay::kernels {
namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();
/// Particles per task; chosen like kBlock in resample.hpp (the result does not depend on it).
constexpr std::size_t kGrain = 256;
/// Up to this many particles the kernel runs serially: the work (~10 us at N = 1000, K = 3) is
/// comparable to waking TBB workers. Timing only; every particle's value is the same either way.
constexpr std::size_t kSerialParticles = 1024;

/// Quantities of the Gaussian that do not depend on the state, computed once per call.
struct Density {
  double log_norm;  // sum over the 4 dimensions of -log(sigma) - log(2 pi) / 2
  double inv_x, inv_y, inv_theta, inv_v;  // 1 / sigma
};

Density makeDensity(const MeasurementSigma& s) {
  const double half_log_2pi = 0.5 * std::log(2.0 * std::numbers::pi);
  return {-(std::log(s.x) + std::log(s.y) + std::log(s.theta) + std::log(s.v)) - 4.0 * half_log_2pi,
          1.0 / s.x, 1.0 / s.y, 1.0 / s.theta, 1.0 / s.v};
}

/// Angle difference wrapped to (-pi, pi]. remainder() is exact and returns [-pi, pi]; the common
/// in-range case skips it (remainder would return a unchanged, so the result is the same bits).
inline double wrapAngle(double a) {
  if (a > -std::numbers::pi && a <= std::numbers::pi) return a;
  double r = std::remainder(a, 2.0 * std::numbers::pi);
  if (r <= -std::numbers::pi) r += 2.0 * std::numbers::pi;
  return r;
}

inline double logDensity(double x, double y, double theta, double v, const AgentMeasurement& z, const Density& d) {
  const double ex = (x - z.x) * d.inv_x;
  const double ey = (y - z.y) * d.inv_y;
  const double et = wrapAngle(theta - z.theta) * d.inv_theta;
  const double ev = (v - z.v) * d.inv_v;
  const double ll = d.log_norm - 0.5 * (ex * ex + ey * ey + et * et + ev * ev);
  // A non-finite state (or measurement) makes the particle impossible rather than NaN.
  return std::isnan(ll) ? kNegInf : ll;
}

bool validSigma(double s) { return std::isfinite(s) && s > 0.0; }

}  // namespace

double measurementLogLikelihood(double x, double y, double theta, double v, const AgentMeasurement& z,
                                const MeasurementSigma& sigma) {
  return logDensity(x, y, theta, v, z, makeDensity(sigma));
}

namespace {

void checkInputs(const char* who, std::size_t measurements, std::size_t agents, const MeasurementSigma& sigma,
                 double power) {
  if (measurements != agents)
    throw std::invalid_argument(std::string(who) + ": " + std::to_string(measurements) + " measurements for " +
                                std::to_string(agents) + " agent slots");
  if (!validSigma(sigma.x) || !validSigma(sigma.y) || !validSigma(sigma.theta) || !validSigma(sigma.v))
    throw std::invalid_argument(std::string(who) + ": measurement sigmas must be positive and finite");
  if (!(power > 0.0 && power <= 1.0)) throw std::invalid_argument(std::string(who) + ": power must be in (0, 1]");
}

/// The shared weighting: out[p] = store.log_weight[p] + power * (sum over the slots `slotAt(i)`,
/// i < count, in that order, of the present agents' log-likelihoods), -inf instead of NaN.
template <class SlotAt>
void weightParticles(const ParticleStore& store, std::span<const AgentMeasurement> z, const Density& d, double power,
                     std::size_t count, SlotAt&& slotAt, std::span<double> out) {
  const std::size_t n = store.particles();
  const auto body = [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) {
      double sum = 0.0;
      for (std::size_t i = 0; i < count; ++i) {
        const std::size_t k = slotAt(i);
        if (!z[k].present) continue;
        const std::size_t e = store.at(k, p);
        sum += logDensity(store.x[e], store.y[e], store.theta[e], store.v[e], z[k], d);
      }
      const double lw = store.log_weight[p] + (power == 1.0 ? sum : power * sum);
      // -inf + (+inf) or a NaN weight coming in: the particle is impossible, never NaN.
      out[p] = std::isnan(lw) ? kNegInf : lw;
    }
  };
  if (n <= kSerialParticles) {
    body(0, n);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
}

}  // namespace

void addMeasurementLogLikelihood(ParticleStore& store, std::span<const AgentMeasurement> z,
                                 const MeasurementSigma& sigma, double power) {
  checkInputs("addMeasurementLogLikelihood", z.size(), store.agents(), sigma, power);
  weightParticles(store, z, makeDensity(sigma), power, store.agents(), [](std::size_t i) { return i; },
                  std::span<double>(store.log_weight));
}

void blockLogWeights(const ParticleStore& store, std::span<const AgentMeasurement> z, const MeasurementSigma& sigma,
                     double power, std::span<const std::uint32_t> slots, std::span<double> out) {
  checkInputs("blockLogWeights", z.size(), store.agents(), sigma, power);
  if (out.size() != store.particles())
    throw std::invalid_argument("blockLogWeights: " + std::to_string(out.size()) + " outputs for " +
                                std::to_string(store.particles()) + " particles");
  for (const std::uint32_t k : slots)
    if (k >= store.agents())
      throw std::invalid_argument("blockLogWeights: agent slot " + std::to_string(k) + " out of range");
  weightParticles(store, z, makeDensity(sigma), power, slots.size(), [&](std::size_t i) { return slots[i]; }, out);
}

}  // namespace interplay::kernels
