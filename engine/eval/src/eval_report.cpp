#include "interplay/eval/eval_report.hpp"

#include "eval_detail.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace interplay {

std::optional<double> MeanStat::mean() const {
  if (n == 0) return std::nullopt;
  return sum / static_cast<double>(n);
}

namespace {

using eval_detail::horizonKey;
using eval_detail::isSceneModel;
using eval_detail::kTimeEps_s;

nlohmann::json meanJson(const MeanStat& m) {
  const auto v = m.mean();
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

nlohmann::json perHorizon(const std::vector<MeanStat>& stats, const std::vector<double>& horizons) {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t h = 0; h < horizons.size(); ++h) j[horizonKey(horizons[h])] = meanJson(stats[h]);
  return j;
}

nlohmann::json metricJson(const MetricSet& m, const std::vector<double>& horizons, bool scene_model) {
  nlohmann::json j = nlohmann::json::object();
  j["samples"] = m.samples;
  nlohmann::json counts = nlohmann::json::object();
  for (std::size_t h = 0; h < horizons.size(); ++h) counts[horizonKey(horizons[h])] = m.ml_fde[h].n;
  j["samples_at"] = counts;
  j["ml_fde"] = perHorizon(m.ml_fde, horizons);
  j["wrmse"] = perHorizon(m.wrmse, horizons);
  j["min_ade6"] = perHorizon(m.min_ade6, horizons);
  j["min_fde6"] = perHorizon(m.min_fde6, horizons);
  // INTERPRET defines its miss thresholds for 3 s.
  nlohmann::json mr = nlohmann::json::object();
  for (std::size_t h = 0; h < horizons.size(); ++h)
    if (std::abs(horizons[h] - 3.0) < kTimeEps_s) mr["3"] = meanJson(m.miss[h]);
  j["mr"] = mr;
  j["nll"] = perHorizon(m.nll, horizons);
  j["route_kl"] = scene_model ? meanJson(m.route_kl) : nlohmann::json(nullptr);
  j["route_kl_samples"] = m.route_kl.n;
  j["route_kl_uniform"] = scene_model ? meanJson(m.route_kl_uniform) : nlohmann::json(nullptr);
  return j;
}

nlohmann::json meanJson(const BreakdownGroup::Mean& m) {
  return m.n ? nlohmann::json(m.sum / static_cast<double>(m.n)) : nlohmann::json(nullptr);
}

nlohmann::json perHorizon(const std::vector<BreakdownGroup::Mean>& stats, const std::vector<double>& horizons) {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t h = 0; h < horizons.size(); ++h) j[horizonKey(horizons[h])] = meanJson(stats[h]);
  return j;
}

nlohmann::json groupsJson(const std::vector<std::pair<std::string, BreakdownGroup>>& groups,
                          const std::vector<double>& horizons) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [key, g] : groups) {
    nlohmann::json counts = nlohmann::json::object();
    for (std::size_t h = 0; h < horizons.size(); ++h) counts[horizonKey(horizons[h])] = g.ml_fde[h].n;
    j[key] = {{"samples", g.samples},
              {"samples_at", counts},
              {"ml_fde", perHorizon(g.ml_fde, horizons)},
              {"along_mean", perHorizon(g.along, horizons)},
              {"along_abs_mean", perHorizon(g.along_abs, horizons)},
              {"across_abs_mean", perHorizon(g.across_abs, horizons)},
              {"p_true_route_mean", meanJson(g.p_true_route)},
              {"p_true_route_samples", g.p_true_route.n}};
  }
  return j;
}

nlohmann::json calibrationJson(const RouteCalibration& c) {
  nlohmann::json bins = nlohmann::json::array();
  const auto n = static_cast<double>(c.bins.size());
  for (std::size_t b = 0; b < c.bins.size(); ++b) {
    const RouteCalibration::Bin& bin = c.bins[b];
    const double pairs = static_cast<double>(bin.pairs);
    bins.push_back({{"p_from", static_cast<double>(b) / n},
                    {"p_to", static_cast<double>(b + 1) / n},
                    {"pairs", bin.pairs},
                    {"driven", bin.driven},
                    {"mean_p", bin.pairs ? nlohmann::json(bin.p_sum / pairs) : nlohmann::json(nullptr)},
                    {"driven_fraction", bin.pairs ? nlohmann::json(static_cast<double>(bin.driven) / pairs)
                                                  : nlohmann::json(nullptr)}});
  }
  return {{"pairs", c.pairs()}, {"bins", bins}};
}

std::string cell(const std::optional<double>& v, int precision = 2) {
  if (!v) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", precision, *v);
  return buf;
}

}  // namespace

std::string evalReportToJson(const EvalReport& r, int indent) {
  nlohmann::json j;
  j["models"] = nlohmann::json::object();
  nlohmann::json per_model = nlohmann::json::object();
  for (const ModelReport& m : r.models) {
    const bool scene = isSceneModel(m.name);
    j["models"][m.name] = {{"all", metricJson(m.all, r.horizons_s, scene)},
                           {"interacting", metricJson(m.interacting, r.horizons_s, scene)}};
    if (scene) j["models"][m.name]["route_calibration"] = calibrationJson(m.route_calibration);
    nlohmann::json t = {{"update_ms_mean", meanJson(m.update_ms)}, {"predict_ms_mean", meanJson(m.predict_ms)},
                        {"predictions", m.predict_ms.n}};
    if (scene) {
      t["combinations_rolled_out_mean"] = meanJson(m.combinations_rolled_out);
      t["pruned_probability_mean"] = meanJson(m.pruned_probability);
      t["ess_fraction_mean"] = meanJson(m.ess_fraction);
      t["ess_below_tenth_fraction"] = meanJson(m.ess_below_tenth);
      t["largest_block_agents_mean"] = meanJson(m.largest_block_agents);
    }
    per_model[m.name] = t;
  }
  j["runtime"] = {{"ms_per_step_mean", r.ms_per_step_mean}, {"ms_per_step_p99", r.ms_per_step_p99},
                  {"agents_per_step_mean", r.agents_per_step_mean}, {"steps", r.steps},
                  {"step_s", r.step_s}, {"timed_model", r.runtime_model}, {"models", per_model}, {"wall_s", r.wall_s}};
  if (!r.ranks.empty()) {
    nlohmann::json ranks = nlohmann::json::array();
    double busy = 0.0;
    for (const EvalReport::RankRuntime& k : r.ranks) {
      ranks.push_back({{"rank", k.rank}, {"files", k.files}, {"failed", k.failed}, {"cost_rows", k.cost}, {"busy_s", k.busy_s},
                       {"message_bytes", k.message_bytes}});
      busy += k.busy_s;
    }
    j["runtime"]["ranks"] = r.ranks.size();
    j["runtime"]["per_rank"] = ranks;
    j["runtime"]["busy_s_total"] = busy;
  }
  if (!r.failed.empty()) {
    j["complete"] = false;
    j["failed"] = r.failed;
  }
  j["samples"] = r.samples;
  j["interacting_samples"] = r.interacting_samples;
  j["route_unmatched"] = r.route_unmatched;
  j["route_match"] = {{"determined", r.route_determined}, {"ambiguous", r.route_ambiguous},
                      {"unmatched", r.route_unmatched}, {"no_hypotheses", r.route_no_hypotheses}};
  if (r.sidecar_checked > 0) j["route_match"]["sidecar"] = {{"checked", r.sidecar_checked}, {"agree", r.sidecar_agree}};
  j["horizons_s"] = r.horizons_s;
  j["files"] = r.files;
  j["vehicle_tracks"] = r.vehicle_tracks;
  j["pedestrian_tracks_ignored"] = r.pedestrian_tracks;
  j["measurements"] = r.measurements;
  j["measurements_off_map"] = r.measurements_off_map;
  j["off_map_fraction"] = r.measurements ? static_cast<double>(r.measurements_off_map) / static_cast<double>(r.measurements) : 0.0;
  j["warnings"] = r.warnings;
  if (!r.breakdown.empty()) {
    std::vector<std::string> names;
    for (const ModelReport& m : r.models) names.push_back(m.name);
    nlohmann::json b = nlohmann::json::object();
    for (const BreakdownSummary& s : summarizeBreakdown(r.breakdown, names, r.horizons_s.size()))
      b[s.model] = {{"speed_band", groupsJson(s.speed_band, r.horizons_s)},
                    {"binding_influence", groupsJson(s.binding_influence, r.horizons_s)},
                    {"route", groupsJson(s.route, r.horizons_s)}};
    j["breakdown"] = b;
  }
  return j.dump(indent);
}

std::string evalReportTable(const EvalReport& r) {
  std::ostringstream out;
  for (const bool interacting : {false, true}) {
    const std::size_t n = interacting ? r.interacting_samples : r.samples;
    out << (interacting ? "Interacting subset" : "All samples") << " (" << n << " samples)\n";
    out << "  model        ";
    for (double h : r.horizons_s) out << "  FDE@" << horizonKey(h) << "s";
    for (double h : r.horizons_s) out << " RMSE@" << horizonKey(h) << "s";
    out << "  mADE6@3s mFDE6@3s  MR@3s  NLL@3s  routeKL  uniformKL\n";
    for (const ModelReport& m : r.models) {
      const MetricSet& s = interacting ? m.interacting : m.all;
      char name[32];
      std::snprintf(name, sizeof name, "  %-12s", m.name.c_str());
      out << name;
      auto col = [&](const std::optional<double>& v, int width, int precision = 2) {
        const std::string c = cell(v, precision);
        out << std::string(static_cast<std::size_t>(std::max<int>(1, width - static_cast<int>(c.size()))), ' ') << c;
      };
      for (std::size_t h = 0; h < r.horizons_s.size(); ++h) col(s.ml_fde[h].mean(), 8);
      for (std::size_t h = 0; h < r.horizons_s.size(); ++h) col(s.wrmse[h].mean(), 9);
      std::optional<std::size_t> h3;
      for (std::size_t h = 0; h < r.horizons_s.size(); ++h)
        if (std::abs(r.horizons_s[h] - 3.0) < kTimeEps_s) h3 = h;
      col(h3 ? s.min_ade6[*h3].mean() : std::nullopt, 10);
      col(h3 ? s.min_fde6[*h3].mean() : std::nullopt, 9);
      col(h3 ? s.miss[*h3].mean() : std::nullopt, 7, 3);
      col(h3 ? s.nll[*h3].mean() : std::nullopt, 8);
      col(isSceneModel(m.name) ? s.route_kl.mean() : std::nullopt, 9, 3);
      col(isSceneModel(m.name) ? s.route_kl_uniform.mean() : std::nullopt, 11, 3);
      out << "\n";
    }
    out << "\n";
  }
  out << "Runtime (" << r.runtime_model << " model): " << cell(r.ms_per_step_mean) << " ms per step (mean), "
      << cell(r.ms_per_step_p99) << " ms (p99), " << cell(r.agents_per_step_mean, 1) << " agents per step, " << r.steps
      << " steps of " << horizonKey(r.step_s) << " s\n";
  for (const ModelReport& m : r.models)
    out << "  " << m.name << ": update " << cell(m.update_ms.mean()) << " ms, prediction " << cell(m.predict_ms.mean())
        << " ms" << (isSceneModel(m.name) ? " (" + cell(m.combinations_rolled_out.mean(), 1) + " combinations rolled out)" : "")
        << (isSceneModel(m.name) && m.ess_fraction.n > 0
                ? "; ESS " + cell(m.ess_fraction.mean().value() * 100.0, 1) + " % of N, below 10 % in " +
                      cell(m.ess_below_tenth.mean().value() * 100.0, 1) + " % of updates, largest block " +
                      cell(m.largest_block_agents.mean(), 1) + " agents"
                : "")
        << "\n";
  out << "True routes: " << r.route_determined << " determined, " << r.route_ambiguous << " ambiguous, " << r.route_unmatched
      << " unmatched, " << r.route_no_hypotheses << " off the map";
  if (r.sidecar_checked > 0) out << "; sidecar truth agrees on " << r.sidecar_agree << " of " << r.sidecar_checked;
  out << "\n";
  for (const ModelReport& m : r.models) {
    if (!isSceneModel(m.name)) continue;
    out << "Route calibration (" << m.name << ", " << m.route_calibration.pairs()
        << " sample-route pairs; bin of predicted P: mean P -> fraction driven, pairs):";
    const auto n = static_cast<double>(m.route_calibration.bins.size());
    for (std::size_t b = 0; b < m.route_calibration.bins.size(); ++b) {
      const RouteCalibration::Bin& bin = m.route_calibration.bins[b];
      if (bin.pairs == 0) continue;
      const double pairs = static_cast<double>(bin.pairs);
      out << " [" << cell(static_cast<double>(b) / n, 1) << "," << cell(static_cast<double>(b + 1) / n, 1)
          << ") " << cell(bin.p_sum / pairs) << "->" << cell(static_cast<double>(bin.driven) / pairs) << " " << bin.pairs
          << ";";
    }
    out << "\n";
  }
  if (!r.breakdown.empty() && !r.horizons_s.empty()) {
    std::vector<std::string> names;
    for (const ModelReport& m : r.models) names.push_back(m.name);
    const std::vector<BreakdownSummary> summary = summarizeBreakdown(r.breakdown, names, r.horizons_s.size());
    out << "By speed at t0 (samples; per model ML-FDE / mean along-track error at " << horizonKey(r.horizons_s.front())
        << " s, m; + ahead of the truth)\n  band     samples";
    for (const BreakdownSummary& s : summary) {
      char name[32];
      std::snprintf(name, sizeof name, " %15s", s.model.c_str());
      out << name;
    }
    out << "\n";
    for (std::size_t b = 0; b < summary.front().speed_band.size(); ++b) {
      char head[48];
      std::snprintf(head, sizeof head, "  %-8s %7zu", summary.front().speed_band[b].first.c_str(),
                    summary.front().speed_band[b].second.samples);
      out << head;
      for (const BreakdownSummary& s : summary) {
        const BreakdownGroup& g = s.speed_band[b].second;
        auto mean = [](const BreakdownGroup::Mean& m) {
          return m.n ? std::optional<double>(m.sum / static_cast<double>(m.n)) : std::nullopt;
        };
        const std::string c = cell(mean(g.ml_fde[0])) + " / " + cell(mean(g.along[0]));
        out << std::string(static_cast<std::size_t>(std::max<int>(1, 16 - static_cast<int>(c.size()))), ' ') << c;
      }
      out << "\n";
    }
  }
  out << "Measurements: " << r.measurements << " (" << r.measurements_off_map << " off the map's lanes); " << r.vehicle_tracks
      << " vehicle tracks, " << r.pedestrian_tracks << " pedestrian/bicycle tracks ignored; wall time " << cell(r.wall_s, 1)
      << " s\n";
  if (!r.ranks.empty()) {
    out << "Ranks: " << r.ranks.size() << " (busy s per rank:";
    for (const EvalReport::RankRuntime& k : r.ranks) out << " " << cell(k.busy_s, 1);
    out << ")\n";
  }
  if (!r.failed.empty()) {
    out << "\nINCOMPLETE: " << r.failed.size() << " file(s) failed, the figures above leave them out:\n";
    for (const std::string& f : r.failed) out << "  FAILED " << f << "\n";
  }
  return out.str();
}

}  // namespace interplay
