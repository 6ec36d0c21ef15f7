#include "interplay/filter/config.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "interplay/error.hpp"

namespace interplay {
namespace {

using nlohmann::json;

constexpr std::size_t kMaxParticles = 10'000'000;
constexpr unsigned kMaxThreads = 256;

// One list of keys per group drives reading, writing and (by name) the documentation, so that
// parseFilterConfig and toJson cannot drift apart. `Target` is the group, const or not.

template <class Target, class Visit>
void forEachTopLevelScalar(Target& c, Visit&& visit) {
  visit("particles", c.particles);
  visit("route_horizon_m", c.route_horizon_m);
  visit("reinjection_probability", c.reinjection_probability);
  visit("route_switch_probability", c.route_switch_probability);
  visit("maneuver_horizon_s", c.maneuver_horizon_s);
  visit("agent_timeout_s", c.agent_timeout_s);
  visit("maneuvers", c.maneuvers);
  visit("route_evidence", c.route_evidence);
  visit("rollout_from_measurement", c.rollout_from_measurement);
  visit("likelihood_power", c.likelihood_power);
  visit("blocked_resampling", c.blocked_resampling);
  visit("nested_resampling", c.nested_resampling);
  visit("standing_start_rate_per_s", c.standing_start_rate_per_s);
  visit("mode_speed_spread_mps2", c.mode_speed_spread_mps2);
  visit("mode_speed_variants", c.mode_speed_variants);
  visit("mode_merge_distance_m", c.mode_merge_distance_m);
  visit("lane_match_heading_rad", c.lane_match_heading_rad);
  visit("lane_match_margin_m", c.lane_match_margin_m);
  visit("seed", c.seed);
  visit("threads", c.threads);
}

template <class Target, class Visit>
void forEachActionField(Target& a, Visit&& visit) {
  visit("dt_s", a.dt_s);
  visit("curvature_window_m", a.curvature_window_m);
  visit("curve_brake_max_mps2", a.curve_brake_max_mps2);
  visit("idm_min_gap_m", a.idm_min_gap_m);
  visit("idm_time_headway_s", a.idm_time_headway_s);
  visit("idm_accel_mps2", a.idm_accel_mps2);
  visit("idm_brake_mps2", a.idm_brake_mps2);
  visit("idm_delta", a.idm_delta);
  visit("lat_accel_max_mps2", a.lat_accel_max_mps2);
  visit("accel_min_mps2", a.accel_min_mps2);
  visit("accel_max_mps2", a.accel_max_mps2);
  visit("conflict_time_gap_s", a.conflict_time_gap_s);
  visit("yield_time_gap_s", a.yield_time_gap_s);
  visit("stop_line_time_headway_s", a.stop_line_time_headway_s);
  visit("sigma_accel_mps2", a.sigma_accel_mps2);
  visit("sigma_yaw_rate_rps", a.sigma_yaw_rate_rps);
  visit("lookahead_min_m", a.lookahead_min_m);
  visit("lookahead_time_s", a.lookahead_time_s);
  visit("yaw_rate_max_rps", a.yaw_rate_max_rps);
  visit("stopped_speed_mps", a.stopped_speed_mps);
  visit("stopped_distance_m", a.stopped_distance_m);
  visit("rollout_sigma_factor", a.rollout_sigma_factor);
  visit("sampling_sigma_factor", a.sampling_sigma_factor);
  visit("desired_speed_factor", a.desired_speed_factor);
  visit("lateral_offset_time_s", a.lateral_offset_time_s);
  visit("rollout_accel_relax_s", a.rollout_accel_relax_s);
  visit("rollout_yaw_relax_s", a.rollout_yaw_relax_s);
  visit("interactions", a.interactions);
  visit("gap_acceptance", a.gap_acceptance);
  visit("all_way_stop_turns", a.all_way_stop_turns);
  visit("merge_following", a.merge_following);
}

template <class Target, class Visit>
void forEachSigmaField(Target& s, Visit&& visit) {
  visit("x_m", s.x_m);
  visit("y_m", s.y_m);
  visit("theta_rad", s.theta_rad);
  visit("v_mps", s.v_mps);
}

/// The sigma groups, by key.
template <class Config, class Visit>
void forEachSigmaGroup(Config& c, Visit&& visit) {
  visit("process_noise", c.process_noise);
  visit("measurement_noise", c.measurement_noise);
  visit("initial_noise", c.initial_noise);
}

// ---------------------------------------------------------------------------------------------

/// JSON pointer escaping (RFC 6901), so a key with '/' in it is still named unambiguously.
std::string pointerTo(const std::string& parent, std::string_view key) {
  std::string out = parent + "/";
  for (const char ch : key) {
    if (ch == '~')
      out += "~0";
    else if (ch == '/')
      out += "~1";
    else
      out += ch;
  }
  return out;
}

std::string describe(const json& j) {
  std::string text = j.dump();
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  return text + " (" + j.type_name() + ")";
}

std::string formatNumber(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

/// Edit distance, for "did you mean" on a misspelt key.
std::size_t editDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

/// Reads one configuration document; every message starts with the source and the JSON path.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& pointer, const std::string& what) const {
    throw InputError(source_ + ": " + (pointer.empty() ? std::string("/") : pointer) + ": " + what);
  }

  [[noreturn]] void unknownKey(const std::string& pointer, const std::string& key,
                               const std::vector<std::string>& known) const {
    std::string best;
    std::size_t best_distance = std::numeric_limits<std::size_t>::max();
    for (const std::string& candidate : known) {
      const std::size_t distance = editDistance(key, candidate);
      if (distance < best_distance) {
        best_distance = distance;
        best = candidate;
      }
    }
    // Up to a third of the key wrong still reads as a typo rather than a different word.
    if (!best.empty() && best_distance <= std::max<std::size_t>(2, key.size() / 3))
      fail(pointer, "unknown key (did you mean \"" + best + "\"?)");
    std::string list;
    for (const std::string& candidate : known) list += (list.empty() ? "" : ", ") + candidate;
    fail(pointer, "unknown key (expected one of: " + list + ")");
  }

  template <class T>
  void read(const json& value, const std::string& pointer, T& out) const {
    if constexpr (std::is_same_v<T, bool>) {
      if (!value.is_boolean()) fail(pointer, "expected true or false, got " + describe(value));
      out = value.get<bool>();
    } else if constexpr (std::is_floating_point_v<T>) {
      if (!value.is_number()) fail(pointer, "expected a number, got " + describe(value));
      out = value.get<T>();
    } else {
      static_assert(std::is_integral_v<T> && std::is_unsigned_v<T>);
      // Integers only: 1e3 or 2.5 particles are more likely a mistake than a wish.
      if (!value.is_number_integer() || (!value.is_number_unsigned() && value.get<std::int64_t>() < 0))
        fail(pointer, "expected a non-negative integer, got " + describe(value));
      const std::uint64_t raw = value.get<std::uint64_t>();
      if (raw > std::numeric_limits<T>::max())
        fail(pointer, "expected an integer at most " + std::to_string(std::numeric_limits<T>::max()) + ", got " +
                          describe(value));
      out = static_cast<T>(raw);
    }
  }

  /// Applies every key of `object` through `for_each` (one of the field lists above).
  template <class Target, class ForEach>
  void readGroup(const json& object, const std::string& pointer, Target& target, ForEach&& for_each) const {
    if (!object.is_object()) fail(pointer, "expected an object, got " + describe(object));
    for (const auto& item : object.items()) {
      // Named references, not a structured binding: Clang 14 does not let lambdas capture one.
      const std::string& key = item.key();
      const json& value = item.value();
      bool found = false;
      for_each(target, [&](std::string_view name, auto& field) {
        if (name != key) return;
        read(value, pointerTo(pointer, key), field);
        found = true;
      });
      if (!found) {
        std::vector<std::string> known;
        for_each(target, [&](std::string_view name, auto&) { known.emplace_back(name); });
        unknownKey(pointerTo(pointer, key), key, known);
      }
    }
  }

  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

/// Rejects duplicate keys while parsing: nlohmann keeps the last one silently, which would hide a
/// pasted override just as an unknown key would.
class DuplicateKeys {
 public:
  explicit DuplicateKeys(const Reader& reader) : reader_(reader) {}

  bool operator()(int /*depth*/, json::parse_event_t event, const json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
        frames_.push_back({false, {}, {}, 0});
        break;
      case json::parse_event_t::array_start:
        frames_.push_back({true, {}, {}, 0});
        break;
      case json::parse_event_t::key: {
        Frame& top = frames_.back();
        top.key = parsed.get<std::string>();
        if (!top.keys.insert(top.key).second) reader_.fail(pointer(), "duplicate key");
        break;
      }
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        frames_.pop_back();
        done();
        break;
      case json::parse_event_t::value:
        done();
        break;
    }
    return true;
  }

 private:
  struct Frame {
    bool array;
    std::set<std::string> keys;
    std::string key;
    std::size_t index;
  };

  void done() {
    if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
  }

  std::string pointer() const {
    std::string out;
    for (const Frame& frame : frames_)
      out = frame.array ? out + "/" + std::to_string(frame.index) : pointerTo(out, frame.key);
    return out;
  }

  const Reader& reader_;
  std::vector<Frame> frames_;
};

/// Line and column (1-based) of byte offset `at` (0-based).
std::string position(std::string_view text, std::size_t at) {
  at = std::min(at, text.size());
  std::size_t line = 1, line_start = 0;
  for (std::size_t i = 0; i < at; ++i)
    if (text[i] == '\n') ++line, line_start = i + 1;
  return "line " + std::to_string(line) + ", column " + std::to_string(at - line_start + 1);
}

json parseDocument(std::string_view text, const Reader& reader) {
  try {
    DuplicateKeys guard(reader);
    return json::parse(text.begin(), text.end(), [&guard](int depth, json::parse_event_t event, json& parsed) {
      return guard(depth, event, parsed);
    });
  } catch (const json::parse_error& e) {
    // nlohmann's byte is 1-based (the byte it stopped at); its own text repeats the position, so
    // only the part after "column N: " is kept.
    std::string what = e.what();
    if (const std::size_t column = what.find("column "); column != std::string::npos)
      if (const std::size_t colon = what.find(": ", column); colon != std::string::npos) what = what.substr(colon + 2);
    throw InputError(reader.source() + ": not valid JSON at " + position(text, e.byte > 0 ? e.byte - 1 : 0) + ": " +
                     what);
  } catch (const json::out_of_range& e) {
    // A number too large for a double: nlohmann names the literal but not where it stands.
    const std::string what = e.what();
    std::string where;
    if (const std::size_t open = what.find('\''), close = what.rfind('\''); open != std::string::npos && close > open)
      if (const std::size_t at = text.find(std::string_view(what).substr(open + 1, close - open - 1));
          at != std::string_view::npos)
        where = " at " + position(text, at);
    throw InputError(reader.source() + ": not valid JSON" + where + ": number out of range (" + what + ")");
  } catch (const json::exception& e) {
    throw InputError(reader.source() + ": not valid JSON: " + e.what());
  }
}

// --- validation --------------------------------------------------------------------------------

class Checker {
 public:
  explicit Checker(std::string source) : source_(std::move(source)) {}

  void require(bool ok, const std::string& pointer, const std::string& requirement, double value) const {
    if (!ok)
      throw InputError(source_ + ": " + pointer + ": must be " + requirement + " (got " + formatNumber(value) + ")");
  }
  void positive(double value, const std::string& pointer) const {
    require(std::isfinite(value) && value > 0.0, pointer, "finite and > 0", value);
  }
  void nonNegative(double value, const std::string& pointer) const {
    require(std::isfinite(value) && value >= 0.0, pointer, "finite and >= 0", value);
  }
  void negative(double value, const std::string& pointer) const {
    require(std::isfinite(value) && value < 0.0, pointer, "finite and < 0", value);
  }
  void probability(double value, const std::string& pointer) const {
    require(value >= 0.0 && value <= 1.0, pointer, "a probability in [0, 1]", value);
  }

  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

void validateWith(const FilterConfig& c, const Checker& check) {
  const std::vector<std::string> presets = presetNames();
  if (std::find(presets.begin(), presets.end(), c.preset) == presets.end()) {
    std::string list;
    for (const std::string& name : presets) list += (list.empty() ? "" : ", ") + name;
    throw InputError(check.source() + ": /preset: unknown preset \"" + c.preset + "\" (the presets are: " + list + ")");
  }
  check.require(c.particles >= 1 && c.particles <= kMaxParticles, "/particles",
                "between 1 and " + std::to_string(kMaxParticles), static_cast<double>(c.particles));
  check.positive(c.route_horizon_m, "/route_horizon_m");
  check.probability(c.reinjection_probability, "/reinjection_probability");
  check.probability(c.route_switch_probability, "/route_switch_probability");
  check.nonNegative(c.maneuver_horizon_s, "/maneuver_horizon_s");
  check.positive(c.agent_timeout_s, "/agent_timeout_s");
  check.require(std::isfinite(c.likelihood_power) && c.likelihood_power > 0.0 && c.likelihood_power <= 1.0,
                "/likelihood_power", "in (0, 1]", c.likelihood_power);
  check.nonNegative(c.standing_start_rate_per_s, "/standing_start_rate_per_s");
  check.nonNegative(c.mode_speed_spread_mps2, "/mode_speed_spread_mps2");
  check.require(c.mode_speed_variants == 3 || c.mode_speed_variants == 5 || c.mode_speed_variants == 7,
                "/mode_speed_variants", "3, 5 or 7", static_cast<double>(c.mode_speed_variants));
  check.nonNegative(c.mode_merge_distance_m, "/mode_merge_distance_m");
  check.require(std::isfinite(c.lane_match_heading_rad) && c.lane_match_heading_rad > 0.0 &&
                    c.lane_match_heading_rad <= std::numbers::pi,
                "/lane_match_heading_rad", "in (0, pi]", c.lane_match_heading_rad);
  check.nonNegative(c.lane_match_margin_m, "/lane_match_margin_m");
  check.require(c.threads <= kMaxThreads, "/threads", "at most " + std::to_string(kMaxThreads) + " (0 = all cores)",
                static_cast<double>(c.threads));

  const kernels::ActionParams& a = c.action;
  check.positive(a.dt_s, "/action/dt_s");
  check.positive(a.curvature_window_m, "/action/curvature_window_m");
  check.nonNegative(a.curve_brake_max_mps2, "/action/curve_brake_max_mps2");
  check.nonNegative(a.idm_min_gap_m, "/action/idm_min_gap_m");
  check.nonNegative(a.idm_time_headway_s, "/action/idm_time_headway_s");
  check.positive(a.idm_accel_mps2, "/action/idm_accel_mps2");
  check.negative(a.idm_brake_mps2, "/action/idm_brake_mps2");
  check.positive(a.idm_delta, "/action/idm_delta");
  check.positive(a.lat_accel_max_mps2, "/action/lat_accel_max_mps2");
  check.negative(a.accel_min_mps2, "/action/accel_min_mps2");
  check.positive(a.accel_max_mps2, "/action/accel_max_mps2");
  check.nonNegative(a.conflict_time_gap_s, "/action/conflict_time_gap_s");
  check.require(std::isfinite(a.yield_time_gap_s), "/action/yield_time_gap_s", "finite (negative: conflict_time_gap_s)",
                a.yield_time_gap_s);
  check.require(std::isfinite(a.stop_line_time_headway_s), "/action/stop_line_time_headway_s",
                "finite (negative: idm_time_headway_s)", a.stop_line_time_headway_s);
  check.nonNegative(a.sigma_accel_mps2, "/action/sigma_accel_mps2");
  check.nonNegative(a.sigma_yaw_rate_rps, "/action/sigma_yaw_rate_rps");
  check.positive(a.lookahead_min_m, "/action/lookahead_min_m");
  check.nonNegative(a.lookahead_time_s, "/action/lookahead_time_s");
  check.positive(a.yaw_rate_max_rps, "/action/yaw_rate_max_rps");
  check.nonNegative(a.stopped_speed_mps, "/action/stopped_speed_mps");
  check.nonNegative(a.stopped_distance_m, "/action/stopped_distance_m");
  check.nonNegative(a.rollout_sigma_factor, "/action/rollout_sigma_factor");
  check.nonNegative(a.sampling_sigma_factor, "/action/sampling_sigma_factor");
  check.positive(a.desired_speed_factor, "/action/desired_speed_factor");
  check.nonNegative(a.lateral_offset_time_s, "/action/lateral_offset_time_s");
  check.nonNegative(a.rollout_accel_relax_s, "/action/rollout_accel_relax_s");
  check.nonNegative(a.rollout_yaw_relax_s, "/action/rollout_yaw_relax_s");

  forEachSigmaGroup(c, [&](std::string_view group, const StateSigma& sigma) {
    const bool measurement = group == "measurement_noise";
    forEachSigmaField(sigma, [&](std::string_view key, const double& value) {
      const std::string pointer = pointerTo(pointerTo("", group), key);
      // The likelihood divides by the measurement sigmas; the others may be 0 (no noise).
      if (measurement)
        check.positive(value, pointer);
      else
        check.nonNegative(value, pointer);
    });
  });
}

}  // namespace

std::vector<std::string> presetNames() { return {"paper", "map-based", "precise", "interaction", "fitted"}; }

FilterConfig preset(std::string_view name) {
  FilterConfig config;  // the defaults are Table II
  if (name == "paper") return config;
  if (name == "map-based") {
    config.preset = "map-based";
    config.action.interactions = false;
    return config;
  }
  if (name == "precise") {
    // The paper's model for precise measurements (drone recordings, simulation): with Table II's
    // loose R the route evidence hardly accumulates, and a tight R with Table II's large Q leaves
    // whole-scene particles with an ESS of a few percent once several agents are measured.
    config.preset = "precise";
    config.measurement_noise = {1.0, 1.0, 0.2, 1.0};
    config.process_noise = {0.2, 0.2, 0.02, 0.6};
    return config;
  }
  if (name == "interaction") {
    // For INTERACTION drone recordings (`interplay eval`); tuned on DR_USA_Intersection_EP0
    // vehicle_tracks_000.csv only (docs/eval.md), every other file is held out.
    // Changes from Table II, each measured there (docs/eval.md): R for drone tracking; sigma_a
    // 0.5 (Table II's 1.5 makes the sampling mean a_max - sigma_a brake on every free road, and the
    // particle mean lags the measurements); b_d -1.5 and T_d 1.0 s for real drivers' braking and
    // headways; rollouts start from the measurements; routes are rejuvenated at 5 % per step so that
    // a hypothesis lost to resampling comes back when the vehicle turns.
    config = preset("precise");
    config.preset = "interaction";
    config.measurement_noise = {0.5, 0.5, 0.1, 0.5};
    config.rollout_from_measurement = true;
    config.route_switch_probability = 0.05;
    config.action.sigma_accel_mps2 = 0.5;
    config.action.idm_brake_mps2 = -1.5;
    config.action.idm_time_headway_s = 1.0;
    return config;
  }
  if (name == "fitted") {
    // Fitted by `interplay fit` to the shared INTERACTION training recordings (EP0 000, 005, 006,
    // 007 and FT 001, 005-014; EP0 001 and FT 000 kept out for validation), starting from
    // `interaction` with blocked and nested resampling, a 2 s maneuver horizon, gap acceptance,
    // merge following, five speed variants and modes joined within 0.5 m (docs/fit_start.json):
    // docs/fit.md has the command, docs/fitted_config.json the output, which a test checks
    // equals this preset. The default of `interplay eval`. The two headways are chosen by the
    // fit's replay grids (the ML-FDE at 3 s of filter replays), the other action values by the
    // likelihood of the recorded actions.
    config = preset("interaction");
    config.preset = "fitted";
    config.blocked_resampling = true;
    config.nested_resampling = true;
    config.maneuver_horizon_s = 2.0;
    config.action.gap_acceptance = true;
    config.action.merge_following = true;
    config.action.yield_time_gap_s = 3.2188788253736966;
    config.likelihood_power = 1.0;
    config.standing_start_rate_per_s = 0.2552805899262642;
    config.mode_speed_spread_mps2 = 0.7207797917661801;
    config.mode_speed_variants = 5;
    config.mode_merge_distance_m = 0.5;
    config.action.idm_min_gap_m = 0.10000250511575202;
    config.action.idm_time_headway_s = 1.0;
    config.action.stop_line_time_headway_s = 3.0;
    config.action.idm_accel_mps2 = 0.2986642923302636;
    config.action.idm_brake_mps2 = -7.999999999965766;
    config.action.lat_accel_max_mps2 = 14.999999999998645;
    config.action.conflict_time_gap_s = 0.02094715545696228;
    config.action.sigma_accel_mps2 = 0.9964547500257087;
    config.action.sigma_yaw_rate_rps = 0.0901390348545601;
    config.action.lookahead_min_m = 1.2403442180450495;
    config.action.lookahead_time_s = 3.9866097453829377;
    config.action.rollout_sigma_factor = 5.768847083143316e-05;
    config.action.sampling_sigma_factor = 5.768847083143316e-05;
    config.action.desired_speed_factor = 2.9902187134707106;
    config.action.lateral_offset_time_s = 18.838277363481446;
    config.action.rollout_accel_relax_s = 0.8897806249177445;
    config.action.rollout_yaw_relax_s = 1.186109225500364;
    config.process_noise.x_m = 0.015391041488032312;
    config.process_noise.y_m = 0.014421567045899874;
    return config;
  }
  std::string list;
  for (const std::string& known : presetNames()) list += (list.empty() ? "" : ", ") + known;
  throw InputError("unknown preset \"" + std::string(name) + "\" (the presets are: " + list + ")");
}

FilterConfig parseFilterConfig(std::string_view json_text, const std::string& source_name) {
  const Reader reader(source_name);
  const json document = parseDocument(json_text, reader);
  if (!document.is_object()) reader.fail("", "expected a JSON object, got " + describe(document));

  // The preset first, wherever it stands in the object, so that overrides always win.
  FilterConfig config;
  if (const auto it = document.find("preset"); it != document.end()) {
    if (!it->is_string()) reader.fail("/preset", "expected a preset name (string), got " + describe(*it));
    const std::string name = it->get<std::string>();
    const std::vector<std::string> names = presetNames();
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      std::string list;
      for (const std::string& known : names) list += (list.empty() ? "" : ", ") + known;
      reader.fail("/preset", "unknown preset \"" + name + "\" (the presets are: " + list + ")");
    }
    config = preset(name);
  }

  for (const auto& item : document.items()) {
    const std::string& key = item.key();  // not a structured binding: captured below (Clang 14)
    const json& value = item.value();
    if (key == "preset") continue;
    const std::string pointer = pointerTo("", key);
    bool found = false;
    forEachTopLevelScalar(config, [&](std::string_view name, auto& field) {
      if (name != key) return;
      reader.read(value, pointer, field);
      found = true;
    });
    if (key == "action") {
      reader.readGroup(value, pointer, config.action,
                       [](auto& target, auto&& visit) { forEachActionField(target, visit); });
      found = true;
    }
    forEachSigmaGroup(config, [&](std::string_view name, StateSigma& group) {
      if (name != key) return;
      reader.readGroup(value, pointer, group, [](auto& target, auto&& visit) { forEachSigmaField(target, visit); });
      found = true;
    });
    if (!found) {
      std::vector<std::string> known{"preset", "action"};
      forEachTopLevelScalar(config, [&](std::string_view name, auto&) { known.emplace_back(name); });
      forEachSigmaGroup(config, [&](std::string_view name, auto&) { known.emplace_back(name); });
      reader.unknownKey(pointer, key, known);
    }
  }

  validateWith(config, Checker(source_name));
  return config;
}

FilterConfig loadFilterConfig(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw InputError(path + ": cannot open the configuration file");
  std::ostringstream text;
  text << file.rdbuf();
  if (file.bad()) throw InputError(path + ": cannot read the configuration file");
  return parseFilterConfig(text.str(), path);
}

std::string toJson(const FilterConfig& config, int indent) {
  // Insertion order, so the file reads like docs/config.md (preset, scalars, groups).
  nlohmann::ordered_json out;
  out["preset"] = config.preset;
  forEachTopLevelScalar(config, [&](std::string_view key, const auto& value) { out[std::string(key)] = value; });
  nlohmann::ordered_json action = nlohmann::ordered_json::object();
  forEachActionField(config.action, [&](std::string_view key, const auto& value) { action[std::string(key)] = value; });
  out["action"] = std::move(action);
  forEachSigmaGroup(config, [&](std::string_view group, const StateSigma& sigma) {
    nlohmann::ordered_json values = nlohmann::ordered_json::object();
    forEachSigmaField(sigma, [&](std::string_view key, const double& value) { values[std::string(key)] = value; });
    out[std::string(group)] = std::move(values);
  });
  // nlohmann writes doubles in the shortest form that reads back to the same value, so
  // parseFilterConfig(toJson(c)) == c bit for bit.
  return out.dump(indent);
}

void validate(const FilterConfig& config) { validateWith(config, Checker("invalid configuration")); }

}  // namespace interplay
