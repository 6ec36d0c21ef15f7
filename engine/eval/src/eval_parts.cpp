// An evaluation's per-file part as bytes (CBOR through nlohmann::json), for sending it between
// processes (docs/cluster.md). CBOR keeps every double bit for bit (NaN and infinities too), so a
// part read back merges into exactly the sums the sender had.
#include "interplay/eval/evaluation.hpp"

#include "interplay/error.hpp"

#include <nlohmann/json.hpp>

namespace interplay {

namespace {

using nlohmann::json;

json statJson(const MeanStat& m) { return json::array({m.sum, m.n}); }
MeanStat statFrom(const json& j) { return {j.at(0).get<double>(), j.at(1).get<std::size_t>()}; }

json statsJson(const std::vector<MeanStat>& v) {
  json a = json::array();
  for (const MeanStat& m : v) a.push_back(statJson(m));
  return a;
}
std::vector<MeanStat> statsFrom(const json& j) {
  std::vector<MeanStat> v;
  for (const json& e : j) v.push_back(statFrom(e));
  return v;
}

json setJson(const MetricSet& s) {
  return {{"samples", s.samples},         {"ml_fde", statsJson(s.ml_fde)},     {"wrmse", statsJson(s.wrmse)},
          {"min_ade6", statsJson(s.min_ade6)}, {"min_fde6", statsJson(s.min_fde6)}, {"nll", statsJson(s.nll)},
          {"miss", statsJson(s.miss)},     {"route_kl", statJson(s.route_kl)}, {"route_kl_uniform", statJson(s.route_kl_uniform)}};
}
MetricSet setFrom(const json& j) {
  MetricSet s;
  s.samples = j.at("samples").get<std::size_t>();
  s.ml_fde = statsFrom(j.at("ml_fde"));
  s.wrmse = statsFrom(j.at("wrmse"));
  s.min_ade6 = statsFrom(j.at("min_ade6"));
  s.min_fde6 = statsFrom(j.at("min_fde6"));
  s.nll = statsFrom(j.at("nll"));
  s.miss = statsFrom(j.at("miss"));
  s.route_kl = statFrom(j.at("route_kl"));
  s.route_kl_uniform = statFrom(j.at("route_kl_uniform"));
  return s;
}

template <class T>
json optJson(const std::optional<T>& v) {
  return v ? json(*v) : json(nullptr);
}
template <class T>
std::optional<T> optFrom(const json& j) {
  if (j.is_null()) return std::nullopt;
  return j.get<T>();
}
json optsJson(const std::vector<std::optional<double>>& v) {
  json a = json::array();
  for (const auto& e : v) a.push_back(optJson(e));
  return a;
}
std::vector<std::optional<double>> optsFrom(const json& j) {
  std::vector<std::optional<double>> v;
  for (const json& e : j) v.push_back(optFrom<double>(e));
  return v;
}

json rowJson(const BreakdownRow& r) {
  return {{"file", r.file},
          {"model", r.model},
          {"track", r.track},
          {"t0", r.t0_s},
          {"speed", r.speed_mps},
          {"accel", optJson(r.accel_mps2)},
          {"interacting", r.interacting},
          {"routes", r.routes},
          {"routes_true", r.routes_true},
          {"p_true", optJson(r.p_true_route)},
          {"ml_route_true", optJson(r.ml_route_true)},
          {"binding", r.binding_1s ? json(static_cast<int>(*r.binding_1s)) : json(nullptr)},
          {"ml_fde", optsJson(r.ml_fde)},
          {"along", optsJson(r.along_m)},
          {"across", optsJson(r.across_m)}};
}
BreakdownRow rowFrom(const json& j) {
  BreakdownRow r;
  r.file = j.at("file").get<std::string>();
  r.model = j.at("model").get<std::string>();
  r.track = j.at("track").get<AgentId>();
  r.t0_s = j.at("t0").get<double>();
  r.speed_mps = j.at("speed").get<double>();
  r.accel_mps2 = optFrom<double>(j.at("accel"));
  r.interacting = j.at("interacting").get<bool>();
  r.routes = j.at("routes").get<std::size_t>();
  r.routes_true = j.at("routes_true").get<std::size_t>();
  r.p_true_route = optFrom<double>(j.at("p_true"));
  r.ml_route_true = optFrom<bool>(j.at("ml_route_true"));
  if (!j.at("binding").is_null()) r.binding_1s = static_cast<Influence>(j.at("binding").get<int>());
  r.ml_fde = optsFrom(j.at("ml_fde"));
  r.along_m = optsFrom(j.at("along"));
  r.across_m = optsFrom(j.at("across"));
  return r;
}

}  // namespace

std::string serialiseEvalPart(const EvalReport& r) {
  json models = json::array();
  for (const ModelReport& m : r.models) {
    json bins = json::array();
    for (const RouteCalibration::Bin& b : m.route_calibration.bins) bins.push_back(json::array({b.p_sum, b.pairs, b.driven}));
    models.push_back({{"name", m.name},
                      {"all", setJson(m.all)},
                      {"interacting", setJson(m.interacting)},
                      {"update_ms", statJson(m.update_ms)},
                      {"predict_ms", statJson(m.predict_ms)},
                      {"update_ms_steps", m.update_ms_steps},
                      {"combinations", statJson(m.combinations_rolled_out)},
                      {"pruned", statJson(m.pruned_probability)},
                      {"ess", statJson(m.ess_fraction)},
                      {"ess_low", statJson(m.ess_below_tenth)},
                      {"block", statJson(m.largest_block_agents)},
                      {"calibration", bins}});
  }
  json rows = json::array();
  for (const BreakdownRow& b : r.breakdown) rows.push_back(rowJson(b));
  const json j = {{"part", 1},
                  {"files", r.files},
                  {"step_s", r.step_s},
                  {"horizons_s", r.horizons_s},
                  {"models", models},
                  {"runtime_model", r.runtime_model},
                  {"counts", {r.steps, r.samples, r.interacting_samples, r.route_determined, r.route_ambiguous, r.route_unmatched,
                              r.route_no_hypotheses, r.sidecar_checked, r.sidecar_agree, r.measurements, r.measurements_off_map,
                              r.vehicle_tracks, r.pedestrian_tracks}},
                  {"agents_step_sum", r.agents_step_sum},
                  {"wall_s", r.wall_s},
                  {"warnings", r.warnings},
                  {"breakdown", rows}};
  const std::vector<std::uint8_t> bytes = json::to_cbor(j);
  return {bytes.begin(), bytes.end()};
}

EvalReport parseEvalPart(std::string_view bytes, const std::string& what) {
  try {
    const json j = json::from_cbor(bytes.begin(), bytes.end());
    if (j.value("part", 0) != 1) throw Error(what + ": not a part of an evaluation");
    EvalReport r;
    r.files = j.at("files").get<std::vector<std::string>>();
    r.step_s = j.at("step_s").get<double>();
    r.horizons_s = j.at("horizons_s").get<std::vector<double>>();
    for (const json& m : j.at("models")) {
      ModelReport mr;
      mr.name = m.at("name").get<std::string>();
      mr.all = setFrom(m.at("all"));
      mr.interacting = setFrom(m.at("interacting"));
      mr.update_ms = statFrom(m.at("update_ms"));
      mr.predict_ms = statFrom(m.at("predict_ms"));
      mr.update_ms_steps = m.at("update_ms_steps").get<std::vector<double>>();
      mr.combinations_rolled_out = statFrom(m.at("combinations"));
      mr.pruned_probability = statFrom(m.at("pruned"));
      mr.ess_fraction = statFrom(m.at("ess"));
      mr.ess_below_tenth = statFrom(m.at("ess_low"));
      mr.largest_block_agents = statFrom(m.at("block"));
      mr.route_calibration.bins.clear();
      for (const json& b : m.at("calibration"))
        mr.route_calibration.bins.push_back({b.at(0).get<double>(), b.at(1).get<std::size_t>(), b.at(2).get<std::size_t>()});
      r.models.push_back(std::move(mr));
    }
    r.runtime_model = j.at("runtime_model").get<std::string>();
    const json& c = j.at("counts");
    std::size_t* counts[] = {&r.steps,           &r.samples,         &r.interacting_samples, &r.route_determined, &r.route_ambiguous,
                             &r.route_unmatched, &r.route_no_hypotheses, &r.sidecar_checked, &r.sidecar_agree,    &r.measurements,
                             &r.measurements_off_map, &r.vehicle_tracks, &r.pedestrian_tracks};
    if (c.size() != std::size(counts)) throw Error(what + ": a part of an evaluation with " + std::to_string(c.size()) + " counts");
    for (std::size_t i = 0; i < std::size(counts); ++i) *counts[i] = c.at(i).get<std::size_t>();
    r.agents_step_sum = j.at("agents_step_sum").get<double>();
    r.wall_s = j.at("wall_s").get<double>();
    r.warnings = j.at("warnings").get<std::vector<std::string>>();
    for (const json& b : j.at("breakdown")) r.breakdown.push_back(rowFrom(b));
    return r;
  } catch (const json::exception& e) {
    throw Error(what + ": not a readable part of an evaluation (" + e.what() + ")");
  }
}

}  // namespace interplay
