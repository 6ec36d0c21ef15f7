// The batched normals of propagate (random_batch.hpp): the generator is Philox-4x32-10 bit for bit,
// a batch gives the same bits however it is split (so any thread count gives the same result), the
// single-precision Box-Muller agrees with a double-precision one of the same words, and the draws
// have the distribution and independence they should. Every test uses fixed keys, so the outcome is
// deterministic; the statistical tolerances are stated next to each check.

#include "interplay/kernels/random_batch.hpp"

#include <Random123/philox.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <vector>

using namespace interplay::kernels;

namespace {

constexpr std::uint64_t kSeed = 0x5eed0000cafef00dULL;

DrawKey key(std::uint64_t step = 7, std::uint32_t agent = 3, RandomPurpose purpose = RandomPurpose::Propagate) {
  return DrawKey{kSeed, purpose, step, agent};
}

// m normals for particles [first, first + count), particle-major: out[n * m + j].
std::vector<float> batch(const DrawKey& k, std::uint32_t first, std::uint32_t count, unsigned m) {
  std::vector<float> soa(static_cast<std::size_t>(m) * count);
  normalBatch(k, first, count, m, soa.data(), count);
  std::vector<float> out(soa.size());
  for (std::uint32_t n = 0; n < count; ++n)
    for (unsigned j = 0; j < m; ++j) out[static_cast<std::size_t>(n) * m + j] = soa[static_cast<std::size_t>(j) * count + n];
  return out;
}

// The double-precision Box-Muller of two words, with the same mapping of bits to (u, angle).
void referencePair(std::uint32_t w0, std::uint32_t w1, double& z0, double& z1) {
  const double u = (static_cast<double>(w0 >> 8) + 1.0) * 0x1p-24;
  const double r = std::sqrt(-2.0 * std::log(u));
  const double k = static_cast<double>(((w1 >> 6) & 0x00ffffffu)) * 2.0 + 1.0 - 0x1p24;
  const double angle = (w1 >> 30) * std::numbers::pi / 2.0 + k * (std::numbers::pi / 4.0) * 0x1p-24;
  z0 = r * std::cos(angle);
  z1 = r * std::sin(angle);
}

double normalCdf(double x) { return 0.5 * std::erfc(-x / std::numbers::sqrt2); }

}  // namespace

TEST(RandomBatch, WordsArePhilox4x32_10) {
  r123::Philox4x32 philox;
  for (const std::uint64_t step : {0ULL, 1ULL, 123456ULL, 0x12'3456'789aULL})
    for (const std::uint32_t agent : {0u, 5u, 0xffffffffu})
      for (const std::uint32_t particle : {0u, 1u, 99999u})
        for (const std::uint32_t block : {0u, 1u}) {
          const DrawKey k = key(step, agent, RandomPurpose::Resample);
          const r123::Philox4x32::ctr_type ctr = {
              {particle, agent, static_cast<std::uint32_t>(step),
               (static_cast<std::uint32_t>(RandomPurpose::Resample) << 24) |
                   ((static_cast<std::uint32_t>(step >> 32) & 0xffu) << 16) | block}};
          const r123::Philox4x32::key_type kk = {{static_cast<std::uint32_t>(kSeed), static_cast<std::uint32_t>(kSeed >> 32)}};
          const r123::Philox4x32::ctr_type expected = philox(ctr, kk);
          std::uint32_t w[4];
          philoxWords(k, particle, block, w);
          for (int j = 0; j < 4; ++j) EXPECT_EQ(w[j], expected.v[j]) << "step " << step << " particle " << particle;
        }
}

TEST(RandomBatch, NormalsAreTheBoxMullerPairsOfTheWords) {
  const DrawKey k = key();
  const std::vector<float> z = batch(k, 40, 3, 8);
  for (std::uint32_t n = 0; n < 3; ++n) {
    std::uint32_t w[8];
    philoxWords(k, 40 + n, 0, w);
    philoxWords(k, 40 + n, 1, w + 4);
    for (unsigned p = 0; p < 4; ++p) {
      float z0 = 0.0f, z1 = 0.0f;
      boxMullerWords(w[2 * p], w[2 * p + 1], z0, z1);
      EXPECT_EQ(z[n * 8 + 2 * p], z0);
      EXPECT_EQ(z[n * 8 + 2 * p + 1], z1);
    }
  }
}

TEST(RandomBatch, SplittingABatchGivesTheSameBits) {
  // One batch of 300 particles against every particle alone and against uneven pieces (across the
  // 64-particle inner chunks and the vector remainders): bit-identical.
  const DrawKey k = key(11, 2);
  const std::vector<float> whole = batch(k, 1000, 300, 6);
  for (std::uint32_t n = 0; n < 300; ++n) {
    const std::vector<float> one = batch(k, 1000 + n, 1, 6);
    for (unsigned j = 0; j < 6; ++j) ASSERT_EQ(one[j], whole[n * 6 + j]) << "particle " << n << " draw " << j;
  }
  std::uint32_t first = 0;
  for (const std::uint32_t piece : {1u, 63u, 64u, 65u, 7u, 100u}) {
    const std::vector<float> part = batch(k, 1000 + first, piece, 6);
    for (std::size_t i = 0; i < part.size(); ++i) ASSERT_EQ(part[i], whole[first * 6 + i]) << "piece at " << first;
    first += piece;
  }
  // Fewer normals per particle are a prefix of more (the same words).
  const std::vector<float> two = batch(k, 1000, 300, 2);
  for (std::uint32_t n = 0; n < 300; ++n) {
    EXPECT_EQ(two[n * 2], whole[n * 6]);
    EXPECT_EQ(two[n * 2 + 1], whole[n * 6 + 1]);
  }
}

TEST(RandomBatch, SinglePrecisionAgreesWithDoubleBoxMuller) {
  // The float polynomials (log, sin, cos) against libm in double for the same words: within
  // 2e-6 (1 + |z|), i.e. a few float ulps; checked on 2e5 pairs and on the extreme words.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> words = {
      {0u, 0u}, {0xffffffffu, 0xffffffffu}, {0u, 0x40000000u}, {0x000000ffu, 0x80000000u},
      {0xffffff00u, 0xc0000000u}, {0x7fffffffu, 0x3fffffffu}, {0x80000000u, 0x7fffffc0u}};
  for (std::uint32_t n = 0; n < 50000; ++n) {
    std::uint32_t w[8];
    philoxWords(key(), n, 0, w);
    philoxWords(key(), n, 1, w + 4);
    for (int p = 0; p < 4; ++p) words.emplace_back(w[2 * p], w[2 * p + 1]);
  }
  double worst = 0.0;
  for (const auto& [w0, w1] : words) {
    float z0 = 0.0f, z1 = 0.0f;
    double r0 = 0.0, r1 = 0.0;
    boxMullerWords(w0, w1, z0, z1);
    referencePair(w0, w1, r0, r1);
    worst = std::max({worst, std::abs(z0 - r0) / (1.0 + std::abs(r0)), std::abs(z1 - r1) / (1.0 + std::abs(r1))});
  }
  EXPECT_LT(worst, 2e-6);
  // The largest radius: u = 2^-24 gives sqrt(2 ln 2^24) = 5.77.
  float z0 = 0.0f, z1 = 0.0f;
  boxMullerWords(0u, 0u, z0, z1);
  EXPECT_NEAR(std::hypot(z0, z1), std::sqrt(2.0 * 24.0 * std::numbers::ln2), 1e-5);
}

TEST(RandomBatch, NormalsHaveTheMomentsAndTheDistributionOfAStandardNormal) {
  constexpr std::uint32_t kParticles = 40000;  // x 6 = 240 000 draws
  const std::vector<float> z = batch(key(3, 1), 0, kParticles, 6);
  const double n = static_cast<double>(z.size());
  double s1 = 0.0, s2 = 0.0, s3 = 0.0, s4 = 0.0;
  for (const float v : z) {
    ASSERT_TRUE(std::isfinite(v));
    s1 += v, s2 += double(v) * v, s3 += double(v) * v * v, s4 += double(v) * v * v * v;
  }
  // Standard errors for n = 2.4e5: mean 1/sqrt(n) = 2.0e-3, variance sqrt(2/n) = 2.9e-3, third
  // moment sqrt(15/n) = 7.9e-3, fourth sqrt(96/n) = 2.0e-2. Allow 5 each.
  EXPECT_NEAR(s1 / n, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(s2 / n, 1.0, 5.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(s3 / n, 0.0, 5.0 * std::sqrt(15.0 / n));
  EXPECT_NEAR(s4 / n, 3.0, 5.0 * std::sqrt(96.0 / n));
  // Kolmogorov-Smirnov against the standard normal: the 0.1 % critical value is 1.95 / sqrt(n).
  std::vector<double> sorted(z.begin(), z.end());
  std::sort(sorted.begin(), sorted.end());
  double d = 0.0;
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    const double f = normalCdf(sorted[i]);
    d = std::max({d, f - static_cast<double>(i) / n, static_cast<double>(i + 1) / n - f});
  }
  EXPECT_LT(d, 1.95 / std::sqrt(n));
  // And it would see a wrong distribution: the same draws scaled by 1.02 fail it.
  double d_wrong = 0.0;
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    const double f = normalCdf(1.02 * sorted[i]);
    d_wrong = std::max({d_wrong, f - static_cast<double>(i) / n, static_cast<double>(i + 1) / n - f});
  }
  EXPECT_GT(d_wrong, 1.95 / std::sqrt(n));
}

TEST(RandomBatch, DrawsAreUncorrelatedAcrossKeysAndWithinAParticle) {
  // Correlations over 2e4 particles have standard error 1/sqrt(2e4) = 7.1e-3; allow 5 (0.035).
  constexpr std::uint32_t kParticles = 20000;
  auto corr = [](const std::vector<float>& a, std::size_t ia, const std::vector<float>& b, std::size_t ib, unsigned m) {
    double sx = 0, sy = 0, sxy = 0, sxx = 0, syy = 0;
    const double n = static_cast<double>(a.size() / m);
    for (std::size_t p = 0; p + 1 < a.size() / m; ++p) {
      const double x = a[p * m + ia], y = b[p * m + ib];
      sx += x, sy += y, sxy += x * y, sxx += x * x, syy += y * y;
    }
    const double cov = sxy / n - sx / n * sy / n;
    return cov / std::sqrt((sxx / n - sx / n * sx / n) * (syy / n - sy / n * sy / n));
  };
  const std::vector<float> base = batch(key(5, 1), 0, kParticles, 6);
  const std::vector<std::vector<float>> others = {
      batch(key(5, 1), 1, kParticles, 6),                             // neighbouring particle
      batch(key(6, 1), 0, kParticles, 6),                             // next step
      batch(key(5, 2), 0, kParticles, 6),                             // next agent
      batch(key(5, 1, RandomPurpose::Rollout), 0, kParticles, 6),     // other purpose
      batch(key(5 + (1ULL << 32), 1), 0, kParticles, 6),              // step beyond 32 bits
      batch(DrawKey{kSeed + 1, RandomPurpose::Propagate, 5, 1}, 0, kParticles, 6),  // seed
  };
  for (std::size_t o = 0; o < others.size(); ++o) {
    EXPECT_NE(others[o][0], base[0]) << "variant " << o;
    for (unsigned j = 0; j < 6; ++j) EXPECT_NEAR(corr(base, j, others[o], j, 6), 0.0, 0.035) << "variant " << o << " draw " << j;
  }
  // Within a particle: every pair of its six draws (including the two halves of a Box-Muller pair).
  for (unsigned i = 0; i < 6; ++i)
    for (unsigned j = i + 1; j < 6; ++j) EXPECT_NEAR(corr(base, i, base, j, 6), 0.0, 0.035) << i << "," << j;
  // Squares too (Box-Muller halves share a radius: their squares are uncorrelated only if the
  // radius and angle are right).
  std::vector<float> sq(base.size());
  std::transform(base.begin(), base.end(), sq.begin(), [](float v) { return v * v; });
  EXPECT_NEAR(corr(sq, 0, sq, 1, 6), 0.0, 0.035);
}

TEST(RandomBatch, RejectsAnOddOrTooLargeCountOfNormals) {
  std::vector<float> out(64);
  EXPECT_THROW(normalBatch(key(), 0, 4, 3, out.data(), 4), std::invalid_argument);
  EXPECT_THROW(normalBatch(key(), 0, 4, 10, out.data(), 4), std::invalid_argument);
  EXPECT_THROW(normalBatch(key(), 0, 8, 2, out.data(), 4), std::invalid_argument);
  EXPECT_NO_THROW(normalBatch(key(), 0, 0, 2, out.data(), 0));
}
