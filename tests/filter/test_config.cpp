#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "interplay/error.hpp"
#include "interplay/filter/config.hpp"

namespace interplay {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

/// The message of the InputError that parsing `text` throws ("" when it does not throw).
std::string parseError(const std::string& text, const std::string& source = "my.json") {
  try {
    parseFilterConfig(text, source);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

/// Every field, compared one by one (FilterConfig has no operator==; this list is independent
/// of the key lists in config.cpp, so a field missing there shows up here).
void expectSame(const FilterConfig& a, const FilterConfig& b) {
  EXPECT_EQ(a.preset, b.preset);
  EXPECT_EQ(a.particles, b.particles);
  EXPECT_EQ(a.route_horizon_m, b.route_horizon_m);
  EXPECT_EQ(a.reinjection_probability, b.reinjection_probability);
  EXPECT_EQ(a.agent_timeout_s, b.agent_timeout_s);
  EXPECT_EQ(a.maneuvers, b.maneuvers);
  EXPECT_EQ(a.route_switch_probability, b.route_switch_probability);
  EXPECT_EQ(a.rollout_from_measurement, b.rollout_from_measurement);
  EXPECT_EQ(a.lane_match_heading_rad, b.lane_match_heading_rad);
  EXPECT_EQ(a.lane_match_margin_m, b.lane_match_margin_m);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.threads, b.threads);
  EXPECT_EQ(a.likelihood_power, b.likelihood_power);
  EXPECT_EQ(a.blocked_resampling, b.blocked_resampling);
  EXPECT_EQ(a.nested_resampling, b.nested_resampling);
  EXPECT_EQ(a.route_evidence, b.route_evidence);
  EXPECT_EQ(a.maneuver_horizon_s, b.maneuver_horizon_s);
  EXPECT_EQ(a.standing_start_rate_per_s, b.standing_start_rate_per_s);
  EXPECT_EQ(a.mode_speed_spread_mps2, b.mode_speed_spread_mps2);
  EXPECT_EQ(a.mode_speed_variants, b.mode_speed_variants);
  EXPECT_EQ(a.mode_merge_distance_m, b.mode_merge_distance_m);
  const kernels::ActionParams &x = a.action, &y = b.action;
  EXPECT_EQ(x.dt_s, y.dt_s);
  EXPECT_EQ(x.idm_min_gap_m, y.idm_min_gap_m);
  EXPECT_EQ(x.idm_time_headway_s, y.idm_time_headway_s);
  EXPECT_EQ(x.idm_accel_mps2, y.idm_accel_mps2);
  EXPECT_EQ(x.idm_brake_mps2, y.idm_brake_mps2);
  EXPECT_EQ(x.idm_delta, y.idm_delta);
  EXPECT_EQ(x.lat_accel_max_mps2, y.lat_accel_max_mps2);
  EXPECT_EQ(x.accel_min_mps2, y.accel_min_mps2);
  EXPECT_EQ(x.accel_max_mps2, y.accel_max_mps2);
  EXPECT_EQ(x.conflict_time_gap_s, y.conflict_time_gap_s);
  EXPECT_EQ(x.yield_time_gap_s, y.yield_time_gap_s);
  EXPECT_EQ(x.sigma_accel_mps2, y.sigma_accel_mps2);
  EXPECT_EQ(x.sigma_yaw_rate_rps, y.sigma_yaw_rate_rps);
  EXPECT_EQ(x.lookahead_min_m, y.lookahead_min_m);
  EXPECT_EQ(x.lookahead_time_s, y.lookahead_time_s);
  EXPECT_EQ(x.yaw_rate_max_rps, y.yaw_rate_max_rps);
  EXPECT_EQ(x.stopped_speed_mps, y.stopped_speed_mps);
  EXPECT_EQ(x.stopped_distance_m, y.stopped_distance_m);
  EXPECT_EQ(x.curvature_window_m, y.curvature_window_m);
  EXPECT_EQ(x.curve_brake_max_mps2, y.curve_brake_max_mps2);
  EXPECT_EQ(x.interactions, y.interactions);
  EXPECT_EQ(x.gap_acceptance, y.gap_acceptance);
  EXPECT_EQ(x.all_way_stop_turns, y.all_way_stop_turns);
  EXPECT_EQ(x.merge_following, y.merge_following);
  EXPECT_EQ(x.rollout_sigma_factor, y.rollout_sigma_factor);
  EXPECT_EQ(x.sampling_sigma_factor, y.sampling_sigma_factor);
  EXPECT_EQ(x.desired_speed_factor, y.desired_speed_factor);
  EXPECT_EQ(x.lateral_offset_time_s, y.lateral_offset_time_s);
  EXPECT_EQ(x.rollout_accel_relax_s, y.rollout_accel_relax_s);
  EXPECT_EQ(x.rollout_yaw_relax_s, y.rollout_yaw_relax_s);
  for (const auto& [s, t] :
       {std::pair{a.process_noise, b.process_noise}, std::pair{a.measurement_noise, b.measurement_noise},
        std::pair{a.initial_noise, b.initial_noise}}) {
    EXPECT_EQ(s.x_m, t.x_m);
    EXPECT_EQ(s.y_m, t.y_m);
    EXPECT_EQ(s.theta_rad, t.theta_rad);
    EXPECT_EQ(s.v_mps, t.v_mps);
  }
}

/// A configuration with every field away from its default (and awkward doubles).
FilterConfig everythingChanged() {
  FilterConfig c = preset("map-based");
  c.particles = 4321;
  c.route_horizon_m = 42.5;
  c.reinjection_probability = 0.1 + 0.2;  // 0.30000000000000004
  c.agent_timeout_s = 2.75;
  c.maneuvers = false;
  c.route_switch_probability = 0.07;
  c.rollout_from_measurement = true;
  c.lane_match_heading_rad = std::numbers::pi / 3.0;
  c.lane_match_margin_m = 0.25;
  c.seed = std::numeric_limits<std::uint64_t>::max();
  c.threads = 7;
  c.likelihood_power = 0.125;
  c.blocked_resampling = true;
  c.nested_resampling = true;
  c.route_evidence = true;
  c.maneuver_horizon_s = 4.5;
  c.standing_start_rate_per_s = 0.3;
  c.mode_speed_spread_mps2 = 0.45;
  c.mode_speed_variants = 7;
  c.mode_merge_distance_m = 0.75;
  kernels::ActionParams& a = c.action;
  a.dt_s = 0.1;
  a.idm_min_gap_m = 2.5;
  a.idm_time_headway_s = 1.1;
  a.idm_accel_mps2 = 1.3;
  a.idm_brake_mps2 = -2.0 / 3.0;
  a.idm_delta = 3.5;
  a.lat_accel_max_mps2 = 2.2;
  a.accel_min_mps2 = -6.0;
  a.accel_max_mps2 = 3.0;
  a.conflict_time_gap_s = 1.7;
  a.yield_time_gap_s = 0.9;
  a.sigma_accel_mps2 = 0.9;
  a.sigma_yaw_rate_rps = 0.07;
  a.lookahead_min_m = 4.0;
  a.lookahead_time_s = 1.2;
  a.yaw_rate_max_rps = 1.0;
  a.stopped_speed_mps = 0.4;
  a.stopped_distance_m = 2.0;
  a.curvature_window_m = 7.0;
  a.curve_brake_max_mps2 = 2.5;
  a.interactions = true;
  a.gap_acceptance = true;
  a.all_way_stop_turns = true;
  a.merge_following = true;
  a.rollout_sigma_factor = 0.25;
  a.sampling_sigma_factor = 0.4;
  a.desired_speed_factor = 1.3;
  a.lateral_offset_time_s = 0.8;
  a.rollout_accel_relax_s = 1.5;
  a.rollout_yaw_relax_s = 0.7;
  c.process_noise = {0.4, 0.45, 0.06, 1.4};
  c.measurement_noise = {1.0, 1.5, 0.2, 2.0};
  c.initial_noise = {0.9, 0.8, 0.04, 1e-3};
  return c;
}

TEST(Config, PresetNames) {
  EXPECT_THAT(presetNames(), ElementsAre("paper", "map-based", "precise", "interaction", "fitted"));
}

TEST(Config, FittedPresetIsTheCommittedOutputOfInterplayFit) {
  // docs/fitted_config.json is what `interplay fit` wrote (docs/fit.md); the preset must be it,
  // key for key, so that re-running the fit and committing its file is the only way to change it.
  std::ifstream file(std::string(INTERPLAY_SOURCE_DIR) + "/docs/fitted_config.json");
  ASSERT_TRUE(file) << "docs/fitted_config.json missing";
  std::stringstream text;
  text << file.rdbuf();
  FilterConfig from_file = parseFilterConfig(text.str(), "docs/fitted_config.json");
  const FilterConfig p = preset("fitted");
  EXPECT_EQ(p.preset, "fitted");
  from_file.preset = p.preset;
  expectSame(from_file, p);
  EXPECT_EQ(toJson(from_file), toJson(p));
  // The options the fit and its start turn on are on. (With blocked resampling and the maneuver
  // horizon the fit's tempering grid picks the full likelihood, power 1.)
  EXPECT_TRUE(p.blocked_resampling);
  EXPECT_TRUE(p.nested_resampling);
  EXPECT_GT(p.maneuver_horizon_s, 0.0);
  EXPECT_TRUE(p.action.gap_acceptance);
  EXPECT_GT(p.likelihood_power, 0.0);
  EXPECT_GT(p.action.rollout_accel_relax_s, 0.0);
  EXPECT_GT(p.mode_speed_spread_mps2, 0.0);
}

TEST(Config, InteractionPresetIsPreciseWithTheEvalChanges) {
  const FilterConfig p = preset("interaction");
  EXPECT_EQ(p.preset, "interaction");
  EXPECT_DOUBLE_EQ(p.measurement_noise.x_m, 0.5);
  EXPECT_DOUBLE_EQ(p.process_noise.v_mps, preset("precise").process_noise.v_mps);
  EXPECT_TRUE(p.rollout_from_measurement);
  EXPECT_DOUBLE_EQ(p.route_switch_probability, 0.05);
  EXPECT_DOUBLE_EQ(p.action.sigma_accel_mps2, 0.5);
  EXPECT_TRUE(p.action.interactions);
  EXPECT_FALSE(preset("paper").rollout_from_measurement);
  EXPECT_EQ(preset("paper").route_switch_probability, 0.0);
  EXPECT_EQ(parseFilterConfig(R"({"preset": "interaction"})", "x.json").preset, "interaction");
}

TEST(Config, PrecisePresetTightensMeasurementAndProcessNoise) {
  const FilterConfig p = preset("precise");
  EXPECT_EQ(p.preset, "precise");
  EXPECT_DOUBLE_EQ(p.measurement_noise.x_m, 1.0);
  EXPECT_DOUBLE_EQ(p.measurement_noise.theta_rad, 0.2);
  EXPECT_DOUBLE_EQ(p.process_noise.v_mps, 0.6);
  EXPECT_TRUE(p.action.interactions);
  EXPECT_EQ(p.particles, preset("paper").particles);
}

TEST(Config, PaperPresetIsTableTwo) {
  const FilterConfig c = preset("paper");
  EXPECT_EQ(c.preset, "paper");
  EXPECT_EQ(c.particles, 1000u);
  EXPECT_EQ(c.route_horizon_m, 30.0);
  EXPECT_EQ(c.reinjection_probability, 0.001);
  EXPECT_EQ(c.action.dt_s, 0.2);
  EXPECT_EQ(c.action.idm_min_gap_m, 2.0);
  EXPECT_EQ(c.action.idm_time_headway_s, 0.1);
  EXPECT_EQ(c.action.idm_accel_mps2, 0.7);
  EXPECT_EQ(c.action.idm_brake_mps2, -0.5);
  EXPECT_EQ(c.action.idm_delta, 4.0);
  EXPECT_EQ(c.action.lat_accel_max_mps2, 2.0);
  EXPECT_EQ(c.action.sigma_accel_mps2, 1.5);
  EXPECT_EQ(c.action.sigma_yaw_rate_rps, 0.05);
  EXPECT_TRUE(c.action.interactions);
  EXPECT_TRUE(c.maneuvers);
  EXPECT_EQ(c.process_noise.x_m, 0.5);
  EXPECT_EQ(c.process_noise.y_m, 0.5);
  EXPECT_EQ(c.process_noise.theta_rad, 0.05);
  EXPECT_EQ(c.process_noise.v_mps, 1.5);
  EXPECT_EQ(c.measurement_noise.x_m, 15.0);
  EXPECT_EQ(c.measurement_noise.y_m, 15.0);
  EXPECT_EQ(c.measurement_noise.theta_rad, 3.14);
  EXPECT_EQ(c.measurement_noise.v_mps, 15.0);
  EXPECT_EQ(c.initial_noise.x_m, 1.0);
  EXPECT_EQ(c.initial_noise.y_m, 1.0);
  EXPECT_EQ(c.initial_noise.theta_rad, 0.03);
  EXPECT_EQ(c.initial_noise.v_mps, 1.0);
  expectSame(c, FilterConfig{});
  EXPECT_NO_THROW(validate(c));
}

TEST(Config, MapBasedPresetOnlySwitchesInteractionsOff) {
  const FilterConfig c = preset("map-based");
  EXPECT_EQ(c.preset, "map-based");
  EXPECT_FALSE(c.action.interactions);
  FilterConfig expected;
  expected.preset = "map-based";
  expected.action.interactions = false;
  expectSame(c, expected);
  EXPECT_NO_THROW(validate(c));
}

TEST(Config, UnknownPresetListsTheKnownOnes) {
  try {
    preset("tuned");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("tuned"));
    EXPECT_THAT(e.what(), HasSubstr("paper, map-based"));
  }
  EXPECT_THAT(parseError(R"({"preset": "tuned"})"), HasSubstr("my.json: /preset: unknown preset \"tuned\""));
  EXPECT_THAT(parseError(R"({"preset": 1})"), HasSubstr("my.json: /preset: expected a preset name (string)"));
}

TEST(Config, EmptyObjectIsThePaperPreset) { expectSame(parseFilterConfig("{}", "empty.json"), FilterConfig{}); }

TEST(Config, OverridesApplyOnTopOfThePreset) {
  // The preset is applied first even when it is written last.
  const FilterConfig c = parseFilterConfig(R"({
      "particles": 500,
      "action": {"idm_accel_mps2": 1.0, "dt_s": 0.1},
      "measurement_noise": {"theta_rad": 0.5},
      "seed": 18446744073709551615,
      "threads": 2,
      "maneuvers": false,
      "preset": "map-based"
    })",
                                           "c.json");
  FilterConfig expected = preset("map-based");
  expected.particles = 500;
  expected.action.idm_accel_mps2 = 1.0;
  expected.action.dt_s = 0.1;
  expected.measurement_noise.theta_rad = 0.5;
  expected.seed = std::numeric_limits<std::uint64_t>::max();
  expected.threads = 2;
  expected.maneuvers = false;
  expectSame(c, expected);
  // An explicit override beats the preset's own value.
  EXPECT_TRUE(
      parseFilterConfig(R"({"preset": "map-based", "action": {"interactions": true}})", "c.json").action.interactions);
  // Integers are fine where a number is expected.
  EXPECT_EQ(parseFilterConfig(R"({"route_horizon_m": 45})", "c.json").route_horizon_m, 45.0);
}

TEST(Config, RoundTripOfThePresets) {
  for (const std::string& name : presetNames()) {
    SCOPED_TRACE(name);
    const FilterConfig c = preset(name);
    const std::string text = toJson(c);
    expectSame(parseFilterConfig(text, "round-trip.json"), c);
    EXPECT_EQ(toJson(parseFilterConfig(text, "round-trip.json")), text);
  }
}

TEST(Config, RoundTripOfAModifiedConfiguration) {
  const FilterConfig c = everythingChanged();
  EXPECT_NO_THROW(validate(c));
  for (int indent : {2, -1, 0}) {
    SCOPED_TRACE(indent);
    expectSame(parseFilterConfig(toJson(c, indent), "round-trip.json"), c);
  }
  // Every field really is away from its default, so the round trip proves each key is written.
  const FilterConfig defaults;
  EXPECT_NE(toJson(c), toJson(defaults));
}

TEST(Config, ToJsonWritesEveryKey) {
  const nlohmann::json j = nlohmann::json::parse(toJson(FilterConfig{}));
  EXPECT_EQ(j.size(), 1u + 20u + 1u + 3u);  // preset, 20 scalars, action, 3 sigma groups
  EXPECT_EQ(j.at("action").size(), 31u);
  for (const char* group : {"process_noise", "measurement_noise", "initial_noise"}) {
    EXPECT_EQ(j.at(group).size(), 4u) << group;
    for (const char* key : {"x_m", "y_m", "theta_rad", "v_mps"}) EXPECT_TRUE(j.at(group).contains(key));
  }
  EXPECT_EQ(j.at("preset"), "paper");
  EXPECT_EQ(j.at("action").at("idm_brake_mps2"), -0.5);
  EXPECT_EQ(j.at("seed"), 1u);
  // Compact output on request.
  EXPECT_EQ(toJson(FilterConfig{}, -1).find('\n'), std::string::npos);
}

TEST(Config, UnknownKeysNameTheSourceAndPath) {
  EXPECT_THAT(parseError(R"({"action": {"idm_acel_mps2": 1.0}})"),
              HasSubstr("my.json: /action/idm_acel_mps2: unknown key (did you mean \"idm_accel_mps2\"?)"));
  EXPECT_THAT(parseError(R"({"particle": 10})"),
              HasSubstr("my.json: /particle: unknown key (did you mean \"particles\"?)"));
  EXPECT_THAT(parseError(R"({"process_noise": {"z_m": 1}})"), HasSubstr("my.json: /process_noise/z_m: unknown key"));
  // Nothing close: the known keys are listed.
  const std::string far = parseError(R"({"initial_noise": {"completely_else": 1}})");
  EXPECT_THAT(far, HasSubstr("my.json: /initial_noise/completely_else: unknown key (expected one of: x_m, y_m, "
                             "theta_rad, v_mps)"));
  // "preset" belongs to the top level only; '/' in a key is escaped in the path.
  EXPECT_THAT(parseError(R"({"action": {"preset": "paper"}})"), HasSubstr("my.json: /action/preset: unknown key"));
  EXPECT_THAT(parseError(R"({"a/b": 1})"), HasSubstr("my.json: /a~1b: unknown key"));
}

TEST(Config, WrongTypesNameThePathAndTheExpectedType) {
  EXPECT_THAT(parseError(R"({"particles": "many"})"),
              HasSubstr("my.json: /particles: expected a non-negative integer, got \"many\" (string)"));
  EXPECT_THAT(parseError(R"({"particles": -5})"), HasSubstr("my.json: /particles: expected a non-negative integer"));
  EXPECT_THAT(parseError(R"({"particles": 2.5})"), HasSubstr("my.json: /particles: expected a non-negative integer"));
  EXPECT_THAT(parseError(R"({"seed": -1})"), HasSubstr("my.json: /seed: expected a non-negative integer"));
  EXPECT_THAT(parseError(R"({"threads": 4294967296})"),
              HasSubstr("my.json: /threads: expected an integer at most 4294967295"));
  EXPECT_THAT(parseError(R"({"maneuvers": 1})"),
              HasSubstr("my.json: /maneuvers: expected true or false, got 1 (number)"));
  EXPECT_THAT(parseError(R"({"action": {"dt_s": "0.2"}})"), HasSubstr("my.json: /action/dt_s: expected a number"));
  EXPECT_THAT(parseError(R"({"action": {"interactions": null}})"),
              HasSubstr("my.json: /action/interactions: expected true or false, got null (null)"));
  EXPECT_THAT(parseError(R"({"action": 5})"), HasSubstr("my.json: /action: expected an object"));
  EXPECT_THAT(parseError(R"({"measurement_noise": [1, 2, 3, 4]})"),
              HasSubstr("my.json: /measurement_noise: expected an object"));
  EXPECT_THAT(parseError(R"([1, 2])"), HasSubstr("my.json: /: expected a JSON object"));
}

TEST(Config, InvalidJsonReportsThePosition) {
  const std::string message = parseError("{\n  \"particles\": 5,\n  oops\n}");
  EXPECT_THAT(message, HasSubstr("my.json: not valid JSON at line 3, column 3"));
  EXPECT_THAT(parseError(""), HasSubstr("my.json: not valid JSON"));
  EXPECT_THAT(parseError(R"({"particles": 5)"), HasSubstr("my.json: not valid JSON at line 1"));
  EXPECT_THAT(parseError(R"({"route_horizon_m": 1e999})"), HasSubstr("my.json: not valid JSON at line 1, column 21"));
}

TEST(Config, DuplicateKeysAreErrors) {
  EXPECT_THAT(parseError(R"({"particles": 5, "particles": 6})"), HasSubstr("my.json: /particles: duplicate key"));
  EXPECT_THAT(parseError(R"({"action": {"dt_s": 0.1, "dt_s": 0.2}})"),
              HasSubstr("my.json: /action/dt_s: duplicate key"));
}

TEST(Config, OutOfRangeValuesAreErrors) {
  struct Case {
    const char* json;
    const char* message;
  };
  for (const Case c : {
           Case{R"({"particles": 0})", "my.json: /particles: must be between 1 and 10000000 (got 0)"},
           Case{R"({"particles": 10000001})", "my.json: /particles: must be between 1 and 10000000"},
           Case{R"({"process_noise": {"x_m": -1}})", "my.json: /process_noise/x_m: must be finite and >= 0 (got -1)"},
           Case{R"({"initial_noise": {"v_mps": -0.5}})", "my.json: /initial_noise/v_mps: must be finite and >= 0"},
           Case{R"({"measurement_noise": {"theta_rad": 0}})",
                "my.json: /measurement_noise/theta_rad: must be finite and > 0"},
           Case{R"({"action": {"dt_s": 0}})", "my.json: /action/dt_s: must be finite and > 0"},
           Case{R"({"action": {"idm_brake_mps2": 0.5}})", "my.json: /action/idm_brake_mps2: must be finite and < 0"},
           Case{R"({"action": {"idm_accel_mps2": 0}})", "my.json: /action/idm_accel_mps2: must be finite and > 0"},
           Case{R"({"action": {"accel_min_mps2": 1}})", "my.json: /action/accel_min_mps2: must be finite and < 0"},
           Case{R"({"action": {"accel_max_mps2": -1}})", "my.json: /action/accel_max_mps2: must be finite and > 0"},
           Case{R"({"action": {"sigma_accel_mps2": -1}})",
                "my.json: /action/sigma_accel_mps2: must be finite and >= 0"},
           Case{R"({"reinjection_probability": 1.5})",
                "my.json: /reinjection_probability: must be a probability in [0, 1]"},
           Case{R"({"route_horizon_m": 0})", "my.json: /route_horizon_m: must be finite and > 0"},
           Case{R"({"agent_timeout_s": -1})", "my.json: /agent_timeout_s: must be finite and > 0"},
           Case{R"({"threads": 257})", "my.json: /threads: must be at most 256"},
           Case{R"({"lane_match_heading_rad": 4})", "my.json: /lane_match_heading_rad: must be in (0, pi]"},
           Case{R"({"likelihood_power": 0})", "my.json: /likelihood_power: must be in (0, 1]"},
           Case{R"({"likelihood_power": 1.5})", "my.json: /likelihood_power: must be in (0, 1]"},
           Case{R"({"standing_start_rate_per_s": -0.1})", "my.json: /standing_start_rate_per_s: must be finite and >= 0"},
           Case{R"({"mode_speed_spread_mps2": -1})", "my.json: /mode_speed_spread_mps2: must be finite and >= 0"},
           Case{R"({"mode_merge_distance_m": -1})", "my.json: /mode_merge_distance_m: must be finite and >= 0"},
           Case{R"({"mode_speed_variants": 4})", "my.json: /mode_speed_variants: must be 3, 5 or 7 (got 4)"},
           Case{R"({"action": {"desired_speed_factor": 0}})", "my.json: /action/desired_speed_factor: must be finite and > 0"},
           Case{R"({"action": {"sampling_sigma_factor": -1}})", "my.json: /action/sampling_sigma_factor: must be finite and >= 0"},
           Case{R"({"action": {"lateral_offset_time_s": -1}})", "my.json: /action/lateral_offset_time_s: must be finite and >= 0"},
           Case{R"({"action": {"rollout_accel_relax_s": -1}})", "my.json: /action/rollout_accel_relax_s: must be finite and >= 0"},
           Case{R"({"action": {"rollout_yaw_relax_s": -1}})", "my.json: /action/rollout_yaw_relax_s: must be finite and >= 0"},
       }) {
    EXPECT_THAT(parseError(c.json), HasSubstr(c.message)) << c.json;
  }
  // The limits themselves are fine.
  EXPECT_NO_THROW(parseFilterConfig(R"({"particles": 1, "threads": 256, "reinjection_probability": 0,
                                        "process_noise": {"x_m": 0}, "seed": 0})",
                                    "ok.json"));
  EXPECT_NO_THROW(parseFilterConfig(R"({"particles": 10000000, "reinjection_probability": 1})", "ok.json"));
}

TEST(Config, ValidateChecksProgrammaticConfigurations) {
  EXPECT_NO_THROW(validate(FilterConfig{}));
  FilterConfig c;
  c.process_noise.y_m = std::numeric_limits<double>::quiet_NaN();
  try {
    validate(c);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("invalid configuration: /process_noise/y_m: must be finite and >= 0 (got nan)"));
  }
  c = FilterConfig{};
  c.action.dt_s = std::numeric_limits<double>::infinity();
  EXPECT_THROW(validate(c), InputError);
  c = FilterConfig{};
  c.preset = "custom";
  EXPECT_THROW(validate(c), InputError);
}

TEST(Config, LoadFromAFile) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / ("interplay_config_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path file = dir / "filter.json";
  {
    std::ofstream out(file);
    out << R"({"preset": "paper", "particles": 250, "action": {"sigma_accel_mps2": 1.0}})";
  }
  const FilterConfig c = loadFilterConfig(file.string());
  EXPECT_EQ(c.particles, 250u);
  EXPECT_EQ(c.action.sigma_accel_mps2, 1.0);
  // Errors name the file.
  {
    std::ofstream out(file);
    out << R"({"particles": 0})";
  }
  try {
    loadFilterConfig(file.string());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(file.string() + ": /particles: must be"));
  }
  std::filesystem::remove_all(dir);
}

TEST(Config, LoadAMissingFile) {
  const std::string missing =
      (std::filesystem::path(::testing::TempDir()) / "interplay_no_such_dir" / "none.json").string();
  try {
    loadFilterConfig(missing);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(missing + ": cannot open the configuration file"));
  }
}

TEST(Config, DocumentationNamesEveryKey) {
  std::ifstream file(std::string(INTERPLAY_SOURCE_DIR) + "/docs/config.md");
  ASSERT_TRUE(file) << "docs/config.md missing";
  std::stringstream text;
  text << file.rdbuf();
  const std::string doc = text.str();
  const nlohmann::json j = nlohmann::json::parse(toJson(FilterConfig{}));
  for (const auto& [key, value] : j.items()) {
    EXPECT_THAT(doc, HasSubstr("`" + key + "`"));
    if (value.is_object()) {
      for (const auto& inner : value.items()) EXPECT_THAT(doc, HasSubstr("`" + inner.key() + "`")) << key;
    }
  }
}

}  // namespace
}  // namespace interplay
