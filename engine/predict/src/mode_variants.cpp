#include "interplay/predict/mode_variants.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <stdexcept>
#include <string>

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

// A quantizer from its upper levels (ascending, > 0) and their masses: levels -l..., 0, +l...;
// names ascending, all 2 h + 1 of them.
SpeedQuantizer symmetricQuantizer(std::initializer_list<double> upper, std::initializer_list<double> upper_masses,
                                  std::initializer_list<const char*> names) {
  SpeedQuantizer q;
  const std::size_t h = upper.size();
  q.count = static_cast<unsigned>(2 * h + 1);
  double outer = 0.0, between = 0.0;
  for (std::size_t i = 0; i < h; ++i) {
    const double l = upper.begin()[i], m = upper_masses.begin()[i];
    q.levels[h + 1 + i] = l;
    q.levels[h - 1 - i] = -l;
    q.masses[h + 1 + i] = m;
    q.masses[h - 1 - i] = m;
    outer += 2.0 * m;
    between += 2.0 * m * l * l;
  }
  q.levels[h] = 0.0;
  q.masses[h] = 1.0 - outer;
  for (std::size_t i = 0; i < names.size() && i < q.names.size(); ++i) q.names[i] = names.begin()[i];
  q.within_variance = 1.0 - between;
  return q;
}

}  // namespace

const SpeedQuantizer& speedQuantizer(unsigned count) {
  // Lloyd-Max quantizers of N(0, 1), iterated to convergence in double precision (the centroid
  // and midpoint conditions hold to 1e-15; tests/predict/test_mode_variants.cpp checks them).
  // Symmetric by construction: the upper half mirrors the lower, the middle mass is what is left.
  static const SpeedQuantizer q3 = symmetricQuantizer({1.2240063619249617}, {0.27026782648771586},
                                                      {"slow", "nominal", "fast"});
  static const SpeedQuantizer q5 = symmetricQuantizer({0.76456757116981944, 1.7241474071611513},
                                                      {0.24444142947923606, 0.10668401065264813},
                                                      {"slower", "slow", "nominal", "fast", "faster"});
  static const SpeedQuantizer q7 =
      symmetricQuantizer({0.56057688827380692, 1.188146953068872, 2.0333691813001709},
                         {0.19866751394746374, 0.13734436199545749, 0.053616231985091717},
                         {"slowest", "slower", "slow", "nominal", "fast", "faster", "fastest"});
  switch (count) {
    case 3: return q3;
    case 5: return q5;
    case 7: return q7;
    default:
      throw std::invalid_argument("speedQuantizer: " + std::to_string(count) +
                                  " speed variants; the counts are 3, 5 and 7");
  }
}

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

namespace {

bool withinAtEveryPoint(const AgentMode& a, const AgentMode& b, double distance_m) {
  if (a.points.size() != b.points.size()) return false;
  for (std::size_t k = 0; k < a.points.size(); ++k) {
    const TrajectoryPoint& p = a.points[k];
    const TrajectoryPoint& q = b.points[k];
    if (p.t_s != q.t_s || std::hypot(p.x - q.x, p.y - q.y) > distance_m) return false;
  }
  return true;
}

}  // namespace

std::vector<AgentMode> mergeCloseModes(const std::vector<AgentMode>& modes, double distance_m) {
  if (!(distance_m > 0.0) || modes.size() < 2) return modes;
  std::vector<std::size_t> order(modes.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return modes[a].probability > modes[b].probability; });
  // Groups of members, each led by its most probable member (the first).
  std::vector<std::vector<std::size_t>> groups;
  for (const std::size_t i : order) {
    bool joined = false;
    for (auto& g : groups)
      if (modes[g.front()].route == modes[i].route && withinAtEveryPoint(modes[g.front()], modes[i], distance_m)) {
        g.push_back(i);
        joined = true;
        break;
      }
    if (!joined) groups.push_back({i});
  }
  std::vector<AgentMode> out;
  for (const auto& g : groups) {
    AgentMode m = modes[g.front()];
    if (g.size() > 1) {
      double W = 0.0;
      for (const std::size_t i : g) W += modes[i].probability;
      const bool weighted = W > 0.0;
      const auto weight = [&](std::size_t i) { return weighted ? modes[i].probability / W : 1.0 / static_cast<double>(g.size()); };
      for (std::size_t k = 0; k < m.points.size(); ++k) {
        double x = 0.0, y = 0.0, c = 0.0, sn = 0.0, v = 0.0, s2 = 0.0;
        for (const std::size_t i : g) {
          const TrajectoryPoint& p = modes[i].points[k];
          const double w = weight(i);
          const double sigma = k < modes[i].sigma_m.size() ? modes[i].sigma_m[k] : 0.0;
          x += w * p.x;
          y += w * p.y;
          c += w * std::cos(p.theta);
          sn += w * std::sin(p.theta);
          v += w * p.v;
          s2 += w * (sigma * sigma + 0.5 * (p.x * p.x + p.y * p.y));
        }
        m.points[k].x = x;
        m.points[k].y = y;
        m.points[k].theta = std::atan2(sn, c);
        m.points[k].v = v;
        // E[sigma^2 + |p|^2 / 2] - |mean|^2 / 2, as for the combinations merged into a mode.
        if (k < m.sigma_m.size()) m.sigma_m[k] = std::sqrt(std::max(0.0, s2 - 0.5 * (x * x + y * y)));
      }
      m.probability = W;
    }
    out.push_back(std::move(m));
  }
  return out;
}

std::vector<AgentMode> longitudinalVariants(const std::vector<AgentMode>& modes, const VariantStart& start,
                                            double start_rate_per_s, double spread_mps2,
                                            unsigned speed_variants) {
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
      const SpeedQuantizer& quant = speedQuantizer(speed_variants);
      const double extra_per_t2 = std::sqrt(quant.within_variance) * spread_mps2 * 0.5;
      const std::size_t first = out.size();
      for (unsigned v = 0; v < quant.count; ++v) {
        AgentMode m = retimedMode(mode, start, quant.levels[v] * spread_mps2);
        m.variant = quant.names[v];
        m.probability = mode.probability * quant.masses[v];
        for (std::size_t k = 0; k < m.points.size() && k < m.sigma_m.size(); ++k) {
          const double t = m.points[k].t_s - start.t0_s;
          const double extra = extra_per_t2 * t * t;
          m.sigma_m[k] = std::sqrt(m.sigma_m[k] * m.sigma_m[k] + extra * extra);
        }
        out.push_back(std::move(m));
      }
      // Most probable first within the mode (nominal, then the inner pairs slow before fast).
      std::stable_sort(out.begin() + static_cast<std::ptrdiff_t>(first), out.end(),
                       [](const AgentMode& a, const AgentMode& b) { return a.probability > b.probability; });
      continue;
    }
    out.push_back(mode);
  }
  return out;
}

}  // namespace interplay
