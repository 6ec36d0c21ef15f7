#pragma once
// The structure-of-arrays store of N whole-scene particles over K agent slots. One contiguous,
// 64-byte aligned array per field, agent-major: field[agent * N + particle]. Sized once when the
// scene's agents are known; a step does not allocate.

#include <cstddef>
#include <cstdint>
#include <new>
#include <span>
#include <vector>

namespace interplay::kernels {

/// Minimal aligned allocator so that every field array starts on a cache line.
template <class T, std::size_t Align = 64>
struct AlignedAllocator {
  using value_type = T;
  AlignedAllocator() noexcept = default;
  template <class U>
  AlignedAllocator(const AlignedAllocator<U, Align>&) noexcept {}
  template <class U>
  struct rebind {
    using other = AlignedAllocator<U, Align>;
  };
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(Align))); }
  void deallocate(T* p, std::size_t) noexcept { ::operator delete(p, std::align_val_t(Align)); }
  friend bool operator==(const AlignedAllocator&, const AlignedAllocator&) { return true; }
};

template <class T>
using AlignedVector = std::vector<T, AlignedAllocator<T>>;

/// Passing-order bits of one agent's maneuver: bit j set = this agent passes before agent slot j.
using ManeuverBits = std::uint64_t;
inline constexpr std::size_t kMaxAgents = 64;

/// Per-agent, per-particle state of the scene.
class ParticleStore {
 public:
  ParticleStore() = default;
  ParticleStore(std::size_t agents, std::size_t particles) { resize(agents, particles); }

  /// Allocates for K agent slots and N particles; contents are zeroed.
  void resize(std::size_t agents, std::size_t particles);

  std::size_t agents() const { return agents_; }
  std::size_t particles() const { return particles_; }
  /// Flat index of (agent, particle).
  std::size_t at(std::size_t agent, std::size_t particle) const { return agent * particles_ + particle; }

  // Kinematic state x = [x, y, theta, v] (m, m, rad, m/s).
  AlignedVector<double> x, y, theta, v;
  /// Arc length of the agent's position along its route (m); meaningless without a route.
  AlignedVector<double> route_s;
  /// Last action a = [a, yaw rate] (m/s^2, rad/s).
  AlignedVector<double> accel, yaw_rate;
  /// Index of the route hypothesis in the agent's current route set (kNoRoute: off the map).
  AlignedVector<std::uint16_t> route;
  /// Maneuver: passing order against every other agent slot.
  AlignedVector<ManeuverBits> maneuver;
  /// Which influence bound the last sampled action's mean (a kernels::BoundKind value).
  AlignedVector<std::uint8_t> influence;
  /// Log-weight per particle (size N).
  AlignedVector<double> log_weight;

  static constexpr std::uint16_t kNoRoute = 0xffff;

  /// Copies particle `from` of every field into particle `to` of `dst` (dst has at least as many
  /// agent slots; the log weight too).
  void copyParticleTo(ParticleStore& dst, std::size_t from, std::size_t to) const;

  /// Copies the state of one (agent, particle) entry, flat index `from`, to flat index `to` of dst.
  void copyEntryTo(ParticleStore& dst, std::size_t from, std::size_t to) const;

  /// Bytes of state per particle (all agents), for benchmarks.
  std::size_t bytesPerParticle() const;

 private:
  std::size_t agents_ = 0;
  std::size_t particles_ = 0;
};

inline void ParticleStore::resize(std::size_t agents, std::size_t particles) {
  agents_ = agents;
  particles_ = particles;
  const std::size_t n = agents * particles;
  for (auto* f : {&x, &y, &theta, &v, &route_s, &accel, &yaw_rate}) f->assign(n, 0.0);
  route.assign(n, kNoRoute);
  maneuver.assign(n, 0);
  influence.assign(n, 0);
  log_weight.assign(particles, 0.0);
}

inline void ParticleStore::copyEntryTo(ParticleStore& dst, std::size_t a, std::size_t b) const {
  dst.x[b] = x[a];
  dst.y[b] = y[a];
  dst.theta[b] = theta[a];
  dst.v[b] = v[a];
  dst.route_s[b] = route_s[a];
  dst.accel[b] = accel[a];
  dst.yaw_rate[b] = yaw_rate[a];
  dst.route[b] = route[a];
  dst.maneuver[b] = maneuver[a];
  dst.influence[b] = influence[a];
}

inline void ParticleStore::copyParticleTo(ParticleStore& dst, std::size_t from, std::size_t to) const {
  for (std::size_t k = 0; k < agents_; ++k) copyEntryTo(dst, at(k, from), dst.at(k, to));
  dst.log_weight[to] = log_weight[from];
}

inline std::size_t ParticleStore::bytesPerParticle() const {
  return agents_ * (7 * sizeof(double) + sizeof(std::uint16_t) + sizeof(ManeuverBits) + sizeof(std::uint8_t)) +
         sizeof(double);
}

}  // namespace interplay::kernels
