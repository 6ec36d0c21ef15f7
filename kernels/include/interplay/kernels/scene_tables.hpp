#pragma once
// What the propagate kernel reads about the scene, flattened: every agent's route hypotheses as
// profiles (path, curvature limits, speed limits, stop lines) and, for every ordered pair of agents
// and pair of their routes, the conflict areas and the shared (follow) parts. Built by the engine
// once per step when route sets change; the kernel only looks things up.

#include "interplay/kernels/action_model.hpp"
#include "interplay/kernels/particle_store.hpp"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace interplay::kernels {

/// One route hypothesis of one agent, in route arc length s (m).
struct RouteProfile {
  std::vector<double> px, py, ps;        ///< path vertices and their arc lengths
  std::vector<double> curve_s, curve_v;  ///< points where the curvature limits speed: v_rho at s
  std::vector<double> limit_s, limit_v;  ///< speed limit limit_v[k] from limit_s[k] on (limit_s[0] = -inf)
  std::vector<double> stop_s;            ///< lines with a mandatory stop (stop sign, all-way stop)
  /// The route's unsigned curvature sampled along it (1/m at kappa_s), from which refreshCurveSpeeds
  /// derives curve_s/curve_v for the current a_lat and desired speed, and the largest speed limit.
  std::vector<double> kappa_s, kappa;
  double limit_v_max = 0.0;
  double length = 0.0;

  // Precomputed by finalizeSceneTables, so that the foresighted curvature bound costs O(log) per
  // particle instead of a scan over every curvature point ahead. Beyond the first step, eq. 5 is
  // increasing in its discriminant, whose point-dependent part is -8 b_d s_m + 4 v_m^2: the binding
  // point ahead is the suffix minimum of that key, independent of the particle's speed.
  std::vector<std::uint32_t> curve_best;  ///< curve_best[m]: argmin of the key over [m, end)
  double curve_v_max = 0.0;               ///< largest curve_v (bounds the first-step window)
  double curve_brake = 0.0;               ///< the b_d the keys were computed with (0: none)
  /// seg_at_m[b]: the path segment holding arc length b metres (b = 0, 1, ...), so that finding
  /// the segment of any s is a table lookup and a short forward walk instead of a binary search.
  std::vector<std::uint32_t> seg_at_m;
  /// inv_len2[i]: 1 / |segment i|^2 (0 for a segment of length 0), so that re-projecting an agent
  /// multiplies where it divided. Built with seg_at_m; profileProject divides without it.
  std::vector<double> inv_len2;
};

/// Index of the path segment [ps[i], ps[i + 1]] holding s (clamped to the first and last segment):
/// the last i with ps[i] <= s. Uses seg_at_m when present.
std::size_t profileSegmentAt(const RouteProfile& r, double s);

/// A conflict area seen from the agent ("own") against another agent ("other").
struct ConflictEntry {
  double own_entry = 0.0, own_exit = 0.0;      ///< own route arc lengths of the area
  double other_entry = 0.0, other_exit = 0.0;  ///< the other's route arc lengths of the area
  double own_stop = 0.0;      ///< where the agent waits when passing after (yield line or entry)
  bool own_priority = false;  ///< the agent has right of way here: no bound
  bool other_priority = false;///< the other has right of way here
  /// A merge: the two routes go on in one lane from own_exit and other_exit (the merge point) on.
  bool merge = false;
  /// The mandatory stop line (stop sign, all-way stop) each route has before the area, within the
  /// yield reach; -inf: none. Where neither has right of way, an agent that still has to stop at
  /// its line comes after one that has stopped at or passed its own (the all-way stop's turn).
  double own_line = -std::numeric_limits<double>::infinity();
  double other_line = -std::numeric_limits<double>::infinity();
};

/// A shared part of the two routes: the other's s in [other_begin, other_begin + own_end - own_begin]
/// is own_begin + (s - other_begin) on the agent's own route.
struct FollowEntry {
  double own_begin = 0.0, own_end = 0.0, other_begin = 0.0;
};

/// Index range of the conflicts and follows of one (agent, route, other, other route).
struct PairSlice {
  std::uint32_t conflict_begin = 0, conflict_count = 0;
  std::uint32_t follow_begin = 0, follow_count = 0;
};

/// The flattened scene.
struct SceneTables {
  std::size_t agents = 0;                     ///< agent slots (== ParticleStore::agents())
  std::vector<std::uint8_t> active;           ///< slot holds a tracked agent
  std::vector<double> length_m;               ///< vehicle length per slot
  std::vector<std::uint32_t> route_begin;     ///< first RouteProfile of each slot
  std::vector<std::uint16_t> route_count;     ///< number of route hypotheses of each slot
  std::vector<RouteProfile> routes;
  /// pair_begin[i * agents + j] + ki * route_count[j] + kj indexes `pairs` (i != j, both with routes).
  std::vector<std::uint32_t> pair_begin;
  std::vector<PairSlice> pairs;
  std::vector<ConflictEntry> conflicts;
  std::vector<FollowEntry> follows;
  /// Related agents, built once per step by finalizeSceneTables: for route hypothesis q (index into
  /// `routes`), related[related_begin[q] .. related_begin[q + 1]) are the agent slots j != i (in
  /// ascending order) with a conflict area or a shared part with at least one of j's hypotheses.
  /// Only those can bound the agent, so a particle costs O(related) instead of O(K). Empty: every
  /// active agent is scanned (the brute-force path, kept for tests).
  std::vector<std::uint32_t> related_begin;
  std::vector<std::uint8_t> related;

  const RouteProfile& route(std::size_t agent, std::size_t k) const { return routes[route_begin[agent] + k]; }
  const PairSlice& pair(std::size_t i, std::size_t ki, std::size_t j, std::size_t kj) const {
    return pairs[pair_begin[i * agents + j] + ki * route_count[j] + kj];
  }
};

/// Rebuilds curve_s/curve_v from the sampled curvature: every point whose curve speed
/// sqrt(a_lat / kappa) is below the largest desired speed (desired_speed_factor * limit_v_max).
void refreshCurveSpeeds(RouteProfile& r, const ActionParams& params);

/// refreshCurveSpeeds for every profile, then the curvature suffix minima (after a change of a_lat,
/// the desired speed factor or b_d; the related-agents lists are kept).
void refreshCurves(SceneTables& tables, const ActionParams& params);

/// Builds the derived lookup structures: the related-agents lists and the curvature suffix minima of
/// every route profile (for the given b_d). Call after the routes, pairs, conflicts and follows.
void finalizeSceneTables(SceneTables& tables, const ActionParams& params);

/// Agent slots related to hypothesis k of agent i by a brute-force scan of every other agent's
/// pair slices (the reference of the related-agents lists).
std::vector<std::uint8_t> relatedAgentsBruteForce(const SceneTables& tables, std::size_t i, std::size_t k);

/// The foresighted curvature bound (eq. 5 minimised over every curvature point at or ahead of s).
/// Uses the precomputed suffix minima when present and valid for `params`, else scans. `at_s`, when
/// given, receives the arc length of the binding point (NaN when no point bounds).
double curvatureBound(const RouteProfile& r, double v, double s, const ActionParams& params, double* at_s = nullptr);

/// Point at arc length s on a route profile (clamped; linear extrapolation is not done).
struct ProfilePoint {
  double x = 0.0, y = 0.0, heading = 0.0;
};
ProfilePoint profilePointAt(const RouteProfile& r, double s);
/// The same point with the segment's unit tangent instead of the heading (no atan2, and no sin/cos
/// of it later): the lane-keeping frame. A zero-length segment has the tangent (1, 0), the heading
/// 0 that atan2(0, 0) gives.
struct ProfileFrame {
  double x = 0.0, y = 0.0, ux = 1.0, uy = 0.0;
};
ProfileFrame profileFrameAt(const RouteProfile& r, double s);
/// The same point's position only (the pure-pursuit target without a lateral offset).
void profilePositionAt(const RouteProfile& r, double s, double& x, double& y);

/// Arc length of the point on the profile's path closest to (x, y), searching only the segments
/// that overlap [s_lo, s_hi] (a local projection around a known previous arc length).
double profileProject(const RouteProfile& r, double x, double y, double s_lo, double s_hi);

}  // namespace interplay::kernels
