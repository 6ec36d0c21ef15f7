// The map- and interaction-free baselines of the paper's evaluation (SPEC "The model", Baselines):
// constant velocity (CV) and constant turn rate and velocity (CTRV). Each agent has its own
// extended Kalman filter; a prediction is the filter's noise-free mean rolled forward, one mode with
// probability 1, with the covariance propagated alongside as the growing spread.

#include "interplay/predict/baselines.hpp"

#include "interplay/core/geometry.hpp"
#include "interplay/error.hpp"
#include "interplay/filter/scene_filter.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <cstddef>
#include <string>
#include <unordered_set>
#include <utility>
#include <vector>

namespace interplay {

namespace {

// Below this turn rate the CTRV arc formula divides by almost zero; the straight line is then the
// exact limit to well under a micrometre per step.
constexpr double kStraightYawRate_rps = 1e-4;
// A freshly seen agent's turn rate is unknown: a generous prior lets the first few measurements
// settle it (0.5 rad/s covers every road turn).
constexpr double kInitialYawRateSigma_rps = 0.5;
// Horizons are given in seconds; this much slack absorbs decimal round-off such as 10 / 0.2.
constexpr double kHorizonTolerance_s = 1e-6;
// A horizon this long is a caller's mistake, not a prediction (and would allocate without bound).
constexpr std::size_t kMaxHorizonSteps = 1000000;
// Same slack as the scene filter, so both drop an agent at the same update.
constexpr double kTimeoutSlack_s = 1e-9;

std::string idText(AgentId id) { return "agent " + std::to_string(id); }

using Vec4 = Eigen::Matrix<double, 4, 1>;
using Mat4 = Eigen::Matrix<double, 4, 4>;

// ---- motion models ---------------------------------------------------------------------------
// A model supplies the state layout, initialisation from one measurement, the (linearised)
// transition with its process noise, and the measurement function. The EKF below is generic.

// CV: state [x, y, vx, vy]; white-noise acceleration on each axis.
struct ConstantVelocity {
  static constexpr int kN = 4;
  using State = Eigen::Matrix<double, kN, 1>;
  using Cov = Eigen::Matrix<double, kN, kN>;
  using MeasJacobian = Eigen::Matrix<double, 4, kN>;
  static constexpr const char* kName = "cv";

  // The measured heading and speed become a velocity vector, so the filter stays linear.
  static Vec4 measurement(const Measurement& m) {
    return Vec4(m.x, m.y, m.v * std::cos(m.theta), m.v * std::sin(m.theta));
  }

  // The exact covariance of v (cos theta, sin theta) is sigma_v^2 along the heading and
  // v^2 sigma_theta^2 across it. The diagonal approximation sigma_v^2 on both vx and vy keeps R
  // independent of the state and of the heading noise, which CV's config does not model
  // (meas_sigma_theta_rad is CTRV's); at the speeds of interest v sigma_theta is of the same order.
  static Mat4 measurementNoise(const BaselineConfig& c) {
    const double pxy = c.meas_sigma_xy_m * c.meas_sigma_xy_m, pv = c.meas_sigma_v_mps * c.meas_sigma_v_mps;
    return Vec4(pxy, pxy, pv, pv).asDiagonal();
  }

  static MeasJacobian measurementJacobian() { return MeasJacobian::Identity(); }

  static Vec4 residual(const Vec4& z, const State& x) { return z - x; }

  static void initialise(const Measurement& m, const BaselineConfig& c, State& x, Cov& P) {
    x = measurement(m);
    P = measurementNoise(c);
  }

  // Piecewise-constant white acceleration over dt: Q = sigma_a^2 G G^T per axis with
  // G = [dt^2 / 2, dt]. Composing two steps reproduces the mean exactly.
  static void propagate(State& x, Cov& P, double dt, const BaselineConfig& c) {
    Cov F = Cov::Identity();
    F(0, 2) = dt;
    F(1, 3) = dt;
    x = F * x;
    const double q = c.accel_noise_mps2 * c.accel_noise_mps2;
    const double q_pp = 0.25 * dt * dt * dt * dt * q, q_pv = 0.5 * dt * dt * dt * q, q_vv = dt * dt * q;
    Cov Q = Cov::Zero();
    Q(0, 0) = Q(1, 1) = q_pp;
    Q(0, 2) = Q(2, 0) = Q(1, 3) = Q(3, 1) = q_pv;
    Q(2, 2) = Q(3, 3) = q_vv;
    P = F * P * F.transpose() + Q;
  }

  static void normalise(State&) {}

  static TrajectoryPoint point(const State& x, double t_s) {
    return {t_s, x(0), x(1), std::atan2(x(3), x(2)), std::hypot(x(2), x(3))};
  }
};

// CTRV: state [x, y, theta, v, omega]; white-noise longitudinal and yaw acceleration.
struct ConstantTurnRate {
  static constexpr int kN = 5;
  using State = Eigen::Matrix<double, kN, 1>;
  using Cov = Eigen::Matrix<double, kN, kN>;
  using MeasJacobian = Eigen::Matrix<double, 4, kN>;
  static constexpr const char* kName = "ctrv";

  static Vec4 measurement(const Measurement& m) { return Vec4(m.x, m.y, m.theta, m.v); }

  static Mat4 measurementNoise(const BaselineConfig& c) {
    const double pxy = c.meas_sigma_xy_m * c.meas_sigma_xy_m;
    return Vec4(pxy, pxy, c.meas_sigma_theta_rad * c.meas_sigma_theta_rad, c.meas_sigma_v_mps * c.meas_sigma_v_mps)
        .asDiagonal();
  }

  static MeasJacobian measurementJacobian() { return MeasJacobian::Identity(); }

  // Headings are angles: a measured 179 deg against a state of -179 deg is 2 deg off, not 358.
  static Vec4 residual(const Vec4& z, const State& x) {
    Vec4 r = z - x.head<4>();
    r(2) = wrapAngle(r(2));
    return r;
  }

  static void initialise(const Measurement& m, const BaselineConfig& c, State& x, Cov& P) {
    x << m.x, m.y, wrapAngle(m.theta), m.v, 0.0;
    P = Cov::Zero();
    P.topLeftCorner<4, 4>() = measurementNoise(c);
    P(4, 4) = kInitialYawRateSigma_rps * kInitialYawRateSigma_rps;
  }

  static void propagate(State& x, Cov& P, double dt, const BaselineConfig& c) {
    const double th = x(2), v = x(3), w = x(4);
    const double s0 = std::sin(th), c0 = std::cos(th);
    Cov F = Cov::Identity();
    if (std::abs(w) > kStraightYawRate_rps) {
      const double th1 = th + w * dt, s1 = std::sin(th1), c1 = std::cos(th1);
      x(0) += v / w * (s1 - s0);
      x(1) += v / w * (c0 - c1);
      F(0, 2) = v / w * (c1 - c0);
      F(0, 3) = (s1 - s0) / w;
      F(0, 4) = v * dt * c1 / w - v * (s1 - s0) / (w * w);
      F(1, 2) = v / w * (s1 - s0);
      F(1, 3) = (c0 - c1) / w;
      F(1, 4) = v * dt * s1 / w - v * (c0 - c1) / (w * w);
    } else {
      x(0) += v * c0 * dt;
      x(1) += v * s0 * dt;
      F(0, 2) = -v * s0 * dt;
      F(0, 3) = c0 * dt;
      F(1, 2) = v * c0 * dt;
      F(1, 3) = s0 * dt;
      // The omega -> 0 limit of the arc's derivative, not 0: a straight-driving agent must still be
      // able to learn a turn rate from its position residuals.
      F(0, 4) = -0.5 * v * dt * dt * s0;
      F(1, 4) = 0.5 * v * dt * dt * c0;
    }
    x(2) = wrapAngle(th + w * dt);
    F(2, 4) = dt;

    // Noise [a, alpha] (longitudinal and yaw acceleration) enters through the usual Gamma matrix,
    // evaluated at the heading at the start of the step.
    Eigen::Matrix<double, kN, 2> G = Eigen::Matrix<double, kN, 2>::Zero();
    G(0, 0) = 0.5 * dt * dt * c0;
    G(1, 0) = 0.5 * dt * dt * s0;
    G(3, 0) = dt;
    G(2, 1) = 0.5 * dt * dt;
    G(4, 1) = dt;
    const Eigen::Vector2d q(c.accel_noise_mps2 * c.accel_noise_mps2, c.yaw_accel_noise_rps2 * c.yaw_accel_noise_rps2);
    P = F * P * F.transpose() + G * q.asDiagonal() * G.transpose();
  }

  static void normalise(State& x) { x(2) = wrapAngle(x(2)); }

  static TrajectoryPoint point(const State& x, double t_s) { return {t_s, x(0), x(1), x(2), x(3)}; }
};

// ---- the generic per-agent EKF predictor -------------------------------------------------------

template <class Model>
class EkfBaseline final : public Predictor {
  using State = typename Model::State;
  using Cov = typename Model::Cov;

  struct Track {
    AgentId id = 0;
    double t_s = 0.0;  // time of the agent's last measurement; x and P hold the posterior then
    State x;
    Cov P;
  };

 public:
  explicit EkfBaseline(const BaselineConfig& config) : cfg_(config), R_(Model::measurementNoise(config)) {}

  std::string name() const override { return Model::kName; }

  void update(double t_s, std::span<const Measurement> measurements) override {
    validate(t_s, measurements);  // throws before anything changes

    // Agents unmeasured for too long leave the scene (like the scene filter: before this update's
    // measurements, so an agent returning after the timeout starts afresh).
    std::erase_if(tracks_, [&](const Track& tr) { return t_s - tr.t_s > cfg_.agent_timeout_s + kTimeoutSlack_s; });

    for (const Measurement& m : measurements) {
      Track* tr = find(m.id);
      if (tr == nullptr) {
        Track fresh;
        fresh.id = m.id;
        fresh.t_s = t_s;
        Model::initialise(m, cfg_, fresh.x, fresh.P);
        tracks_.push_back(std::move(fresh));
        continue;
      }
      // The EKF predicts over the actual elapsed time: baselines accept any increasing times.
      Model::propagate(tr->x, tr->P, t_s - tr->t_s, cfg_);
      correct(*tr, m);
      tr->t_s = t_s;
    }
    t_last_ = t_s;
    initialised_ = true;
  }

  void remove(AgentId id) override {
    if (std::erase_if(tracks_, [&](const Track& tr) { return tr.id == id; }) == 0)
      throw InputError(std::string(Model::kName) + ": remove: " + idText(id) + " is not tracked");
  }

  ScenePrediction predict(const PredictOptions& options) const override {
    const std::string who = std::string(Model::kName) + " predict: ";
    if (!initialised_) throw InputError(who + "no update yet; call update() with measurements first");
    if (options.ego)
      throw InputError(who + "conditioning on an ego plan (" + idText(*options.ego) +
                       ") is not supported: the baselines predict every agent independently");
    const double dt = cfg_.dt_s;
    const double steps = options.horizon_s / dt;
    if (!std::isfinite(options.horizon_s) || !(options.horizon_s > 0.0))
      throw InputError(who + "horizon " + std::to_string(options.horizon_s) + " s must be positive and finite");
    if (std::abs(steps - std::round(steps)) * dt > kHorizonTolerance_s || std::round(steps) < 1.0)
      throw InputError(who + "horizon " + std::to_string(options.horizon_s) + " s is not a whole multiple of dt_s = " +
                       std::to_string(dt) + " s");
    if (steps > static_cast<double>(kMaxHorizonSteps))
      throw InputError(who + "horizon " + std::to_string(options.horizon_s) + " s is more than " +
                       std::to_string(kMaxHorizonSteps) + " steps");
    const auto H = static_cast<std::size_t>(std::round(steps));

    ScenePrediction out;
    out.model = Model::kName;
    out.t0_s = t_last_;
    out.dt_s = dt;
    out.horizon_s = static_cast<double>(H) * dt;
    out.combinations_total = 1;
    out.pruned_probability = 0.0;
    SceneMode scene;
    scene.probability = 1.0;
    for (const Track& tr : tracks_) {
      State x = tr.x;
      Cov P = tr.P;
      // An agent measured before t0 first catches up with the scene's time.
      if (t_last_ > tr.t_s) Model::propagate(x, P, t_last_ - tr.t_s, cfg_);
      AgentMode mode;
      mode.probability = 1.0;
      mode.points.reserve(H);
      mode.sigma_m.reserve(H);
      for (std::size_t k = 1; k <= H; ++k) {
        Model::propagate(x, P, dt, cfg_);
        // Times from t0 + k dt rather than summed steps, so they match every other model's grid.
        mode.points.push_back(Model::point(x, t_last_ + static_cast<double>(k) * dt));
        mode.sigma_m.push_back(std::sqrt(0.5 * (P(0, 0) + P(1, 1))));
      }
      scene.agents.push_back(tr.id);
      scene.trajectories.push_back(mode.points);
      scene.left_map.push_back(0);
      AgentPrediction ap;
      ap.id = tr.id;
      ap.modes.push_back(std::move(mode));
      out.agents.push_back(std::move(ap));
    }
    out.combinations.push_back(std::move(scene));
    return out;
  }

 private:
  Track* find(AgentId id) {
    for (Track& tr : tracks_)
      if (tr.id == id) return &tr;
    return nullptr;
  }

  // Same checks and wording as SceneFilter::update, except that times need not be multiples of dt.
  void validate(double t_s, std::span<const Measurement> ms) const {
    const std::string prefix = std::string(Model::kName) + " update: ";
    if (!std::isfinite(t_s)) throw InputError(prefix + "time is not finite");
    checkMeasurements(ms, t_s, prefix);
    if (initialised_ && !(t_s > t_last_))
      throw InputError(prefix + "time " + std::to_string(t_s) + " s does not increase (last update at " +
                       std::to_string(t_last_) + " s)");
  }

  // EKF measurement update with the Joseph form, which keeps P symmetric positive definite even
  // when the gain is large (the first corrections after initialisation).
  void correct(Track& tr, const Measurement& m) const {
    const auto Hm = Model::measurementJacobian();
    const Vec4 y = Model::residual(Model::measurement(m), tr.x);
    const Mat4 S = Hm * tr.P * Hm.transpose() + R_;
    // K = P H^T S^-1 = (S^-1 H P)^T, as P and S are symmetric.
    const Eigen::Matrix<double, Model::kN, 4> K = S.llt().solve(Hm * tr.P).transpose();
    tr.x += K * y;
    Model::normalise(tr.x);
    const Cov IKH = Cov::Identity() - K * Hm;
    tr.P = IKH * tr.P * IKH.transpose() + K * R_ * K.transpose();
    tr.P = 0.5 * (tr.P + tr.P.transpose()).eval();
  }

  BaselineConfig cfg_;
  Mat4 R_;
  std::vector<Track> tracks_;  // in order of first appearance
  bool initialised_ = false;
  double t_last_ = 0.0;
};

void checkPositive(double value, const char* field) {
  if (!std::isfinite(value) || !(value > 0.0))
    throw InputError(std::string("BaselineConfig: ") + field + " must be positive and finite (got " +
                     std::to_string(value) + ")");
}

void checkNonNegative(double value, const char* field) {
  if (!std::isfinite(value) || value < 0.0)
    throw InputError(std::string("BaselineConfig: ") + field + " must be non-negative and finite (got " +
                     std::to_string(value) + ")");
}

}  // namespace

std::unique_ptr<Predictor> makeBaseline(BaselineModel model, const BaselineConfig& config) {
  checkPositive(config.dt_s, "dt_s");
  checkPositive(config.agent_timeout_s, "agent_timeout_s");
  // Process noise may be zero (a perfectly rigid model); measurement noise may not, or S would be
  // singular on the first correction.
  checkNonNegative(config.accel_noise_mps2, "accel_noise_mps2");
  checkNonNegative(config.yaw_accel_noise_rps2, "yaw_accel_noise_rps2");
  checkPositive(config.meas_sigma_xy_m, "meas_sigma_xy_m");
  checkPositive(config.meas_sigma_theta_rad, "meas_sigma_theta_rad");
  checkPositive(config.meas_sigma_v_mps, "meas_sigma_v_mps");
  switch (model) {
    case BaselineModel::ConstantVelocity: return std::make_unique<EkfBaseline<ConstantVelocity>>(config);
    case BaselineModel::ConstantTurnRateAndVelocity: return std::make_unique<EkfBaseline<ConstantTurnRate>>(config);
  }
  throw InputError("makeBaseline: unknown model " + std::to_string(static_cast<int>(model)));
}

}  // namespace interplay
