#include "interplay/core/geometry.hpp"
#include "interplay/error.hpp"
#include "interplay/eval/metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

using namespace interplay;

namespace {

constexpr double kPi = std::numbers::pi;

TrajectoryPoint pt(double t, double x, double y, double theta = 0.0, double v = 0.0) {
  return TrajectoryPoint{t, x, y, theta, v};
}

// A mode with a constant spread, so that tests which do not look at sigma need not spell it out.
AgentMode mode(double probability, std::vector<TrajectoryPoint> points, double sigma = 0.5) {
  AgentMode m;
  m.probability = probability;
  m.sigma_m.assign(points.size(), sigma);
  m.points = std::move(points);
  return m;
}

AgentPrediction prediction(std::vector<AgentMode> modes) {
  AgentPrediction p;
  p.id = 7;
  p.modes = std::move(modes);
  return p;
}

// The true path: straight along +x at 10 m/s, heading 0, sampled every 0.2 s over [0, 1].
std::vector<TrajectoryPoint> straightTruth(double v = 10.0) {
  std::vector<TrajectoryPoint> truth;
  for (int k = 0; k <= 5; ++k) {
    const double t = 0.2 * k;
    truth.push_back(pt(t, 10.0 * t, 0.0, 0.0, v));
  }
  return truth;
}

// A mode at 5 Hz over (0, 0.8] that follows straightTruth() offset by (dx_k, dy_k) at its points.
AgentMode offsetMode(double probability, std::vector<Vec2> offsets, double sigma = 0.5) {
  std::vector<TrajectoryPoint> points;
  for (std::size_t k = 0; k < offsets.size(); ++k) {
    const double t = 0.2 * static_cast<double>(k + 1);
    points.push_back(pt(t, 10.0 * t + offsets[k].x(), offsets[k].y()));
  }
  return mode(probability, std::move(points), sigma);
}

}  // namespace

// ------------------------------------------------------------------------------ ML-FDE, minADE, minFDE

TEST(Metrics, MlFdeTakesTheMostProbableModeEvenWhenModesAreUnsorted) {
  const auto truth = straightTruth();
  // Listed least probable first: the order must not decide which mode is "most probable".
  const auto pred = prediction({offsetMode(0.3, {{0, 1}, {0, 1}, {0, 1}}),     // FDE@0.6 = 1
                                offsetMode(0.7, {{0, 0}, {0, 0}, {0, -3}})});  // FDE@0.6 = 3
  EXPECT_DOUBLE_EQ(*mlFde(pred, truth, 0.0, 0.6), 3.0);
  EXPECT_DOUBLE_EQ(*minFde(pred, truth, 0.0, 0.6), 1.0);
  EXPECT_DOUBLE_EQ(*minFde(pred, truth, 0.0, 0.6, 1), *mlFde(pred, truth, 0.0, 0.6));
  // At 0.4 both modes are 0 / 1 m off; the ML mode (second listed) is the exact one.
  EXPECT_DOUBLE_EQ(*mlFde(pred, truth, 0.0, 0.4), 0.0);
}

TEST(Metrics, MinAdeAndMinFdeOverTheKMostProbableModes) {
  const auto truth = straightTruth();
  // Horizon 0.6 s: points at 0.2, 0.4, 0.6 count; the 0.8 s point (100 m off) must not.
  const auto a = offsetMode(0.5, {{0, 1}, {0, 1}, {0, 1}, {0, 100}});  // ADE 1, FDE 1
  const auto b = offsetMode(0.3, {{0, 0}, {0, 0}, {1.5, 0}, {0, 100}});  // ADE 0.5, FDE 1.5
  const auto c = offsetMode(0.2, {{0, 0}, {0, 0}, {0, 0}, {0, 100}});  // ADE 0, FDE 0
  const auto pred = prediction({b, c, a});
  EXPECT_DOUBLE_EQ(*minAde(pred, truth, 0.0, 0.6, 1), 1.0);
  EXPECT_DOUBLE_EQ(*minAde(pred, truth, 0.0, 0.6, 2), 0.5);
  EXPECT_DOUBLE_EQ(*minAde(pred, truth, 0.0, 0.6, 3), 0.0);
  EXPECT_DOUBLE_EQ(*minFde(pred, truth, 0.0, 0.6, 1), 1.0);
  EXPECT_DOUBLE_EQ(*minFde(pred, truth, 0.0, 0.6, 2), 1.0);
  EXPECT_DOUBLE_EQ(*minFde(pred, truth, 0.0, 0.6, 3), 0.0);
}

TEST(Metrics, KLargerThanTheNumberOfModesUsesAllModes) {
  const auto truth = straightTruth();
  const auto pred = prediction({offsetMode(0.6, {{0, 2}, {0, 2}}), offsetMode(0.4, {{0, 1}, {0, 0.5}})});
  EXPECT_DOUBLE_EQ(*minAde(pred, truth, 0.0, 0.4, 6), 0.75);
  EXPECT_DOUBLE_EQ(*minAde(pred, truth, 0.0, 0.4, 100), 0.75);
  EXPECT_DOUBLE_EQ(*minFde(pred, truth, 0.0, 0.4, 6), 0.5);
  EXPECT_DOUBLE_EQ(*minFde(pred, truth, 0.0, 0.4, 100), 0.5);
}

TEST(Metrics, TiesInProbabilityKeepTheGivenOrder) {
  const auto truth = straightTruth();
  const auto two = offsetMode(0.5, {{0, 2}});
  const auto one = offsetMode(0.5, {{0, 1}});
  EXPECT_DOUBLE_EQ(*mlFde(prediction({two, one}), truth, 0.0, 0.2), 2.0);
  EXPECT_DOUBLE_EQ(*mlFde(prediction({one, two}), truth, 0.0, 0.2), 1.0);
  EXPECT_DOUBLE_EQ(*minFde(prediction({two, one}), truth, 0.0, 0.2, 1), 2.0);
  EXPECT_DOUBLE_EQ(*minFde(prediction({two, one}), truth, 0.0, 0.2, 2), 1.0);
}

TEST(Metrics, TruthEndingBeforeTheHorizonGivesNoValue) {
  const std::vector<TrajectoryPoint> truth{pt(0.0, 0, 0), pt(0.2, 2, 0), pt(0.4, 4, 0)};
  const auto pred = prediction({offsetMode(1.0, {{0, 0}, {0, 0}, {0, 0}})});
  EXPECT_FALSE(mlFde(pred, truth, 0.0, 0.6).has_value());
  EXPECT_FALSE(minAde(pred, truth, 0.0, 0.6).has_value());
  EXPECT_FALSE(minFde(pred, truth, 0.0, 0.6).has_value());
  EXPECT_FALSE(isMiss(pred, truth, 0.0, 0.6).has_value());
  EXPECT_FALSE(weightedRmse(pred, truth, 0.0, 0.6).has_value());
  EXPECT_FALSE(mixtureNll(pred, truth, 0.0, 0.6).has_value());
  // The same truth does reach 0.4 s.
  EXPECT_DOUBLE_EQ(*mlFde(pred, truth, 0.0, 0.4), 0.0);
}

TEST(Metrics, NoModeReachingTheHorizonGivesNoValue) {
  const auto truth = straightTruth();
  const auto short_pred = prediction({offsetMode(1.0, {{0, 0}, {0, 0}})});  // up to 0.4 s
  EXPECT_FALSE(mlFde(short_pred, truth, 0.0, 0.6).has_value());
  EXPECT_FALSE(minAde(short_pred, truth, 0.0, 0.6).has_value());
  EXPECT_FALSE(minFde(short_pred, truth, 0.0, 0.6).has_value());
  EXPECT_FALSE(isMiss(short_pred, truth, 0.0, 0.6).has_value());
  EXPECT_FALSE(weightedRmse(short_pred, truth, 0.0, 0.6).has_value());
  EXPECT_FALSE(mixtureNll(short_pred, truth, 0.0, 0.6).has_value());
  const auto empty = prediction({});
  EXPECT_FALSE(mlFde(empty, truth, 0.0, 0.6).has_value());
  EXPECT_FALSE(minAde(empty, truth, 0.0, 0.6).has_value());
  EXPECT_FALSE(isMiss(empty, truth, 0.0, 0.6).has_value());
  EXPECT_FALSE(weightedRmse(empty, truth, 0.0, 0.6).has_value());
  EXPECT_FALSE(mixtureNll(empty, truth, 0.0, 0.6).has_value());
}

TEST(Metrics, ModesStoppingShortOfTheHorizonAreSkipped) {
  const auto truth = straightTruth();
  // The ML mode ends at 0.4 s; the other reaches 0.6 s, 2 m off.
  const auto pred = prediction({offsetMode(0.8, {{0, 0}, {0, 0}}), offsetMode(0.2, {{0, 2}, {0, 2}, {0, 2}})});
  // ML-FDE is about the ML mode only: it has no error at 0.6 s.
  EXPECT_FALSE(mlFde(pred, truth, 0.0, 0.6).has_value());
  EXPECT_FALSE(minFde(pred, truth, 0.0, 0.6, 1).has_value());
  EXPECT_DOUBLE_EQ(*minFde(pred, truth, 0.0, 0.6, 2), 2.0);
  EXPECT_DOUBLE_EQ(*minAde(pred, truth, 0.0, 0.6, 2), 2.0);
}

TEST(Metrics, TruthAt10HzIsInterpolatedAtPredictionPointsAt5Hz) {
  // Truth x = 10 t^2 sampled at 0.05, 0.15, ..., 0.65: every 5 Hz prediction time falls midway
  // between two truth samples, so the truth is interpolated (not evaluated on the parabola).
  std::vector<TrajectoryPoint> truth;
  for (int k = 0; k <= 6; ++k) {
    const double t = 0.05 + 0.1 * k;
    truth.push_back(pt(t, 10.0 * t * t, 0.0));
  }
  const auto pred = prediction({mode(1.0, {pt(0.2, 0, 0), pt(0.4, 0, 0), pt(0.6, 0, 0)})});
  // Truth at 0.2 = (0.225 + 0.625) / 2 = 0.425; at 0.4 = (1.225 + 2.025) / 2 = 1.625.
  EXPECT_NEAR(*mlFde(pred, truth, 0.0, 0.2), 0.425, 1e-12);
  EXPECT_NEAR(*mlFde(pred, truth, 0.0, 0.4), 1.625, 1e-12);
  EXPECT_NEAR(*minAde(pred, truth, 0.0, 0.4), (0.425 + 1.625) / 2.0, 1e-12);
  // A horizon between prediction points interpolates both: the prediction at 0.3 s is (2, 0), the
  // truth (0.625 + 1.225) / 2 = 0.925.
  const auto moving = prediction({mode(1.0, {pt(0.2, 1, 0), pt(0.4, 3, 0)})});
  EXPECT_NEAR(*mlFde(moving, truth, 0.0, 0.3), 2.0 - 0.925, 1e-12);
}

TEST(Metrics, AdeSkipsPointsBeforeTheTruthStarts) {
  // Truth on y = 0 from 0.3 s: the 0.2 s point (10 m off) has no truth and is left out.
  const std::vector<TrajectoryPoint> truth{pt(0.3, 0, 0), pt(0.5, 0, 0), pt(0.7, 0, 0)};
  const auto pred = prediction({mode(1.0, {pt(0.2, 0, 10), pt(0.4, 0, 1), pt(0.6, 0, 3)})});
  EXPECT_DOUBLE_EQ(*minAde(pred, truth, 0.0, 0.6), 2.0);
  // Horizon 0.3 s: the mode covers it by interpolation, but its only point in (0, 0.3] (0.2 s) has no
  // truth, so there is nothing to average.
  EXPECT_FALSE(minAde(pred, truth, 0.0, 0.3).has_value());
  EXPECT_NEAR(*minFde(pred, truth, 0.0, 0.3), 5.5, 1e-12);
}

TEST(Metrics, AdeOnlyCountsPointsAfterT0) {
  // A prediction at t0 = 1.0 whose points start at 1.2; truth 0 to 2 s. A (non-conforming) point at
  // t0 itself, 50 m off, must not count.
  std::vector<TrajectoryPoint> truth;
  for (int k = 0; k <= 10; ++k) truth.push_back(pt(0.2 * k, 0, 0));
  const auto pred = prediction({mode(1.0, {pt(1.0, 50, 0), pt(1.2, 1, 0), pt(1.4, 2, 0)})});
  EXPECT_DOUBLE_EQ(*minAde(pred, truth, 1.0, 0.4), 1.5);
}

// ------------------------------------------------------------------------------------- INTERPRET miss

TEST(Metrics, InterpretThresholdsAtAndAroundTheSpeedBoundaries) {
  EXPECT_DOUBLE_EQ(interpretMissThreshold(0.0).longitudinal_m, 1.0);
  EXPECT_DOUBLE_EQ(interpretMissThreshold(1.4 - 1e-9).longitudinal_m, 1.0);
  EXPECT_DOUBLE_EQ(interpretMissThreshold(1.4).longitudinal_m, 1.0);
  EXPECT_NEAR(interpretMissThreshold(1.4 + 1e-9).longitudinal_m, 1.0, 1e-9);
  EXPECT_NEAR(interpretMissThreshold(1.4 + 0.96).longitudinal_m, 1.1, 1e-12);
  EXPECT_NEAR(interpretMissThreshold(6.2).longitudinal_m, 1.5, 1e-12);
  EXPECT_NEAR(interpretMissThreshold(11.0 - 1e-9).longitudinal_m, 2.0, 1e-9);
  // Continuity at 11 m/s: 1 + (11 - 1.4) / 9.6 = 2.
  EXPECT_DOUBLE_EQ(interpretMissThreshold(11.0).longitudinal_m, 2.0);
  EXPECT_DOUBLE_EQ(interpretMissThreshold(11.0 + 1e-9).longitudinal_m, 2.0);
  EXPECT_DOUBLE_EQ(interpretMissThreshold(30.0).longitudinal_m, 2.0);
  for (const double v : {0.0, 1.4, 6.2, 11.0, 30.0}) EXPECT_DOUBLE_EQ(interpretMissThreshold(v).lateral_m, 1.0);
  EXPECT_THROW(interpretMissThreshold(std::numeric_limits<double>::quiet_NaN()), InputError);
}

TEST(Metrics, MissIsStrictlyBeyondTheThresholds) {
  // Heading 0, 20 m/s at the horizon: longitudinal threshold 2 m along x, lateral 1 m along y. At
  // 0.6 s the truth is at (6, 0).
  const auto truth = straightTruth(20.0);
  const auto at = [&](double x, double y) {
    return *isMiss(prediction({mode(1.0, {pt(0.2, 2, 0), pt(0.4, 4, 0), pt(0.6, x, y)})}), truth, 0.0, 0.6);
  };
  EXPECT_FALSE(at(6.0, 0.0));
  EXPECT_FALSE(at(8.0, 0.0));   // exactly 2 m ahead
  EXPECT_FALSE(at(4.0, 0.0));   // exactly 2 m behind
  EXPECT_FALSE(at(6.0, 1.0));   // exactly 1 m left
  EXPECT_FALSE(at(6.0, -1.0));  // exactly 1 m right
  EXPECT_FALSE(at(8.0, 1.0));   // both exactly at the threshold
  EXPECT_TRUE(at(8.001, 0.0));
  EXPECT_TRUE(at(3.999, 0.0));
  EXPECT_TRUE(at(6.0, 1.001));
  EXPECT_TRUE(at(6.0, -1.001));
}

TEST(Metrics, MissThresholdFollowsTheInterpolatedTrueSpeed) {
  // Speed 0 at 0 s and 20 m/s at 1 s: 10 m/s at 0.5 s, so the longitudinal threshold is
  // 1 + 8.6 / 9.6 = 1.8958 m there. Truth position at 0.5 s: (5, 0).
  const std::vector<TrajectoryPoint> truth{pt(0.0, 0, 0, 0.0, 0.0), pt(1.0, 10, 0, 0.0, 20.0)};
  const auto at = [&](double dx) {
    return *isMiss(prediction({mode(1.0, {pt(0.4, 4, 0), pt(0.6, 6 + 2 * dx, 0)})}), truth, 0.0, 0.5);
  };
  EXPECT_FALSE(at(1.85));
  EXPECT_TRUE(at(1.95));
  // Below 1.4 m/s (0.05 s: 1 m/s) the threshold is 1 m.
  const auto slow = [&](double dx) {
    return *isMiss(prediction({mode(1.0, {pt(0.05, 0.5 + dx, 0)})}), truth, 0.0, 0.05);
  };
  EXPECT_FALSE(slow(0.99));
  EXPECT_TRUE(slow(1.01));
}

TEST(Metrics, MissInARotatedFrameSwapsLateralAndLongitudinal) {
  // Truth driving along +y (heading 90 deg) at 20 m/s: at 0.2 s it is at (0, 2). Longitudinal is now
  // along y (threshold 2 m), lateral along x (1 m).
  const std::vector<TrajectoryPoint> north{pt(0.0, 0, 0, kPi / 2, 20), pt(0.2, 0, 2, kPi / 2, 20),
                                           pt(0.4, 0, 4, kPi / 2, 20)};
  // The same positions with heading 0 (only the heading defines the frame).
  const std::vector<TrajectoryPoint> east{pt(0.0, 0, 0, 0.0, 20), pt(0.2, 0, 2, 0.0, 20), pt(0.4, 0, 4, 0.0, 20)};
  const auto pred = [](double x, double y) { return prediction({mode(1.0, {pt(0.2, x, y)})}); };
  // 1.8 m off along y: within the longitudinal threshold heading north, a lateral miss heading east.
  EXPECT_FALSE(*isMiss(pred(0.0, 3.8), north, 0.0, 0.2));
  EXPECT_TRUE(*isMiss(pred(0.0, 3.8), east, 0.0, 0.2));
  // 1.2 m off along x: a lateral miss heading north, within the longitudinal threshold heading east.
  EXPECT_TRUE(*isMiss(pred(1.2, 2.0), north, 0.0, 0.2));
  EXPECT_FALSE(*isMiss(pred(1.2, 2.0), east, 0.0, 0.2));
}

TEST(Metrics, MissHeadingIsInterpolatedAlongTheShorterArc) {
  // Heading 3.0 rad at 0 s and -3.0 rad at 0.8 s: across +-pi the shorter arc is 0.283 rad, so at
  // 0.2 s the heading is 3.0708 rad (nearly -x). Interpolating the numbers naively would give 1.5 rad
  // (nearly +y) and turn the longitudinal error below into a lateral miss.
  const std::vector<TrajectoryPoint> truth{pt(0.0, 0, 0, 3.0, 20), pt(0.8, 0, 0, -3.0, 20)};
  const double heading = 3.0 + 0.25 * (2.0 * kPi - 6.0);
  const Vec2 along(std::cos(heading), std::sin(heading));
  const Vec2 e_lon = 1.8 * along;                           // 1.8 m longitudinal: a hit
  const Vec2 e_lat = 1.1 * Vec2(-along.y(), along.x());     // 1.1 m lateral: a miss
  EXPECT_FALSE(*isMiss(prediction({mode(1.0, {pt(0.2, e_lon.x(), e_lon.y())})}), truth, 0.0, 0.2));
  EXPECT_TRUE(*isMiss(prediction({mode(1.0, {pt(0.2, e_lat.x(), e_lat.y())})}), truth, 0.0, 0.2));
}

TEST(Metrics, SampleMissesOnlyWhenAllTopKModesMiss) {
  const auto truth = straightTruth(20.0);
  // Listed unsorted: the probable mode is 3 m lateral off (miss), the improbable one exact (hit).
  const auto pred = prediction({offsetMode(0.1, {{0, 0}, {0, 0}, {0, 0}}), offsetMode(0.9, {{0, 3}, {0, 3}, {0, 3}})});
  EXPECT_TRUE(*isMiss(pred, truth, 0.0, 0.6, 1));
  EXPECT_FALSE(*isMiss(pred, truth, 0.0, 0.6, 2));
  EXPECT_FALSE(*isMiss(pred, truth, 0.0, 0.6, 6));
  const auto all_off = prediction({offsetMode(0.5, {{0, 3}}), offsetMode(0.5, {{2.5, 0}})});
  EXPECT_TRUE(*isMiss(all_off, truth, 0.0, 0.2, 6));
}

// ------------------------------------------------------------------------------ weighted RMSE (eq. 8)

TEST(Metrics, WeightedRmseWithOneModeIsItsDisplacement) {
  const auto truth = straightTruth();
  // Probability 0.4 alone renormalises to 1; displacement (3, 4) at 0.4 s.
  const auto pred = prediction({offsetMode(0.4, {{0, 0}, {3, 4}})});
  EXPECT_DOUBLE_EQ(*weightedRmse(pred, truth, 0.0, 0.4), 5.0);
  EXPECT_DOUBLE_EQ(*weightedRmse(pred, truth, 0.0, 0.4), *mlFde(pred, truth, 0.0, 0.4));
}

TEST(Metrics, WeightedRmseRenormalisesOverModesReachingTheHorizon) {
  const auto truth = straightTruth();
  // Errors 2 and 4 m with weights 0.3 : 0.1 -> 0.75 : 0.25: sqrt(0.75 * 4 + 0.25 * 16) = sqrt(7).
  const auto a = offsetMode(0.3, {{0, 0}, {0, 2}});
  const auto b = offsetMode(0.1, {{0, 0}, {0, -4}});
  EXPECT_NEAR(*weightedRmse(prediction({a, b}), truth, 0.0, 0.4), std::sqrt(7.0), 1e-12);
  // A third mode that ends at 0.2 s takes no part (and no share of the probability) at 0.4 s.
  const auto short_mode = offsetMode(0.6, {{0, 100}});
  EXPECT_NEAR(*weightedRmse(prediction({short_mode, b, a}), truth, 0.0, 0.4), std::sqrt(7.0), 1e-12);
  // All weight zero: no distribution to evaluate.
  EXPECT_FALSE(weightedRmse(prediction({offsetMode(0.0, {{0, 0}, {0, 2}})}), truth, 0.0, 0.4).has_value());
}

// --------------------------------------------------------------------------------------- mixture NLL

TEST(Metrics, MixtureNllWithOneModeIsTheGaussianFormula) {
  const auto truth = straightTruth();
  // Displacement (0.3, 0.4) at 0.4 s, sigma 0.5: -log N = log(2 pi 0.25) + 0.25 / (2 * 0.25).
  auto m = offsetMode(0.2, {{0, 0}, {0.3, 0.4}});
  m.sigma_m = {0.5, 0.5};
  const double expected = std::log(2.0 * kPi * 0.25) + 0.5;
  EXPECT_NEAR(*mixtureNll(prediction({m}), truth, 0.0, 0.4), expected, 1e-12);
  // Sigma is interpolated like positions: 0.4 at 0.2 s and 0.6 at 0.4 s give 0.5 at 0.3 s, where the
  // displacement is (0.15, 0.2), |d|^2 = 0.0625.
  m.sigma_m = {0.4, 0.6};
  EXPECT_NEAR(*mixtureNll(prediction({m}), truth, 0.0, 0.3), std::log(2.0 * kPi * 0.25) + 0.0625 / 0.5, 1e-12);
}

TEST(Metrics, MixtureNllFloorsSigma) {
  const auto truth = straightTruth();
  auto m = offsetMode(1.0, {{0, 0}, {0.3, 0.4}});
  m.sigma_m = {0.05, 0.05};
  // Floor 0.1: log(2 pi 0.01) + 0.25 / 0.02.
  EXPECT_NEAR(*mixtureNll(prediction({m}), truth, 0.0, 0.4), std::log(2.0 * kPi * 0.01) + 12.5, 1e-9);
  // Floor 0.5 dominates too; a floor below sigma leaves sigma alone.
  EXPECT_NEAR(*mixtureNll(prediction({m}), truth, 0.0, 0.4, 0.5), std::log(2.0 * kPi * 0.25) + 0.5, 1e-12);
  EXPECT_NEAR(*mixtureNll(prediction({m}), truth, 0.0, 0.4, 0.01), std::log(2.0 * kPi * 0.0025) + 50.0, 1e-9);
}

TEST(Metrics, MixtureNllOfTwoModesRenormalisesProbabilities) {
  const auto truth = straightTruth();
  // Weights 2 : 2 -> 1/2 each, sigma 1; one mode exact, one sqrt(2) m off:
  // -log(0.5 / (2 pi) * (1 + exp(-1))).
  auto exact = offsetMode(2.0, {{0, 0}, {0, 0}});
  auto off = offsetMode(2.0, {{0, 0}, {1, 1}});
  exact.sigma_m = off.sigma_m = {1.0, 1.0};
  const double expected = -std::log(0.5 / (2.0 * kPi) * (1.0 + std::exp(-1.0)));
  EXPECT_NEAR(*mixtureNll(prediction({off, exact}), truth, 0.0, 0.4), expected, 1e-12);
  // A zero-probability mode changes nothing, even one right on the truth.
  auto zero = offsetMode(0.0, {{0, 0}, {0, 0}});
  const double off_only = std::log(2.0 * kPi) + 1.0;
  EXPECT_NEAR(*mixtureNll(prediction({off, zero}), truth, 0.0, 0.4), off_only, 1e-12);
  EXPECT_FALSE(mixtureNll(prediction({zero}), truth, 0.0, 0.4).has_value());
}

TEST(Metrics, MixtureNllOfAFarTruthIsLargeButFinite) {
  const auto truth = straightTruth();
  // 1 km off with sigma 0.1: exp(-5e7) underflows, the NLL itself is 5e7 + log(2 pi 0.01).
  auto far = offsetMode(0.5, {{0, 0}, {0, 1000}}, 0.1);
  auto farther = offsetMode(0.5, {{0, 0}, {0, -2000}}, 0.1);
  const auto nll = mixtureNll(prediction({far, farther}), truth, 0.0, 0.4);
  ASSERT_TRUE(nll.has_value());
  EXPECT_TRUE(std::isfinite(*nll));
  // The farther mode's share is exp(-1.5e8) relative: nothing; the near one's weight is 1/2.
  EXPECT_NEAR(*nll, 5e7 + std::log(2.0 * kPi * 0.01) + std::log(2.0), 1e-6);
}

// ------------------------------------------------------------------------------------ route KL (eq. 6)

TEST(Metrics, RouteKlIsMinusLogOfTheTrueRouteProbability) {
  const std::vector<double> p{0.7, 0.2, 0.1};
  EXPECT_NEAR(routeKl(p, 0), -std::log(0.7), 1e-15);
  EXPECT_NEAR(routeKl(p, 1), -std::log(0.2), 1e-15);
  EXPECT_DOUBLE_EQ(routeKl(std::vector<double>{0.0, 1.0}, 1), 0.0);
  // Not renormalised: a model that lost mass to pruning pays for it.
  EXPECT_NEAR(routeKl(std::vector<double>{0.2, 0.2}, 0), -std::log(0.2), 1e-15);
}

TEST(Metrics, RouteKlFloorKeepsAZeroEstimateFinite) {
  const std::vector<double> p{1.0, 0.0, 0.0005};
  EXPECT_NEAR(routeKl(p, 1), std::log(1000.0), 1e-12);
  EXPECT_NEAR(routeKl(p, 2), std::log(1000.0), 1e-12);  // below the floor counts as the floor
  EXPECT_NEAR(routeKl(p, 1, 0.01), std::log(100.0), 1e-12);
  EXPECT_NEAR(routeKl(p, 2, 1e-4), -std::log(0.0005), 1e-12);
}

TEST(Metrics, RouteKlRejectsBadInput) {
  const std::vector<double> p{0.5, 0.5};
  EXPECT_THROW(routeKl(p, 2), InputError);
  EXPECT_THROW(routeKl(std::vector<double>{}, 0), InputError);
  EXPECT_THROW(routeKl(std::vector<double>{0.5, -0.1}, 0), InputError);
  EXPECT_THROW(routeKl(std::vector<double>{0.5, std::numeric_limits<double>::quiet_NaN()}, 0), InputError);
  EXPECT_THROW(routeKl(std::vector<double>{std::numeric_limits<double>::infinity(), 0.5}, 1), InputError);
  EXPECT_THROW(routeKl(p, 0, 0.0), InputError);
}

// --------------------------------------------------------------------------------------- bad input

TEST(Metrics, BadPredictionsAndArgumentsAreInputErrors) {
  const auto truth = straightTruth();
  const auto good = prediction({offsetMode(1.0, {{0, 0}, {0, 0}})});
  EXPECT_THROW(minAde(good, truth, 0.0, 0.4, 0), InputError);
  EXPECT_THROW(minFde(good, truth, 0.0, 0.4, 0), InputError);
  EXPECT_THROW(isMiss(good, truth, 0.0, 0.4, 0), InputError);
  EXPECT_THROW(mlFde(good, truth, 0.0, 0.0), InputError);
  EXPECT_THROW(weightedRmse(good, truth, 0.0, -0.2), InputError);
  EXPECT_THROW(mixtureNll(good, truth, 0.0, 0.4, 0.0), InputError);
  const auto nan = prediction({offsetMode(std::numeric_limits<double>::quiet_NaN(), {{0, 0}, {0, 0}})});
  EXPECT_THROW(mlFde(nan, truth, 0.0, 0.4), InputError);
  EXPECT_THROW(weightedRmse(nan, truth, 0.0, 0.4), InputError);
  const auto negative = prediction({offsetMode(-0.1, {{0, 0}, {0, 0}})});
  EXPECT_THROW(weightedRmse(negative, truth, 0.0, 0.4), InputError);
  auto no_sigma = offsetMode(1.0, {{0, 0}, {0, 0}});
  no_sigma.sigma_m.clear();
  EXPECT_THROW(mixtureNll(prediction({no_sigma}), truth, 0.0, 0.4), InputError);
}

TEST(Metrics, QuantileInterpolatesBetweenOrderStatistics) {
  EXPECT_EQ(interplay::quantile({}, 0.5), 0.0);
  EXPECT_EQ(interplay::quantile({3.0, 1.0, 2.0}, 0.5), 2.0);
  EXPECT_EQ(interplay::quantile({4.0, 1.0}, 0.5), 2.5);
  EXPECT_EQ(interplay::quantile({1.0, 2.0, 3.0, 4.0, 5.0}, 0.99), 4.96);
  EXPECT_EQ(interplay::quantile({7.0}, 0.99), 7.0);
  EXPECT_EQ(interplay::quantile({1.0, 9.0}, 1.0), 9.0);
}
