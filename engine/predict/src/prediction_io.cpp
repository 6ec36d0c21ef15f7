#include "interplay/predict/prediction_io.hpp"

#include "interplay/error.hpp"
#include "interplay/predict/trajectory.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace interplay {

namespace {

using nlohmann::json;

json ordersJson(const std::vector<PassingOrder>& orders) {
  json a = json::array();
  for (const PassingOrder& o : orders) a.push_back({{"other", o.other}, {"passes", o.before ? "before" : "after"}});
  return a;
}

json pointsJson(const std::vector<TrajectoryPoint>& pts) {
  json a = json::array();
  for (const TrajectoryPoint& p : pts) a.push_back({p.t_s, p.x, p.y, p.theta, p.v});
  return a;
}

// One explanation as [influence, accel, bound, other or null, arc length or null].
json explanationJson(const std::vector<ActionExplanation>& ex) {
  json a = json::array();
  for (const ActionExplanation& e : ex) {
    json other = e.other ? json(*e.other) : json(nullptr);
    json at = std::isfinite(e.at_route_s_m) ? json(e.at_route_s_m) : json(nullptr);
    a.push_back({toString(e.influence), e.accel_mps2, e.bound_mps2, other, at});
  }
  return a;
}

}  // namespace

std::string intentionsToJson(double t_s, const std::vector<AgentIntention>& intentions,
                             const std::vector<Combination>& combinations, int indent) {
  json j;
  j["t_s"] = t_s;
  j["agents"] = json::array();
  for (const AgentIntention& it : intentions) {
    json a;
    a["id"] = it.id;
    a["on_map"] = it.on_map;
    a["mean_state"] = {{"x", it.mean_x}, {"y", it.mean_y}, {"theta", it.mean_theta}, {"v", it.mean_v}};
    a["routes"] = json::array();
    for (const RouteBelief& r : it.routes) a["routes"].push_back({{"lanes", r.lanes}, {"probability", r.probability}});
    a["maneuvers"] = json::array();
    for (const ManeuverBelief& m : it.maneuvers)
      a["maneuvers"].push_back({{"orders", ordersJson(m.orders)}, {"probability", m.probability}});
    a["influences"] = json::array();
    for (const InfluenceShare& f : it.influences)
      a["influences"].push_back({{"influence", toString(f.influence)}, {"share", f.share}, {"mean_accel_mps2", f.mean_accel_mps2}});
    j["agents"].push_back(std::move(a));
  }
  j["combinations"] = json::array();
  for (const Combination& c : combinations) {
    json parts = json::array();
    for (const Combination::Part& p : c.parts) parts.push_back({{"agent", p.agent}, {"route", p.route}, {"orders", ordersJson(p.orders)}});
    j["combinations"].push_back({{"probability", c.probability}, {"agents", parts}});
  }
  return j.dump(indent);
}

std::string predictionToJson(const ScenePrediction& p, int indent) {
  json j;
  j["model"] = p.model;
  j["t0_s"] = p.t0_s;
  j["dt_s"] = p.dt_s;
  j["horizon_s"] = p.horizon_s;
  j["combinations_total"] = p.combinations_total;
  j["pruned_probability"] = p.pruned_probability;
  j["point_fields"] = {"t_s", "x", "y", "theta", "v"};
  j["explanation_fields"] = {"influence", "accel_mps2", "bound_mps2", "other", "at_route_s_m"};
  j["agents"] = json::array();
  for (const AgentPrediction& a : p.agents) {
    json modes = json::array();
    for (const AgentMode& m : a.modes) {
      json mode = {{"probability", m.probability}, {"route", m.route}, {"orders", ordersJson(m.orders)},
                   {"left_map", m.left_map}, {"points", pointsJson(m.points)}, {"sigma_m", m.sigma_m}};
      if (!m.variant.empty()) mode["variant"] = m.variant;
      if (!m.explanation.empty()) mode["explanation"] = explanationJson(m.explanation);
      modes.push_back(std::move(mode));
    }
    json agent = {{"id", a.id}, {"modes", modes}};
    if (a.fallback) agent["fallback"] = "lane-cv";
    j["agents"].push_back(std::move(agent));
  }
  j["combinations"] = json::array();
  for (const SceneMode& c : p.combinations) {
    json agents = json::array();
    for (std::size_t q = 0; q < c.agents.size(); ++q)
      agents.push_back({{"id", c.agents[q]}, {"left_map", c.left_map[q] != 0}, {"points", pointsJson(c.trajectories[q])}});
    j["combinations"].push_back({{"probability", c.probability}, {"agents", agents}});
  }
  return j.dump(indent);
}

std::string interpretCsvHeader() {
  std::string h = "case_id,track_id,frame_id,timestamp_ms";
  for (int m = 1; m <= 6; ++m) h += ",x" + std::to_string(m) + ",y" + std::to_string(m);
  return h;
}

void writeInterpretCsv(std::ostream& out, const ScenePrediction& p, const InterpretCase& c) {
  if (!(c.frame_period_s > 0.0)) throw InputError("INTERPRET CSV: frame period must be positive");
  const double last = static_cast<double>(c.frames) * c.frame_period_s;
  if (last > p.horizon_s + 1e-6)
    throw InputError("INTERPRET CSV: " + std::to_string(c.frames) + " frames of " + std::to_string(c.frame_period_s) +
                     " s reach beyond the prediction horizon of " + std::to_string(p.horizon_s) + " s");
  char buf[64];
  for (const AgentPrediction& a : p.agents) {
    if (a.modes.empty()) continue;
    std::vector<const AgentMode*> modes;
    for (const AgentMode& m : a.modes) modes.push_back(&m);
    std::stable_sort(modes.begin(), modes.end(), [](const AgentMode* x, const AgentMode* y) { return x->probability > y->probability; });
    for (std::size_t k = 1; k <= c.frames; ++k) {
      const double dt = static_cast<double>(k) * c.frame_period_s;
      out << c.case_id << ',' << a.id << ',' << c.frame_id_t0 + static_cast<std::int64_t>(k) << ','
          << c.timestamp_ms_t0 + static_cast<std::int64_t>(std::llround(dt * 1000.0));
      for (std::size_t m = 0; m < 6; ++m) {
        const AgentMode& mode = *modes[m < modes.size() ? m : 0];
        auto pos = positionAt(mode.points, p.t0_s + dt);
        // Frames between t0 and the first predicted step: extend the first segment backwards.
        if (!pos && mode.points.size() >= 2 && p.t0_s + dt < mode.points[0].t_s) {
          const TrajectoryPoint& p0 = mode.points[0];
          const TrajectoryPoint& p1 = mode.points[1];
          const double u = (p.t0_s + dt - p0.t_s) / (p1.t_s - p0.t_s);
          pos = Vec2(p0.x + u * (p1.x - p0.x), p0.y + u * (p1.y - p0.y));
        }
        if (!pos) throw InputError("INTERPRET CSV: agent " + std::to_string(a.id) + " has a mode without a point at t0 + " + std::to_string(dt) + " s");
        std::snprintf(buf, sizeof buf, ",%.3f,%.3f", pos->x(), pos->y());
        out << buf;
      }
      out << '\n';
    }
  }
}

}  // namespace interplay
