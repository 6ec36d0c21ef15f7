#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "interplay/kernels/action_model.hpp"

namespace interplay::kernels {
namespace {

// Table II values (and the defaults of ActionParams): d_d 2, T_d 0.1, a_d 0.7, b_d -0.5, delta 4,
// a_lat 2, dT 0.2.
const ActionParams kPaper{};
/// The paper configuration's conflict time gap, the gap the conflict bounds are checked with.
const double kGap = kPaper.conflict_time_gap_s;

// --- independent simulators for the properties the bounds promise -----------------------------

/// Position after time t under constant acceleration a from speed v, stopping (not reversing).
double positionAt(double v, double a, double t) {
  if (a < 0.0 && v + a * t < 0.0) return v * v / (2.0 * -a);
  return v * t + 0.5 * a * t * t;
}

/// First time the agent (speed v, constant a, no reversing) reaches distance d; inf if never.
double timeToReach(double v, double a, double d) {
  if (d <= 0.0) return 0.0;
  if (a == 0.0) return v > 0.0 ? d / v : kInf;
  const double disc = v * v + 2.0 * a * d;
  if (disc < 0.0) return kInf;  // stops before d
  return (-v + std::sqrt(disc)) / a;
}

/// Eq. 5's plan simulated: one step of `accel` (dt), then braking at b_d in many small exact
/// sub-steps until the speed is v_target. Returns the distance covered when v_target is reached.
double twoPhaseDistance(double v, double accel, double v_target, const ActionParams& p) {
  const double v1 = v + accel * p.dt_s;
  double distance = v * p.dt_s + 0.5 * accel * p.dt_s * p.dt_s;
  const double braking_time = (v_target - v1) / p.idm_brake_mps2;
  EXPECT_GE(braking_time, -1e-12) << "the plan must brake, not accelerate, in its second phase";
  const int steps = 10000;
  const double h = braking_time / steps;
  double speed = v1;
  for (int i = 0; i < steps; ++i) {
    distance += speed * h + 0.5 * p.idm_brake_mps2 * h * h;
    speed += p.idm_brake_mps2 * h;
  }
  EXPECT_NEAR(speed, v_target, 1e-9);
  return distance;
}

/// Speed at distance d when accelerating at `accel` for one step and braking at b_d afterwards.
double speedAtDistance(double v, double accel, double d, const ActionParams& p) {
  const double d1 = v * p.dt_s + 0.5 * accel * p.dt_s * p.dt_s;
  if (d <= d1) return std::sqrt(std::max(v * v + 2.0 * accel * d, 0.0));
  const double v1 = v + accel * p.dt_s;
  return std::sqrt(std::max(v1 * v1 + 2.0 * p.idm_brake_mps2 * (d - d1), 0.0));
}

// --- IDM (eq. 4) -------------------------------------------------------------------------------

TEST(ActionModel, IdmFreeRoadAtTheLimitIsZero) {
  EXPECT_NEAR(idmAcceleration(13.0, 13.0, kInf, 0.0, kPaper), 0.0, 1e-12);
}

TEST(ActionModel, IdmFreeRoadFromStandstillIsComfortableAcceleration) {
  EXPECT_DOUBLE_EQ(idmAcceleration(0.0, 13.0, kInf, 0.0, kPaper), 0.7);
  // Half the limit: 0.7 (1 - 1/16).
  EXPECT_DOUBLE_EQ(idmAcceleration(5.0, 10.0, kInf, 0.0, kPaper), 0.7 * 15.0 / 16.0);
  // An unlimited road: nothing but a_d.
  EXPECT_DOUBLE_EQ(idmAcceleration(30.0, kInf, kInf, 0.0, kPaper), 0.7);
}

TEST(ActionModel, IdmBehindASlowerLeaderByHand) {
  // v = 10, v_lim = 15, gap 20, leader 8 m/s.
  // (v / v_lim)^4 = (2/3)^4 = 16/81 = 0.197531
  // sqrt(|a_d b_d|) = sqrt(0.35) = 0.591608
  // s* = 2 + 10 * 0.1 + 10 * 2 / (2 * 0.591608) = 3 + 16.903085 = 19.903085
  // a = 0.7 (1 - 0.197531 - (19.903085 / 20)^2) = 0.7 (1 - 0.197531 - 0.990332) = -0.131504
  EXPECT_NEAR(idmAcceleration(10.0, 15.0, 20.0, 8.0, kPaper), -0.131504, 1e-6);
  EXPECT_DOUBLE_EQ(idmAcceleration(10.0, 15.0, 20.0, 8.0, kPaper),
                   0.7 * (1.0 - 16.0 / 81.0 - std::pow((3.0 + 10.0 / std::sqrt(0.35)) / 20.0, 2)));
}

TEST(ActionModel, IdmStandingLeaderOrStopLine) {
  // v = 5, stop line 10 m ahead (v_lead = 0), v_lim = 10:
  // s* = 2 + 0.5 + 25 / (2 * 0.591608) = 23.628856; (5/10)^4 = 0.0625
  // a = 0.7 (1 - 0.0625 - 2.3628856^2) = 0.7 (1 - 0.0625 - 5.5832286) = -3.252010
  EXPECT_NEAR(idmAcceleration(5.0, 10.0, 10.0, 0.0, kPaper), -3.252010, 1e-6);
  // Standing at the minimum gap: s* = d_d, so a = a_d (1 - 1) = 0 (the agent stays).
  EXPECT_NEAR(idmAcceleration(0.0, 10.0, 2.0, 0.0, kPaper), 0.0, 1e-12);
}

TEST(ActionModel, IdmFasterLeaderDoesNotBrake) {
  // Leader pulling away at 20 m/s: v dv / (2 sqrt(ab)) = -84.5 makes the dynamic part negative;
  // s* is floored at d_d = 2, so a = 0.7 (1 - 16/81 - (2/30)^2) = 0.558617 (no braking).
  EXPECT_NEAR(idmAcceleration(10.0, 15.0, 30.0, 20.0, kPaper), 0.558617, 1e-6);
}

TEST(ActionModel, IdmDegenerateInputsStayFinite) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // A gap <= 0 is a tiny positive gap: strong braking, finite.
  for (double gap : {0.0, -3.0, nan}) {
    const double a = idmAcceleration(10.0, 15.0, gap, 0.0, kPaper);
    EXPECT_TRUE(std::isfinite(a)) << gap;
    EXPECT_LT(a, -100.0) << gap;
  }
  // gap 0 and gap 0.1 m are the same demand.
  EXPECT_DOUBLE_EQ(idmAcceleration(10.0, 15.0, 0.0, 0.0, kPaper), idmAcceleration(10.0, 15.0, 0.1, 0.0, kPaper));
  // A negative speed is standstill.
  EXPECT_DOUBLE_EQ(idmAcceleration(-1.0, 15.0, kInf, 0.0, kPaper), 0.7);
  // A speed limit <= 0: finite, braking for a moving agent.
  for (double limit : {0.0, -5.0}) {
    const double a = idmAcceleration(10.0, limit, kInf, 0.0, kPaper);
    EXPECT_TRUE(std::isfinite(a));
    EXPECT_LT(a, -1000.0);
  }
  // Absurd values: still finite.
  EXPECT_TRUE(std::isfinite(idmAcceleration(1e300, 1e-300, 1e-300, -1e300, kPaper)));
  EXPECT_TRUE(std::isfinite(idmAcceleration(0.0, 10.0, 5.0, kInf, kPaper)));
  EXPECT_TRUE(std::isfinite(idmAcceleration(10.0, 10.0, 5.0, kInf, kPaper)));
}

// --- curvature --------------------------------------------------------------------------------

TEST(ActionModel, CurvatureSpeed) {
  EXPECT_DOUBLE_EQ(curvatureSpeed(1.0 / 20.0, kPaper), std::sqrt(40.0));
  EXPECT_DOUBLE_EQ(curvatureSpeed(-1.0 / 20.0, kPaper), std::sqrt(40.0));  // right turns alike
  EXPECT_EQ(curvatureSpeed(0.0, kPaper), kInf);
  ActionParams p;
  p.lat_accel_max_mps2 = 3.0;
  EXPECT_DOUBLE_EQ(curvatureSpeed(0.1, p), std::sqrt(30.0));
}

// --- eq. 5 -------------------------------------------------------------------------------------

TEST(ActionModel, ReachSpeedAtDistanceMatchesTwoPhasePlan) {
  struct Case {
    double v, v_target, d;
  };
  for (const Case c :
       {Case{10.0, 5.0, 50.0}, Case{5.0, 5.0, 20.0}, Case{2.0, 8.0, 30.0}, Case{15.0, 0.0, 250.0}, Case{0.0, 3.0, 5.0},
        Case{13.9, 6.3, 12.0}, Case{8.0, 0.0, 3.0}, Case{0.0, 0.0, 5.0}, Case{4.0, 6.0, 1.5}}) {
    SCOPED_TRACE(testing::Message() << "v " << c.v << " v_target " << c.v_target << " d " << c.d);
    const double a = reachSpeedAtDistance(c.v, c.v_target, c.d, kPaper);
    ASSERT_GE(c.v + a * kPaper.dt_s, c.v_target - 1e-12);  // a braking phase follows
    EXPECT_NEAR(twoPhaseDistance(c.v, a, c.v_target, kPaper), c.d, 1e-9);
    // It is the largest such acceleration: a little more is too fast at d.
    // (Squared: near a stop the square root would magnify rounding.)
    EXPECT_NEAR(std::pow(speedAtDistance(c.v, a, c.d, kPaper), 2), c.v_target * c.v_target, 1e-9);
    EXPECT_GT(speedAtDistance(c.v, a + 0.01, c.d, kPaper), c.v_target);
  }
}

TEST(ActionModel, ReachSpeedAtDistanceIsThePapersFormula) {
  // Eq. 5 verbatim for v = 10, v_rho = 5, d_rho = 50, dT = 0.2, b_d = -0.5.
  const double v = 10.0, vr = 5.0, d = 50.0, dt = 0.2, b = -0.5;
  const double paper =
      (-2.0 * v + dt * b + std::sqrt(4.0 * v * dt * b + dt * dt * b * b - 8.0 * b * d + 4.0 * vr * vr)) / (2.0 * dt);
  EXPECT_DOUBLE_EQ(reachSpeedAtDistance(v, vr, d, kPaper), paper);
}

TEST(ActionModel, ReachSpeedAtDistanceWithinTheFirstStep) {
  // v = 10 to 4 m/s at 1 m: a step that ends at 4 m/s covers (10 + 4) / 2 * 0.2 = 1.4 m > 1 m, so
  // the braking phase would have negative duration. With one acceleration per step the target
  // is reached by the end of the step: (4 - 10) / 0.2 = -30.
  EXPECT_DOUBLE_EQ(reachSpeedAtDistance(10.0, 4.0, 1.0, kPaper), -30.0);
  EXPECT_DOUBLE_EQ(reachSpeedAtDistance(10.0, 4.0, 1e-300, kPaper), -30.0);
  // Continuous where the two regimes meet (d = 1.4 m), where eq. 5 gives the same.
  EXPECT_NEAR(reachSpeedAtDistance(10.0, 4.0, 1.4 - 1e-9, kPaper), -30.0, 1e-6);
  EXPECT_NEAR(reachSpeedAtDistance(10.0, 4.0, 1.4 + 1e-9, kPaper), -30.0, 1e-6);
  // Below the target: accelerate up to it within the step (6 m/s from 4 m/s: 10 m/s^2), also
  // continuous at d = (4 + 6) / 2 * 0.2 = 1 m.
  EXPECT_DOUBLE_EQ(reachSpeedAtDistance(4.0, 6.0, 0.5, kPaper), 10.0);
  EXPECT_NEAR(reachSpeedAtDistance(4.0, 6.0, 1.0 + 1e-9, kPaper), 10.0, 1e-6);
}

TEST(ActionModel, ReachSpeedAtDistanceDegenerateCases) {
  // At or past the point: reach the target by the end of this step.
  EXPECT_DOUBLE_EQ(reachSpeedAtDistance(10.0, 4.0, 0.0, kPaper), -30.0);
  EXPECT_DOUBLE_EQ(reachSpeedAtDistance(10.0, 4.0, -2.0, kPaper), -30.0);
  // ... which allows accelerating up to it when slower (e.g. inside a curve below its speed).
  EXPECT_DOUBLE_EQ(reachSpeedAtDistance(4.0, 6.0, 0.0, kPaper), 10.0);
  EXPECT_DOUBLE_EQ(reachSpeedAtDistance(0.0, 0.0, 0.0, kPaper), 0.0);
  // No limit (a straight road): no bound.
  EXPECT_EQ(reachSpeedAtDistance(10.0, curvatureSpeed(0.0, kPaper), 20.0, kPaper), kInf);
  // A target far above anything reachable: a large, finite upper bound.
  for (double d : {10.0, 1000.0}) {
    const double loose = reachSpeedAtDistance(5.0, 100.0, d, kPaper);
    EXPECT_TRUE(std::isfinite(loose)) << d;
    EXPECT_GT(loose, kPaper.accel_max_mps2) << d;
  }
  // Negative speeds are standstill; a negative target is a stop.
  EXPECT_DOUBLE_EQ(reachSpeedAtDistance(-1.0, 3.0, 5.0, kPaper), reachSpeedAtDistance(0.0, 3.0, 5.0, kPaper));
  EXPECT_DOUBLE_EQ(reachSpeedAtDistance(8.0, -1.0, 30.0, kPaper), reachSpeedAtDistance(8.0, 0.0, 30.0, kPaper));
  // The bound tightens (never loosens) as the point comes closer, through both regimes.
  double previous = kInf;
  for (double d = 100.0; d > 0.01; d *= 0.8) {
    const double a = reachSpeedAtDistance(12.0, 5.0, d, kPaper);
    EXPECT_TRUE(std::isfinite(a));
    EXPECT_LE(a, previous + 1e-12) << d;
    previous = a;
  }
}

// --- conflicts ---------------------------------------------------------------------------------

TEST(ActionModel, PassAfterKeepsTheTimeGap) {
  struct Case {
    double v, d_entry, d_stop, v_other, d_exit_other;
  };
  for (const Case c :
       {Case{10.0, 30.0, 28.0, 10.0, 20.0}, Case{5.0, 50.0, 45.0, 10.0, 10.0}, Case{10.0, 10.0, 8.0, 5.0, 40.0},
        Case{0.0, 3.0, 2.0, 8.0, 30.0}, Case{12.0, 40.0, 35.0, 3.0, 25.0}, Case{6.0, 20.0, 15.0, 14.0, 60.0},
        Case{3.0, 1.0, 1.0, 0.5, 4.0}}) {
    SCOPED_TRACE(testing::Message() << "v " << c.v << " entry " << c.d_entry << " stop " << c.d_stop << " v_other "
                                    << c.v_other << " exit_other " << c.d_exit_other);
    const double a = passAfterBound(c.v, c.d_entry, c.d_stop, c.v_other, c.d_exit_other, kGap);
    ASSERT_TRUE(std::isfinite(a));
    const double t_clear = c.d_exit_other / c.v_other + kPaper.conflict_time_gap_s;
    // Entering means passing the entry; stopping exactly at it (d_stop = d_entry) does not count.
    EXPECT_GE(timeToReach(c.v, a, c.d_entry + 1e-9), t_clear - 1e-9);
    // Never more than a stop at the stop point is demanded.
    EXPECT_GE(a, -c.v * c.v / (2.0 * c.d_stop) - 1e-12);
    // Tight: a little more acceleration enters the area before the other has cleared it, unless
    // the agent is waiting at its stop point.
    if (positionAt(c.v, a, t_clear) > c.d_stop + 1e-9) {
      EXPECT_LT(timeToReach(c.v, a + 0.01, c.d_entry), t_clear);
    }
  }
}

TEST(ActionModel, PassAfterByHand) {
  // T = 20 / 10 + 1 = 3 s; 10 m/s covers exactly the 30 m to the entry in 3 s: bound 0.
  EXPECT_NEAR(passAfterBound(10.0, 30.0, 28.0, 10.0, 20.0, kGap), 0.0, 1e-12);
  // T = 10 / 10 + 1 = 2 s for 50 m from 5 m/s: a <= 2 (50 - 10) / 4 = 20.
  EXPECT_DOUBLE_EQ(passAfterBound(5.0, 50.0, 50.0, 10.0, 10.0, kGap), 20.0);
  // T = 40 / 5 + 1 = 9 s, but the entry is 10 m ahead at 10 m/s (10 < v T / 2 = 45): slowing down
  // does not suffice, the agent stops at its yield line 8 m ahead: -100 / 16.
  EXPECT_DOUBLE_EQ(passAfterBound(10.0, 10.0, 8.0, 5.0, 40.0, kGap), -6.25);
}

TEST(ActionModel, PassAfterDegenerateCases) {
  // The other stands inside or before the area and will not clear it: stop at the yield line.
  EXPECT_DOUBLE_EQ(passAfterBound(10.0, 30.0, 25.0, 0.05, 5.0, kGap), -2.0);
  EXPECT_DOUBLE_EQ(passAfterBound(10.0, 30.0, 25.0, 0.0, 5.0, kGap), -2.0);
  // ... and a standing agent stays.
  EXPECT_DOUBLE_EQ(passAfterBound(0.0, 30.0, 25.0, 0.0, 5.0, kGap), 0.0);
  // The other has just left the area: the time gap (1 s) still runs from its exit ...
  EXPECT_DOUBLE_EQ(passAfterBound(10.0, 30.0, 25.0, 10.0, 0.0, kGap), 2.0 * (30.0 - 10.0 * 1.0) / 1.0);
  EXPECT_NEAR(passAfterBound(10.0, 30.0, 25.0, 10.0, -3.0, kGap), 2.0 * (30.0 - 10.0 * 0.7) / 0.49, 1e-9);
  // ... and once it is over, or the other stands beyond the exit, there is no bound.
  EXPECT_EQ(passAfterBound(10.0, 30.0, 25.0, 10.0, -11.0, kGap), kInf);
  EXPECT_EQ(passAfterBound(10.0, 30.0, 25.0, 0.0, -3.0, kGap), kInf);
  // The agent is at or past the entry: committed, no bound.
  EXPECT_EQ(passAfterBound(10.0, 0.0, 0.0, 10.0, 20.0, kGap), kInf);
  EXPECT_EQ(passAfterBound(10.0, -1.0, -3.0, 10.0, 20.0, kGap), kInf);
  // Past the yield line but not yet in the area: the entry is the last place to stop.
  EXPECT_DOUBLE_EQ(passAfterBound(4.0, 2.0, -1.0, 0.0, 10.0, kGap), -4.0);
  // A yield line given beyond the entry is clamped to the entry.
  EXPECT_DOUBLE_EQ(passAfterBound(4.0, 2.0, 5.0, 0.0, 10.0, kGap), -4.0);
}

TEST(ActionModel, PassBeforeLeavesInTime) {
  struct Case {
    double v, d_exit, v_other, d_entry_other;
  };
  for (const Case c : {Case{10.0, 20.0, 10.0, 40.0}, Case{10.0, 5.0, 10.0, 40.0}, Case{5.0, 25.0, 8.0, 40.0},
                       Case{12.0, 30.0, 15.0, 100.0}, Case{2.0, 4.0, 6.0, 20.0}}) {
    SCOPED_TRACE(testing::Message() << "v " << c.v << " exit " << c.d_exit << " v_other " << c.v_other
                                    << " entry_other " << c.d_entry_other);
    const double a = passBeforeBound(c.v, c.d_exit, c.v_other, c.d_entry_other, kGap, kPaper);
    ASSERT_TRUE(std::isfinite(a));
    ASSERT_LT(a, kPaper.accel_max_mps2);
    const double t_arrive = c.d_entry_other / c.v_other - kPaper.conflict_time_gap_s;
    // (1e-9 short of the exit: a bound that stops exactly at the exit must not fail on rounding.)
    EXPECT_LE(timeToReach(c.v, a, c.d_exit - 1e-9), t_arrive + 1e-9);
    // Tight: a little less and the agent is still in the area when the other arrives.
    EXPECT_GT(timeToReach(c.v, a - 0.01, c.d_exit - 1e-9), t_arrive);
  }
}

TEST(ActionModel, PassBeforeByHand) {
  // T' = 40 / 10 - 1 = 3 s to leave 20 m ahead from 10 m/s: a >= 2 (20 - 30) / 9 = -20/9.
  EXPECT_DOUBLE_EQ(passBeforeBound(10.0, 20.0, 10.0, 40.0, kGap, kPaper), -20.0 / 9.0);
  // Exit 5 m ahead: even a stop lies beyond the exit; only "do not stop inside": -100 / 10.
  EXPECT_DOUBLE_EQ(passBeforeBound(10.0, 5.0, 10.0, 40.0, kGap, kPaper), -10.0);
}

TEST(ActionModel, PassBeforeDegenerateCases) {
  // The other is not coming, or the agent has left the area: no bound.
  EXPECT_EQ(passBeforeBound(10.0, 20.0, 0.05, 40.0, kGap, kPaper), -kInf);
  EXPECT_EQ(passBeforeBound(10.0, 20.0, 0.0, 40.0, kGap, kPaper), -kInf);
  EXPECT_EQ(passBeforeBound(10.0, 0.0, 10.0, 40.0, kGap, kPaper), -kInf);
  EXPECT_EQ(passBeforeBound(10.0, -2.0, 10.0, 40.0, kGap, kPaper), -kInf);
  // The gap is lost already (T' = 5 / 10 - 1 < 0, or the other is inside): full acceleration.
  EXPECT_EQ(passBeforeBound(10.0, 20.0, 10.0, 5.0, kGap, kPaper), kPaper.accel_max_mps2);
  EXPECT_EQ(passBeforeBound(10.0, 20.0, 10.0, -1.0, kGap, kPaper), kPaper.accel_max_mps2);
  // More than the vehicle can do (from standstill, 20 m in 2 s needs 10 m/s^2): accel_max.
  EXPECT_EQ(passBeforeBound(0.0, 20.0, 10.0, 30.0, kGap, kPaper), kPaper.accel_max_mps2);
}

// --- combination and kinematics ------------------------------------------------------------------

TEST(ActionModel, MeanAcceleration) {
  // sigma_a 1.5, vehicle dynamics [-8, 4].
  EXPECT_DOUBLE_EQ(meanAcceleration({-kInf, 1.0}, kPaper), -0.5);  // a_max - sigma_a
  EXPECT_DOUBLE_EQ(meanAcceleration({0.0, 1.0}, kPaper), 0.0);     // raised to a_min
  EXPECT_DOUBLE_EQ(meanAcceleration({-3.0, 1.0}, kPaper), -0.5);
  EXPECT_DOUBLE_EQ(meanAcceleration({2.0, 1.0}, kPaper), 1.0);     // empty: the upper bound wins
  EXPECT_DOUBLE_EQ(meanAcceleration({-kInf, kInf}, kPaper), 4.0);  // clamped to the dynamics
  EXPECT_DOUBLE_EQ(meanAcceleration({5.0, kInf}, kPaper), 4.0);
  EXPECT_DOUBLE_EQ(meanAcceleration({-kInf, -20.0}, kPaper), -8.0);
  EXPECT_DOUBLE_EQ(meanAcceleration({-kInf, -kInf}, kPaper), -8.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_DOUBLE_EQ(meanAcceleration({nan, 1.0}, kPaper), -0.5);  // a NaN bound is no bound
  EXPECT_DOUBLE_EQ(meanAcceleration({-kInf, nan}, kPaper), 4.0);
}

TEST(ActionModel, IntegrateMatchesEquationTwo) {
  const Kinematics k{1.0, 2.0, 0.3, 8.0};
  const double a = 1.2, yaw_rate = 0.4, dt = 0.2;
  const Kinematics n = integrate(k, a, yaw_rate, dt);
  const double theta = 0.3 + 0.4 * 0.2;
  const double s = 8.0 * 0.2 + 0.5 * 1.2 * 0.04;
  EXPECT_DOUBLE_EQ(n.theta, theta);
  EXPECT_DOUBLE_EQ(n.x, 1.0 + s * std::cos(theta));
  EXPECT_DOUBLE_EQ(n.y, 2.0 + s * std::sin(theta));
  EXPECT_DOUBLE_EQ(n.v, 8.0 + 1.2 * 0.2);
  // Braking that does not stop within the step follows the same closed form.
  const Kinematics b = integrate({0.0, 0.0, std::numbers::pi / 2.0, 5.0}, -4.0, 0.0, 0.5);
  EXPECT_NEAR(b.x, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(b.y, 5.0 * 0.5 - 0.5 * 4.0 * 0.25);
  EXPECT_DOUBLE_EQ(b.v, 3.0);
}

TEST(ActionModel, IntegrateStopsWithinTheStep) {
  // 2 m/s braking at -8 stops after 0.25 s < 0.5 s, having travelled 4 / 16 = 0.25 m.
  const Kinematics n = integrate({10.0, -5.0, 0.0, 2.0}, -8.0, 1.0, 0.5);
  EXPECT_DOUBLE_EQ(n.v, 0.0);
  EXPECT_DOUBLE_EQ(n.theta, 0.5);
  EXPECT_DOUBLE_EQ(n.x, 10.0 + 0.25 * std::cos(0.5));
  EXPECT_DOUBLE_EQ(n.y, -5.0 + 0.25 * std::sin(0.5));
  // A standing vehicle that "brakes" stays where it is; it never reverses.
  const Kinematics still = integrate({3.0, 4.0, 1.0, 0.0}, -2.0, 0.0, 0.2);
  EXPECT_DOUBLE_EQ(still.x, 3.0);
  EXPECT_DOUBLE_EQ(still.y, 4.0);
  EXPECT_DOUBLE_EQ(still.v, 0.0);
  // Exactly reaching zero at the end of the step is the closed form too.
  const Kinematics exact = integrate({0.0, 0.0, 0.0, 2.0}, -10.0, 0.0, 0.2);
  EXPECT_DOUBLE_EQ(exact.v, 0.0);
  EXPECT_DOUBLE_EQ(exact.x, 0.2);
}

TEST(ActionModel, IntegrateTurnedAgreesWithIntegrate) {
  // Every heading, turn (inside the series' |yaw_rate dt| <= 0.5 and beyond it), acceleration
  // (including a stop within the step) and speed: the rotated heading equals cos/sin of the new
  // heading to rounding, so the positions agree to 1e-13 of the distance.
  int series = 0, fallback = 0;
  for (double theta = -3.14; theta <= 3.15; theta += 0.157)
    for (const double yaw : {-3.0, -2.4, -1.5, -1.25, -0.7, -0.01, 0.0, 1e-9, 0.3, 1.1, 1.25, 1.26, 2.6})
      for (const double a : {-8.0, -1.0, 0.0, 2.5})
        for (const double v : {0.0, 0.4, 7.0, 21.0}) {
          const Kinematics k{12.5, -3.25, theta, v};
          const double dt = 0.2;
          const Kinematics ref = integrate(k, a, yaw, dt);
          const Kinematics got = integrateTurned(k, std::cos(theta), std::sin(theta), a, yaw, dt);
          const double dist = std::hypot(ref.x - k.x, ref.y - k.y);
          EXPECT_EQ(got.theta, ref.theta);
          EXPECT_EQ(got.v, ref.v);
          EXPECT_NEAR(got.x, ref.x, 1e-13 * (1.0 + dist)) << theta << ' ' << yaw << ' ' << a << ' ' << v;
          EXPECT_NEAR(got.y, ref.y, 1e-13 * (1.0 + dist)) << theta << ' ' << yaw << ' ' << a << ' ' << v;
          (std::abs(yaw * dt) <= 0.25 ? series : fallback) += 1;
        }
  EXPECT_GT(series, 0);
  EXPECT_GT(fallback, 0);
}

}  // namespace
}  // namespace interplay::kernels
