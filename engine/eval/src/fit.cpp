#include "interplay/eval/fit.hpp"

#include "interplay/error.hpp"
#include "interplay/eval/evaluation.hpp"
#include "interplay/filter/scene_tables_build.hpp"
#include "interplay/kernels/action_bounds.hpp"
#include "interplay/core/geometry.hpp"
#include "interplay/kernels/propagate.hpp"
#include "interplay/predict/mode_variants.hpp"
#include "interplay/routing/lane_matching.hpp"
#include "interplay/routing/route_search.hpp"
#include "interplay/eval/true_route.hpp"

#include <nlohmann/json.hpp>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>

namespace interplay {

namespace fit_detail {

std::vector<double> nelderMead(const std::function<double(const std::vector<double>&)>& f, std::vector<double> x0,
                               double step, std::size_t max_evaluations, double tolerance, std::size_t& evaluations) {
  const std::size_t n = x0.size();
  evaluations = 0;
  const auto eval = [&](const std::vector<double>& x) {
    ++evaluations;
    const double v = f(x);
    return std::isfinite(v) ? v : std::numeric_limits<double>::max();
  };
  std::vector<std::vector<double>> pts(n + 1, x0);
  std::vector<double> val(n + 1);
  for (std::size_t i = 0; i < n; ++i) pts[i + 1][i] += step;
  for (std::size_t i = 0; i <= n; ++i) val[i] = eval(pts[i]);
  std::vector<std::size_t> order(n + 1);
  while (evaluations < max_evaluations) {
    for (std::size_t i = 0; i <= n; ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return val[a] < val[b]; });
    const std::size_t best = order.front(), worst = order.back(), second = order[n - 1];
    if (std::abs(val[worst] - val[best]) <= tolerance * (1.0 + std::abs(val[best]))) break;
    std::vector<double> centre(n, 0.0);
    for (std::size_t i = 0; i <= n; ++i)
      if (i != worst)
        for (std::size_t d = 0; d < n; ++d) centre[d] += pts[i][d] / static_cast<double>(n);
    const auto along = [&](double t) {
      std::vector<double> x(n);
      for (std::size_t d = 0; d < n; ++d) x[d] = centre[d] + t * (pts[worst][d] - centre[d]);
      return x;
    };
    const std::vector<double> xr = along(-1.0);
    const double fr = eval(xr);
    if (fr < val[best]) {
      const std::vector<double> xe = along(-2.0);
      const double fe = eval(xe);
      if (fe < fr) {
        pts[worst] = xe;
        val[worst] = fe;
      } else {
        pts[worst] = xr;
        val[worst] = fr;
      }
      continue;
    }
    if (fr < val[second]) {
      pts[worst] = xr;
      val[worst] = fr;
      continue;
    }
    const bool outside = fr < val[worst];
    const std::vector<double> xc = along(outside ? -0.5 : 0.5);
    const double fc = eval(xc);
    if (fc < (outside ? fr : val[worst])) {
      pts[worst] = xc;
      val[worst] = fc;
      continue;
    }
    for (std::size_t i = 0; i <= n; ++i) {
      if (i == best) continue;
      for (std::size_t d = 0; d < n; ++d) pts[i][d] = pts[best][d] + 0.5 * (pts[i][d] - pts[best][d]);
      val[i] = eval(pts[i]);
    }
  }
  std::size_t best = 0;
  for (std::size_t i = 1; i <= n; ++i)
    if (val[i] < val[best]) best = i;
  return pts[best];
}

std::vector<double> sumRowsInFileOrder(const std::vector<double>& rows, std::size_t width) {
  if (rows.size() % (width + 1) != 0) throw Error("fit: contributions of " + std::to_string(rows.size()) + " values are not rows of " +
                                                 std::to_string(width + 1) + " (internal error)");
  std::vector<std::pair<double, std::size_t>> order;  // (file index, row start)
  for (std::size_t r = 0; r < rows.size(); r += width + 1) order.emplace_back(rows[r], r);
  std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<double> out(width, 0.0);
  for (const auto& [file, start] : order)
    for (std::size_t i = 0; i < width; ++i) out[i] += rows[start + 1 + i];
  return out;
}

namespace {

nlohmann::json::json_pointer configPointer(const nlohmann::json& j, const std::string& key) {
  const std::string what = "replay grid: '" + key + "' is not a real-valued key of the configuration";
  if (key.empty() || key.front() != '/') throw InputError(what + " (keys start with '/', e.g. /action/idm_time_headway_s)");
  try {
    nlohmann::json::json_pointer ptr(key);
    if (!j.contains(ptr) || !j.at(ptr).is_number_float()) throw InputError(what);
    return ptr;
  } catch (const nlohmann::json::exception&) {
    throw InputError(what);
  }
}

}  // namespace

double configValue(const FilterConfig& config, const std::string& key) {
  const nlohmann::json j = nlohmann::json::parse(toJson(config));
  return j.at(configPointer(j, key)).get<double>();
}

FilterConfig withConfigValue(const FilterConfig& config, const std::string& key, double value) {
  nlohmann::json j = nlohmann::json::parse(toJson(config));
  if (!std::isfinite(value)) throw InputError("replay grid: " + key + " = " + std::to_string(value) + " is not a finite number");
  j[configPointer(j, key)] = value;
  FilterConfig out = parseFilterConfig(j.dump(), "replay grid " + key);
  validate(out);
  return out;
}

}  // namespace fit_detail

namespace {

using kernels::ActionBounds;
using kernels::ManeuverBits;
using kernels::ParticleStore;
using kernels::SceneTables;

constexpr double kFutureWindow_s = 10.0;  // how far ahead passing orders are read
constexpr double kPersistWindow_s = 3.0;  // the persistent part of the residual: mean over this

// One vehicle at one step with everything its action's likelihood needs.
struct Sample {
  std::uint16_t slot = 0;
  AgentId id = 0;
  double accel = 0.0, yaw_rate = 0.0;       // recorded over the next step
  double pos_residual_x = 0.0, pos_residual_y = 0.0;  // kinematics under the recorded action
  std::size_t next = std::numeric_limits<std::size_t>::max();  // the same vehicle's sample one step later
};

struct Step {
  std::size_t file = 0;  // the position of its file among this process's files
  SceneTables tables;
  ParticleStore state;
  std::vector<ManeuverBits> known;
  std::vector<Sample> samples;
};

// A vehicle's state at a time (speed from the recorded velocity).
struct VehicleAt {
  const Track* track = nullptr;
  std::size_t index = 0;  // into track->points
};

std::size_t indexAt(const Track& tr, std::int64_t frame) {
  const auto it = std::lower_bound(tr.points.begin(), tr.points.end(), frame,
                                   [](const TrackPoint& p, std::int64_t f) { return p.frame_id < f; });
  if (it == tr.points.end() || it->frame_id != frame) return std::numeric_limits<std::size_t>::max();
  return static_cast<std::size_t>(it - tr.points.begin());
}

struct Dataset {
  std::vector<Step> steps;
  std::size_t vehicle_steps = 0, without_route = 0;
  // Standing vehicles: exposure (s) and starts, for the start rate.
  double standing_s = 0.0;
  std::size_t starts = 0;
};

// Sums of per-file contributions over every file of the fit, added in file order: here, or over
// every process through FitOptions::combine (each process holding some of the files). per_file[k]
// is the contribution (width values) of this process's k-th file.
struct FileSums {
  const FitOptions& options;
  std::vector<std::size_t> index;  // the global index of this process's k-th file
  std::vector<double> operator()(const std::vector<std::vector<double>>& per_file, std::size_t width) const {
    std::vector<double> rows;
    for (std::size_t k = 0; k < per_file.size(); ++k) {
      if (per_file[k].size() != width) throw Error("fit: a file's contribution has the wrong size (internal error)");
      rows.push_back(static_cast<double>(index[k]));
      rows.insert(rows.end(), per_file[k].begin(), per_file[k].end());
    }
    if (options.combine) return options.combine(rows, width);
    return fit_detail::sumRowsInFileOrder(rows, width);
  }
};

// Builds the hindsight steps of one file.
void addFile(const FitFile& file, std::size_t file_pos, const FilterConfig& cfg, Dataset& data) {
  const Map& map = *file.map;
  const TrackFile& tf = file.tracks;
  const double dt = cfg.action.dt_s;
  const auto frames_per_step = static_cast<std::int64_t>(std::llround(dt * 1000.0 / static_cast<double>(tf.frame_period_ms)));
  if (frames_per_step < 1) throw InputError(tf.path + ": the frame period is longer than the step dt_s");
  LaneMatchOptions lm;
  lm.max_heading_error_rad = cfg.lane_match_heading_rad;
  lm.lateral_margin_m = cfg.lane_match_margin_m;
  RouteSearchOptions rso;
  rso.horizon_m = cfg.route_horizon_m;
  RouteMatchOptions rmo;
  rmo.horizon_m = cfg.route_horizon_m;
  // Per vehicle id, the sample index of the previous step (to link residuals in time).
  std::map<AgentId, std::pair<std::size_t, std::size_t>> previous;  // id -> (step, sample)
  for (std::int64_t frame = tf.first_frame; frame + frames_per_step <= tf.last_frame; frame += frames_per_step) {
    std::vector<VehicleAt> now;
    for (const Track& tr : tf.vehicles) {
      const std::size_t i = indexAt(tr, frame);
      if (i == std::numeric_limits<std::size_t>::max()) continue;
      if (i + static_cast<std::size_t>(frames_per_step) >= tr.points.size()) continue;
      if (tr.points[i + static_cast<std::size_t>(frames_per_step)].frame_id != frame + frames_per_step) continue;
      now.push_back({&tr, i});
    }
    Step step;
    step.file = file_pos;
    std::vector<Route> routes;
    std::vector<VehicleAt> kept;
    for (const VehicleAt& va : now) {
      ++data.vehicle_steps;
      const TrackPoint& p = va.track->points[va.index];
      const TrackPoint& q = va.track->points[va.index + static_cast<std::size_t>(frames_per_step)];
      if (p.speed() < kStandingSpeed_mps) {
        data.standing_s += dt;
        if (q.speed() >= kStandingSpeed_mps) ++data.starts;
      }
      const auto matches = matchLanes(map, {p.x, p.y}, p.psi_rad, lm);
      if (matches.empty()) {
        ++data.without_route;
        continue;
      }
      const RouteSet rs = searchRoutes(map, matches, rso);
      std::vector<TrajectoryPoint> future;
      for (std::size_t k = va.index; k < va.track->points.size(); ++k) {
        const TrackPoint& f = va.track->points[k];
        future.push_back({f.t_s(), f.x, f.y, f.psi_rad, f.speed()});
      }
      const RouteMatch m = matchTrueRoute(map, rs.routes, future, rmo);
      if (m.consistent.empty() || kept.size() >= kernels::kMaxAgents) {
        ++data.without_route;
        continue;
      }
      const Route& r = rs.routes[m.consistent.front()];
      routes.push_back(extendRoute(map, r, r.start_s_m + std::max(detail::kTableLookahead_m, cfg.route_horizon_m)));
      kept.push_back(va);
    }
    if (kept.empty()) continue;
    const std::size_t K = kept.size();
    std::vector<std::vector<Route>> per_slot(K);
    std::vector<detail::SlotRoutes> slots(K);
    for (std::size_t i = 0; i < K; ++i) {
      per_slot[i] = {routes[i]};
      slots[i] = {true, kept[i].track->length_m, &per_slot[i]};
    }
    step.tables = detail::buildSceneTables(map, slots, cfg.action);
    step.state.resize(K, 1);
    // Arc lengths now and over the next seconds along each vehicle's own route.
    std::vector<std::vector<std::pair<double, double>>> fut(K);  // (t, s) pairs
    for (std::size_t i = 0; i < K; ++i) {
      const Track& tr = *kept[i].track;
      const TrackPoint& p = tr.points[kept[i].index];
      const kernels::RouteProfile& prof = step.tables.route(i, 0);
      double s = per_slot[i][0].path.project({p.x, p.y}).s_m;
      step.state.x[i] = p.x;
      step.state.y[i] = p.y;
      step.state.theta[i] = p.psi_rad;
      step.state.v[i] = p.speed();
      step.state.route[i] = 0;
      step.state.route_s[i] = s;
      for (std::size_t k = kept[i].index; k < tr.points.size() && tr.points[k].t_s() - p.t_s() <= kFutureWindow_s; ++k) {
        const TrackPoint& f = tr.points[k];
        if (k > kept[i].index) s = kernels::profileProject(prof, f.x, f.y, s - 1.0, s + 6.0);
        fut[i].push_back({f.t_s() - p.t_s(), s});
      }
    }
    const auto reachTime = [&](std::size_t i, double s_front) {
      const double half = 0.5 * step.tables.length_m[i];
      for (const auto& [t, s] : fut[i])
        if (s + half >= s_front) return t;
      return std::numeric_limits<double>::infinity();
    };
    step.known.assign(K, 0);
    for (std::size_t i = 0; i < K; ++i)
      for (std::size_t j = 0; j < K; ++j) {
        if (i == j) continue;
        const kernels::PairSlice& slice = step.tables.pair(i, 0, j, 0);
        for (std::uint32_t c = 0; c < slice.conflict_count; ++c) {
          const kernels::ConflictEntry& ce = step.tables.conflicts[slice.conflict_begin + c];
          if (ce.own_priority) continue;
          const double ti = reachTime(i, ce.own_entry), tj = reachTime(j, ce.other_entry);
          if (!std::isfinite(ti) && !std::isfinite(tj)) continue;
          step.known[i] |= ManeuverBits{1} << j;
          if (ti < tj) step.state.maneuver[i] |= ManeuverBits{1} << j;
          break;
        }
      }
    const std::size_t step_index = data.steps.size();
    for (std::size_t i = 0; i < K; ++i) {
      const Track& tr = *kept[i].track;
      const TrackPoint& p = tr.points[kept[i].index];
      const TrackPoint& q = tr.points[kept[i].index + static_cast<std::size_t>(frames_per_step)];
      Sample smp;
      smp.slot = static_cast<std::uint16_t>(i);
      smp.id = tr.id;
      smp.accel = (q.speed() - p.speed()) / dt;
      smp.yaw_rate = wrapAngle(q.psi_rad - p.psi_rad) / dt;
      const kernels::Kinematics k =
          kernels::integrate({p.x, p.y, p.psi_rad, p.speed()}, smp.accel, smp.yaw_rate, dt);
      smp.pos_residual_x = q.x - k.x;
      smp.pos_residual_y = q.y - k.y;
      const auto prev = previous.find(tr.id);
      if (prev != previous.end() && prev->second.first + 1 == step_index)
        data.steps[prev->second.first].samples[prev->second.second].next = step.samples.size();
      previous[tr.id] = {step_index, step.samples.size()};
      step.samples.push_back(smp);
    }
    data.steps.push_back(std::move(step));
  }
}

// The model's action for a sample under params.
struct ModelAction {
  double accel = 0.0, yaw_rate = 0.0;
  Influence influence = Influence::free;
};

ModelAction modelAction(const Step& st, const Sample& s, const kernels::PropagateParams& pp) {
  const ActionBounds b = kernels::actionBounds(st.state, st.tables, pp, s.slot, 0);
  const double offset = pp.action.sampling_sigma_factor * pp.action.sigma_accel_mps2;
  ModelAction m;
  m.accel = kernels::meanAccelerationWithOffset(b.range, offset, pp.action);
  m.yaw_rate = b.lane_keeping_yaw_rate;
  m.influence = static_cast<Influence>(kernels::explain(b, m.accel, offset).kind);
  return m;
}

double logNormal(double x, double mu, double sigma) {
  const double z = (x - mu) / sigma;
  return -0.5 * z * z - std::log(sigma) - 0.5 * std::log(2.0 * std::numbers::pi);
}

// The recorded accelerations are clipped to the vehicle range the filter samples in.
double clippedAccel(const Sample& s, const kernels::ActionParams& a) { return std::clamp(s.accel, a.accel_min_mps2, a.accel_max_mps2); }

// Sum over every sample of fn(step, sample, model action), in a fixed order (deterministic).
template <class Fn>
double sumOverSamples(std::vector<Step>& steps, const FileSums& sums, const kernels::ActionParams& params, bool refresh, Fn fn) {
  std::vector<double> per_step(steps.size(), 0.0);
  kernels::PropagateParams pp;
  pp.action = params;
  pp.maneuvers = true;
  tbb::parallel_for(std::size_t{0}, steps.size(), [&](std::size_t k) {
    Step& st = steps[k];
    if (refresh) kernels::refreshCurves(st.tables, params);
    kernels::PropagateParams p = pp;
    p.maneuver_known = st.known.data();
    double sum = 0.0;
    for (const Sample& s : st.samples) sum += fn(st, s, modelAction(st, s, p));
    per_step[k] = sum;
  });
  std::vector<std::vector<double>> per_file(sums.index.size(), std::vector<double>(1, 0.0));
  for (std::size_t k = 0; k < steps.size(); ++k) per_file[steps[k].file][0] += per_step[k];
  return sums(per_file, 1).front();
}

// A parameter fitted within a plausible range [lo, hi]: value = lo + (hi - lo) / (1 + exp(-u)).
// The ranges keep the fit physical (a braking of -400 m/s^2 is "no influence" in disguise); a
// value at its range's edge is reported as such. `guess` starts a parameter whose starting value
// lies outside the range (an option that is off, 0).
struct BoundedParam {
  const char* key;
  double kernels::ActionParams::*field;
  double lo, hi, guess;
};

constexpr BoundedParam kActionParams[] = {
    {"/action/idm_accel_mps2", &kernels::ActionParams::idm_accel_mps2, 0.1, 4.0, 1.0},
    {"/action/idm_brake_mps2", &kernels::ActionParams::idm_brake_mps2, -8.0, -0.3, -1.5},
    {"/action/idm_time_headway_s", &kernels::ActionParams::idm_time_headway_s, 0.0, 4.0, 1.0},
    {"/action/idm_min_gap_m", &kernels::ActionParams::idm_min_gap_m, 0.1, 10.0, 2.0},
    {"/action/desired_speed_factor", &kernels::ActionParams::desired_speed_factor, 0.3, 3.0, 1.0},
    {"/action/lat_accel_max_mps2", &kernels::ActionParams::lat_accel_max_mps2, 0.5, 15.0, 2.0},
    {"/action/conflict_time_gap_s", &kernels::ActionParams::conflict_time_gap_s, 0.0, 5.0, 1.0},
    {"/action/yield_time_gap_s", &kernels::ActionParams::yield_time_gap_s, 0.0, 5.0, 1.0},
    {"/action/sigma_accel_mps2", &kernels::ActionParams::sigma_accel_mps2, 0.05, 5.0, 0.5},
    {"/action/sampling_sigma_factor", &kernels::ActionParams::sampling_sigma_factor, 0.0, 3.0, 1.0},
};

constexpr BoundedParam kYawParams[] = {
    {"/action/lookahead_time_s", &kernels::ActionParams::lookahead_time_s, 0.1, 6.0, 1.0},
    {"/action/lookahead_min_m", &kernels::ActionParams::lookahead_min_m, 1.0, 30.0, 3.0},
    {"/action/lateral_offset_time_s", &kernels::ActionParams::lateral_offset_time_s, 0.01, 20.0, 1.0},
    {"/action/sigma_yaw_rate_rps", &kernels::ActionParams::sigma_yaw_rate_rps, 0.005, 1.0, 0.05},
};

double logistic(double u) { return 1.0 / (1.0 + std::exp(-u)); }

template <std::size_t N>
std::vector<double> toUnbounded(const kernels::ActionParams& a, const BoundedParam (&ps)[N]) {
  std::vector<double> u;
  for (const BoundedParam& p : ps) {
    double v = a.*p.field;
    if (!(v > p.lo && v < p.hi)) v = p.guess;
    const double q = (v - p.lo) / (p.hi - p.lo);
    u.push_back(std::log(q / (1.0 - q)));
  }
  return u;
}

template <std::size_t N>
kernels::ActionParams fromUnbounded(kernels::ActionParams a, const std::vector<double>& u, const BoundedParam (&ps)[N]) {
  for (std::size_t i = 0; i < N; ++i) a.*(ps[i].field) = ps[i].lo + (ps[i].hi - ps[i].lo) * logistic(std::clamp(u[i], -30.0, 30.0));
  return a;
}

// Standard errors from the diagonal of the Hessian of the negative log-likelihood in the
// unbounded space (central differences), mapped to natural units by the delta method.
template <std::size_t N>
std::vector<double> standardErrors(const std::function<double(const std::vector<double>&)>& nll, const std::vector<double>& u,
                                   const BoundedParam (&ps)[N]) {
  std::vector<double> se(N, std::nan(""));
  const double f0 = nll(u), h = 1e-2;
  for (std::size_t i = 0; i < N; ++i) {
    std::vector<double> up = u, dn = u;
    up[i] += h;
    dn[i] -= h;
    const double curv = (nll(up) - 2.0 * f0 + nll(dn)) / (h * h);
    const double s = logistic(u[i]);
    if (curv > 0.0) se[i] = (ps[i].hi - ps[i].lo) * s * (1.0 - s) / std::sqrt(curv);
  }
  return se;
}

// "at the range's edge" notes for fitted values within 1 % of the range of an end.
template <std::size_t N>
std::string edgeNotes(const kernels::ActionParams& a, const BoundedParam (&ps)[N]) {
  std::string out;
  for (const BoundedParam& p : ps) {
    const double v = a.*p.field, margin = 0.01 * (p.hi - p.lo);
    if (v < p.lo + margin || v > p.hi - margin) {
      std::ostringstream o;
      o << (out.empty() ? "" : "; ") << p.key << " at the " << (v < p.lo + margin ? "lower" : "upper") << " end of its range [" << p.lo
        << ", " << p.hi << "]";
      out += o.str();
    }
  }
  return out;
}

void refreshAllCurves(std::vector<Step>& steps, const kernels::ActionParams& params) {
  tbb::parallel_for(std::size_t{0}, steps.size(), [&](std::size_t k) { kernels::refreshCurves(steps[k].tables, params); });
}

// One maximum-likelihood stage: Nelder-Mead over the parameters `ps` from `start`, where ll(params)
// is the summed log-likelihood of the samples; the fitted parameters go to `fitted`.
template <std::size_t K, class LogLikelihood>
FitStage likelihoodStage(const std::string& name, const kernels::ActionParams& start, const BoundedParam (&ps)[K],
                         std::size_t samples, const FitOptions& options, LogLikelihood&& ll, kernels::ActionParams& fitted) {
  const double n = static_cast<double>(samples);
  std::size_t calls = 0;
  const auto nll = [&](const std::vector<double>& u) {  // per sample, so the simplex tolerance is relative
    if (++calls % 10 == 0 && options.progress)
      options.progress(name, std::min(1.0, static_cast<double>(calls) / static_cast<double>(options.max_evaluations)));
    return -ll(fromUnbounded(start, u, ps)) / n;
  };
  FitStage st;
  st.name = name;
  st.samples = samples;
  st.loglik_before = ll(start);
  const std::vector<double> u = fit_detail::nelderMead(nll, toUnbounded(start, ps), 0.5, options.max_evaluations, 1e-7, st.evaluations);
  fitted = fromUnbounded(start, u, ps);
  st.loglik_after = -nll(u) * n;
  const std::vector<double> se = standardErrors(nll, u, ps);
  for (std::size_t i = 0; i < K; ++i)
    st.parameters.push_back({ps[i].key, start.*(ps[i].field), fitted.*(ps[i].field), se[i] / std::sqrt(n)});
  st.note = "standard errors from the Hessian's diagonal; consecutive samples are correlated, so they are lower bounds";
  if (const std::string edges = edgeNotes(fitted, ps); !edges.empty()) st.note += "; " + edges;
  return st;
}

// What the fit's filter replays evaluate: the interactive model with `cfg`, ML-FDE at 1, 3 and 5 s.
EvalOptions replayOptions(const FilterConfig& cfg) {
  EvalOptions eo;
  eo.models = {"interactive"};
  eo.horizons_s = {1.0, 3.0, 5.0};
  eo.filter = cfg;
  eo.max_combinations = 64;
  return eo;
}

// The filter replay of every file (the first filter_duration_s of each, or all) with `cfg`: route KL
// and ML-FDE over all files, each file replayed on its own (the parts of an evaluation) and the
// sums added in file order.
ReplayScore replayScore(const std::vector<FitFile>& files, const FileSums& sums, const FilterConfig& cfg, const FitOptions& options) {
  std::vector<std::vector<double>> per_file(files.size());
  const EvalOptions eo = replayOptions(cfg);
  for (std::size_t f = 0; f < files.size(); ++f) {
    const TrackFile tf = options.filter_duration_s > 0.0 ? sliceTracks(files[f].tracks, options.filter_duration_s) : files[f].tracks;
    const EvalReport er = evaluateFile(files[f].map, tf, eo, sums.index[f]);
    const MetricSet& m = er.models.front().all;
    per_file[f] = {m.route_kl.sum, static_cast<double>(m.route_kl.n)};
    for (std::size_t h = 0; h < 3; ++h) {
      per_file[f].push_back(m.ml_fde[h].sum);
      per_file[f].push_back(static_cast<double>(m.ml_fde[h].n));
    }
  }
  const std::vector<double> tot = sums(per_file, 8);
  const auto mean = [](double sum, double n) { return n > 0.0 ? sum / n : std::nan(""); };
  ReplayScore score;
  score.route_kl = mean(tot[0], tot[1]);
  score.ml_fde_1s = mean(tot[2], tot[3]);
  score.ml_fde_3s = mean(tot[4], tot[5]);
  score.ml_fde_5s = mean(tot[6], tot[7]);
  score.samples = static_cast<std::size_t>(tot[1]);
  score.predictions_3s = static_cast<std::size_t>(tot[5]);
  return score;
}

}  // namespace

void checkReplayGrids(const FitOptions& options) {
  for (const ReplayGrid& g : options.replay_grids) {
    if (g.key == "/likelihood_power" && !options.likelihood_powers.empty())
      throw InputError("replay grid: /likelihood_power is chosen by the tempering (give --no-tempering to grid it)");
    for (double v : g.values) checkEvalOptions(replayOptions(fit_detail::withConfigValue(options.start, g.key, v)));
  }
}

FitReport fitModel(const std::vector<FitFile>& files, const FitOptions& options) {
  FitReport report;
  FilterConfig cfg = options.start;
  validate(cfg);
  checkReplayGrids(options);  // bad keys or values fail before the long stages
  const auto progress = [&](const std::string& stage, double f) {
    if (options.progress) options.progress(stage, f);
  };
  FileSums sums{options, options.file_indices};
  if (sums.index.empty())
    for (std::size_t f = 0; f < files.size(); ++f) sums.index.push_back(f);
  if (sums.index.size() != files.size())
    throw InputError("fit: " + std::to_string(options.file_indices.size()) + " file indices for " + std::to_string(files.size()) + " files");
  Dataset data;
  std::vector<std::vector<double>> counts(files.size());  // per file: vehicle steps, without route, samples, standing s, starts
  for (std::size_t f = 0; f < files.size(); ++f) {
    progress("hindsight routes", static_cast<double>(f) / static_cast<double>(files.size()));
    report.files.push_back(files[f].tracks.path);
    Dataset one;
    addFile(files[f], f, cfg, one);
    std::size_t samples = 0;
    for (Step& st : one.steps) {
      samples += st.samples.size();
      data.steps.push_back(std::move(st));
    }
    counts[f] = {static_cast<double>(one.vehicle_steps), static_cast<double>(one.without_route), static_cast<double>(samples),
                 one.standing_s, static_cast<double>(one.starts)};
  }
  progress("hindsight routes", 1.0);
  const std::vector<double> total = sums(counts, 5);
  data.vehicle_steps = static_cast<std::size_t>(total[0]);
  data.without_route = static_cast<std::size_t>(total[1]);
  const auto n_samples = static_cast<std::size_t>(total[2]);
  data.standing_s = total[3];
  data.starts = static_cast<std::size_t>(total[4]);
  report.vehicle_steps = data.vehicle_steps;
  report.samples = n_samples;
  report.samples_without_route = data.without_route;
  if (n_samples < 20) throw InputError("fit: only " + std::to_string(n_samples) + " usable vehicle steps in the files (need 20)");
  const double N = static_cast<double>(n_samples);

  // --- 1. the action model by maximum likelihood of the recorded accelerations.
  const kernels::ActionParams start_action = cfg.action;
  report.stages.push_back(likelihoodStage("action", start_action, kActionParams, n_samples, options, [&](const kernels::ActionParams& a) {
    return sumOverSamples(data.steps, sums, a, true, [&](const Step&, const Sample& s, const ModelAction& m) {
      return logNormal(clippedAccel(s, a), m.accel, a.sigma_accel_mps2);
    });
  }, cfg.action));
  // The curve speeds of the fitted a_lat and desired speed from here on.
  refreshAllCurves(data.steps, cfg.action);

  // --- 2. lane keeping by maximum likelihood of the recorded yaw rates.
  const kernels::ActionParams after_accel = cfg.action;
  report.stages.push_back(likelihoodStage("lane keeping", after_accel, kYawParams, n_samples, options, [&](const kernels::ActionParams& a) {
    return sumOverSamples(data.steps, sums, a, false, [&](const Step&, const Sample& s, const ModelAction& m) {
      return logNormal(std::clamp(s.yaw_rate, -a.yaw_rate_max_rps, a.yaw_rate_max_rps), m.yaw_rate, a.sigma_yaw_rate_rps);
    });
  }, cfg.action));

  // --- How much each influence explains, before and after.
  {
    std::vector<std::array<double, 3 * kInfluenceCount>> per_step(data.steps.size());
    for (int pass = 0; pass < 2; ++pass) {
      const kernels::ActionParams a = pass == 0 ? start_action : cfg.action;
      for (auto& arr : per_step) arr.fill(0.0);
      kernels::PropagateParams pp;
      pp.action = a;
      tbb::parallel_for(std::size_t{0}, data.steps.size(), [&](std::size_t q) {
        Step& st = data.steps[q];
        kernels::refreshCurves(st.tables, a);
        kernels::PropagateParams p = pp;
        p.maneuver_known = st.known.data();
        for (const Sample& s : st.samples) {
          const ModelAction m = modelAction(st, s, p);
          const auto kind = static_cast<std::size_t>(m.influence);
          per_step[q][3 * kind] += 1.0;
          per_step[q][3 * kind + 1] += logNormal(clippedAccel(s, a), m.accel, a.sigma_accel_mps2);
          per_step[q][3 * kind + 2] += clippedAccel(s, a) - m.accel;
        }
      });
      std::vector<std::vector<double>> per_file(files.size(), std::vector<double>(3 * kInfluenceCount, 0.0));
      for (std::size_t q = 0; q < data.steps.size(); ++q)
        for (std::size_t i = 0; i < 3 * kInfluenceCount; ++i) per_file[data.steps[q].file][i] += per_step[q][i];
      const std::vector<double> tot = sums(per_file, 3 * kInfluenceCount);
      for (std::size_t kind = 0; kind < kInfluenceCount; ++kind) {
        InfluenceFit& inf = report.influences[kind];
        inf.influence = static_cast<Influence>(kind);
        const double n = tot[3 * kind];
        (pass == 0 ? inf.samples_before : inf.samples_after) = static_cast<std::size_t>(n);
        (pass == 0 ? inf.loglik_before : inf.loglik_after) = n > 0 ? tot[3 * kind + 1] / n : 0.0;
        (pass == 0 ? inf.residual_before : inf.residual_after) = n > 0 ? tot[3 * kind + 2] / n : 0.0;
      }
    }
  }

  // --- 3. continuity: residual autocorrelation and the persistent spread; 5. Q from positions.
  {
    kernels::PropagateParams pp;
    pp.action = cfg.action;
    std::vector<std::vector<std::pair<double, double>>> res(data.steps.size());  // (accel, yaw) residuals
    tbb::parallel_for(std::size_t{0}, data.steps.size(), [&](std::size_t q) {
      Step& st = data.steps[q];
      kernels::PropagateParams p = pp;
      p.maneuver_known = st.known.data();
      for (const Sample& s : st.samples) {
        const ModelAction m = modelAction(st, s, p);
        res[q].push_back({clippedAccel(s, cfg.action) - m.accel, s.yaw_rate - m.yaw_rate});
      }
    });
    // Per file: saa, sa0, sa1, syy, sy0, sy1, pairs, qx, qy, windows, sum of the window means.
    std::vector<std::vector<double>> per_file(files.size(), std::vector<double>(11, 0.0));
    std::vector<double> window_means;
    std::vector<std::size_t> window_file;
    const auto per_window = static_cast<std::size_t>(std::llround(kPersistWindow_s / cfg.action.dt_s));
    for (std::size_t q = 0; q < data.steps.size(); ++q)
      for (std::size_t i = 0; i < data.steps[q].samples.size(); ++i) {
        const Sample& s = data.steps[q].samples[i];
        std::vector<double>& f = per_file[data.steps[q].file];
        f[7] += s.pos_residual_x * s.pos_residual_x;
        f[8] += s.pos_residual_y * s.pos_residual_y;
        if (s.next != std::numeric_limits<std::size_t>::max() && q + 1 < data.steps.size()) {
          const auto [a0, y0] = res[q][i];
          const auto [a1, y1] = res[q + 1][s.next];
          f[0] += a0 * a1;
          f[1] += a0 * a0;
          f[2] += a1 * a1;
          f[3] += y0 * y1;
          f[4] += y0 * y0;
          f[5] += y1 * y1;
          f[6] += 1.0;
        }
      }
    // Windows: follow each chain of samples that starts at a step where the vehicle was not
    // sampled the step before, cut into windows of kPersistWindow_s.
    std::vector<std::vector<std::uint8_t>> has_prev(data.steps.size());
    for (std::size_t q = 0; q < data.steps.size(); ++q) has_prev[q].assign(data.steps[q].samples.size(), 0);
    for (std::size_t q = 0; q + 1 < data.steps.size(); ++q)
      for (const Sample& s : data.steps[q].samples)
        if (s.next != std::numeric_limits<std::size_t>::max()) has_prev[q + 1][s.next] = 1;
    for (std::size_t q = 0; q < data.steps.size(); ++q)
      for (std::size_t i = 0; i < data.steps[q].samples.size(); ++i) {
        if (has_prev[q][i]) continue;
        std::size_t cq = q, ci = i, count = 0;
        double sum = 0.0;
        while (true) {
          sum += res[cq][ci].first;
          if (++count == per_window) {
            window_means.push_back(sum / static_cast<double>(count));
            window_file.push_back(data.steps[q].file);
            per_file[data.steps[q].file][9] += 1.0;
            per_file[data.steps[q].file][10] += window_means.back();
            sum = 0.0;
            count = 0;
          }
          const std::size_t nx = data.steps[cq].samples[ci].next;
          if (nx == std::numeric_limits<std::size_t>::max() || cq + 1 >= data.steps.size()) break;
          ++cq;
          ci = nx;
        }
      }
    const std::vector<double> tot = sums(per_file, 11);
    const double saa = tot[0], sa0 = tot[1], sa1 = tot[2], syy = tot[3], sy0 = tot[4], sy1 = tot[5], qx = tot[7], qy = tot[8];
    const auto pairs = static_cast<std::size_t>(tot[6]);
    const auto windows = static_cast<std::size_t>(tot[9]);
    const double mean_w = windows > 0 ? tot[10] / static_cast<double>(windows) : 0.0;
    std::vector<std::vector<double>> squares(files.size(), std::vector<double>(1, 0.0));
    for (std::size_t w = 0; w < window_means.size(); ++w) squares[window_file[w]][0] += (window_means[w] - mean_w) * (window_means[w] - mean_w);
    const double var_w = sums(squares, 1).front() / static_cast<double>(std::max<std::size_t>(1, windows - (windows > 0 ? 1 : 0)));
    const double dt = cfg.action.dt_s;
    FitStage st;
    st.name = "continuity and noise";
    st.samples = pairs;
    const double rho_a = pairs > 0 ? saa / std::sqrt(sa0 * sa1) : 0.0;
    const double rho_y = pairs > 0 ? syy / std::sqrt(sy0 * sy1) : 0.0;
    const auto tau = [&](double rho) { return rho > 0.0 && rho < 1.0 ? -dt / std::log(rho) : 0.0; };
    const kernels::ActionParams before = cfg.action;
    cfg.action.rollout_accel_relax_s = tau(rho_a);
    cfg.action.rollout_yaw_relax_s = tau(rho_y);
    // The rollouts take the model's mean action: the fitted sampling mean.
    cfg.action.rollout_sigma_factor = cfg.action.sampling_sigma_factor;
    const double spread_before = cfg.mode_speed_spread_mps2;
    cfg.mode_speed_spread_mps2 = windows > 1 ? std::sqrt(var_w) : 0.0;
    const StateSigma q_before = cfg.process_noise;
    cfg.process_noise.x_m = std::sqrt(qx / N);
    cfg.process_noise.y_m = std::sqrt(qy / N);
    const double rate_before = cfg.standing_start_rate_per_s;
    cfg.standing_start_rate_per_s = data.standing_s > 0.0 ? static_cast<double>(data.starts) / data.standing_s : 0.0;
    st.parameters = {
        {"/action/rollout_accel_relax_s", before.rollout_accel_relax_s, cfg.action.rollout_accel_relax_s, std::nan("")},
        {"/action/rollout_yaw_relax_s", before.rollout_yaw_relax_s, cfg.action.rollout_yaw_relax_s, std::nan("")},
        {"/action/rollout_sigma_factor", before.rollout_sigma_factor, cfg.action.rollout_sigma_factor, std::nan("")},
        {"/mode_speed_spread_mps2", spread_before, cfg.mode_speed_spread_mps2,
         windows > 1 ? cfg.mode_speed_spread_mps2 / std::sqrt(2.0 * static_cast<double>(windows - 1)) : std::nan("")},
        {"/process_noise/x_m", q_before.x_m, cfg.process_noise.x_m, std::nan("")},
        {"/process_noise/y_m", q_before.y_m, cfg.process_noise.y_m, std::nan("")},
        {"/standing_start_rate_per_s", rate_before, cfg.standing_start_rate_per_s,
         data.starts > 0 ? cfg.standing_start_rate_per_s / std::sqrt(static_cast<double>(data.starts)) : std::nan("")},
    };
    std::ostringstream note;
    note << "lag-one residual autocorrelation: acceleration " << rho_a << ", yaw rate " << rho_y << " (" << pairs
         << " pairs); " << windows << " windows of " << kPersistWindow_s << " s for the spread; "
         << data.starts << " starts in " << data.standing_s << " s standing; Q_theta and Q_v are kept (the recorded "
         << "action explains heading and speed exactly, so their residuals carry no information)";
    st.note = note.str();
    report.stages.push_back(std::move(st));
  }

  // --- 6. replay grids: a parameter chosen by the ML-FDE at 3 s of filter replays.
  for (const ReplayGrid& g : options.replay_grids) {
    const double current = fit_detail::configValue(cfg, g.key);
    std::vector<double> values{current};
    for (double v : g.values)
      if (std::find(values.begin(), values.end(), v) == values.end()) values.push_back(v);
    double best = std::numeric_limits<double>::infinity(), best_value = current;
    std::size_t best_predictions = 0;
    for (std::size_t k = 0; k < values.size(); ++k) {
      GridScore score;
      static_cast<ReplayScore&>(score) = replayScore(files, sums, fit_detail::withConfigValue(cfg, g.key, values[k]), options);
      score.key = g.key;
      score.value = values[k];
      score.current = k == 0;
      report.grid.push_back(score);
      if (k == 0) best_predictions = score.predictions_3s;
      if (score.ml_fde_3s < best) {  // ties keep the earlier value: the current one first; NaN never wins
        best = score.ml_fde_3s;
        best_value = values[k];
        best_predictions = score.predictions_3s;
      }
      progress("replay grid " + g.key, static_cast<double>(k + 1) / static_cast<double>(values.size()));
    }
    FitStage st;
    st.name = "replay grid";
    st.samples = best_predictions;
    st.parameters.push_back({g.key, current, best_value, std::nan("")});
    st.note = std::isfinite(best) ? "chosen by the mean ML-FDE at 3 s of filter replays (lower is better), everything else kept; see grid"
                                  : "no prediction was scored at 3 s in the replays (files or --filter-duration too short): kept";
    cfg = fit_detail::withConfigValue(cfg, g.key, best_value);
    report.stages.push_back(std::move(st));
  }

  // --- 7. tempering by the route log score of filter replays.
  if (!options.likelihood_powers.empty()) {
    double best = std::numeric_limits<double>::infinity();
    double best_power = cfg.likelihood_power;
    for (std::size_t g = 0; g < options.likelihood_powers.size(); ++g) {
      FilterConfig tempered = cfg;
      tempered.likelihood_power = options.likelihood_powers[g];
      PowerScore score;
      static_cast<ReplayScore&>(score) = replayScore(files, sums, tempered, options);
      score.power = tempered.likelihood_power;
      report.powers.push_back(score);
      if (score.route_kl < best) {
        best = score.route_kl;
        best_power = score.power;
      }
      progress("tempering", static_cast<double>(g + 1) / static_cast<double>(options.likelihood_powers.size()));
    }
    FitStage st;
    st.name = "tempering";
    st.samples = report.powers.empty() ? 0 : report.powers.front().samples;
    st.parameters.push_back({"/likelihood_power", cfg.likelihood_power, best_power, std::nan("")});
    st.note = "chosen by the mean route KL of filter replays (lower is better); see powers";
    cfg.likelihood_power = best_power;
    report.stages.push_back(std::move(st));
  }
  validate(cfg);
  report.config = cfg;
  return report;
}

std::string fitReportJson(const FitReport& r, int indent) {
  using nlohmann::json;
  json j;
  j["files"] = r.files;
  j["vehicle_steps"] = r.vehicle_steps;
  j["samples"] = r.samples;
  j["samples_without_route"] = r.samples_without_route;
  const auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  j["stages"] = json::array();
  for (const FitStage& s : r.stages) {
    json st{{"name", s.name}, {"samples", s.samples}, {"loglik_before", num(s.loglik_before)},
            {"loglik_after", num(s.loglik_after)}, {"evaluations", s.evaluations}, {"note", s.note}};
    st["parameters"] = json::array();
    for (const FitParameter& p : s.parameters)
      st["parameters"].push_back({{"key", p.key}, {"before", num(p.before)}, {"value", num(p.value)}, {"std_error", num(p.std_error)}});
    j["stages"].push_back(std::move(st));
  }
  j["influences"] = json::array();
  for (const InfluenceFit& f : r.influences)
    j["influences"].push_back({{"influence", toString(f.influence)},
                               {"samples_before", f.samples_before},
                               {"samples_after", f.samples_after},
                               {"loglik_before", num(f.loglik_before)},
                               {"loglik_after", num(f.loglik_after)},
                               {"residual_before", num(f.residual_before)},
                               {"residual_after", num(f.residual_after)}});
  j["powers"] = json::array();
  for (const PowerScore& p : r.powers)
    j["powers"].push_back({{"power", p.power}, {"route_kl", num(p.route_kl)}, {"ml_fde_1s", num(p.ml_fde_1s)},
                           {"ml_fde_3s", num(p.ml_fde_3s)}, {"ml_fde_5s", num(p.ml_fde_5s)},
                           {"samples", p.samples}});
  j["grid"] = json::array();
  for (const GridScore& g : r.grid)
    j["grid"].push_back({{"key", g.key}, {"value", g.value}, {"current", g.current}, {"route_kl", num(g.route_kl)},
                         {"ml_fde_1s", num(g.ml_fde_1s)}, {"ml_fde_3s", num(g.ml_fde_3s)}, {"ml_fde_5s", num(g.ml_fde_5s)},
                         {"samples", g.samples}, {"predictions_3s", g.predictions_3s}});
  j["notes"] = r.notes;
  j["config"] = json::parse(toJson(r.config));
  return j.dump(indent);
}

std::string fitReportText(const FitReport& r) {
  std::ostringstream o;
  o << std::setprecision(4);
  o << r.files.size() << " files, " << r.vehicle_steps << " vehicle steps, " << r.samples << " samples with a hindsight route ("
    << r.samples_without_route << " without)\n";
  for (const FitStage& s : r.stages) {
    o << "\n== " << s.name << " (" << s.samples << " samples";
    if (s.evaluations > 0) o << ", " << s.evaluations << " evaluations";
    o << ")";
    if (s.loglik_before != 0.0 || s.loglik_after != 0.0) o << ": log-likelihood " << s.loglik_before << " -> " << s.loglik_after;
    o << "\n";
    for (const FitParameter& p : s.parameters) {
      o << "  " << std::left << std::setw(34) << p.key << std::right << std::setw(10) << p.before << " -> " << std::setw(10) << p.value;
      if (std::isfinite(p.std_error)) o << "  +- " << p.std_error;
      o << "\n";
    }
    if (!s.note.empty()) o << "  (" << s.note << ")\n";
  }
  o << "\n== what binds the action (samples; mean log-likelihood; mean residual m/s^2), before -> after\n";
  for (const InfluenceFit& f : r.influences) {
    if (f.samples_before == 0 && f.samples_after == 0) continue;
    o << "  " << std::left << std::setw(17) << toString(f.influence) << std::right << std::setw(8) << f.samples_before << " -> "
      << std::setw(8) << f.samples_after << "   " << std::setw(8) << f.loglik_before << " -> " << std::setw(8) << f.loglik_after
      << "   " << std::setw(8) << f.residual_before << " -> " << std::setw(8) << f.residual_after << "\n";
  }
  for (std::size_t k = 0; k < r.grid.size(); ++k) {
    const GridScore& g = r.grid[k];
    if (k == 0 || g.key != r.grid[k - 1].key)
      o << "\n== replay grid " << g.key << " (filter replays): value, route KL, ML-FDE 1 s, 3 s, 5 s\n";
    o << "  " << std::setw(10) << g.value << std::setw(10) << g.route_kl << std::setw(10) << g.ml_fde_1s << std::setw(10) << g.ml_fde_3s
      << std::setw(10) << g.ml_fde_5s << (g.current ? "  (before)" : "") << "\n";
  }
  if (!r.powers.empty()) {
    o << "\n== tempering (filter replays): power, route KL, ML-FDE 1 s, 3 s, 5 s\n";
    for (const PowerScore& p : r.powers)
      o << "  " << std::setw(8) << p.power << std::setw(10) << p.route_kl << std::setw(10) << p.ml_fde_1s << std::setw(10) << p.ml_fde_3s
        << std::setw(10) << p.ml_fde_5s << "\n";
  }
  return o.str();
}

}  // namespace interplay
