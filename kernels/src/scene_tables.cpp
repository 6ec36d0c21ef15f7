#include "interplay/kernels/scene_tables.hpp"

#include <algorithm>
#include <cmath>

// Derived lookup structures of the scene tables, built once per step (when the route sets change)
// so that the propagate kernel does O(1)-ish work per particle and influence.

namespace interplay::kernels {

namespace {

bool sliceRelates(const PairSlice& slice) { return slice.conflict_count > 0 || slice.follow_count > 0; }

// The point-dependent part of eq. 5's discriminant for a point at s_m with target speed v_m.
double curveKey(double s_m, double v_m, double brake) {
  const double target = v_m > 0.0 ? v_m : 0.0;
  return -8.0 * brake * s_m + 4.0 * target * target;
}

void finalizeProfile(RouteProfile& r, double brake) {
  const std::size_t n = r.curve_s.size();
  r.curve_best.assign(n, 0);
  r.curve_v_max = 0.0;
  r.curve_brake = 0.0;
  if (n == 0 || !(brake < 0.0)) {
    r.curve_best.clear();
    return;
  }
  for (double v : r.curve_v) r.curve_v_max = std::max(r.curve_v_max, v);
  std::uint32_t best = static_cast<std::uint32_t>(n - 1);
  for (std::size_t m = n; m-- > 0;) {
    // Ties keep the nearer point; either gives the same bound.
    if (curveKey(r.curve_s[m], r.curve_v[m], brake) <= curveKey(r.curve_s[best], r.curve_v[best], brake))
      best = static_cast<std::uint32_t>(m);
    r.curve_best[m] = best;
  }
  r.curve_brake = brake;
}

std::size_t segmentSearch(const std::vector<double>& ps, double s) {
  const auto it = std::upper_bound(ps.begin(), ps.end(), s);
  const auto i = static_cast<std::size_t>(it - ps.begin());
  return std::min(i == 0 ? 0 : i - 1, ps.size() - 2);
}

void indexSegments(RouteProfile& r) {
  r.seg_at_m.clear();
  r.inv_len2.clear();
  if (r.ps.size() < 2 || !(r.ps.back() >= 0.0) || r.ps.back() > 1e6) return;
  r.inv_len2.resize(r.ps.size() - 1);
  for (std::size_t i = 0; i + 1 < r.ps.size(); ++i) {
    const double dx = r.px[i + 1] - r.px[i], dy = r.py[i + 1] - r.py[i];
    const double len2 = dx * dx + dy * dy;
    r.inv_len2[i] = len2 > 0.0 ? 1.0 / len2 : 0.0;
  }
  const auto metres = static_cast<std::size_t>(r.ps.back()) + 1;
  r.seg_at_m.resize(metres);
  for (std::size_t b = 0; b < metres; ++b) r.seg_at_m[b] = static_cast<std::uint32_t>(segmentSearch(r.ps, static_cast<double>(b)));
}

}  // namespace

std::size_t profileSegmentAt(const RouteProfile& r, double s) {
  if (r.seg_at_m.empty() || !(s >= 0.0)) return segmentSearch(r.ps, s);
  const double top = static_cast<double>(r.seg_at_m.size() - 1);
  std::size_t i = r.seg_at_m[static_cast<std::size_t>(s < top ? s : top)];
  const std::size_t last = r.ps.size() - 2;
  while (i < last && r.ps[i + 1] <= s) ++i;
  return i;
}

void refreshCurveSpeeds(RouteProfile& r, const ActionParams& params) {
  r.curve_s.clear();
  r.curve_v.clear();
  const double v_top = r.limit_v_max * params.desired_speed_factor;
  for (std::size_t m = 0; m < r.kappa_s.size(); ++m) {
    const double v_rho = curvatureSpeed(r.kappa[m], params);
    if (v_rho < v_top) {
      r.curve_s.push_back(r.kappa_s[m]);
      r.curve_v.push_back(v_rho);
    }
  }
}

void refreshCurves(SceneTables& t, const ActionParams& params) {
  for (RouteProfile& r : t.routes) {
    refreshCurveSpeeds(r, params);
    finalizeProfile(r, params.idm_brake_mps2);
  }
}

std::vector<std::uint8_t> relatedAgentsBruteForce(const SceneTables& t, std::size_t i, std::size_t k) {
  std::vector<std::uint8_t> out;
  for (std::size_t j = 0; j < t.agents; ++j) {
    if (j == i || t.route_count[j] == 0) continue;
    bool rel = false;
    for (std::size_t kj = 0; kj < t.route_count[j] && !rel; ++kj) rel = sliceRelates(t.pair(i, k, j, kj));
    if (rel) out.push_back(static_cast<std::uint8_t>(j));
  }
  return out;
}

void finalizeSceneTables(SceneTables& t, const ActionParams& params) {
  for (RouteProfile& r : t.routes) {
    finalizeProfile(r, params.idm_brake_mps2);
    indexSegments(r);
  }
  t.related_begin.assign(t.routes.size() + 1, 0);
  t.related.clear();
  // One pass over the pair slices (which are O(K^2 R^2) already): a slot j is related to (i, k)
  // when any slice (i, k, j, *) holds a conflict or a shared part.
  for (std::size_t i = 0; i < t.agents; ++i)
    for (std::size_t k = 0; k < t.route_count[i]; ++k) {
      const std::size_t q = t.route_begin[i] + k;
      t.related_begin[q] = static_cast<std::uint32_t>(t.related.size());
      for (std::size_t j = 0; j < t.agents; ++j) {
        if (j == i || t.route_count[j] == 0) continue;
        const PairSlice* slices = &t.pairs[t.pair_begin[i * t.agents + j] + k * t.route_count[j]];
        for (std::size_t kj = 0; kj < t.route_count[j]; ++kj)
          if (sliceRelates(slices[kj])) {
            t.related.push_back(static_cast<std::uint8_t>(j));
            break;
          }
      }
    }
  // Route profiles are stored slot by slot, so the begin of hypothesis q + 1 is the end of q.
  t.related_begin[t.routes.size()] = static_cast<std::uint32_t>(t.related.size());
}

double curvatureBound(const RouteProfile& r, double v, double s, const ActionParams& ap, double* at_s) {
  const std::size_t n = r.curve_s.size();
  std::size_t m = static_cast<std::size_t>(std::lower_bound(r.curve_s.begin(), r.curve_s.end(), s) - r.curve_s.begin());
  double bound = kInf;
  std::size_t arg = n;
  const auto consider = [&](std::size_t q) {
    const double b = reachSpeedAtDistance(v, r.curve_v[q], r.curve_s[q] - s, ap);
    if (b < bound) {
      bound = b;
      arg = q;
    }
  };
  const bool fast = r.curve_best.size() == n && n > 0 && r.curve_brake == ap.idm_brake_mps2;
  if (!fast) {
    for (; m < n; ++m) consider(m);
  } else {
    // Points within the first step take eq. 5's in-step branch, which depends on the speed: scan
    // them. Every point beyond 0.5 dT (v + max v_m) is on the quadratic branch: its minimum is the
    // suffix one.
    const double speed = v > 0.0 ? v : 0.0;
    const double window = 0.5 * ap.dt_s * (speed + r.curve_v_max);
    for (; m < n && !(r.curve_s[m] - s > window); ++m) consider(m);
    if (m < n) consider(r.curve_best[m]);
  }
  if (at_s != nullptr) *at_s = arg < n ? r.curve_s[arg] : std::nan("");
  return bound;
}

}  // namespace interplay::kernels
