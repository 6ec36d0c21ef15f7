#pragma once
// Counter-based randomness (Random123 Philox-4x64). Every draw is a pure function of
// (seed, purpose, step, agent, particle, draw index), so results do not depend on how particles
// are split across threads or in which order they run.

#include <Random123/boxmuller.hpp>
#include <Random123/philox.h>
#include <Random123/uniform.hpp>

#include <cstdint>

namespace interplay::kernels {

/// What a stream of draws is for; part of the key so that purposes never share draws.
enum class RandomPurpose : std::uint64_t {
  Initialise = 1,
  Propagate = 2,
  Hypotheses = 3,
  Resample = 4,
  Reinject = 5,
  Rollout = 6,
  RouteSwitch = 7,
};

/// A stream of random numbers for one (seed, purpose, step, agent, particle).
class RandomStream {
 public:
  RandomStream(std::uint64_t seed, RandomPurpose purpose, std::uint64_t step, std::uint32_t agent,
               std::uint32_t particle)
      : key_{{seed, static_cast<std::uint64_t>(purpose)}},
        ctr_{{step, (static_cast<std::uint64_t>(agent) << 32) | particle, 0, 0}} {}

  /// Uniform in (0, 1].
  double uniform() {
    next();
    return r123::u01<double>(block_.v[lane_++]);
  }

  /// Standard normal (Box-Muller on two 64-bit words).
  double normal() {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    next();
    const std::uint64_t u0 = block_.v[lane_++];
    next();
    const std::uint64_t u1 = block_.v[lane_++];
    const r123::double2 z = r123::boxmuller(u0, u1);
    spare_ = z.y;
    have_spare_ = true;
    return z.x;
  }

  /// Normal with the given mean and standard deviation.
  double normal(double mean, double sd) { return mean + sd * normal(); }

  /// Uniform integer in [0, n) for n > 0.
  std::uint32_t below(std::uint32_t n) {
    const double u = uniform();  // (0, 1]
    const auto k = static_cast<std::uint32_t>((1.0 - u) * n);
    return k < n ? k : n - 1;
  }

 private:
  void next() {
    if (lane_ < 4) return;
    block_ = philox_(ctr_, key_);
    ++ctr_.v[2];
    lane_ = 0;
  }

  r123::Philox4x64 philox_;
  r123::Philox4x64::key_type key_;
  r123::Philox4x64::ctr_type ctr_;
  r123::Philox4x64::ctr_type block_{};
  unsigned lane_ = 4;
  bool have_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace interplay::kernels
