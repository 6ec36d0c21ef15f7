#include "interplay/eval/breakdown.hpp"

#include "eval_detail.hpp"

#include "interplay/error.hpp"
#include "interplay/eval/metrics.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace interplay {

namespace {

using eval_detail::horizonKey;
using eval_detail::kTimeEps_s;

constexpr std::array<const char*, 4> kSpeedBands{"standing", "<4", "4-8", ">=8"};

std::string number(const std::optional<double>& v) {
  if (!v) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", *v);
  return buf;
}

BreakdownGroup emptyGroup(std::size_t horizons) {
  BreakdownGroup g;
  for (auto* v : {&g.ml_fde, &g.along, &g.along_abs, &g.across_abs}) v->assign(horizons, BreakdownGroup::Mean{});
  return g;
}

void addTo(BreakdownGroup::Mean& m, const std::optional<double>& v) {
  if (!v) return;
  m.sum += *v;
  ++m.n;
}

void addRow(BreakdownGroup& g, const BreakdownRow& row) {
  ++g.samples;
  for (std::size_t h = 0; h < g.ml_fde.size(); ++h) {
    addTo(g.ml_fde[h], row.ml_fde[h]);
    addTo(g.along[h], row.along_m[h]);
    if (row.along_m[h]) addTo(g.along_abs[h], std::abs(*row.along_m[h]));
    if (row.across_m[h]) addTo(g.across_abs[h], std::abs(*row.across_m[h]));
  }
  addTo(g.p_true_route, row.p_true_route);
}

BreakdownGroup& groupOf(std::vector<std::pair<std::string, BreakdownGroup>>& groups, const std::string& key,
                        std::size_t horizons) {
  for (auto& [k, g] : groups)
    if (k == key) return g;
  groups.emplace_back(key, emptyGroup(horizons));
  return groups.back().second;
}

}  // namespace

const char* speedBand(double speed_mps) {
  if (speed_mps < kStandingSpeed_mps) return kSpeedBands[0];
  if (speed_mps < 4.0) return kSpeedBands[1];
  if (speed_mps < 8.0) return kSpeedBands[2];
  return kSpeedBands[3];
}

std::optional<Influence> bindingInfluence(const AgentMode& mode, double t0_s, double window_s) {
  if (mode.explanation.empty()) return std::nullopt;
  if (mode.explanation.size() != mode.points.size())
    throw InputError("breakdown: a mode has " + std::to_string(mode.explanation.size()) + " action explanations for " +
                     std::to_string(mode.points.size()) + " points; expected one per point");
  std::array<std::size_t, kInfluenceCount> count{};
  std::array<std::size_t, kInfluenceCount> first{};
  first.fill(mode.points.size());
  for (std::size_t k = 0; k < mode.points.size(); ++k) {
    const double t = mode.points[k].t_s;
    if (t <= t0_s + kTimeEps_s || t > t0_s + window_s + kTimeEps_s) continue;
    const auto i = static_cast<std::size_t>(mode.explanation[k].influence);
    if (i >= kInfluenceCount) throw InputError("breakdown: influence " + std::to_string(i) + " out of range");
    ++count[i];
    first[i] = std::min(first[i], k);
  }
  std::optional<std::size_t> best;
  for (std::size_t i = 0; i < kInfluenceCount; ++i) {
    if (count[i] == 0) continue;
    if (!best || count[i] > count[*best] || (count[i] == count[*best] && first[i] < first[*best])) best = i;
  }
  if (!best) return std::nullopt;
  return static_cast<Influence>(*best);
}

double uniformRouteKl(std::size_t k_true, std::size_t k) {
  if (k_true == 0 || k_true > k)
    throw InputError("uniformRouteKl: " + std::to_string(k_true) + " consistent of " + std::to_string(k) +
                     " hypotheses; expected 0 < consistent <= hypotheses");
  return -std::log(static_cast<double>(k_true) / static_cast<double>(k));
}

std::optional<KinematicsAtT0> kinematicsAt(std::span<const TrajectoryPoint> truth, double t0_s) {
  const auto it = std::lower_bound(truth.begin(), truth.end(), t0_s - kTimeEps_s,
                                   [](const TrajectoryPoint& p, double t) { return p.t_s < t; });
  if (it == truth.end() || std::abs(it->t_s - t0_s) > kTimeEps_s) return std::nullopt;
  const auto i = static_cast<std::size_t>(it - truth.begin());
  KinematicsAtT0 out;
  out.speed_mps = truth[i].v;
  if (truth.size() >= 2) {
    const std::size_t lo = i > 0 ? i - 1 : i;
    const std::size_t hi = i + 1 < truth.size() ? i + 1 : i;
    out.accel_mps2 = (truth[hi].v - truth[lo].v) / (truth[hi].t_s - truth[lo].t_s);
  }
  return out;
}

BreakdownRow breakdownRow(const AgentPrediction& prediction, std::span<const TrajectoryPoint> truth, double t0_s,
                          std::span<const double> horizons_s) {
  const auto kin = kinematicsAt(truth, t0_s);
  if (!kin)
    throw InputError("breakdown: track " + std::to_string(prediction.id) + " has no recorded point at t0 = " +
                     horizonKey(t0_s) + " s");
  BreakdownRow row;
  row.track = prediction.id;
  row.t0_s = t0_s;
  row.speed_mps = kin->speed_mps;
  row.accel_mps2 = kin->accel_mps2;
  if (const AgentMode* ml = mostProbableMode(prediction)) row.binding_1s = bindingInfluence(*ml, t0_s);
  for (const double h : horizons_s) {
    row.ml_fde.push_back(mlFde(prediction, truth, t0_s, h));
    const auto e = mlErrorInTruthFrame(prediction, truth, t0_s, h);
    row.along_m.push_back(e ? std::optional<double>(e->along_m) : std::nullopt);
    row.across_m.push_back(e ? std::optional<double>(e->across_m) : std::nullopt);
  }
  return row;
}

void setRouteFields(BreakdownRow& row, const AgentPrediction& prediction, std::span<const RouteBelief> routes,
                    std::span<const std::size_t> consistent) {
  row.routes = routes.size();
  row.routes_true = consistent.size();
  double p = 0.0;
  for (const std::size_t h : consistent) p += routes[h].probability;
  row.p_true_route = p;
  const AgentMode* ml = mostProbableMode(prediction);
  if (!ml) return;
  row.ml_route_true = std::any_of(consistent.begin(), consistent.end(),
                                  [&](std::size_t h) { return routes[h].lanes == ml->route; });
}

std::string breakdownCsv(std::span<const BreakdownRow> rows, std::span<const double> horizons_s) {
  std::ostringstream out;
  out << "file,model,track_id,t0_s,speed_mps,accel_mps2,speed_band,interacting,routes,routes_true,p_true_route,"
         "ml_route_true,binding_influence_1s";
  for (const double h : horizons_s) {
    const std::string k = horizonKey(h);
    out << ",ml_fde_" << k << ",along_" << k << ",across_" << k;
  }
  out << '\n';
  for (const BreakdownRow& r : rows) {
    // The file is the path as given; quoted when it holds a comma or a quote.
    std::string file = r.file;
    if (file.find_first_of(",\"") != std::string::npos) {
      std::string q = "\"";
      for (const char c : file) q += c == '"' ? std::string("\"\"") : std::string(1, c);
      file = q + "\"";
    }
    out << file << ',' << r.model << ',' << r.track << ',' << number(r.t0_s) << ',' << number(r.speed_mps) << ','
        << number(r.accel_mps2) << ',' << speedBand(r.speed_mps) << ',' << (r.interacting ? 1 : 0) << ',' << r.routes
        << ',' << r.routes_true << ',' << number(r.p_true_route) << ','
        << (r.ml_route_true ? (*r.ml_route_true ? "1" : "0") : "") << ','
        << (r.binding_1s ? toString(*r.binding_1s) : "");
    for (std::size_t h = 0; h < horizons_s.size(); ++h)
      out << ',' << number(r.ml_fde[h]) << ',' << number(r.along_m[h]) << ',' << number(r.across_m[h]);
    out << '\n';
  }
  return out.str();
}

std::vector<BreakdownSummary> summarizeBreakdown(std::span<const BreakdownRow> rows, std::span<const std::string> models,
                                                 std::size_t horizons) {
  std::vector<BreakdownSummary> out;
  for (const std::string& m : models) {
    BreakdownSummary s;
    s.model = m;
    for (const char* band : kSpeedBands) groupOf(s.speed_band, band, horizons);
    for (const char* key : {"true", "wrong", "undetermined"}) groupOf(s.route, key, horizons);
    for (const BreakdownRow& r : rows) {
      if (r.model != m) continue;
      if (r.ml_fde.size() != horizons)
        throw InputError("breakdown: a row has " + std::to_string(r.ml_fde.size()) + " horizons; expected " +
                         std::to_string(horizons));
      addRow(groupOf(s.speed_band, speedBand(r.speed_mps), horizons), r);
      addRow(groupOf(s.binding_influence, r.binding_1s ? toString(*r.binding_1s) : "none", horizons), r);
      addRow(groupOf(s.route, r.ml_route_true ? (*r.ml_route_true ? "true" : "wrong") : "undetermined", horizons), r);
    }
    std::erase_if(s.route, [](const auto& kv) { return kv.second.samples == 0; });
    out.push_back(std::move(s));
  }
  return out;
}

void RouteCalibration::add(std::span<const RouteBelief> routes, std::span<const std::size_t> consistent) {
  for (std::size_t h = 0; h < routes.size(); ++h) {
    const double p = routes[h].probability;
    if (!std::isfinite(p) || p < 0.0 || p > 1.0 + 1e-9)
      throw InputError("route calibration: route " + std::to_string(h) + " has probability " + std::to_string(p));
    const auto b = std::min(bins.size() - 1, static_cast<std::size_t>(p * static_cast<double>(bins.size())));
    bins[b].p_sum += p;
    ++bins[b].pairs;
    if (std::find(consistent.begin(), consistent.end(), h) != consistent.end()) ++bins[b].driven;
  }
}

std::size_t RouteCalibration::pairs() const {
  std::size_t n = 0;
  for (const Bin& b : bins) n += b.pairs;
  return n;
}

}  // namespace interplay
