#pragma once
// Configuration of the scene filter: the paper's Table II as the "paper" preset, every parameter
// overridable from a JSON file (docs/config.md). Unknown keys are errors, so typos do not pass.

#include "interplay/kernels/action_model.hpp"

#include <cstddef>
#include <cstdint>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

namespace interplay {

/// Standard deviations of the four kinematic components [x, y, theta, v].
struct StateSigma {
  double x_m = 0.0;
  double y_m = 0.0;
  double theta_rad = 0.0;
  double v_mps = 0.0;
};

/// Everything the scene filter needs to know besides the map.
struct FilterConfig {
  std::string preset = "paper";
  std::size_t particles = 1000;                ///< N
  double route_horizon_m = 30.0;               ///< l_H
  kernels::ActionParams action;                ///< action model and kinematics (dt_s = Delta T)
  StateSigma process_noise{0.5, 0.5, 0.05, 1.5};        ///< Q: sigma_x/y, sigma_theta, sigma_v
  StateSigma measurement_noise{15.0, 15.0, 3.14, 15.0};  ///< R: sigma_z x/y, theta, v
  StateSigma initial_noise{1.0, 1.0, 0.03, 1.0};         ///< sigma_s: sampling around a first measurement
  double reinjection_probability = 0.001;      ///< particles replaced by samples from the measurement
  /// Per step, particle and agent: the chance that the agent's route is redrawn uniformly from its
  /// hypotheses (0 = the paper: routes stay fixed; a lost hypothesis then returns only by re-injection).
  double route_switch_probability = 0.0;
  /// Passing orders are negotiated (hypotheses s_m) only for conflict areas that both agents reach
  /// within this many seconds at their measured speeds (at least 1 m/s); farther conflicts follow
  /// the map's rule (first come, first served where neither has right of way), in the filter as in
  /// the rollouts. 0 = the paper: every conflict neither agent has passed.
  double maneuver_horizon_s = 0.0;
  double agent_timeout_s = 1.0;                ///< an agent unmeasured this long is removed
  bool maneuvers = true;                       ///< false: one maneuver per agent (no passing orders)
  /// Diagnostics: with blocked resampling, record where each agent's route evidence came from
  /// (FilterDiagnostics::route_evidence). Costs one more weighting of a block per agent in blocks of
  /// two or more, and exponentials per particle; off by default.
  bool route_evidence = false;
  /// Where rollouts start: false (the paper) from each combination's weighted mean state; true from
  /// each agent's measurement of the last update (the combination still sets routes and maneuvers),
  /// for precise sensors, where the particle mean lags the measurement.
  bool rollout_from_measurement = false;
  /// Tempering: each update adds likelihood_power * log p(z | x) to the particle weights. 1 = the
  /// paper. With a misspecified action model and precise measurements the full likelihood of a whole
  /// scene is far too sharp for N particles: the weights collapse and the route posterior drifts to
  /// 0 or 1 (docs/model.md).
  double likelihood_power = 1.0;
  /// Resampling: false (the paper) resamples whole-scene particles by the product of every agent's
  /// likelihood; true resamples each block of agents that negotiate passing orders with each other
  /// (connected through the maneuver relevance) by its own agents' likelihood only. With K agents
  /// the joint weights degenerate (ESS of a few at K >= 9 on a roundabout, docs/model.md) and each
  /// agent's posterior is then decided by the others' measurements; blocks keep every agent's
  /// ESS that of a small scene. Passing orders stay consistent within a block; agents in different
  /// blocks are independent in the particle set (a block particle filter).
  bool blocked_resampling = false;
  /// With blocked_resampling: a block's passing orders are drawn by its agents' joint likelihood,
  /// then each agent's route and state by its own likelihood among the particles that hold the
  /// same orders (nested resampling), so that a partner's measurement weighs on the orders but not
  /// directly on this agent's route. false: the whole block is drawn jointly.
  bool nested_resampling = false;
  /// Predictions: a standing agent (v < 0.5 m/s at t0) starts moving at this rate (1/s, exponential
  /// waiting time, fitted from recordings); each of its modes is split into "waits" (stays for the
  /// whole horizon, P = exp(-rate T)) and the model's rollout. 0 = no split (the paper).
  double standing_start_rate_per_s = 0.0;
  /// Predictions: each mode of a moving agent splits into longitudinal variants, re-timed along its
  /// path by a Gaussian acceleration offset of this standard deviation (m/s^2, fitted), quantized
  /// into mode_speed_variants levels (predict/mode_variants.hpp), so that the modes span how fast
  /// the agent may go. 0 = no variants (the paper). The predicted sigma_m keeps the spread the
  /// levels leave out.
  double mode_speed_spread_mps2 = 0.0;
  /// Predictions: how many speed variants per mode (3, 5 or 7: the optimal quantizer of the offset
  /// with that many levels; with 5, an agent with one likely route fills five of the six modes
  /// minFDE@6 scores with its speeds).
  unsigned mode_speed_variants = 3;
  /// Predictions: an agent's modes on the same route that stay within this distance (m) of each
  /// other at every point are one mode (they differ only in passing orders that leave the path as
  /// it is; predict/mode_variants.hpp, mergeCloseModes), before the speed variants. 0 = every
  /// route and passing order its own mode (the paper).
  double mode_merge_distance_m = 0.0;
  double lane_match_heading_rad = std::numbers::pi / 4.0;  ///< lane matching heading tolerance
  double lane_match_margin_m = 0.5;            ///< lane matching lateral tolerance beyond the bounds
  std::uint64_t seed = 1;                      ///< results are a pure function of seed and input
  unsigned threads = 0;                        ///< worker threads; 0 = all cores
};

/// Names of the built-in presets ("paper" first).
std::vector<std::string> presetNames();

/// A built-in preset. Throws InputError for an unknown name, listing the known ones.
FilterConfig preset(std::string_view name);

/// Parses a JSON configuration: an optional "preset" (default "paper") and then overrides, e.g.
/// {"preset": "paper", "particles": 500, "action": {"idm_accel_mps2": 1.0}}. Throws InputError
/// naming `source_name`, the key (as a JSON path) and what was expected, for unknown keys, wrong
/// types and out-of-range values (e.g. particles 0, negative sigmas, dt_s <= 0).
FilterConfig parseFilterConfig(std::string_view json_text, const std::string& source_name);

/// The same from a file. Throws InputError naming the file when it cannot be read.
FilterConfig loadFilterConfig(const std::string& path);

/// The whole configuration as JSON (every key, so it can be edited and read back).
std::string toJson(const FilterConfig& config, int indent = 2);

/// Throws InputError when a value is out of range (the checks parseFilterConfig applies).
void validate(const FilterConfig& config);

}  // namespace interplay
