// Longitudinal variants of predicted modes: re-timing along the mode's own path, the standing
// split, and probabilities that keep each mode's mass.

#include "interplay/predict/mode_variants.hpp"

#include <gtest/gtest.h>

#include <cmath>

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

TEST(ModeVariants, MovingAgentsGetSlowNominalFastWithGaussHermiteWeights) {
  const std::vector<AgentMode> modes{straightMode(6.0, 15, 0.7), straightMode(6.0, 15, 0.3)};
  const auto out = longitudinalVariants(modes, {0.0, 0.0, 0.0, 6.0, 0.0}, 0.3, 0.5);
  ASSERT_EQ(out.size(), 6u);
  EXPECT_NEAR(sumProbability(out), 1.0, 1e-12);
  EXPECT_EQ(out[0].variant, "nominal");
  EXPECT_NEAR(out[0].probability, 0.7 * 2.0 / 3.0, 1e-12);
  EXPECT_EQ(out[1].variant, "slow");
  EXPECT_NEAR(out[1].probability, 0.7 / 6.0, 1e-12);
  EXPECT_EQ(out[2].variant, "fast");
  const double t = 3.0, shift = 0.5 * std::sqrt(3.0) * 0.5 * t * t;
  EXPECT_NEAR(out[2].points.back().x - out[0].points.back().x, shift, 1e-9);
  EXPECT_NEAR(out[0].points.back().x - out[1].points.back().x, shift, 1e-9);
  // Sigma widened by the spread's standard deviation.
  const double extra = std::sqrt(1.0 / 3.0) * 0.5 * 0.5 * t * t;
  EXPECT_NEAR(out[0].sigma_m.back(), std::hypot(0.3, extra), 1e-12);
  // No spread, no variants: the modes come back unchanged.
  const auto same = longitudinalVariants(modes, {0.0, 0.0, 0.0, 6.0, 0.0}, 0.3, 0.0);
  ASSERT_EQ(same.size(), 2u);
  EXPECT_EQ(same[0].variant, "");
  EXPECT_EQ(same[0].points.back().x, modes[0].points.back().x);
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
