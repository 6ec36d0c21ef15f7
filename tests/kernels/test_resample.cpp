// Log-weight normalisation, effective sample size, systematic resampling and the gather: hand-computed
// values, the textbook serial walk as reference, unbiasedness, and bit-identical results for 1 and 2
// threads.

#include "interplay/kernels/random.hpp"
#include "interplay/kernels/resample.hpp"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

using namespace interplay::kernels;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::uint64_t kSeed = 77;
// Up to 1024 particles the kernels run serially (timing only), so 4097 and 20000 are the sizes
// that exercise the parallel path in the thread-count tests.
const std::vector<std::size_t> kSizes = {1, 7, 256, 1000, 4097, 20000};

/// Random log weights with a wide spread (so that summation order matters) and some -inf; the
/// first is always finite, so the weights can be normalised.
std::vector<double> randomLogWeights(std::size_t n, std::uint64_t step, double zero_fraction = 0.0) {
  RandomStream s(kSeed, RandomPurpose::Initialise, step, 0, 0);
  std::vector<double> lw(n);
  for (auto& x : lw) x = s.uniform() < zero_fraction ? -kInf : 4.0 * s.normal();
  if (n > 0 && lw[0] == -kInf) lw[0] = 4.0 * s.normal();
  return lw;
}

std::vector<double> normalized(std::vector<double> lw) {
  normalizeLogWeights(lw);
  return lw;
}

/// Bitwise equality, so that NaN entries compare equal to themselves.
bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

/// The textbook serial walk: one running sum, advanced while the position is not below it. Clamps
/// to n - 1 like the classic formulation; the exact-weight tests below have total exactly 1, where
/// the clamp never fires.
std::vector<std::uint32_t> referenceSystematic(const std::vector<double>& lw, double u0, std::size_t m) {
  const std::size_t n = lw.size();
  std::vector<std::uint32_t> out(m);
  const auto w = [&](std::size_t i) { return std::isnan(lw[i]) ? 0.0 : std::exp(lw[i]); };
  std::size_t i = 0;
  double c = w(0);
  for (std::size_t k = 0; k < m; ++k) {
    const double u = (u0 + static_cast<double>(k)) / static_cast<double>(m);
    while (u >= c && i + 1 < n) c += w(++i);
    out[k] = static_cast<std::uint32_t>(i);
  }
  return out;
}

/// A log weight whose exp is exactly w, if one exists near log(w). exp is monotone, so stepping
/// through neighbouring doubles of log(w) hits w when the step in exp is below one ulp of w.
std::optional<double> exactLog(double w) {
  double lw = std::log(w);
  for (int i = 0; i < 24; ++i) lw = std::nextafter(lw, -kInf);
  for (int i = 0; i < 48; ++i, lw = std::nextafter(lw, kInf))
    if (std::exp(lw) == w) return lw;
  return std::nullopt;
}

/// Normalised log weights whose linear weights are multiples of 2^-40 summing to exactly 1, with a
/// fraction of exact zeros. Every partial sum is then exact in double precision whatever the
/// summation order, so the blocked CDF and the serial running sum agree bit for bit and the
/// comparison with the textbook walk is exact (ties included).
std::vector<double> exactLogWeights(std::size_t n, std::uint64_t step, double zero_fraction) {
  const double unit = std::ldexp(1.0, -40);
  const std::uint64_t total = std::uint64_t{1} << 40;
  RandomStream s(kSeed, RandomPurpose::Hypotheses, step, 0, 0);
  const auto hittable = [&](std::uint64_t count) { return exactLog(static_cast<double>(count) * unit).has_value(); };
  // Counts of the first n - 1 particles: uniform in [1, total / n] (or zero), so they sum to less
  // than the total; the last particle takes the rest.
  std::vector<std::uint64_t> c(n, 0);
  const double cap = static_cast<double>(total / n);
  std::uint64_t sum = 0;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    if (s.uniform() < zero_fraction) continue;
    auto ci = static_cast<std::uint64_t>(s.uniform() * (cap - 2.0)) + 1;
    while (!hittable(ci)) ++ci;
    c[i] = ci;
    sum += ci;
  }
  // If the rest has no exact log, move mass from it to particle n - 2 until both have one.
  std::uint64_t rest = total - sum;
  while (!hittable(rest)) {
    c[n - 2] += 1;
    rest -= 1;
    while (!hittable(c[n - 2])) c[n - 2] += 1, rest -= 1;
  }
  c[n - 1] = rest;
  std::vector<double> lw(n, -kInf);
  std::uint64_t check = 0;
  for (std::size_t i = 0; i < n; ++i) {
    check += c[i];
    if (c[i] != 0) lw[i] = *exactLog(static_cast<double>(c[i]) * unit);
  }
  EXPECT_EQ(check, total);
  return lw;
}

template <class F>
void inArena(int threads, F&& f) {
  tbb::task_arena arena(threads);
  arena.execute(f);
}

ParticleStore distinctStore(std::size_t agents, std::size_t n) {
  ParticleStore s(agents, n);
  for (std::size_t k = 0; k < agents; ++k)
    for (std::size_t p = 0; p < n; ++p) {
      const std::size_t i = s.at(k, p);
      const double id = static_cast<double>(1000 * k + p);
      s.x[i] = id + 0.1;
      s.y[i] = id + 0.2;
      s.theta[i] = id + 0.3;
      s.v[i] = id + 0.4;
      s.route_s[i] = id + 0.5;
      s.accel[i] = id + 0.6;
      s.yaw_rate[i] = id + 0.7;
      s.route[i] = static_cast<std::uint16_t>(1000 * k + p);
      s.maneuver[i] = (ManeuverBits{k + 1} << 40) | p;
    }
  for (std::size_t p = 0; p < n; ++p) s.log_weight[p] = -0.5 * static_cast<double>(p);
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// logSumExp and normalisation

TEST(Resample, LogSumExpHandComputed) {
  const std::vector<double> a = {0.0, std::log(2.0), std::log(3.0)};
  EXPECT_NEAR(logSumExp(a), 1.791759469228055, 1e-15);  // log 6
  // Shifted far down: exp would underflow to 0 without the max shift.
  const std::vector<double> b = {-1e5, -1e5 - 1.0};
  EXPECT_NEAR(logSumExp(b), -99999.68673831248, 1e-10);  // -1e5 + log(1 + e^-1)
  // Far up: exp would overflow.
  const std::vector<double> c = {1e5, 1e5};
  EXPECT_NEAR(logSumExp(c), 1e5 + std::log(2.0), 1e-10);
  // Across many blocks: 4097 equal weights.
  const std::vector<double> d(4097, -3.0);
  EXPECT_NEAR(logSumExp(d), -3.0 + std::log(4097.0), 1e-12);
}

TEST(Resample, LogSumExpNanAndInfinities) {
  EXPECT_EQ(logSumExp(std::vector<double>{}), -kInf);
  EXPECT_EQ(logSumExp(std::vector<double>{-kInf, -kInf}), -kInf);
  EXPECT_EQ(logSumExp(std::vector<double>{kNaN, -kInf, kNaN}), -kInf);
  EXPECT_DOUBLE_EQ(logSumExp(std::vector<double>{kNaN, 0.0, -kInf}), 0.0);
  EXPECT_EQ(logSumExp(std::vector<double>{0.0, kInf}), kInf);
}

TEST(Resample, NormalizeHandComputed) {
  std::vector<double> lw = {0.0, std::log(3.0)};
  EXPECT_NEAR(normalizeLogWeights(lw), std::log(4.0), 1e-15);
  EXPECT_NEAR(lw[0], std::log(0.25), 1e-15);
  EXPECT_NEAR(lw[1], std::log(0.75), 1e-15);
}

TEST(Resample, NormalizeExtremeValues) {
  std::vector<double> lw = {-1e5, -1e5 - 1.0};
  EXPECT_NEAR(normalizeLogWeights(lw), -99999.68673831248, 1e-10);
  const double w0 = 1.0 / (1.0 + std::exp(-1.0));
  EXPECT_NEAR(std::exp(lw[0]), w0, 1e-12);
  EXPECT_NEAR(std::exp(lw[1]), 1.0 - w0, 1e-12);

  std::vector<double> big = {700.0, 709.0, 710.0};  // exp(710) overflows a double
  normalizeLogWeights(big);
  double sum = 0.0;
  for (const double x : big) sum += std::exp(x);
  EXPECT_NEAR(sum, 1.0, 1e-14);

  // Many particles, wide spread: the normalised weights sum to 1.
  std::vector<double> many = randomLogWeights(4097, 1, 0.1);
  for (auto& x : many) x -= 1e4;
  ASSERT_TRUE(std::isfinite(normalizeLogWeights(many)));
  sum = 0.0;
  for (const double x : many) sum += std::exp(x);
  EXPECT_NEAR(sum, 1.0, 1e-12);
}

TEST(Resample, NormalizeTreatsNanAsMinusInfinity) {
  std::vector<double> lw = {kNaN, std::log(2.0), kNaN, std::log(2.0)};
  EXPECT_NEAR(normalizeLogWeights(lw), std::log(4.0), 1e-15);
  EXPECT_EQ(lw[0], -kInf);
  EXPECT_EQ(lw[2], -kInf);
  EXPECT_NEAR(lw[1], std::log(0.5), 1e-15);
  EXPECT_NEAR(lw[3], std::log(0.5), 1e-15);
}

TEST(Resample, NormalizeZeroOrInfiniteTotalLeavesWeightsUntouched) {
  for (const std::vector<double>& input : {std::vector<double>{-kInf, -kInf, -kInf}, std::vector<double>{kNaN, -kInf},
                                           std::vector<double>{0.0, kInf, 1.0}, std::vector<double>(600, -kInf)}) {
    std::vector<double> lw = input;
    EXPECT_EQ(normalizeLogWeights(lw), -kInf);
    EXPECT_TRUE(sameBits(lw, input));
  }
  std::vector<double> empty;
  EXPECT_EQ(normalizeLogWeights(empty), -kInf);
}

// ---------------------------------------------------------------------------------------------
// Effective sample size

TEST(Resample, EffectiveSampleSizeEqualWeightsIsN) {
  for (const std::size_t n : kSizes) {
    const std::vector<double> lw(n, -std::log(static_cast<double>(n)));
    EXPECT_NEAR(effectiveSampleSize(lw), static_cast<double>(n), 1e-10 * static_cast<double>(n)) << n;
  }
}

TEST(Resample, EffectiveSampleSizeOfOneHeavyParticleIsOne) {
  std::vector<double> lw(1000, -kInf);
  lw[617] = 0.0;
  EXPECT_DOUBLE_EQ(effectiveSampleSize(lw), 1.0);
  lw[3] = kNaN;  // NaN counts as zero weight
  EXPECT_DOUBLE_EQ(effectiveSampleSize(lw), 1.0);
}

TEST(Resample, EffectiveSampleSizeHandComputed) {
  // w = (1/2, 1/4, 1/4): 1 / (1/4 + 1/16 + 1/16) = 8/3.
  const std::vector<double> lw = {std::log(0.5), std::log(0.25), std::log(0.25)};
  EXPECT_NEAR(effectiveSampleSize(lw), 8.0 / 3.0, 1e-14);
  EXPECT_EQ(effectiveSampleSize(std::vector<double>(5, -kInf)), 0.0);
}

// ---------------------------------------------------------------------------------------------
// inverseCdf

TEST(Resample, InverseCdfFirstIndexWhoseCdfExceedsThePosition) {
  const std::vector<double> cdf = {0.25, 0.5, 0.5, 1.0};
  const std::vector<double> pos = {0.0, 0.2499, 0.25, 0.3, 0.5, 0.99};
  std::vector<std::uint32_t> out(pos.size());
  inverseCdf(cdf, pos, out);
  EXPECT_EQ(out, (std::vector<std::uint32_t>{0, 0, 1, 1, 3, 3}));  // equal CDF: strictly exceeds
}

TEST(Resample, InverseCdfClampsToLastParticleWithWeight) {
  // Last CDF value below 1 and trailing zero weights: positions past it go to index 1, the last
  // particle with weight, never to the zero-weight index 3.
  const std::vector<double> cdf = {0.5, 1.0 - 1e-12, 1.0 - 1e-12, 1.0 - 1e-12};
  const std::vector<double> pos = {0.75, 1.0 - 1e-13};
  std::vector<std::uint32_t> out(pos.size());
  inverseCdf(cdf, pos, out);
  EXPECT_EQ(out, (std::vector<std::uint32_t>{1, 1}));
}

// ---------------------------------------------------------------------------------------------
// Systematic resampling

TEST(SystematicResample, EqualsTextbookWalkExactlyForExactWeights) {
  // Weights multiples of 2^-40 summing to exactly 1 (see exactLogWeights): the blocked CDF equals the
  // serial running sum bit for bit, so the ancestors must agree everywhere, including runs of equal
  // CDF values (30% zero weights in every other case) and the top position with u0 just below 1.
  RandomStream us(kSeed, RandomPurpose::Resample, 0, 0, 0);
  int cases = 0;
  for (const std::size_t n : {1, 2, 7, 255, 256, 257, 1000, 4097}) {
    for (std::uint64_t rep = 0; rep < 6; ++rep) {
      const std::vector<double> lw = exactLogWeights(n, 100 * n + rep, rep % 2 == 0 ? 0.0 : 0.3);
      for (const std::size_t m : {n, std::size_t{1}, n / 2 + 1, 3 * n + 5, std::size_t{256}}) {
        for (const double u0 : {0.0, 1.0 - us.uniform(), 1.0 - us.uniform(), std::nextafter(1.0, 0.0)}) {
          std::vector<std::uint32_t> got(m);
          systematicResample(lw, u0, got);
          ASSERT_EQ(got, referenceSystematic(lw, u0, m)) << "n=" << n << " m=" << m << " u0=" << u0;
          ++cases;
        }
      }
    }
  }
  EXPECT_GT(cases, 900);
}

TEST(SystematicResample, PositionOnACdfValueGoesToTheNextParticle) {
  // w = (1/4, 1/4, 0, 1/2), u0 = 0, M = 4: positions 0, 1/4, 1/2, 3/4 against CDF 1/4, 1/2, 1/2, 1.
  // A position equal to a CDF value belongs to the next particle with weight (the CDF must exceed it).
  const std::vector<double> lw = {std::log(0.25), std::log(0.25), -kInf, std::log(0.5)};
  std::vector<std::uint32_t> anc(4);
  systematicResample(lw, 0.0, anc);
  EXPECT_EQ(anc, (std::vector<std::uint32_t>{0, 1, 3, 3}));
  EXPECT_EQ(anc, referenceSystematic(lw, 0.0, 4));
}

TEST(SystematicResample, MatchesTextbookWalkUpToRoundingForArbitraryWeights) {
  // General weights: the blocked and serial CDFs differ by rounding (~1e-16), so an ancestor may only
  // differ where a position lies within that rounding of a CDF value. Such a near-tie is vanishingly
  // rare for random u0; the test allows it but checks that every difference is one.
  RandomStream us(kSeed, RandomPurpose::Resample, 1, 0, 0);
  std::size_t compared = 0, differing = 0;
  for (const std::size_t n : kSizes) {
    for (std::uint64_t rep = 0; rep < 20; ++rep) {
      const std::vector<double> lw = normalized(randomLogWeights(n, 1000 * n + rep, 0.2));
      std::vector<double> cdf(n);
      double c = 0.0;
      for (std::size_t i = 0; i < n; ++i) cdf[i] = c += std::exp(lw[i]);
      const std::size_t m = rep % 2 == 0 ? n : 2 * n + 1;
      const double u0 = 1.0 - us.uniform();
      std::vector<std::uint32_t> got(m);
      systematicResample(lw, u0, got);
      const std::vector<std::uint32_t> ref = referenceSystematic(lw, u0, m);
      for (std::size_t k = 0; k < m; ++k, ++compared) {
        if (got[k] == ref[k]) continue;
        ++differing;
        const double u = (u0 + static_cast<double>(k)) / static_cast<double>(m);
        const std::size_t lo = std::min(got[k], ref[k]);
        EXPECT_NEAR(cdf[lo], u, 1e-12) << "n=" << n << " k=" << k;
        EXPECT_TRUE(std::isfinite(lw[got[k]]));
      }
    }
  }
  EXPECT_LE(differing, compared / 1000);
}

TEST(SystematicResample, OffspringCountsAreFloorOrCeilAndUnbiased) {
  // For each particle i the number of grid points (u0 + k) in its CDF interval of length M w_i is
  // floor(M w_i) or ceil(M w_i), the latter with probability f = frac(M w_i) over u0 ~ U[0, 1). So
  // over R independent u0 the mean count estimates M w_i with standard deviation sqrt(f (1 - f) / R)
  // (<= 0.011 for R = 2000). We allow 5 standard deviations plus 3 / R: the number of ceil draws
  // is binomial(R, f), and for tiny f (R f << 1) the normal approximation fails -- a single ceil draw
  // at f = 1.5e-5 would already be 5.6 "standard deviations" -- while P(>= 4 draws | R f <= 0.1) is
  // below 5e-6.
  constexpr int kDraws = 2000;
  const std::vector<std::pair<std::size_t, std::size_t>> shapes = {{50, 50}, {300, 137}, {40, 1000}};
  for (const auto& [n, m] : shapes) {
    const std::vector<double> lw = normalized(randomLogWeights(n, 7 + n, 0.1));
    std::vector<double> expected(n), mean(n, 0.0);
    for (std::size_t i = 0; i < n; ++i) expected[i] = static_cast<double>(m) * std::exp(lw[i]);
    std::vector<std::uint32_t> anc(m);
    std::vector<int> count(n);
    for (int r = 0; r < kDraws; ++r) {
      const double u0 = 1.0 - RandomStream(kSeed, RandomPurpose::Resample, static_cast<std::uint64_t>(r), 0, 0).uniform();
      systematicResample(lw, u0, anc);
      std::fill(count.begin(), count.end(), 0);
      for (const std::uint32_t a : anc) ++count[a];
      for (std::size_t i = 0; i < n; ++i) {
        ASSERT_GE(count[i], std::floor(expected[i] - 1e-9)) << "particle " << i << ", draw " << r;
        ASSERT_LE(count[i], std::ceil(expected[i] + 1e-9)) << "particle " << i << ", draw " << r;
        mean[i] += count[i];
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      const double f = expected[i] - std::floor(expected[i]);
      const double tol = 5.0 * std::sqrt(f * (1.0 - f) / kDraws) + 3.0 / kDraws;
      EXPECT_NEAR(mean[i] / kDraws, expected[i], tol) << "n=" << n << " m=" << m << " particle " << i;
    }
  }
}

TEST(SystematicResample, NeverSelectsZeroWeightParticles) {
  RandomStream us(kSeed, RandomPurpose::Resample, 2, 0, 0);
  for (const std::size_t n : kSizes) {
    std::vector<double> lw = randomLogWeights(n, 5000 + n, 0.4);
    lw[0] = 0.0;  // at least one particle with weight
    if (n > 3) lw[3] = kNaN;  // NaN counts as -inf
    normalizeLogWeights(lw);
    for (const double u0 : {0.0, 1.0 - us.uniform(), std::nextafter(1.0, 0.0)}) {
      std::vector<std::uint32_t> anc(n + 3);
      systematicResample(lw, u0, anc);
      for (const std::uint32_t a : anc) ASSERT_GT(lw[a], -kInf) << "n=" << n << " ancestor " << a;
    }
  }
}

TEST(SystematicResample, TotalSlightlyBelowOneDoesNotPickTrailingZeros) {
  // Ten particles of weight 0.1 (1 - 1e-9) followed by 590 of weight 0: the top positions lie above
  // the total, and must go to particle 9 (the last with weight), not to particle 599.
  std::vector<double> lw(600, -kInf);
  for (std::size_t i = 0; i < 10; ++i) lw[i] = std::log(0.1) - 1e-9;
  const double u0 = 1.0 - 1e-8;
  std::vector<std::uint32_t> anc(600);
  systematicResample(lw, u0, anc);
  for (const std::uint32_t a : anc) ASSERT_LT(a, 10u);
  EXPECT_EQ(anc.back(), 9u);
  // Position 60 i - 1 is 0.1 i - 1.7e-11, just above the CDF boundary 0.1 i (1 - 1e-9), so every
  // boundary moves one position down: 59 offspring for particle 0, 61 for particle 9.
  for (std::size_t i = 0; i < 10; ++i)
    EXPECT_EQ(std::count(anc.begin(), anc.end(), i), i == 0 ? 59 : (i == 9 ? 61 : 60)) << i;
}

TEST(SystematicResample, SingleHeavyParticleTakesEverything) {
  std::vector<double> lw(1000, -kInf);
  lw[777] = 0.0;
  std::vector<std::uint32_t> anc(1234);
  systematicResample(lw, 0.5, anc);
  for (const std::uint32_t a : anc) ASSERT_EQ(a, 777u);
}

TEST(SystematicResample, RejectsInvalidInput) {
  std::vector<std::uint32_t> anc(4);
  EXPECT_THROW(systematicResample(std::vector<double>{}, 0.5, anc), std::invalid_argument);
  EXPECT_THROW(systematicResample(std::vector<double>{0.0}, 1.0, anc), std::invalid_argument);
  EXPECT_THROW(systematicResample(std::vector<double>{0.0}, -0.1, anc), std::invalid_argument);
  EXPECT_THROW(systematicResample(std::vector<double>{0.0}, kNaN, anc), std::invalid_argument);
  EXPECT_THROW(systematicResample(std::vector<double>(300, -kInf), 0.5, anc), std::invalid_argument);
  std::vector<std::uint32_t> none;
  EXPECT_NO_THROW(systematicResample(std::vector<double>{}, 0.5, none));
}

// ---------------------------------------------------------------------------------------------
// Gather

TEST(Resample, GatherCopiesEveryFieldOfEveryAgent) {
  constexpr std::size_t kAgents = 3, kN = 300;  // two blocks
  const ParticleStore src = distinctStore(kAgents, kN);
  ParticleStore dst(kAgents, kN);
  RandomStream s(kSeed, RandomPurpose::Resample, 9, 0, 0);
  std::vector<std::uint32_t> anc(kN);
  for (auto& a : anc) a = s.below(kN);
  gatherParticles(src, anc, dst);
  for (std::size_t k = 0; k < kAgents; ++k)
    for (std::size_t p = 0; p < kN; ++p) {
      const std::size_t i = dst.at(k, p), j = src.at(k, anc[p]);
      ASSERT_EQ(dst.x[i], src.x[j]);
      ASSERT_EQ(dst.y[i], src.y[j]);
      ASSERT_EQ(dst.theta[i], src.theta[j]);
      ASSERT_EQ(dst.v[i], src.v[j]);
      ASSERT_EQ(dst.route_s[i], src.route_s[j]);
      ASSERT_EQ(dst.accel[i], src.accel[j]);
      ASSERT_EQ(dst.yaw_rate[i], src.yaw_rate[j]);
      ASSERT_EQ(dst.route[i], src.route[j]);
      ASSERT_EQ(dst.maneuver[i], src.maneuver[j]);
      // The distinct values identify (agent, particle): the right agent slot was read.
      ASSERT_EQ(dst.x[i], static_cast<double>(1000 * k + anc[p]) + 0.1);
      ASSERT_EQ(dst.maneuver[i], (ManeuverBits{k + 1} << 40) | anc[p]);
    }
  for (std::size_t p = 0; p < kN; ++p) EXPECT_EQ(dst.log_weight[p], -std::log(300.0));
}

TEST(Resample, GatherAgreesWithCopyParticleTo) {
  const ParticleStore src = distinctStore(2, 513);
  ParticleStore dst(2, 513), ref(2, 513);
  std::vector<std::uint32_t> anc(513);
  for (std::size_t p = 0; p < anc.size(); ++p) anc[p] = static_cast<std::uint32_t>((p * 37 + 11) % 513);
  gatherParticles(src, anc, dst);
  for (std::size_t p = 0; p < anc.size(); ++p) src.copyParticleTo(ref, anc[p], p);
  EXPECT_TRUE(std::equal(dst.x.begin(), dst.x.end(), ref.x.begin()));
  EXPECT_TRUE(std::equal(dst.yaw_rate.begin(), dst.yaw_rate.end(), ref.yaw_rate.begin()));
  EXPECT_TRUE(std::equal(dst.route.begin(), dst.route.end(), ref.route.begin()));
  EXPECT_TRUE(std::equal(dst.maneuver.begin(), dst.maneuver.end(), ref.maneuver.begin()));
}

TEST(Resample, GatherRejectsBadShapesAndIndices) {
  const ParticleStore src = distinctStore(2, 10);
  ParticleStore dst(2, 10), wrong(3, 10);
  std::vector<std::uint32_t> anc(10, 0);
  EXPECT_THROW(gatherParticles(src, anc, wrong), std::invalid_argument);
  EXPECT_THROW(gatherParticles(src, std::vector<std::uint32_t>(9, 0), dst), std::invalid_argument);
  anc[4] = 10;
  EXPECT_THROW(gatherParticles(src, anc, dst), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Determinism across thread counts

TEST(Resample, ReductionsBitIdenticalForOneAndTwoThreads) {
  for (const std::size_t n : kSizes) {
    const std::vector<double> input = randomLogWeights(n, 31 + n, 0.1);
    double lse[2], total[2], ess[2];
    std::vector<double> norm[2];
    for (int t = 0; t < 2; ++t)
      inArena(t + 1, [&] {
        lse[t] = logSumExp(input);
        norm[t] = input;
        total[t] = normalizeLogWeights(norm[t]);
        ess[t] = effectiveSampleSize(norm[t]);
      });
    EXPECT_EQ(lse[0], lse[1]) << n;
    EXPECT_EQ(total[0], total[1]) << n;
    EXPECT_TRUE(sameBits(norm[0], norm[1])) << n;
    EXPECT_EQ(ess[0], ess[1]) << n;
  }
}

TEST(SystematicResample, BitIdenticalForOneAndTwoThreads) {
  for (const std::size_t n : kSizes) {
    const std::vector<double> lw = normalized(randomLogWeights(n, 61 + n, 0.2));
    for (const std::size_t m : {n, 2 * n + 3}) {
      std::vector<std::uint32_t> anc[2] = {std::vector<std::uint32_t>(m), std::vector<std::uint32_t>(m)};
      for (int t = 0; t < 2; ++t) inArena(t + 1, [&] { systematicResample(lw, 0.3141592653589793, anc[t]); });
      EXPECT_EQ(anc[0], anc[1]) << "n=" << n << " m=" << m;
    }
  }
}

TEST(Resample, GatherBitIdenticalForOneAndTwoThreads) {
  for (const std::size_t n : kSizes) {
    const ParticleStore src = distinctStore(3, n);
    std::vector<std::uint32_t> anc(n);
    RandomStream s(kSeed, RandomPurpose::Resample, 10 + n, 0, 0);
    for (auto& a : anc) a = s.below(static_cast<std::uint32_t>(n));
    ParticleStore dst[2] = {ParticleStore(3, n), ParticleStore(3, n)};
    for (int t = 0; t < 2; ++t) inArena(t + 1, [&] { gatherParticles(src, anc, dst[t]); });
    EXPECT_TRUE(dst[0].x == dst[1].x && dst[0].y == dst[1].y && dst[0].theta == dst[1].theta &&
                dst[0].v == dst[1].v && dst[0].route_s == dst[1].route_s && dst[0].accel == dst[1].accel &&
                dst[0].yaw_rate == dst[1].yaw_rate && dst[0].route == dst[1].route &&
                dst[0].maneuver == dst[1].maneuver && dst[0].log_weight == dst[1].log_weight)
        << n;
  }
}

TEST(Resample, AgentGatherWithOneRowForEveryAgentIsTheWholeSceneGather) {
  const ParticleStore src = distinctStore(3, 700);  // three blocks
  ParticleStore whole(3, 700), per_agent(3, 700);
  std::vector<std::uint32_t> anc(700), rows;
  for (std::size_t p = 0; p < anc.size(); ++p) anc[p] = static_cast<std::uint32_t>((p * 53 + 7) % 700);
  for (int k = 0; k < 3; ++k) rows.insert(rows.end(), anc.begin(), anc.end());
  gatherParticles(src, anc, whole);
  gatherAgentParticles(src, rows, per_agent);
  EXPECT_EQ(whole.x, per_agent.x);
  EXPECT_EQ(whole.route_s, per_agent.route_s);
  EXPECT_EQ(whole.route, per_agent.route);
  EXPECT_EQ(whole.maneuver, per_agent.maneuver);
  EXPECT_EQ(whole.influence, per_agent.influence);
  EXPECT_EQ(whole.log_weight, per_agent.log_weight);
}

TEST(Resample, AgentGatherTakesEveryAgentFromItsOwnRow) {
  constexpr std::size_t kAgents = 3, kN = 300;
  const ParticleStore src = distinctStore(kAgents, kN);
  ParticleStore dst(kAgents, kN);
  std::vector<std::uint32_t> rows(kAgents * kN);
  RandomStream s(kSeed, RandomPurpose::Resample, 10, 0, 0);
  for (auto& a : rows) a = s.below(kN);
  gatherAgentParticles(src, rows, dst);
  for (std::size_t k = 0; k < kAgents; ++k)
    for (std::size_t p = 0; p < kN; ++p) {
      const std::size_t i = dst.at(k, p), j = src.at(k, rows[k * kN + p]);
      ASSERT_EQ(dst.x[i], src.x[j]);
      ASSERT_EQ(dst.v[i], src.v[j]);
      ASSERT_EQ(dst.yaw_rate[i], src.yaw_rate[j]);
      ASSERT_EQ(dst.maneuver[i], (ManeuverBits{k + 1} << 40) | rows[k * kN + p]);
    }
  for (std::size_t p = 0; p < kN; ++p) EXPECT_EQ(dst.log_weight[p], -std::log(300.0));
  ParticleStore wrong(2, kN);
  EXPECT_THROW(gatherAgentParticles(src, rows, wrong), std::invalid_argument);
  EXPECT_THROW(gatherAgentParticles(src, std::vector<std::uint32_t>(kN, 0), dst), std::invalid_argument);
  rows[2 * kN + 5] = kN;
  EXPECT_THROW(gatherAgentParticles(src, rows, dst), std::invalid_argument);
  EXPECT_THROW(gatherAgentParticles(src, rows, const_cast<ParticleStore&>(src)), std::invalid_argument);
}

namespace {

// Random classes, joint ancestors and own log weights for the nested draw.
struct NestedCase {
  std::vector<std::uint32_t> cls, joint;
  std::vector<double> own, u0;
};

NestedCase nestedCase(std::size_t n, std::uint32_t classes, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::uint32_t> pick_class(0, classes - 1);
  std::uniform_int_distribution<std::uint32_t> pick(0, static_cast<std::uint32_t>(n - 1));
  std::normal_distribution<double> lw(0.0, 2.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  NestedCase c;
  for (std::size_t p = 0; p < n; ++p) {
    c.cls.push_back(pick_class(rng));
    c.joint.push_back(pick(rng));
    c.own.push_back(lw(rng));
  }
  std::sort(c.joint.begin(), c.joint.end());  // as a systematic draw gives them
  for (std::uint32_t k = 0; k < classes; ++k) c.u0.push_back(u(rng));
  return c;
}

}  // namespace

TEST(NestedSystematicResample, OneClassIsTheSystematicDrawOfTheOwnWeights) {
  NestedCase c = nestedCase(700, 1, 3);
  std::vector<std::uint32_t> out(700), expect(700);
  interplay::kernels::nestedSystematicResample(c.cls, c.joint, c.own, c.u0, out);
  std::vector<double> w = c.own;
  interplay::kernels::normalizeLogWeights(w);
  interplay::kernels::systematicResample(w, c.u0[0], expect);
  EXPECT_EQ(out, expect);
}

TEST(NestedSystematicResample, EveryNewParticleKeepsItsClassAndOwnWeightsDecideWithinIt) {
  const std::size_t n = 2000;
  const std::uint32_t classes = 5;
  NestedCase c = nestedCase(n, classes, 11);
  c.own[17] = -std::numeric_limits<double>::infinity();  // never drawn
  std::vector<std::uint32_t> out(n);
  interplay::kernels::nestedSystematicResample(c.cls, c.joint, c.own, c.u0, out);
  std::vector<std::size_t> draws(classes, 0), offspring(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_LT(out[i], n);
    EXPECT_EQ(c.cls[out[i]], c.cls[c.joint[i]]) << "new particle " << i;
    ++draws[c.cls[c.joint[i]]];
    ++offspring[out[i]];
  }
  EXPECT_EQ(offspring[17], 0u);
  // Within a class of d draws, a member of own weight w (normalised in the class) has floor or
  // ceil of d w offspring: the systematic draw's property.
  std::vector<double> total(classes, 0.0);
  for (std::size_t p = 0; p < n; ++p) total[c.cls[p]] += std::exp(c.own[p]);
  for (std::size_t p = 0; p < n; ++p) {
    const double expected = static_cast<double>(draws[c.cls[p]]) * std::exp(c.own[p]) / total[c.cls[p]];
    EXPECT_GE(static_cast<double>(offspring[p]), std::floor(expected - 1e-9)) << p;
    EXPECT_LE(static_cast<double>(offspring[p]), std::ceil(expected + 1e-9)) << p;
  }
  // The new particles of a class take its draw in index order.
  for (std::size_t i = 1; i < n; ++i)
    for (std::size_t j = i; j-- > 0;)
      if (c.cls[c.joint[j]] == c.cls[c.joint[i]]) {
        EXPECT_LE(out[j], out[i]);
        break;
      }
}

TEST(NestedSystematicResample, AClassWithoutOwnWeightKeepsTheJointDraw) {
  NestedCase c = nestedCase(300, 3, 5);
  for (std::size_t p = 0; p < c.cls.size(); ++p)
    if (c.cls[p] == 1) c.own[p] = -std::numeric_limits<double>::infinity();
  std::vector<std::uint32_t> out(300);
  interplay::kernels::nestedSystematicResample(c.cls, c.joint, c.own, c.u0, out);
  std::size_t kept = 0;
  for (std::size_t i = 0; i < out.size(); ++i)
    if (c.cls[c.joint[i]] == 1) {
      EXPECT_EQ(out[i], c.joint[i]);
      ++kept;
    } else {
      EXPECT_NE(c.cls[out[i]], 1u);
    }
  EXPECT_GT(kept, 0u);
}

TEST(NestedSystematicResample, RejectsInvalidInput) {
  NestedCase c = nestedCase(10, 2, 7);
  std::vector<std::uint32_t> out(10), short_out(9);
  EXPECT_THROW(interplay::kernels::nestedSystematicResample(c.cls, c.joint, c.own, c.u0, short_out),
               std::invalid_argument);
  std::vector<double> one_u{0.5};
  c.cls[3] = 1;
  EXPECT_THROW(interplay::kernels::nestedSystematicResample(c.cls, c.joint, c.own, one_u, out), std::invalid_argument);
  NestedCase d = nestedCase(10, 2, 7);
  d.joint[0] = 10;
  EXPECT_THROW(interplay::kernels::nestedSystematicResample(d.cls, d.joint, d.own, d.u0, out), std::invalid_argument);
  NestedCase e = nestedCase(10, 2, 7);
  e.u0 = {1.0, 1.0};
  EXPECT_THROW(interplay::kernels::nestedSystematicResample(e.cls, e.joint, e.own, e.u0, out), std::invalid_argument);
}
