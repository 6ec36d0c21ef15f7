#pragma once
// Scripted ground truth for filter tests: agents driving along known routes with a given arc
// length over time, measured exactly (the filter's own noise model does the rest).

#include "interplay/filter/scene_filter.hpp"
#include "interplay/routing/route.hpp"

#include <functional>
#include <vector>

namespace interplay::test {

/// One scripted agent: route, arc length s(t) along it (from the route's start), active interval.
struct ScriptedAgent {
  AgentId id = 0;
  Route route;
  std::function<double(double)> s_of_t;
  double t_begin = 0.0, t_end = 1e9;
};

/// Arc length of a drive at constant speed v from s0 that brakes at `decel` to stand at s_stop
/// (if it is ahead) until t_go, then accelerates at `accel` back to v.
inline std::function<double(double)> driveStopGo(double s0, double v, double s_stop, double t_go, double accel,
                                                 double decel = 2.0) {
  return [=](double t) {
    const double d_brake = v * v / (2.0 * decel);
    const double t_brake_start = (s_stop - d_brake - s0) / v;
    if (t <= t_brake_start) return s0 + v * t;
    const double tb = v / decel;
    if (t <= t_brake_start + tb) {
      const double u = t - t_brake_start;
      return s_stop - d_brake + v * u - 0.5 * decel * u * u;
    }
    if (t <= t_go) return s_stop;
    const double tau = t - t_go, t_acc = v / accel;
    if (tau <= t_acc) return s_stop + 0.5 * accel * tau * tau;
    return s_stop + 0.5 * accel * t_acc * t_acc + v * (tau - t_acc);
  };
}

/// Measurements of all active agents at time t (position and heading on the path, speed by
/// central difference).
inline std::vector<Measurement> measure(const std::vector<ScriptedAgent>& agents, double t) {
  std::vector<Measurement> out;
  for (const ScriptedAgent& a : agents) {
    if (t < a.t_begin || t > a.t_end) continue;
    const double s = a.s_of_t(t);
    const Vec2 p = a.route.path.pointAt(s);
    const double h = 0.05;
    const double v = std::max(0.0, (a.s_of_t(t + h) - a.s_of_t(std::max(a.t_begin, t - h))) / (t + h - std::max(a.t_begin, t - h)));
    Measurement m;
    m.id = a.id;
    m.x = p.x();
    m.y = p.y();
    m.theta = a.route.path.headingAt(s);
    m.v = v;
    out.push_back(m);
  }
  return out;
}

/// Probability of the agent's route hypotheses that pass through the given lane.
inline double routeProbabilityVia(const SceneFilter& f, AgentId id, LaneId lane) {
  for (const AgentIntention& it : f.intentions()) {
    if (it.id != id) continue;
    double p = 0.0;
    for (const RouteBelief& r : it.routes)
      for (LaneId l : r.lanes)
        if (l == lane) {
          p += r.probability;
          break;
        }
    return p;
  }
  return 0.0;
}

}  // namespace interplay::test
