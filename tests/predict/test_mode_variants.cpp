// Longitudinal variants of predicted modes: re-timing along the mode's own path, the standing
// split, and probabilities that keep each mode's mass.

#include "interplay/predict/mode_variants.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

using namespace interplay;

namespace {

// A mode driving along +x at constant speed v from (0, 0), points at 0.2 s steps.
AgentMode straightMode(double v, std::size_t steps, double probability = 1.0) {
  AgentMode m;
  m.probability = probability;
  m.route = {1, 2};
  for (std::size_t k = 1; k <= steps; ++k) {
    const double t = 0.2 * static_cast<double>(k);
    m.points.push_back({t, v * t, 0.0, 0.0, v});
    m.sigma_m.push_back(0.1 * t);
    m.explanation.push_back({Influence::free, 0.0, 0.5, std::nullopt, std::nan("")});
  }
  return m;
}

double sumProbability(const std::vector<AgentMode>& modes) {
  double s = 0.0;
  for (const AgentMode& m : modes) s += m.probability;
  return s;
}

}  // namespace

TEST(ModeVariants, RetimingMovesAlongThePathByHalfATSquared) {
  const AgentMode m = straightMode(5.0, 25);
  const VariantStart start{0.0, 0.0, 0.0, 5.0, 0.0};
  const AgentMode fast = retimedMode(m, start, 1.0);
  const AgentMode slow = retimedMode(m, start, -1.0);
  for (std::size_t k = 0; k < 25; ++k) {
    const double t = 0.2 * static_cast<double>(k + 1);
    EXPECT_NEAR(fast.points[k].x, 5.0 * t + 0.5 * t * t, 1e-9) << k;  // beyond the end: straight on
    EXPECT_NEAR(fast.points[k].y, 0.0, 1e-12);
    EXPECT_NEAR(fast.points[k].v, 5.0 + t, 1e-12);
    EXPECT_NEAR(slow.points[k].x, 5.0 * t - 0.5 * t * t, 1e-9) << k;
    EXPECT_NEAR(slow.points[k].v, 5.0 - t, 1e-12);
    EXPECT_EQ(fast.points[k].t_s, m.points[k].t_s);
  }
  // Strong braking never drives backwards and never below zero speed.
  const AgentMode stop = retimedMode(m, start, -10.0);
  for (std::size_t k = 1; k < 25; ++k) EXPECT_GE(stop.points[k].x, stop.points[k - 1].x);
  EXPECT_GE(stop.points.front().x, 0.0);
  EXPECT_EQ(stop.points.back().v, 0.0);
  EXPECT_EQ(stop.route, m.route);
  EXPECT_EQ(stop.explanation.size(), m.explanation.size());
}

TEST(ModeVariants, RetimingFollowsACurvedPath) {
  // A quarter circle of radius 10 m: re-timed points stay on the circle.
  AgentMode m;
  m.probability = 1.0;
  const double r = 10.0, v = 4.0;
  for (std::size_t k = 1; k <= 15; ++k) {
    const double t = 0.2 * static_cast<double>(k), phi = v * t / r;
    m.points.push_back({t, r * std::sin(phi), r - r * std::cos(phi), phi, v});
    m.sigma_m.push_back(0.0);
  }
  const AgentMode slow = retimedMode(m, {0.0, 0.0, 0.0, v, 0.0}, -0.5);
  for (const TrajectoryPoint& q : slow.points) EXPECT_NEAR(std::hypot(q.x, q.y - r), r, 0.02);
}

TEST(ModeVariants, TheSpeedQuantizersAreLloydMaxForTheStandardNormal) {
  // Each level is the mean of N(0, 1) over its cell (bounded by the midpoints between levels),
  // each mass the cell's probability, and within_variance the mean square error within the cells:
  // the conditions of the optimal quantizer, checked against the normal's closed forms.
  const auto Phi = [](double z) { return std::isinf(z) ? (z > 0 ? 1.0 : 0.0) : 0.5 * std::erfc(-z / std::sqrt(2.0)); };
  const auto phi = [](double z) { return std::isinf(z) ? 0.0 : std::exp(-0.5 * z * z) / std::sqrt(2.0 * M_PI); };
  for (const unsigned n : kSpeedVariantCounts) {
    const SpeedQuantizer& q = speedQuantizer(n);
    ASSERT_EQ(q.count, n);
    double mass = 0.0, mse = 0.0;
    for (unsigned i = 0; i < n; ++i) {
      const double lo = i == 0 ? -INFINITY : 0.5 * (q.levels[i - 1] + q.levels[i]);
      const double hi = i + 1 == n ? INFINITY : 0.5 * (q.levels[i] + q.levels[i + 1]);
      const double p = Phi(hi) - Phi(lo);
      const double mean = (phi(lo) - phi(hi)) / p;  // E[Z | lo < Z < hi]
      EXPECT_NEAR(q.masses[i], p, 1e-13) << n << " " << i;
      EXPECT_NEAR(q.levels[i], mean, 1e-12) << n << " " << i;
      EXPECT_EQ(q.levels[i], -q.levels[n - 1 - i]);
      EXPECT_EQ(q.masses[i], q.masses[n - 1 - i]);
      // Integral of (z - l)^2 phi over the cell: p + lo phi(lo) - hi phi(hi) - 2 l p mean + l^2 p.
      const double lphi = std::isinf(lo) ? 0.0 : lo * phi(lo), hphi = std::isinf(hi) ? 0.0 : hi * phi(hi);
      const double l = q.levels[i];
      mse += p + lphi - hphi - 2.0 * l * p * mean + l * l * p;
      mass += q.masses[i];
      ASSERT_NE(q.names[i], nullptr);
    }
    EXPECT_NEAR(mass, 1.0, 1e-15) << n;
    EXPECT_NEAR(q.within_variance, mse, 1e-12) << n;
    EXPECT_EQ(q.levels[n / 2], 0.0);
    EXPECT_STREQ(q.names[n / 2], "nominal");
  }
  EXPECT_LT(speedQuantizer(5).within_variance, speedQuantizer(3).within_variance);
  EXPECT_LT(speedQuantizer(7).within_variance, speedQuantizer(5).within_variance);
  EXPECT_THROW(speedQuantizer(4), std::invalid_argument);
  EXPECT_THROW(speedQuantizer(1), std::invalid_argument);
}

TEST(ModeVariants, MovingAgentsGetSpeedVariantsWithTheQuantizersMasses) {
  const std::vector<AgentMode> modes{straightMode(6.0, 15, 0.7), straightMode(6.0, 15, 0.3)};
  const auto out = longitudinalVariants(modes, {0.0, 0.0, 0.0, 6.0, 0.0}, 0.3, 0.5);
  const SpeedQuantizer& q = speedQuantizer(3);
  ASSERT_EQ(out.size(), 6u);
  EXPECT_NEAR(sumProbability(out), 1.0, 1e-12);
  EXPECT_EQ(out[0].variant, "nominal");
  EXPECT_NEAR(out[0].probability, 0.7 * q.masses[1], 1e-12);
  EXPECT_EQ(out[1].variant, "slow");
  EXPECT_NEAR(out[1].probability, 0.7 * q.masses[0], 1e-12);
  EXPECT_EQ(out[2].variant, "fast");
  EXPECT_EQ(out[3].variant, "nominal");
  EXPECT_NEAR(out[3].probability, 0.3 * q.masses[1], 1e-12);
  const double t = 3.0, shift = q.levels[2] * 0.5 * 0.5 * t * t;
  EXPECT_NEAR(out[2].points.back().x - out[0].points.back().x, shift, 1e-9);
  EXPECT_NEAR(out[0].points.back().x - out[1].points.back().x, shift, 1e-9);
  // Sigma widened by the spread the levels leave out.
  const double extra = std::sqrt(q.within_variance) * 0.5 * 0.5 * t * t;
  EXPECT_NEAR(out[0].sigma_m.back(), std::hypot(0.3, extra), 1e-12);
  // No spread, no variants: the modes come back unchanged.
  const auto same = longitudinalVariants(modes, {0.0, 0.0, 0.0, 6.0, 0.0}, 0.3, 0.0);
  ASSERT_EQ(same.size(), 2u);
  EXPECT_EQ(same[0].variant, "");
  EXPECT_EQ(same[0].points.back().x, modes[0].points.back().x);
}

TEST(ModeVariants, FiveVariantsPutOneLikelyRoutesSpeedsFirst) {
  // A route at P = 0.9 and one at 0.1: with five variants the five most probable modes are the
  // first route's, ordered nominal, slow, fast, slower, faster, and the sixth the other's nominal,
  // so minFDE@6 sees five speeds of the likely route and the unlikely route once.
  const std::vector<AgentMode> modes{straightMode(6.0, 15, 0.9), straightMode(6.0, 15, 0.1)};
  auto out = longitudinalVariants(modes, {0.0, 0.0, 0.0, 6.0, 0.0}, 0.3, 0.5, 5);
  ASSERT_EQ(out.size(), 10u);
  EXPECT_NEAR(sumProbability(out), 1.0, 1e-12);
  std::stable_sort(out.begin(), out.end(), [](const AgentMode& a, const AgentMode& b) { return a.probability > b.probability; });
  const char* names[5] = {"nominal", "slow", "fast", "slower", "faster"};
  const std::size_t level[5] = {2, 1, 3, 0, 4};  // the quantizer's levels are ascending
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(out[i].variant, names[i]) << i;
    EXPECT_NEAR(out[i].probability, 0.9 * speedQuantizer(5).masses[level[i]], 1e-12) << i;
  }
  EXPECT_EQ(out[5].variant, "nominal");
  EXPECT_NEAR(out[5].probability, 0.1 * speedQuantizer(5).masses[2], 1e-12);
  EXPECT_THROW(longitudinalVariants(modes, {0.0, 0.0, 0.0, 6.0, 0.0}, 0.3, 0.5, 4), std::invalid_argument);
}

TEST(ModeVariants, TheClosestVariantLeavesTheWithinCellSpreadOnDrawsOfTheModel) {
  // Truths drawn from the model the variants stand for: constant speed plus a Gaussian acceleration
  // offset of the spread. The mean squared distance to the closest variant at t is
  // within_variance (spread t^2 / 2)^2, to a 5-standard-error tolerance; with 5 and 7 variants it
  // is smaller. A variant off its level, or a wrong mass, fails it.
  const double v = 6.0, spread = 0.5, t = 3.0, scale = spread * 0.5 * t * t;
  const std::vector<AgentMode> modes{straightMode(v, 15)};
  std::mt19937_64 rng(7);
  std::vector<double> z(20000);
  for (double& x : z) {
    // Box-Muller from 53-bit uniforms: the same draws on every standard library.
    const double u1 = (static_cast<double>(rng() >> 11) + 0.5) / 9007199254740992.0;
    const double u2 = (static_cast<double>(rng() >> 11) + 0.5) / 9007199254740992.0;
    x = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }
  double previous = INFINITY;
  for (const unsigned n : kSpeedVariantCounts) {
    const auto out = longitudinalVariants(modes, {0.0, 0.0, 0.0, v, 0.0}, 0.0, spread, n);
    ASSERT_EQ(out.size(), n);
    double sum = 0.0, sum2 = 0.0;
    std::vector<double> hits(n, 0.0);
    for (const double zi : z) {
      const double truth = v * t + zi * scale;
      double best = INFINITY;
      std::size_t arg = 0;
      for (std::size_t m = 0; m < out.size(); ++m) {
        const double e = std::abs(out[m].points.back().x - truth);
        if (e < best) best = e, arg = m;
      }
      hits[arg] += 1.0;
      sum += best * best;
      sum2 += best * best * best * best;
    }
    const double N = static_cast<double>(z.size()), mean = sum / N;
    const double se = std::sqrt((sum2 / N - mean * mean) / N);
    const double expected = speedQuantizer(n).within_variance * scale * scale;
    EXPECT_NEAR(mean, expected, 5.0 * se) << n;
    EXPECT_LT(mean, previous);
    previous = mean;
    // Each variant is the closest as often as its probability says (5 standard errors).
    for (std::size_t m = 0; m < out.size(); ++m) {
      const double p = out[m].probability;
      EXPECT_NEAR(hits[m] / N, p, 5.0 * std::sqrt(p * (1.0 - p) / N)) << n << " " << out[m].variant;
    }
  }
}

TEST(ModeVariants, StandingAgentsWaitWithTheFittedStartRate) {
  const std::vector<AgentMode> modes{straightMode(2.0, 25, 1.0)};
  const VariantStart start{3.0, 4.0, 0.5, 0.1, 0.0};
  const auto out = longitudinalVariants(modes, start, 0.2, 0.5);
  ASSERT_EQ(out.size(), 2u);
  const double p_wait = std::exp(-0.2 * 5.0);
  EXPECT_EQ(out[0].variant, "waits");
  EXPECT_NEAR(out[0].probability, p_wait, 1e-12);
  EXPECT_NEAR(out[1].probability, 1.0 - p_wait, 1e-12);
  for (const TrajectoryPoint& q : out[0].points) {
    EXPECT_EQ(q.x, 3.0);
    EXPECT_EQ(q.y, 4.0);
    EXPECT_EQ(q.v, 0.0);
  }
  EXPECT_EQ(out[1].points.back().x, modes[0].points.back().x);  // the rollout itself
  // Rate 0: standing agents keep their rollout only.
  EXPECT_EQ(longitudinalVariants(modes, start, 0.0, 0.5).size(), 1u);
}

TEST(ModeVariants, ModesThatStayTogetherOnOneRouteAreOne) {
  // Three modes on route {1, 2}: two differ only in an order that leaves the path as it is (0.2 m
  // apart), one yields (it falls behind by metres); a fourth on another route lies on the first.
  AgentMode a = straightMode(6.0, 15, 0.4), b = straightMode(6.0, 15, 0.3), yields = straightMode(4.0, 15, 0.2);
  AgentMode other_route = straightMode(6.0, 15, 0.1);
  other_route.route = {1, 3};
  a.orders = {{7, true}};
  b.orders = {{7, false}};
  for (TrajectoryPoint& p : b.points) p.y += 0.2;
  const std::vector<AgentMode> modes{b, yields, a, other_route};
  const auto out = mergeCloseModes(modes, 0.5);
  ASSERT_EQ(out.size(), 3u);
  // The kept mode is the most probable member's (a), with the joined probability.
  EXPECT_NEAR(out[0].probability, 0.7, 1e-12);
  ASSERT_EQ(out[0].orders.size(), 1u);
  EXPECT_TRUE(out[0].orders[0].before);
  EXPECT_EQ(out[0].route, a.route);
  // Points: the probability-weighted mean; sigma covers the spread between the members.
  const double y_mean = 0.3 / 0.7 * 0.2;
  const double t = 3.0, s_a = 0.1 * t;  // straightMode's sigma at t
  EXPECT_NEAR(out[0].points.back().x, 18.0, 1e-9);
  EXPECT_NEAR(out[0].points.back().y, y_mean, 1e-12);
  const double between = 0.4 / 0.7 * y_mean * y_mean + 0.3 / 0.7 * (0.2 - y_mean) * (0.2 - y_mean);
  EXPECT_NEAR(out[0].sigma_m.back(), std::sqrt(s_a * s_a + 0.5 * between), 1e-6);
  EXPECT_NEAR(out[1].probability, 0.2, 1e-12);  // the yielding mode stays apart
  EXPECT_EQ(out[2].route, other_route.route);   // another route never joins
  EXPECT_NEAR(sumProbability(out), 1.0, 1e-12);
  // Distance 0 (the paper): unchanged.
  const auto same = mergeCloseModes(modes, 0.0);
  ASSERT_EQ(same.size(), modes.size());
  for (std::size_t i = 0; i < modes.size(); ++i) EXPECT_EQ(same[i].probability, modes[i].probability);
  // Just below the modes' distance they stay apart.
  EXPECT_EQ(mergeCloseModes(modes, 0.19).size(), 4u);
}
