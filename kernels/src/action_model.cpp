#include "interplay/kernels/action_model.hpp"

#include <algorithm>
#include <cmath>

// The influences of Table I as closed forms. Every function tolerates the inputs a noisy particle
// can produce (negative speeds, zero distances, a standing other agent) and returns a number the
// range combination can use: finite, or +-kInf where "no bound" is the honest answer.

namespace interplay::kernels {
namespace {

/// A speed limit at or below zero is a map defect; the IDM divides by it, so it becomes this.
constexpr double kMinSpeedLimit_mps = 0.01;
/// A bumper gap at or below zero (overlapping particles) becomes this: maximal, finite braking.
constexpr double kMinGap_m = 0.1;
/// Each IDM ratio term is capped here so that extreme inputs give a large but finite demand.
constexpr double kMaxIdmTerm = 1e6;
/// A leader faster than this is as good as absent; keeps v * (v - v_lead) finite.
constexpr double kMaxLeadSpeed_mps = 1e3;
/// Below this speed another agent is taken as standing: it will not clear (or reach) the conflict
/// area under the constant-velocity assumption.
constexpr double kStandingSpeed_mps = 0.1;

/// Speed as the kinematics see it: never negative (NaN counts as standing).
double nonNegative(double v) { return v > 0.0 ? v : 0.0; }

/// Stopping distances are floored here, which keeps the stop demand finite for a point just ahead.
constexpr double kMinStopDistance_m = 0.01;

/// The constant acceleration that brings speed v to a stop exactly after distance d (> 0).
double stopWithin(double v, double d) { return -(v * v) / (2.0 * std::max(d, kMinStopDistance_m)); }

}  // namespace

double idmAcceleration(double v, double v_lim, double gap_m, double v_lead, const ActionParams& p) {
  return idmAcceleration(v, v_lim, gap_m, v_lead, p.idm_time_headway_s, p);
}

double idmAcceleration(double v, double v_lim, double gap_m, double v_lead, double time_headway_s, const ActionParams& p) {
  const double speed = nonNegative(v);
  const double limit = v_lim > kMinSpeedLimit_mps ? v_lim : kMinSpeedLimit_mps;
  // speed / inf = 0, so an unlimited road needs no special case.
  const double ratio_v = speed / limit;
  // delta = 4 (the paper's value) without the slow std::pow.
  const double free_power = p.idm_delta == 4.0 ? (ratio_v * ratio_v) * (ratio_v * ratio_v) : std::pow(ratio_v, p.idm_delta);
  const double free_term = std::min(free_power, kMaxIdmTerm);

  double interaction_term = 0.0;
  if (!(std::isinf(gap_m) && gap_m > 0.0)) {
    const double gap = gap_m > kMinGap_m ? gap_m : kMinGap_m;  // also catches NaN
    const double lead = std::min(nonNegative(v_lead), kMaxLeadSpeed_mps);
    const double sqrt_ab = std::max(std::sqrt(std::abs(p.idm_accel_mps2 * p.idm_brake_mps2)), 1e-9);
    // Desired gap s* = d_d + max(0, v T_d + v dv / (2 sqrt(a b))), the standard IDM form: eq. 4 as
    // printed lets a leader pulling away make the dynamic part negative, and squaring a negative
    // s* would turn "the gap is opening" into a braking demand. So s* is floored at d_d.
    const double dynamic = speed * time_headway_s + speed * (speed - lead) / (2.0 * sqrt_ab);
    const double desired_gap = p.idm_min_gap_m + std::max(0.0, dynamic);
    const double ratio = desired_gap / gap;
    interaction_term = std::min(ratio * ratio, kMaxIdmTerm);
  }
  return p.idm_accel_mps2 * (1.0 - free_term - interaction_term);
}

double curvatureSpeed(double curvature_1pm, const ActionParams& p) {
  const double kappa = std::abs(curvature_1pm);
  if (!(kappa > 0.0)) return kInf;  // straight (or undefined) geometry imposes nothing
  if (std::isinf(kappa)) return 0.0;
  return std::sqrt(std::max(p.lat_accel_max_mps2, 0.0) / kappa);
}

double reachSpeedAtDistance(double v, double v_target, double distance_m, const ActionParams& p) {
  if (std::isinf(v_target) && v_target > 0.0) return kInf;
  const double speed = nonNegative(v);
  const double target = nonNegative(v_target);
  const double dt = p.dt_s;
  const double b = p.idm_brake_mps2;

  // Eq. 5 plans one step at a~ (v1 = v + a~ dT, d1 = dT (v + v1) / 2) and then braking at b_d
  // until v_target: dT2 = (v_target - v1) / b_d >= 0 requires v1 >= v_target, and then
  // d = d1 + (v_target^2 - v1^2) / (2 b_d), a quadratic in v1 that is increasing for v1 >= 0.
  // At v1 = v_target (no braking phase) the point lies at d1 = dT (v + v_target) / 2.
  const double first_step_m = 0.5 * dt * (speed + target);
  if (!(distance_m > first_step_m)) {
    // The point lies within this step (or behind): the braking phase would last a negative time
    // and eq. 5 has no valid root. With one constant acceleration per step the model can only
    // reach v_target by the end of the step, so the bound is (v_target - v) / dT: eq. 5's own value
    // at d = d1, hence continuous in d, finite, and the same for every point at or behind d1.
    // The exact in-step bound (v_t^2 - v^2) / (2 d) would grow without limit as d -> 0 and jump
    // back at d = 0, hitting every particle slightly over a curve speed with full braking from the
    // next curvature sample. Unlike the header's -max(v - v_t, 0) / dT this also lets an agent
    // below the target accelerate up to it (e.g. inside a curve below its curve speed), which keeps
    // the bound continuous at d = d1 for v < v_target too.
    return (target - speed) / dt;
  }
  // Beyond the first step the quadratic has a root v1 >= v_target (the discriminant is then
  // non-negative; max() only absorbs rounding). The "+" root is eq. 5 of the paper.
  const double discriminant = 4.0 * speed * dt * b + dt * dt * b * b - 8.0 * b * distance_m + 4.0 * target * target;
  return (-2.0 * speed + dt * b + std::sqrt(std::max(discriminant, 0.0))) / (2.0 * dt);
}

double passAfterBound(double v, double d_entry_m, double d_stop_m, double v_other, double d_exit_other_m,
                      double time_gap_s) {
  // Already at or inside the area: the agent is committed, braking now would only block it.
  if (!(d_entry_m > 0.0)) return kInf;
  // The other has left the area (and stopped there, or the gap is over): nothing to wait for.
  if (!(d_exit_other_m > 0.0) && !(v_other >= kStandingSpeed_mps)) return kInf;

  const double speed = nonNegative(v);
  // Where the agent waits: its yield line, or the entry itself once the yield line is behind it.
  const double stop_m = d_stop_m > 0.0 ? std::min(d_stop_m, d_entry_m) : d_entry_m;
  // The comfortable stop is the kinematic one (constant deceleration that stops exactly at the
  // stop point), not the IDM stop-line law: the IDM asks for +a_d far from the line and relies on
  // later steps to brake, so it would not keep the time gap for a constant acceleration, and the
  // stop line itself already has its own IDM influence. The kinematic stop never enters the area.
  const double stop_bound = stopWithin(speed, stop_m);

  // A standing other will not clear the area under constant velocity: wait at the stop point.
  if (!(v_other >= kStandingSpeed_mps)) return stop_bound;

  // Negative d_exit_other: the other left recently; the gap runs on from its exit.
  const double t_clear = d_exit_other_m / v_other + time_gap_s;
  if (!(t_clear > 0.0)) return kInf;
  // a <= 2 (d_entry - v T) / T^2 keeps the agent out of the area until T, provided it is still
  // moving at T, i.e. v + a T >= 0, i.e. d_entry >= v T / 2. Otherwise the formula assumes
  // driving backwards after stopping (and would let the agent enter); the agent then cannot make
  // it by slowing down and has to stop and wait at its stop point.
  const double time_bound =
      d_entry_m >= 0.5 * speed * t_clear ? 2.0 * (d_entry_m - speed * t_clear) / (t_clear * t_clear) : stop_bound;
  // Stopping at the stop point always keeps the gap, so the bound never demands more than that.
  // (In the slowing-down branch time_bound >= -v^2 / (2 d_entry) >= stop_bound already; the max
  // states the guarantee rather than relying on it.)
  return std::max(time_bound, stop_bound);
}

double passBeforeBound(double v, double d_exit_m, double v_other, double d_entry_other_m, double time_gap_s,
                       const ActionParams& p) {
  if (!(d_exit_m > 0.0)) return -kInf;                 // left the area already
  if (!(v_other >= kStandingSpeed_mps)) return -kInf;  // the other is not coming
  const double t_arrive = d_entry_other_m / v_other - time_gap_s;
  if (!(t_arrive > 0.0)) return p.accel_max_mps2;  // the gap is lost: hurry as much as possible

  const double speed = nonNegative(v);
  // Smallest a with position(T') >= d_exit. While the agent is still moving at T' (d_exit >= v T'/2)
  // that is 2 (d_exit - v T') / T'^2. Otherwise even a stop would come after the exit, so the only
  // requirement is not to stop inside the area: a >= -v^2 / (2 d_exit).
  const double required = d_exit_m >= 0.5 * speed * t_arrive
                              ? 2.0 * (d_exit_m - speed * t_arrive) / (t_arrive * t_arrive)
                              : stopWithin(speed, d_exit_m);
  // Beyond the vehicle's ability the best it can do is full acceleration.
  return std::min(required, p.accel_max_mps2);
}

double meanAcceleration(const AccelRange& range, const ActionParams& p) {
  return meanAccelerationWithOffset(range, p.sigma_accel_mps2, p);
}

double meanAccelerationWithOffset(const AccelRange& range, double offset, const ActionParams& p) {
  // A NaN bound is no bound (it must not turn the particle's action into NaN).
  const double hi = std::isnan(range.max) ? kInf : range.max;
  const double lo = std::isnan(range.min) ? -kInf : range.min;
  // max(a_max - sigma_a, a_min), then capped at a_max: for an empty range the upper bound (the
  // safety influences: leader, stop line, yielding) wins over the lower one (a passing order), and
  // the result stays continuous as a_min crosses a_max.
  const double mu = std::min(std::max(hi - offset, lo), hi);
  return std::clamp(mu, p.accel_min_mps2, p.accel_max_mps2);
}

Kinematics integrate(const Kinematics& k, double accel, double yaw_rate, double dt_s) {
  Kinematics next;
  next.theta = k.theta + yaw_rate * dt_s;
  const double distance = integrate_detail::advance(k, accel, dt_s, next);
  next.x = k.x + distance * std::cos(next.theta);
  next.y = k.y + distance * std::sin(next.theta);
  return next;
}

}  // namespace interplay::kernels
