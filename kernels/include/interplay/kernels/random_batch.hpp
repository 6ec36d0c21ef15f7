#pragma once
// Normal draws for many particles at once, at vector speed (the hot path of propagate).
//
// Every draw stays a pure function of (seed, purpose, step, agent, particle, draw index), like
// RandomStream, so results do not depend on how particles are split across threads. The generator
// is Philox-4x32-10 (Salmon et al. 2011, the Random123 family; bit-identical to
// r123::Philox4x32, which the tests check), keyed by the seed, with the counter
//   (particle, agent, low 32 bits of step, purpose << 24 | high 8 bits of step << 16 | block).
// Normals come from Box-Muller on pairs of 32-bit words, evaluated in single precision by
// branch-free polynomials (our own log and sin/cos; no libm call), so that the compiler
// vectorises the loop over particles; random_batch.cpp is compiled without FMA contraction and
// with IEEE operations only, so the vectorised and the scalar code give the same bits.
//
// Resolution: the radius uses 24 bits, u in [2^-24, 1], so |z| <= sqrt(2 ln 2^24) = 5.77: the
// tail beyond it (probability 8e-9 per draw) is cut. The angle uses 26 bits. The float results
// agree with a double-precision Box-Muller of the same words to within 2e-6 (1 + |z|), tested.

#include "interplay/kernels/random.hpp"

#include <cstddef>
#include <cstdint>

namespace interplay::kernels {

/// Everything of a draw's key but the particle.
struct DrawKey {
  std::uint64_t seed = 1;
  RandomPurpose purpose = RandomPurpose::Propagate;
  std::uint64_t step = 0;  ///< the low 40 bits are used
  std::uint32_t agent = 0;
};

/// At most this many normals per particle and key (two Philox blocks).
inline constexpr unsigned kMaxNormalsPerParticle = 8;

/// The four 32-bit words of Philox-4x32-10 block `block` of `particle` under `key`.
void philoxWords(const DrawKey& key, std::uint32_t particle, std::uint32_t block, std::uint32_t out[4]);

/// Standard normals for the particles first .. first + count - 1: normal j (j < m) of particle
/// first + n goes to out[j * stride + n]. m must be even and at most kMaxNormalsPerParticle;
/// stride >= count. Normal 2p and 2p + 1 are the Box-Muller pair of words 2p, 2p + 1 (word w is
/// word w % 4 of block w / 4).
void normalBatch(const DrawKey& key, std::uint32_t first, std::uint32_t count, unsigned m, float* out,
                 std::size_t stride);

/// One Box-Muller pair of two 32-bit words, the same arithmetic as normalBatch (exposed for tests).
void boxMullerWords(std::uint32_t w0, std::uint32_t w1, float& z0, float& z1);

}  // namespace interplay::kernels
