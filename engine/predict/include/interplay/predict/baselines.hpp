#pragma once
// Map- and interaction-free baselines: constant velocity (CV) and constant turn rate and velocity
// (CTRV), each with its own extended Kalman filter per agent, predicting one mode with a growing
// spread.

#include "interplay/predict/prediction.hpp"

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

}  // namespace interplay
