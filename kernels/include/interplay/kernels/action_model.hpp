#pragma once
// The influences of the paper's action model (Table I) as pure scalar functions, shared by the
// propagate kernel and the rollouts. Units: m, s, m/s, m/s^2, rad. b_d (braking) is negative.

#include <cmath>
#include <limits>

namespace interplay::kernels {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// Parameters of the action model and kinematics (paper Table II plus what the paper leaves open).
struct ActionParams {
  double dt_s = 0.2;                   ///< Delta T
  double idm_min_gap_m = 2.0;          ///< d_d
  double idm_time_headway_s = 0.1;     ///< T_d
  /// T_d of the IDM law towards a stop line (a standing obstacle at the line): a longer headway
  /// brakes earlier and more gently. Negative: idm_time_headway_s, as behind a leader (the paper).
  /// Not in the paper: drivers approach a stop sign otherwise than they follow a car.
  double stop_line_time_headway_s = -1.0;
  double idm_accel_mps2 = 0.7;         ///< a_d
  double idm_brake_mps2 = -0.5;        ///< b_d (negative)
  double idm_delta = 4.0;              ///< delta
  double lat_accel_max_mps2 = 2.0;     ///< a_lat^max
  /// Curvature for the curve speed: the heading change over this window of route arc length, so
  /// that kinks at the joints of hand-drawn lanes do not read as sharp curves (not in the paper).
  double curvature_window_m = 3.0;
  /// The curve-speed influence asks for at most this much braking (m/s^2, positive; 0 = no limit,
  /// the paper): a driver already in a curve faster than v_rho eases off instead of braking to
  /// v_rho within one step (not in the paper).
  double curve_brake_max_mps2 = 0.0;
  double accel_min_mps2 = -8.0;        ///< a_vd^min (not in the paper: a hard braking limit)
  double accel_max_mps2 = 4.0;         ///< a_vd^max (not in the paper)
  double conflict_time_gap_s = 1.0;    ///< minimum time gap kept at a conflict area (not in the paper)
  /// The time gap at conflict areas where the other agent has right of way (yield lines,
  /// roundabout entries); conflict_time_gap_s then applies where neither has (an all-way stop).
  /// Negative: conflict_time_gap_s everywhere (not in the paper).
  double yield_time_gap_s = -1.0;
  double sigma_accel_mps2 = 1.5;       ///< sigma_a
  /// The filter samples actions around a_max - sampling_sigma_factor * sigma_a (raised to a_min):
  /// 1 is the paper. A fitted value below 1 says that drivers stay closer to the upper bound than
  /// one sigma (not in the paper).
  double sampling_sigma_factor = 1.0;
  /// The desired speed is desired_speed_factor * the speed limit (the IDM's v_lim; 1 = the paper).
  /// Real drivers drive below or above the posted limit; the fit estimates the factor.
  double desired_speed_factor = 1.0;
  double sigma_yaw_rate_rps = 0.05;    ///< sigma_thetadot
  double lookahead_min_m = 3.0;        ///< pure-pursuit look-ahead at standstill
  double lookahead_time_s = 1.0;       ///< look-ahead grows with speed: L = max(min, v * time)
  double yaw_rate_max_rps = 1.5;       ///< |thetadot| limit of the lane-keeping law
  /// Lane keeping aims at the centreline point ahead shifted by the agent's current lateral offset
  /// times exp(-T_L / lateral_offset_time_s), T_L = the look-ahead's time: the offset decays with
  /// this time constant instead of being pulled onto the centreline within one look-ahead. 0: the
  /// paper (aim at the centreline). Drivers keep their place in wide lanes.
  double lateral_offset_time_s = 0.0;
  double stopped_speed_mps = 0.5;      ///< below this near a stop line the stop is served
  double stopped_distance_m = 3.0;     ///< "near" a stop line
  /// Rollouts take a_max - rollout_sigma_factor * sigma_a (raised to a_min) as the mean action.
  /// 0 (default): the upper bound itself, deterministic IDM-like driving. 1 would be the filter's
  /// sampling mean, which with the paper's a_d = 0.7 < sigma_a = 1.5 brakes on every free road.
  double rollout_sigma_factor = 0.0;
  /// Kinematic continuity of the rollouts: the acceleration and yaw rate of step k blend from the
  /// rollout's start action (the measured one) to the model's, weight exp(-t / tau) with t the time
  /// since the start. 0 = the model's action from the first step (the paper).
  double rollout_accel_relax_s = 0.0;
  double rollout_yaw_relax_s = 0.0;
  bool interactions = true;            ///< false: the map-based model (no preceding/conflict bounds)
  /// Where no passing order is known (not negotiated, see FilterConfig::maneuver_horizon_s) and the
  /// other agent has right of way: true = the agent goes first when it clears the area at its speed
  /// at least conflict_time_gap_s before the other reaches it (gap acceptance); false (the paper)
  /// = it always waits.
  bool gap_acceptance = false;
  /// Where no passing order is known and neither agent has right of way (an all-way stop): true =
  /// an agent that still has to stop at its mandatory line goes after one that has stopped at or
  /// passed its own (ConflictEntry::own_line), first come, first served otherwise; false (the
  /// paper's rule) = first come, first served by the times to the area at the current speeds.
  bool all_way_stop_turns = false;
  /// Passing after another agent at a merge (the routes go on in one lane): true = follow it
  /// through the merge as a leader, at the gap the two would have if each were moved along its
  /// route to the merge point (a virtual leader; the IDM law behind a leader), once it is ahead in
  /// that sense; false (the paper's conflict area) = keep out of the whole merging area until the
  /// other has left it, as at a crossing. Not in the paper.
  bool merge_following = false;

  bool operator==(const ActionParams&) const = default;
};

/// An acceleration range [min, max].
struct AccelRange {
  double min = -kInf;
  double max = kInf;
};

/// IDM acceleration (paper eq. 4) for speed v under limit v_lim, behind a leader at bumper gap
/// gap_m driving at v_lead. gap_m = kInf gives the free-road term a_d (1 - (v / v_lim)^delta).
/// A gap <= 0 is treated as a tiny positive gap (maximal braking demand, finite).
double idmAcceleration(double v, double v_lim, double gap_m, double v_lead, const ActionParams& p);

/// The same with the time headway `time_headway_s` in place of p.idm_time_headway_s.
double idmAcceleration(double v, double v_lim, double gap_m, double v_lead, double time_headway_s, const ActionParams& p);

/// The time headway of the IDM law towards a stop line (stop_line_time_headway_s, or T_d).
inline double stopLineHeadway(const ActionParams& p) {
  return p.stop_line_time_headway_s < 0.0 ? p.idm_time_headway_s : p.stop_line_time_headway_s;
}

/// Speed allowed by a curvature: v_rho = sqrt(a_lat_max / |kappa|); kInf for kappa = 0.
double curvatureSpeed(double curvature_1pm, const ActionParams& p);

/// Paper eq. 5: the largest acceleration for one step dt such that braking at b_d afterwards
/// reaches v_target exactly at the given distance. distance <= 0 or an unreachable target gives
/// the strongest braking that reaches v_target within one step, -max(v - v_target, 0) / dt.
double reachSpeedAtDistance(double v, double v_target, double distance_m, const ActionParams& p);

/// Upper bound for an agent passing AFTER another: it must not enter the conflict area before the
/// other (constant speed v_other, d_exit_other to its exit) has left it plus the time gap. The
/// agent may always stop at d_stop_m (its yield line or the area's entry, <= d_entry).
/// d_exit_other <= 0: the other has left; the bound holds until the time gap after its exit is
/// over (kInf after that, or when it stands beyond the exit).
/// time_gap_s: conflictTimeGap of the area.
double passAfterBound(double v, double d_entry_m, double d_stop_m, double v_other, double d_exit_other_m,
                      double time_gap_s);

/// Lower bound for an agent passing BEFORE another: it must have left the area (d_exit) before the
/// other (constant speed v_other) reaches its entry d_entry_other minus the time gap. Returns
/// -kInf when the other is not coming (v_other ~ 0) or the agent has left already; accel_max when
/// the gap cannot be kept any more.
double passBeforeBound(double v, double d_exit_m, double v_other, double d_entry_other_m, double time_gap_s,
                       const ActionParams& p);

/// The time gap kept at a conflict area: yield_time_gap_s where the other agent has right of way
/// and that gap is set (>= 0), conflict_time_gap_s otherwise.
inline double conflictTimeGap(bool other_has_priority, const ActionParams& p) {
  return other_has_priority && p.yield_time_gap_s >= 0.0 ? p.yield_time_gap_s : p.conflict_time_gap_s;
}

/// Mean acceleration from the combined range: mu = a_max - sigma_a, raised to a_min when that is
/// below it; when the range is empty (a_min > a_max) the upper bound wins (safety before the
/// maneuver). Clamped to the vehicle-dynamics range.
double meanAcceleration(const AccelRange& range, const ActionParams& p);

/// Mean acceleration with an explicit offset below the upper bound: max(a_max - offset, a_min)
/// capped at a_max and clamped to the vehicle range (meanAcceleration with offset = sigma_a).
double meanAccelerationWithOffset(const AccelRange& range, double offset, const ActionParams& p);

/// Kinematic state.
struct Kinematics {
  double x = 0.0, y = 0.0, theta = 0.0, v = 0.0;
};

/// Paper eq. 2 without noise: theta' = theta + thetadot dt; x' = x + (v dt + a dt^2 / 2) cos theta';
/// y' likewise; v' = v + a dt, never below 0 (a stop within the step shortens the distance).
Kinematics integrate(const Kinematics& k, double accel, double yaw_rate, double dt_s);

/// integrate with the heading's cosine and sine given (cos_theta = cos k.theta, sin_theta =
/// sin k.theta, as lane keeping computed them): the new heading's are those rotated by
/// yaw_rate dt, from a series where |yaw_rate dt| <= 0.25 rad (error below 2e-16) and from cos/sin
/// of the new heading beyond. One sincos per update instead of two.
/// Inline: it runs once per agent update and rollout step.
inline Kinematics integrateTurned(const Kinematics& k, double cos_theta, double sin_theta, double accel,
                                  double yaw_rate, double dt_s);
/// integrateTurned that also returns the cosine and sine of the new heading (next.theta), which it
/// computed for the position anyway.
inline Kinematics integrateTurned(const Kinematics& k, double cos_theta, double sin_theta, double accel,
                                  double yaw_rate, double dt_s, double& cos_next, double& sin_next);

namespace integrate_detail {

/// The distance travelled and the new speed of eq. 2's longitudinal part (next.v is set).
inline double advance(const Kinematics& k, double accel, double dt_s, Kinematics& next) {
  const double speed = k.v > 0.0 ? k.v : 0.0;
  if (speed + accel * dt_s >= 0.0) {
    next.v = speed + accel * dt_s;
    return speed * dt_s + 0.5 * accel * dt_s * dt_s;
  }
  // The vehicle stops within the step (accel < 0 here) and stays: it does not reverse.
  next.v = 0.0;
  return speed * speed / (2.0 * -accel);
}

}  // namespace integrate_detail

inline Kinematics integrateTurned(const Kinematics& k, double cos_theta, double sin_theta, double accel,
                                  double yaw_rate, double dt_s, double& cos_next, double& sin_next) {
  Kinematics next;
  const double d = yaw_rate * dt_s;
  next.theta = k.theta + d;
  const double distance = integrate_detail::advance(k, accel, dt_s, next);
  if (std::abs(d) <= 0.25) {
    // Taylor series of cos and sin to d^10 and d^11: the first omitted terms are below
    // 0.25^12 / 12! = 1.3e-16 and 0.25^13 / 13! = 2.4e-18.
    const double d2 = d * d;
    const double c = 1.0 + d2 * (-1.0 / 2 + d2 * (1.0 / 24 + d2 * (-1.0 / 720 + d2 * (1.0 / 40320 + d2 * (-1.0 / 3628800)))));
    const double s =
        d * (1.0 + d2 * (-1.0 / 6 + d2 * (1.0 / 120 + d2 * (-1.0 / 5040 + d2 * (1.0 / 362880 + d2 * (-1.0 / 39916800))))));
    cos_next = cos_theta * c - sin_theta * s;
    sin_next = sin_theta * c + cos_theta * s;
  } else {
    cos_next = std::cos(next.theta);
    sin_next = std::sin(next.theta);
  }
  next.x = k.x + distance * cos_next;
  next.y = k.y + distance * sin_next;
  return next;
}

inline Kinematics integrateTurned(const Kinematics& k, double cos_theta, double sin_theta, double accel,
                                  double yaw_rate, double dt_s) {
  double cos_next = 0.0, sin_next = 0.0;
  return integrateTurned(k, cos_theta, sin_theta, accel, yaw_rate, dt_s, cos_next, sin_next);
}

}  // namespace interplay::kernels
