// The counter-based random streams: reproducible per key, distinct across keys, and with the
// advertised distributions. Statistical tolerances are stated next to each check; every test uses a
// fixed seed, so the outcome is deterministic (the tolerances only guard against a wrong generator).

#include "interplay/kernels/random.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

using namespace interplay::kernels;

namespace {

constexpr std::uint64_t kSeed = 20180921;

std::vector<double> draws(RandomStream s, int count) {
  std::vector<double> out;
  for (int i = 0; i < count; ++i) out.push_back(i % 3 == 2 ? s.normal() : s.uniform());
  return out;
}

}  // namespace

TEST(Random, SameKeyGivesSameSequence) {
  const RandomStream a(kSeed, RandomPurpose::Propagate, 17, 2, 999);
  const RandomStream b(kSeed, RandomPurpose::Propagate, 17, 2, 999);
  const std::vector<double> da = draws(a, 200), db = draws(b, 200);
  EXPECT_EQ(da, db);
  // Integer draws too.
  RandomStream c(kSeed, RandomPurpose::Resample, 3, 0, 0), d(kSeed, RandomPurpose::Resample, 3, 0, 0);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(c.below(1000), d.below(1000));
}

TEST(Random, EveryKeyComponentChangesTheSequence) {
  const std::vector<double> base = draws(RandomStream(kSeed, RandomPurpose::Propagate, 5, 1, 7), 16);
  const std::array<RandomStream, 6> others = {
      RandomStream(kSeed + 1, RandomPurpose::Propagate, 5, 1, 7),  // seed
      RandomStream(kSeed, RandomPurpose::Rollout, 5, 1, 7),        // purpose
      RandomStream(kSeed, RandomPurpose::Propagate, 6, 1, 7),      // step
      RandomStream(kSeed, RandomPurpose::Propagate, 5, 2, 7),      // agent
      RandomStream(kSeed, RandomPurpose::Propagate, 5, 1, 8),      // particle
      RandomStream(kSeed, RandomPurpose::Propagate, 5, 7, 1),      // agent and particle swapped
  };
  for (std::size_t o = 0; o < others.size(); ++o) {
    const std::vector<double> d = draws(others[o], 16);
    for (std::size_t i = 0; i < d.size(); ++i) EXPECT_NE(d[i], base[i]) << "variant " << o << ", draw " << i;
  }
}

TEST(Random, UniformIsInHalfOpenUnitIntervalWithMeanOneHalf) {
  RandomStream s(kSeed, RandomPurpose::Initialise, 0, 0, 0);
  constexpr int kDraws = 100000;
  double sum = 0.0, lo = 1.0, hi = 0.0;
  for (int i = 0; i < kDraws; ++i) {
    const double u = s.uniform();
    ASSERT_GT(u, 0.0);
    ASSERT_LE(u, 1.0);
    lo = std::min(lo, u);
    hi = std::max(hi, u);
    sum += u;
  }
  // Mean of U(0,1): 1/2 with standard error sqrt(1/12 / 1e5) = 9.1e-4; allow 5 standard errors.
  EXPECT_NEAR(sum / kDraws, 0.5, 5.0 * std::sqrt(1.0 / 12.0 / kDraws));
  // 1e5 draws cover the interval: the extremes are within 1e-3 of the ends (P(miss) ~ e^-100).
  EXPECT_LT(lo, 1e-3);
  EXPECT_GT(hi, 1.0 - 1e-3);
}

TEST(Random, BelowStaysInRangeAndIsRoughlyUniform) {
  RandomStream s(kSeed, RandomPurpose::Hypotheses, 1, 0, 0);
  for (const std::uint32_t n : {1u, 2u, 3u, 7u, 1000u, 4000000000u})
    for (int i = 0; i < 1000; ++i) ASSERT_LT(s.below(n), n);

  // Chi-square goodness of fit over 10 bins, 1e5 draws: 9 degrees of freedom, whose 99.9% quantile
  // is 27.88 (a correct generator fails this with probability 0.001; the seed is fixed).
  constexpr std::uint32_t kBins = 10;
  constexpr int kDraws = 100000;
  std::array<int, kBins> count{};
  for (int i = 0; i < kDraws; ++i) ++count[s.below(kBins)];
  const double expected = static_cast<double>(kDraws) / kBins;
  double chi2 = 0.0;
  for (const int c : count) chi2 += (c - expected) * (c - expected) / expected;
  EXPECT_LT(chi2, 27.88);
  // Both ends are reachable.
  EXPECT_GT(count.front(), 0);
  EXPECT_GT(count.back(), 0);
}

TEST(Random, NormalHasMeanZeroAndUnitVariance) {
  RandomStream s(kSeed, RandomPurpose::Propagate, 42, 3, 11);
  constexpr int kDraws = 100000;
  double sum = 0.0, sum_sq = 0.0;
  int beyond_3sd = 0;
  for (int i = 0; i < kDraws; ++i) {
    const double z = s.normal();
    ASSERT_TRUE(std::isfinite(z));
    sum += z;
    sum_sq += z * z;
    if (std::abs(z) > 3.0) ++beyond_3sd;
  }
  const double mean = sum / kDraws, var = sum_sq / kDraws - mean * mean;
  // Standard error of the mean 1/sqrt(1e5) = 3.2e-3; of the variance sqrt(2/1e5) = 4.5e-3.
  // Allow 5 standard errors each.
  EXPECT_NEAR(mean, 0.0, 5.0 / std::sqrt(kDraws));
  EXPECT_NEAR(var, 1.0, 5.0 * std::sqrt(2.0 / kDraws));
  // P(|z| > 3) = 0.0027: expect 270 of 1e5, binomial sd 16.4; allow 5 sd.
  EXPECT_NEAR(beyond_3sd, 270.0, 5.0 * 16.4);
}

TEST(Random, NormalWithMeanAndSdIsAffine) {
  RandomStream a(kSeed, RandomPurpose::Rollout, 1, 2, 3), b(kSeed, RandomPurpose::Rollout, 1, 2, 3);
  for (int i = 0; i < 100; ++i) EXPECT_DOUBLE_EQ(a.normal(2.0, 0.5), 2.0 + 0.5 * b.normal());
}

TEST(Random, NeighbouringParticleStreamsAreUncorrelated) {
  // Particles p and p + 1 of the same step: the sample correlation of their first draws over 1e4
  // pairs has standard error 1/sqrt(1e4) = 0.01; allow 5.
  constexpr int kPairs = 10000;
  double sxy = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, syy = 0.0;
  for (std::uint32_t p = 0; p < kPairs; ++p) {
    const double x = RandomStream(kSeed, RandomPurpose::Propagate, 9, 0, p).normal();
    const double y = RandomStream(kSeed, RandomPurpose::Propagate, 9, 0, p + 1).normal();
    sx += x, sy += y, sxy += x * y, sxx += x * x, syy += y * y;
  }
  const double n = kPairs;
  const double cov = sxy / n - sx / n * sy / n;
  const double corr = cov / std::sqrt((sxx / n - sx / n * sx / n) * (syy / n - sy / n * sy / n));
  EXPECT_NEAR(corr, 0.0, 0.05);
}
