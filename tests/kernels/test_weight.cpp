// Measurement likelihood weighting: the Gaussian density against hand-computed values, heading
// wrap-around, absent agents, non-finite states, and the parallel kernel against a scalar loop and
// across thread counts.

#include "interplay/kernels/random.hpp"
#include "interplay/kernels/resample.hpp"
#include "interplay/kernels/weight.hpp"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

using namespace interplay::kernels;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = std::numbers::pi;

AgentMeasurement measured(double x, double y, double theta, double v) { return {x, y, theta, v, true}; }

/// A store of n particles over `agents` slots with random states around (10 k, -5 k), and random
/// prior log weights.
ParticleStore randomStore(std::size_t agents, std::size_t n, std::uint64_t seed) {
  ParticleStore s(agents, n);
  for (std::size_t k = 0; k < agents; ++k)
    for (std::size_t p = 0; p < n; ++p) {
      RandomStream r(seed, RandomPurpose::Initialise, 0, static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(p));
      const std::size_t i = s.at(k, p);
      s.x[i] = 10.0 * static_cast<double>(k) + r.normal(0.0, 20.0);
      s.y[i] = -5.0 * static_cast<double>(k) + r.normal(0.0, 20.0);
      s.theta[i] = r.normal(0.0, 3.0);
      s.v[i] = std::abs(r.normal(8.0, 5.0));
    }
  RandomStream r(seed, RandomPurpose::Initialise, 1, 0, 0);
  for (auto& lw : s.log_weight) lw = r.normal(-7.0, 2.0);
  return s;
}

std::vector<AgentMeasurement> threeMeasurements() {
  return {measured(1.0, -2.0, 0.5, 9.0), AgentMeasurement{}, measured(18.0, -11.0, -3.0, 4.0)};
}

bool sameBits(const std::vector<double>& a, std::span<const double> b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

}  // namespace

TEST(Weight, LogLikelihoodHandComputed) {
  // sigma (2, 3, 0.5, 4), residual (-1, 2, 0.2, -2):
  // -2 log(2 pi) - log(2 * 3 * 0.5 * 4) - (1/4 + 4/9 + 0.16 + 1/4) / 2 = -6.712883004828913.
  const MeasurementSigma sigma{2.0, 3.0, 0.5, 4.0};
  EXPECT_NEAR(measurementLogLikelihood(1.0, 2.0, 0.3, 5.0, measured(2.0, 0.0, 0.1, 7.0), sigma), -6.712883004828913,
              1e-13);
  // At the measurement only the normalisation remains; paper sigmas (15, 15, 3.14, 15).
  const MeasurementSigma paper;
  const double norm = -2.0 * std::log(2.0 * kPi) - std::log(15.0 * 15.0 * 3.14 * 15.0);
  EXPECT_NEAR(measurementLogLikelihood(3.0, 4.0, 1.0, 2.0, measured(3.0, 4.0, 1.0, 2.0), paper), norm, 1e-13);
}

TEST(Weight, HeadingDifferenceWrapsAround) {
  const MeasurementSigma sigma{1.0, 1.0, 0.1, 1.0};
  const AgentMeasurement z = measured(0.0, 0.0, -kPi + 0.01, 0.0);
  // pi - 0.01 against -pi + 0.01 is a difference of 0.02, not 2 pi - 0.02.
  const double wrapped = measurementLogLikelihood(0.0, 0.0, kPi - 0.01, 0.0, z, sigma);
  const double direct = measurementLogLikelihood(0.0, 0.0, 0.01, 0.0, measured(0.0, 0.0, -0.01, 0.0), sigma);
  EXPECT_NEAR(wrapped, direct, 1e-9);
  const double expected = -2.0 * std::log(2.0 * kPi) - std::log(0.1) - 0.5 * (0.02 / 0.1) * (0.02 / 0.1);
  EXPECT_NEAR(wrapped, expected, 1e-9);
  // Whole turns do not matter either.
  EXPECT_NEAR(measurementLogLikelihood(0.0, 0.0, 0.3 + 6.0 * kPi, 0.0, measured(0.0, 0.0, 0.1, 0.0), sigma),
              measurementLogLikelihood(0.0, 0.0, 0.3, 0.0, measured(0.0, 0.0, 0.1, 0.0), sigma), 1e-9);
  // Exactly opposite headings are the farthest apart (|difference| = pi).
  EXPECT_NEAR(measurementLogLikelihood(0.0, 0.0, kPi / 2.0, 0.0, measured(0.0, 0.0, -kPi / 2.0, 0.0), sigma),
              -2.0 * std::log(2.0 * kPi) - std::log(0.1) - 0.5 * (kPi / 0.1) * (kPi / 0.1), 1e-9);
}

TEST(Weight, NonFiniteStateGivesMinusInfinity) {
  const MeasurementSigma sigma;
  const AgentMeasurement z = measured(0.0, 0.0, 0.0, 0.0);
  EXPECT_EQ(measurementLogLikelihood(kNaN, 0.0, 0.0, 0.0, z, sigma), -kInf);
  EXPECT_EQ(measurementLogLikelihood(0.0, kInf, 0.0, 0.0, z, sigma), -kInf);
  EXPECT_EQ(measurementLogLikelihood(0.0, 0.0, kInf, 0.0, z, sigma), -kInf);
  EXPECT_EQ(measurementLogLikelihood(0.0, 0.0, 0.0, -kInf, z, sigma), -kInf);

  ParticleStore s(2, 3);
  s.x[s.at(1, 1)] = kNaN;
  s.theta[s.at(0, 2)] = kInf;
  s.log_weight[0] = -kInf;
  const std::vector<AgentMeasurement> zs = {z, z};
  addMeasurementLogLikelihood(s, zs, sigma);
  EXPECT_EQ(s.log_weight[0], -kInf);  // was already impossible
  EXPECT_EQ(s.log_weight[1], -kInf);
  EXPECT_EQ(s.log_weight[2], -kInf);
  s.log_weight[0] = kNaN;  // a NaN coming in does not survive either
  addMeasurementLogLikelihood(s, zs, sigma);
  for (const double lw : s.log_weight) EXPECT_EQ(lw, -kInf);
}

TEST(Weight, AbsentAgentsContributeNothing) {
  const MeasurementSigma sigma{3.0, 3.0, 0.5, 2.0};
  ParticleStore s = randomStore(3, 50, 5);
  // Garbage in the absent agent's slot must not matter.
  for (std::size_t p = 0; p < 50; ++p) s.x[s.at(1, p)] = kNaN;
  const std::vector<double> before(s.log_weight.begin(), s.log_weight.end());
  const std::vector<AgentMeasurement> z = threeMeasurements();
  addMeasurementLogLikelihood(s, z, sigma);
  for (std::size_t p = 0; p < 50; ++p) {
    double sum = 0.0;
    for (const std::size_t k : {0u, 2u}) {
      const std::size_t i = s.at(k, p);
      sum += measurementLogLikelihood(s.x[i], s.y[i], s.theta[i], s.v[i], z[k], sigma);
    }
    EXPECT_EQ(s.log_weight[p], before[p] + sum);
  }
  // Nobody measured: weights unchanged, bit for bit.
  const std::vector<double> now(s.log_weight.begin(), s.log_weight.end());
  addMeasurementLogLikelihood(s, std::vector<AgentMeasurement>(3), sigma);
  EXPECT_TRUE(sameBits(now, s.log_weight));
}

TEST(Weight, ParallelKernelEqualsScalarLoop) {
  const MeasurementSigma sigma;
  const std::vector<AgentMeasurement> z = {measured(1.0, -2.0, 0.5, 9.0), measured(8.0, -4.0, 3.1, 7.5),
                                           measured(18.0, -11.0, -3.0, 4.0)};
  for (const std::size_t n : {1u, 7u, 256u, 1000u, 4097u}) {
    ParticleStore s = randomStore(3, n, 11 + n);
    std::vector<double> expected(s.log_weight.begin(), s.log_weight.end());
    for (std::size_t p = 0; p < n; ++p) {
      double sum = 0.0;
      for (std::size_t k = 0; k < 3; ++k) {
        const std::size_t i = s.at(k, p);
        sum += measurementLogLikelihood(s.x[i], s.y[i], s.theta[i], s.v[i], z[k], sigma);
      }
      expected[p] += sum;
    }
    addMeasurementLogLikelihood(s, z, sigma);
    EXPECT_TRUE(sameBits(expected, s.log_weight)) << n;
  }
}

TEST(Weight, BitIdenticalForOneAndTwoThreads) {
  const MeasurementSigma sigma{15.0, 15.0, 3.14, 15.0};
  const std::vector<AgentMeasurement> z = threeMeasurements();
  for (const std::size_t n : {1u, 7u, 256u, 1000u, 4097u, 20000u}) {
    ParticleStore s[2] = {randomStore(3, n, 3 + n), randomStore(3, n, 3 + n)};
    for (int t = 0; t < 2; ++t) {
      tbb::task_arena arena(t + 1);
      arena.execute([&] { addMeasurementLogLikelihood(s[t], z, sigma); });
    }
    EXPECT_TRUE(sameBits(std::vector<double>(s[0].log_weight.begin(), s[0].log_weight.end()), s[1].log_weight)) << n;
  }
}

TEST(Weight, RejectsMismatchedMeasurementsAndBadSigmas) {
  ParticleStore s(2, 4);
  EXPECT_THROW(addMeasurementLogLikelihood(s, std::vector<AgentMeasurement>(3), MeasurementSigma{}),
               std::invalid_argument);
  EXPECT_THROW(addMeasurementLogLikelihood(s, std::vector<AgentMeasurement>(2), MeasurementSigma{0.0, 1.0, 1.0, 1.0}),
               std::invalid_argument);
  EXPECT_THROW(addMeasurementLogLikelihood(s, std::vector<AgentMeasurement>(2), MeasurementSigma{1.0, 1.0, kNaN, 1.0}),
               std::invalid_argument);
}

TEST(Weight, TemperedLikelihoodAddsThePowerTimesTheLogLikelihood) {
  const MeasurementSigma sigma{0.5, 0.5, 0.1, 0.5};
  const std::vector<AgentMeasurement> z = threeMeasurements();
  const ParticleStore base = randomStore(3, 300, 21);
  ParticleStore full = base, tempered = base, one = base;
  addMeasurementLogLikelihood(full, z, sigma);
  addMeasurementLogLikelihood(tempered, z, sigma, 0.25);
  addMeasurementLogLikelihood(one, z, sigma, 1.0);
  EXPECT_TRUE(sameBits(std::vector<double>(full.log_weight.begin(), full.log_weight.end()),
                       std::vector<double>(one.log_weight.begin(), one.log_weight.end())));
  for (std::size_t p = 0; p < 300; ++p)
    EXPECT_NEAR(tempered.log_weight[p] - base.log_weight[p], 0.25 * (full.log_weight[p] - base.log_weight[p]),
                1e-9 * std::abs(full.log_weight[p]) + 1e-12)
        << p;
  // Tempering flattens: the effective sample size grows.
  std::vector<double> wf(full.log_weight.begin(), full.log_weight.end()), wt(tempered.log_weight.begin(), tempered.log_weight.end());
  normalizeLogWeights(wf);
  normalizeLogWeights(wt);
  EXPECT_GT(effectiveSampleSize(wt), effectiveSampleSize(wf));
  for (double bad : {0.0, -0.5, 1.5, std::nan("")}) EXPECT_THROW(addMeasurementLogLikelihood(full, z, sigma, bad), std::invalid_argument);
}

TEST(Weight, BlockWeightsOfEverySlotEqualTheWholeSceneKernel) {
  // 2000 particles (parallel path) and 300 (serial): with every slot in order, the block kernel
  // is the whole-scene kernel to the bit, for the full and a tempered likelihood.
  for (const std::size_t n : {std::size_t{300}, std::size_t{2000}})
    for (const double power : {1.0, 0.3}) {
      ParticleStore s = randomStore(3, n, 11);
      std::vector<double> out(n);
      const std::vector<std::uint32_t> all{0, 1, 2};
      blockLogWeights(s, threeMeasurements(), MeasurementSigma{2.0, 3.0, 0.5, 1.5}, power, all, out);
      addMeasurementLogLikelihood(s, threeMeasurements(), MeasurementSigma{2.0, 3.0, 0.5, 1.5}, power);
      EXPECT_TRUE(sameBits(out, s.log_weight)) << n << " " << power;
    }
}

TEST(Weight, BlockWeightsSumOnlyTheBlocksPresentAgentsAndLeaveTheStoreAlone) {
  const ParticleStore s = randomStore(3, 700, 12);
  const ParticleStore before = s;
  const auto z = threeMeasurements();  // slot 1 absent
  const MeasurementSigma sigma{2.0, 3.0, 0.5, 1.5};
  std::vector<double> out(700);
  blockLogWeights(s, z, sigma, 0.5, std::vector<std::uint32_t>{2, 1}, out);
  for (std::size_t p = 0; p < 700; ++p) {
    const std::size_t i = s.at(2, p);
    const double expected =
        s.log_weight[p] + 0.5 * measurementLogLikelihood(s.x[i], s.y[i], s.theta[i], s.v[i], z[2], sigma);
    ASSERT_EQ(out[p], expected) << p;
  }
  EXPECT_TRUE(std::equal(before.log_weight.begin(), before.log_weight.end(), s.log_weight.begin()));
  EXPECT_EQ(before.x, s.x);
  EXPECT_THROW(blockLogWeights(s, z, sigma, 1.0, std::vector<std::uint32_t>{3}, out), std::invalid_argument);
  std::vector<double> short_out(699);
  EXPECT_THROW(blockLogWeights(s, z, sigma, 1.0, std::vector<std::uint32_t>{0}, short_out), std::invalid_argument);
  EXPECT_THROW(blockLogWeights(s, z, sigma, 0.0, std::vector<std::uint32_t>{0}, out), std::invalid_argument);
}
