// lane-cv: the map-based baseline that users of Autoware's map_based_prediction would pick. Every
// lane the agent matches gets the likelihood 1 / (d^2 / sigma_d^2 + dpsi^2 / sigma_psi^2) of its
// lateral offset d and heading difference dpsi; every route hypothesis from that lane (the route
// search of the scene models) gets the lane's likelihood, and the likelihoods of all routes are
// normalised to probabilities. Along each route the agent keeps its speed, and its lateral offset
// decays to the centreline on a quintic in Frenet coordinates.

#include "interplay/predict/baselines.hpp"

#include "interplay/core/geometry.hpp"
#include "interplay/error.hpp"
#include "interplay/filter/scene_filter.hpp"
#include "interplay/routing/route_search.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace interplay {

namespace {

// The CV filter's errors, in lane-cv's name ("cv predict: ..." becomes "lane-cv predict: ...").
[[noreturn]] void rethrowAsLaneCv(const InputError& e) {
  std::string what = e.what();
  if (what.rfind("cv ", 0) == 0) what = "lane-cv" + what.substr(2);
  throw InputError(what);
}

// Autoware's floor on the squared Mahalanobis distance, so that a pose exactly on a centreline
// does not get an infinite likelihood.
constexpr double kMinSquaredDistance = 1e-6;
// Same slack as the scene filter and the EKF baselines, so all drop an agent at the same update.
constexpr double kTimeoutSlack_s = 1e-9;
// Road beyond the horizon's distance that the extended route must hold.
constexpr double kExtraLength_m = 5.0;

// Quintic d(t) on [0, T] with d(0) = d0, d'(0) = r0, d''(0) = 0 and d = d' = d'' = 0 at T
// (Werling et al.'s lateral polynomial, as in Autoware's path generator).
struct LateralQuintic {
  double c0 = 0.0, c1 = 0.0, c3 = 0.0, c4 = 0.0, c5 = 0.0, T = 0.0;

  LateralQuintic(double d0, double r0, double T_s) : c0(d0), c1(r0), T(T_s) {
    const double T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
    c3 = -(10.0 * d0 + 6.0 * r0 * T) / T3;
    c4 = (15.0 * d0 + 8.0 * r0 * T) / T4;
    c5 = -(6.0 * d0 + 3.0 * r0 * T) / T5;
  }
  double value(double t) const {
    if (t >= T) return 0.0;
    return c0 + t * (c1 + t * t * (c3 + t * (c4 + t * c5)));
  }
  double rate(double t) const {
    if (t >= T) return 0.0;
    return c1 + t * t * (3.0 * c3 + t * (4.0 * c4 + t * 5.0 * c5));
  }
};

class LaneCv final : public Predictor {
  struct Agent {
    Measurement last;
    double t_s = 0.0;  // time of the last measurement
  };

 public:
  LaneCv(std::shared_ptr<const Map> map, const LaneCvConfig& config, const BaselineConfig& baseline)
      : map_(std::move(map)), cfg_(config), baseline_(baseline),
        cv_(makeBaseline(BaselineModel::ConstantVelocity, baseline)) {}

  std::string name() const override { return "lane-cv"; }

  void update(double t_s, std::span<const Measurement> measurements) override {
    // The CV filter validates first and throws before anything changes, here as there.
    try {
      cv_->update(t_s, measurements);
    } catch (const InputError& e) {
      rethrowAsLaneCv(e);
    }
    std::erase_if(agents_, [&](const Agent& a) { return t_s - a.t_s > baseline_.agent_timeout_s + kTimeoutSlack_s; });
    for (const Measurement& m : measurements) {
      Agent* a = find(m.id);
      if (a == nullptr) {
        agents_.push_back({m, t_s});
      } else {
        a->last = m;
        a->t_s = t_s;
      }
    }
  }

  void remove(AgentId id) override {
    try {
      cv_->remove(id);
    } catch (const InputError&) {
      throw InputError("lane-cv: remove: agent " + std::to_string(id) + " is not tracked");
    }
    std::erase_if(agents_, [&](const Agent& a) { return a.last.id == id; });
  }

  ScenePrediction predict(const PredictOptions& options) const override {
    ScenePrediction cv;
    try {
      cv = cv_->predict(options);  // the same checks of the options, and every agent's spread
    } catch (const InputError& e) {
      rethrowAsLaneCv(e);
    }
    ScenePrediction out;
    out.model = name();
    out.t0_s = cv.t0_s;
    out.dt_s = cv.dt_s;
    out.horizon_s = cv.horizon_s;
    SceneMode joint;  // the agents' most probable modes together
    joint.probability = 1.0;
    double total = 1.0;
    for (AgentPrediction& cv_agent : cv.agents) {
      const Agent* a = find(cv_agent.id);
      if (a == nullptr) throw InputError("lane-cv predict: agent " + std::to_string(cv_agent.id) + " is not tracked");
      AgentPrediction ap = predictAgent(*a, cv_agent, out.t0_s, out.dt_s);
      total = std::min(total * static_cast<double>(ap.modes.size()), 1e18);
      joint.probability *= ap.modes.front().probability;
      joint.agents.push_back(ap.id);
      joint.trajectories.push_back(ap.modes.front().points);
      joint.left_map.push_back(ap.modes.front().left_map ? 1 : 0);
      out.agents.push_back(std::move(ap));
    }
    out.combinations_total = static_cast<std::size_t>(total);
    out.pruned_probability = 1.0 - joint.probability;
    out.combinations.push_back(std::move(joint));
    return out;
  }

 private:
  const Agent* find(AgentId id) const {
    for (const Agent& a : agents_)
      if (a.last.id == id) return &a;
    return nullptr;
  }
  Agent* find(AgentId id) {
    for (Agent& a : agents_)
      if (a.last.id == id) return &a;
    return nullptr;
  }

  AgentPrediction predictAgent(const Agent& a, AgentPrediction& cv_agent, double t0, double dt) const {
    const Measurement& m = a.last;
    AgentMode& cv_mode = cv_agent.modes.front();
    const std::size_t H = cv_mode.points.size();
    AgentPrediction ap;
    ap.id = m.id;

    std::vector<LaneMatch> matches;
    if (m.v >= cfg_.min_speed_mps) matches = matchLanes(*map_, Vec2(m.x, m.y), m.theta, cfg_.match);
    if (matches.empty()) {
      // Off the lanes, or too slow for a lane to say where it goes: CV's own mode; off the lanes
      // is flagged as left_map.
      cv_mode.left_map = m.v >= cfg_.min_speed_mps;
      ap.modes.push_back(std::move(cv_mode));
      return ap;
    }

    const double travel_m = m.v * (t0 + static_cast<double>(H) * dt - a.t_s);
    RouteSearchOptions search;
    search.horizon_m = cfg_.route_horizon_m;
    double weight_sum = 0.0;
    for (const LaneMatch& match : matches) {
      const double d = match.lateral_m / cfg_.sigma_lateral_m, psi = match.heading_error_rad / cfg_.sigma_heading_rad;
      const double likelihood = 1.0 / std::max(d * d + psi * psi, kMinSquaredDistance);
      for (const Route& route : searchRoutes(*map_, match.lane, match.s_m, search).routes) {
        AgentMode mode = rollout(route, match, m, a.t_s, t0, dt, H, travel_m);
        mode.probability = likelihood;
        mode.sigma_m = cv_mode.sigma_m;
        weight_sum += likelihood;
        ap.modes.push_back(std::move(mode));
      }
    }
    if (ap.modes.empty()) {  // a lane without any route ahead cannot happen on a loaded map; be safe
      ap.modes.push_back(std::move(cv_mode));
      return ap;
    }
    for (AgentMode& mode : ap.modes) mode.probability /= weight_sum;
    std::stable_sort(ap.modes.begin(), ap.modes.end(),
                     [](const AgentMode& l, const AgentMode& r) { return l.probability > r.probability; });
    return ap;
  }

  // Constant speed along the route, the lateral offset decaying to the centreline; past the end of
  // the (extended) route straight on along its last heading, flagged as left_map.
  AgentMode rollout(const Route& route, const LaneMatch& match, const Measurement& m, double t_meas, double t0,
                    double dt, std::size_t H, double travel_m) const {
    AgentMode mode;
    for (LaneIndex lane : route.lanes) mode.route.push_back(map_->lane(lane).id);
    const Route road = extendRoute(*map_, route, route.start_s_m + travel_m + kExtraLength_m);
    const Polyline& path = road.path;
    const double v_along = m.v * std::cos(match.heading_error_rad);
    const LateralQuintic lateral(match.lateral_m, m.v * std::sin(match.heading_error_rad), cfg_.lateral_decay_s);
    mode.points.reserve(H);
    for (std::size_t k = 1; k <= H; ++k) {
      const double t = t0 + static_cast<double>(k) * dt, tau = t - t_meas;
      const double s = route.start_s_m + v_along * tau, d = lateral.value(tau);
      const double beyond = s - path.length();
      const double h = path.headingAt(std::min(s, path.length()));
      const Vec2 along(std::cos(h), std::sin(h)), normal(-std::sin(h), std::cos(h));
      Vec2 p = path.pointAt(s) + d * normal;
      if (beyond > 0.0) {
        p += beyond * along;
        mode.left_map = true;
      }
      const double rate = lateral.rate(tau);
      mode.points.push_back({t, p.x(), p.y(), wrapAngle(h + std::atan2(rate, v_along)), std::hypot(v_along, rate)});
    }
    return mode;
  }

  std::shared_ptr<const Map> map_;
  LaneCvConfig cfg_;
  BaselineConfig baseline_;
  std::unique_ptr<Predictor> cv_;
  std::vector<Agent> agents_;  // in order of first appearance, as in the CV filter
};

void check(bool ok, const char* field, double value, const char* what) {
  if (!ok)
    throw InputError(std::string("LaneCvConfig: ") + field + " must be " + what + " (got " + std::to_string(value) +
                     ")");
}

}  // namespace

std::unique_ptr<Predictor> makeLaneCv(std::shared_ptr<const Map> map, const LaneCvConfig& config,
                                      const BaselineConfig& baseline) {
  if (!map) throw InputError("makeLaneCv: no map");
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  check(positive(config.sigma_lateral_m), "sigma_lateral_m", config.sigma_lateral_m, "positive and finite");
  check(positive(config.sigma_heading_rad), "sigma_heading_rad", config.sigma_heading_rad, "positive and finite");
  check(positive(config.lateral_decay_s), "lateral_decay_s", config.lateral_decay_s, "positive and finite");
  check(positive(config.route_horizon_m), "route_horizon_m", config.route_horizon_m, "positive and finite");
  check(std::isfinite(config.min_speed_mps) && config.min_speed_mps >= 0.0, "min_speed_mps", config.min_speed_mps,
        "non-negative and finite");
  return std::make_unique<LaneCv>(std::move(map), config, baseline);
}

}  // namespace interplay
