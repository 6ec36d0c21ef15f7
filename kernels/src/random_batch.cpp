// Batched Philox-4x32-10 and single-precision Box-Muller; see random_batch.hpp. This file is
// compiled with -ffp-contract=off and -fno-math-errno (kernels/CMakeLists.txt): no fused
// multiply-adds, so a vectorised lane and the scalar remainder loop round alike, and sqrt needs no
// errno path, so it vectorises. With GCC the batch loop is cloned for AVX-512, AVX2 and the x86-64
// baseline and picked at load time; all clones give the same bits (IEEE add, mul, div, sqrt and
// exact integer conversions only).

#include "interplay/kernels/random_batch.hpp"

#include <algorithm>
#include <bit>
#include <stdexcept>

namespace interplay::kernels {

namespace {

constexpr std::uint32_t kM0 = 0xD2511F53u, kM1 = 0xCD9E8D57u;  // Philox-4x32 multipliers
constexpr std::uint32_t kW0 = 0x9E3779B9u, kW1 = 0xBB67AE85u;  // Weyl key increments
constexpr int kRounds = 10;
constexpr std::uint32_t kChunk = 64;  // particles per inner batch (words stay in L1)

struct RoundKeys {
  std::uint32_t k0[kRounds], k1[kRounds];
};

RoundKeys roundKeys(std::uint64_t seed) {
  RoundKeys r{};
  std::uint32_t k0 = static_cast<std::uint32_t>(seed), k1 = static_cast<std::uint32_t>(seed >> 32);
  for (int i = 0; i < kRounds; ++i) {
    r.k0[i] = k0;
    r.k1[i] = k1;
    k0 += kW0;
    k1 += kW1;
  }
  return r;
}

std::uint32_t counterWord3(const DrawKey& key, std::uint32_t block) {
  return (static_cast<std::uint32_t>(key.purpose) << 24) | ((static_cast<std::uint32_t>(key.step >> 32) & 0xffu) << 16) |
         (block & 0xffffu);
}

// One Philox-4x32-10 block. The words are carried in 64-bit integers whose high halves are zero:
// then every product is a 32 x 32 -> 64 bit multiply of the low halves (pmuludq), and the vectorised
// loop needs no shuffles between 32- and 64-bit lanes.
inline void philoxLane(const RoundKeys rk, std::uint32_t w0, std::uint32_t w1, std::uint32_t w2, std::uint32_t w3,
                       std::uint32_t& o0, std::uint32_t& o1, std::uint32_t& o2, std::uint32_t& o3) {
  constexpr std::uint64_t kLow = 0xffffffffULL;
  std::uint64_t c0 = w0, c1 = w1, c2 = w2, c3 = w3;
#pragma GCC unroll 10
  for (int r = 0; r < kRounds; ++r) {
    const std::uint64_t p0 = (c0 & kLow) * kM0;
    const std::uint64_t p1 = (c2 & kLow) * kM1;
    c0 = (p1 >> 32) ^ c1 ^ rk.k0[r];
    c1 = p1 & kLow;
    c2 = (p0 >> 32) ^ c3 ^ rk.k1[r];
    c3 = p0 & kLow;
  }
  o0 = static_cast<std::uint32_t>(c0);
  o1 = static_cast<std::uint32_t>(c1);
  o2 = static_cast<std::uint32_t>(c2);
  o3 = static_cast<std::uint32_t>(c3);
}

// ln(u) for u in [2^-24, 1]: u = 2^e m with m in [sqrt(1/2), sqrt(2)), ln m = 2 atanh(y),
// y = (m - 1) / (m + 1), |y| <= 0.1716, by its series to y^9 (truncation below 3e-10).
inline float logUnit(float u) {
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(u), mb = bits & 0x007fffffu;
  const std::uint32_t adj = (mb + 0x004afb0du) >> 23;  // 1 when the mantissa is >= sqrt(2): halve it
  const float m = std::bit_cast<float>(mb | ((127u - adj) << 23));
  const std::int32_t e = static_cast<std::int32_t>((bits >> 23) + adj) - 127;
  const float y = (m - 1.0f) / (m + 1.0f), y2 = y * y;
  float p = 1.0f / 9.0f;
  p = p * y2 + 1.0f / 7.0f;
  p = p * y2 + 1.0f / 5.0f;
  p = p * y2 + 1.0f / 3.0f;
  p = p * y2 + 1.0f;
  const float fe = static_cast<float>(e);
  return fe * 0.693145752f + (fe * 1.42860682e-06f + 2.0f * y * p);  // ln 2 split hi + lo
}

inline void boxMuller(std::uint32_t w0, std::uint32_t w1, float& z0, float& z1) {
  const float u = static_cast<float>(static_cast<std::int32_t>((w0 >> 8) + 1u)) * 5.9604644775390625e-08f;  // (0, 1]
  const float r = __builtin_sqrtf(-2.0f * logUnit(u));
  // The angle: quadrant from the top two bits, phi in (-pi/4, pi/4) from the next 24.
  const std::uint32_t q = w1 >> 30;
  const std::int32_t k = static_cast<std::int32_t>(((w1 >> 6) & 0x00ffffffu) * 2u + 1u) - 0x01000000;
  const float phi = static_cast<float>(k) * 4.68133785e-08f;  // pi/4 * 2^-24
  const float p2 = phi * phi;
  const float s = phi + phi * p2 * (-1.0f / 6.0f + p2 * (1.0f / 120.0f + p2 * (-1.0f / 5040.0f + p2 * (1.0f / 362880.0f))));
  const float c = 1.0f + p2 * (-0.5f + p2 * (1.0f / 24.0f + p2 * (-1.0f / 720.0f + p2 * (1.0f / 40320.0f))));
  // Rotate (c, s) by q quarter turns with bit operations (no branches, so the loop vectorises):
  // odd q swaps the two, q = 1, 2 negate the cosine, q = 2, 3 the sine.
  const std::uint32_t cb = std::bit_cast<std::uint32_t>(c), sb = std::bit_cast<std::uint32_t>(s);
  const std::uint32_t swap = (cb ^ sb) & (0u - (q & 1u));
  const std::uint32_t cos_sign = ((q + 1u) & 2u) << 30, sin_sign = (q & 2u) << 30;
  z0 = r * std::bit_cast<float>((cb ^ swap) ^ cos_sign);
  z1 = r * std::bit_cast<float>((sb ^ swap) ^ sin_sign);
}

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
#define INTERPLAY_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define INTERPLAY_CLONES
#endif

// The words of `blocks` blocks for `len` <= kChunk particles: w[(4 b + j) * kChunk + l].
INTERPLAY_CLONES void philoxChunk(const RoundKeys& rk, std::uint32_t first, std::uint32_t len, std::uint32_t agent,
                                  std::uint32_t step_lo, const std::uint32_t* c3, unsigned blocks, std::uint32_t* w) {
  for (unsigned b = 0; b < blocks; ++b) {
    std::uint32_t* __restrict o0 = w + 4 * b * kChunk;
    std::uint32_t* __restrict o1 = o0 + kChunk;
    std::uint32_t* __restrict o2 = o1 + kChunk;
    std::uint32_t* __restrict o3 = o2 + kChunk;
    const std::uint32_t cb = c3[b];
    const RoundKeys keys = rk;  // a local copy: no store can alias it
    for (std::uint32_t l = 0; l < len; ++l)  // vectorised: tests/kernels/check_vectorised.sh
      philoxLane(keys, first + l, agent, step_lo, cb, o0[l], o1[l], o2[l], o3[l]);
  }
}

INTERPLAY_CLONES void boxMullerChunk(const std::uint32_t* w, std::uint32_t len, unsigned pairs, float* out,
                                     std::size_t stride) {
  for (unsigned p = 0; p < pairs; ++p) {
    const std::uint32_t* a = w + 2 * p * kChunk;
    const std::uint32_t* b = a + kChunk;
    float* __restrict z0 = out + 2 * p * stride;
    float* __restrict z1 = z0 + stride;
    for (std::uint32_t l = 0; l < len; ++l)  // vectorised: tests/kernels/check_vectorised.sh
      boxMuller(a[l], b[l], z0[l], z1[l]);
  }
}

}  // namespace

void philoxWords(const DrawKey& key, std::uint32_t particle, std::uint32_t block, std::uint32_t out[4]) {
  const RoundKeys rk = roundKeys(key.seed);
  philoxLane(rk, particle, key.agent, static_cast<std::uint32_t>(key.step), counterWord3(key, block), out[0], out[1],
             out[2], out[3]);
}

void boxMullerWords(std::uint32_t w0, std::uint32_t w1, float& z0, float& z1) { boxMuller(w0, w1, z0, z1); }

void normalBatch(const DrawKey& key, std::uint32_t first, std::uint32_t count, unsigned m, float* out,
                 std::size_t stride) {
  if (m % 2 != 0 || m > kMaxNormalsPerParticle) throw std::invalid_argument("normalBatch: m must be even and <= 8");
  if (stride < count) throw std::invalid_argument("normalBatch: stride below count");
  if (m == 0 || count == 0) return;
  const RoundKeys rk = roundKeys(key.seed);
  const unsigned blocks = (m + 3) / 4;
  std::uint32_t c3[2];
  for (unsigned b = 0; b < blocks; ++b) c3[b] = counterWord3(key, b);
  alignas(64) std::uint32_t w[8 * kChunk];
  for (std::uint32_t n0 = 0; n0 < count; n0 += kChunk) {
    const std::uint32_t len = std::min(kChunk, count - n0);
    philoxChunk(rk, first + n0, len, key.agent, static_cast<std::uint32_t>(key.step), c3, blocks, w);
    boxMullerChunk(w, len, m / 2, out + n0, stride);
  }
}

}  // namespace interplay::kernels
