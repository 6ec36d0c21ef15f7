#include "interplay/predict/mode_variants.hpp"

#include <algorithm>
#include <cmath>

namespace interplay {

namespace {

struct Path {
  std::vector<double> x, y, s;  // vertices: the start, then the mode's points
};

Path pathOf(const AgentMode& mode, const VariantStart& start) {
  Path p;
  p.x.push_back(start.x);
  p.y.push_back(start.y);
  p.s.push_back(0.0);
  for (const TrajectoryPoint& q : mode.points) {
    const double d = std::hypot(q.x - p.x.back(), q.y - p.y.back());
    p.x.push_back(q.x);
    p.y.push_back(q.y);
    p.s.push_back(p.s.back() + d);
  }
  return p;
}

// Position and heading at arc length s on the path; beyond its end straight on at the last heading.
void positionAt(const Path& p, double s, double fallback_heading, double& x, double& y, double& heading) {
  const std::size_t n = p.s.size();
  // The last segment with a length gives the heading for extrapolation.
  if (s >= p.s.back()) {
    heading = fallback_heading;
    for (std::size_t i = n - 1; i > 0; --i)
      if (p.s[i] - p.s[i - 1] > 1e-9) {
        heading = std::atan2(p.y[i] - p.y[i - 1], p.x[i] - p.x[i - 1]);
        break;
      }
    const double extra = s - p.s.back();
    x = p.x.back() + extra * std::cos(heading);
    y = p.y.back() + extra * std::sin(heading);
    return;
  }
  const auto it = std::upper_bound(p.s.begin(), p.s.end(), s);
  const std::size_t i = static_cast<std::size_t>(it - p.s.begin()) - 1;
  const double len = p.s[i + 1] - p.s[i];
  const double u = len > 0.0 ? (s - p.s[i]) / len : 0.0;
  x = p.x[i] + u * (p.x[i + 1] - p.x[i]);
  y = p.y[i] + u * (p.y[i + 1] - p.y[i]);
  heading = len > 1e-9 ? std::atan2(p.y[i + 1] - p.y[i], p.x[i + 1] - p.x[i]) : fallback_heading;
}

}  // namespace

AgentMode retimedMode(const AgentMode& mode, const VariantStart& start, double accel_offset) {
  AgentMode out = mode;
  if (mode.points.empty() || accel_offset == 0.0) return out;
  const Path path = pathOf(mode, start);
  double s_prev = 0.0;
  for (std::size_t k = 0; k < mode.points.size(); ++k) {
    const TrajectoryPoint& q = mode.points[k];
    const double t = q.t_s - start.t0_s;
    const double s = std::max(s_prev, path.s[k + 1] + 0.5 * accel_offset * t * t);
    s_prev = s;
    double x = 0.0, y = 0.0, heading = q.theta;
    positionAt(path, s, q.theta, x, y, heading);
    TrajectoryPoint& o = out.points[k];
    o.x = x;
    o.y = y;
    // Keep the rollout's heading where the variant is on the rollout's own points; the path's
    // heading elsewhere.
    o.theta = std::abs(s - path.s[k + 1]) < 1e-9 ? q.theta : heading;
    o.v = std::max(0.0, q.v + accel_offset * t);
  }
  return out;
}

std::vector<AgentMode> longitudinalVariants(const std::vector<AgentMode>& modes, const VariantStart& start,
                                            double start_rate_per_s, double spread_mps2) {
  std::vector<AgentMode> out;
  const bool standing = start.v < kStandingSpeed_mps;
  for (const AgentMode& mode : modes) {
    if (mode.points.empty()) {
      out.push_back(mode);
      continue;
    }
    if (standing && start_rate_per_s > 0.0) {
      const double horizon = mode.points.back().t_s - start.t0_s;
      const double p_wait = std::exp(-start_rate_per_s * horizon);
      AgentMode waits = mode;
      waits.variant = "waits";
      waits.probability = mode.probability * p_wait;
      for (TrajectoryPoint& q : waits.points) {
        q.x = start.x;
        q.y = start.y;
        q.theta = start.theta;
        q.v = 0.0;
      }
      AgentMode moves = mode;
      moves.variant = "nominal";
      moves.probability = mode.probability * (1.0 - p_wait);
      out.push_back(std::move(waits));
      out.push_back(std::move(moves));
      continue;
    }
    if (!standing && spread_mps2 > 0.0) {
      const double offset = std::sqrt(3.0) * spread_mps2;
      const double weights[3] = {2.0 / 3.0, 1.0 / 6.0, 1.0 / 6.0};
      const double offsets[3] = {0.0, -offset, offset};
      const char* names[3] = {"nominal", "slow", "fast"};
      for (int v = 0; v < 3; ++v) {
        AgentMode m = retimedMode(mode, start, offsets[v]);
        m.variant = names[v];
        m.probability = mode.probability * weights[v];
        for (std::size_t k = 0; k < m.points.size() && k < m.sigma_m.size(); ++k) {
          const double t = m.points[k].t_s - start.t0_s;
          const double extra = std::sqrt(1.0 / 3.0) * spread_mps2 * 0.5 * t * t;
          m.sigma_m[k] = std::sqrt(m.sigma_m[k] * m.sigma_m[k] + extra * extra);
        }
        out.push_back(std::move(m));
      }
      continue;
    }
    out.push_back(mode);
  }
  return out;
}

}  // namespace interplay
