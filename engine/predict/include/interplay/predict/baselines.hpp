#pragma once
// Interaction-free baselines: constant velocity (CV) and constant turn rate and velocity (CTRV),
// each with its own extended Kalman filter per agent, predicting one mode with a growing spread;
// and lane-cv, constant speed along every route hypothesis of the map, one mode per route, as
// Autoware's map_based_prediction does it.

#include "interplay/predict/prediction.hpp"
#include "interplay/routing/lane_matching.hpp"

#include <numbers>

#include <memory>
#include <string>

namespace interplay {

/// Noise and timing of the baseline filters.
struct BaselineConfig {
  double dt_s = 0.2;                    ///< prediction step
  double agent_timeout_s = 1.0;         ///< an agent unmeasured this long is dropped
  double accel_noise_mps2 = 1.5;        ///< white-noise acceleration (process noise of v / vx, vy)
  double yaw_accel_noise_rps2 = 0.5;    ///< white-noise yaw acceleration (CTRV's turn rate)
  double meas_sigma_xy_m = 0.5;         ///< measurement noise of position
  double meas_sigma_theta_rad = 0.1;    ///< of heading (CTRV)
  double meas_sigma_v_mps = 0.5;        ///< of speed
};

/// Which motion model.
enum class BaselineModel { ConstantVelocity, ConstantTurnRateAndVelocity };

/// Creates "cv" or "ctrv". Throws InputError for a config value out of range.
std::unique_ptr<Predictor> makeBaseline(BaselineModel model, const BaselineConfig& config = {});

/// Parameters of lane-cv; the defaults are those of Autoware's map_based_prediction where it has one.
struct LaneCvConfig {
  /// sigma of the lateral offset from a lane's centreline in a route's likelihood (Autoware's
  /// sigma_lateral_offset).
  double sigma_lateral_m = 0.5;
  /// sigma of the heading difference to the lane (Autoware's sigma_yaw_angle_deg, 5 deg).
  double sigma_heading_rad = 5.0 * std::numbers::pi / 180.0;
  /// Time in which the lateral offset decays to the centreline (Autoware's
  /// lateral_control_time_horizon); the offset follows a quintic with zero rate and curvature at
  /// its end and stays 0 afterwards.
  double lateral_decay_s = 5.0;
  /// Below this speed an agent is predicted by CV instead (Autoware's
  /// min_velocity_for_map_based_prediction).
  double min_speed_mps = 1.0;
  /// l_H of the route search from the matched lanes (the paper's 30 m, as the scene models); a
  /// route shorter than the horizon's distance is extended by its straightest successors.
  double route_horizon_m = 30.0;
  /// Which lanes a pose matches (the scene filter's defaults).
  LaneMatchOptions match{};
};

/// Creates "lane-cv" on a map. Positions and speeds are those of each agent's last measurement;
/// every mode's spread (sigma_m) is that of the CV filter configured by `baseline`, which also
/// predicts the agents that match no lane (one mode, empty route, left_map set) or are slower than
/// min_speed_mps (one mode, empty route). Throws InputError for a null map or a value out of range.
std::unique_ptr<Predictor> makeLaneCv(std::shared_ptr<const Map> map, const LaneCvConfig& config = {},
                                      const BaselineConfig& baseline = {});

}  // namespace interplay
