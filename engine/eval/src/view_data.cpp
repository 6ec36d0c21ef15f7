// The page data of `interplay view`: the layout is described in docs/view.md. Coordinates are
// whole centimetres relative to an origin, and every path is its first point followed by the
// differences between consecutive points, so that a whole recording stays a few MB of JSON.

#include "interplay/eval/view_data.hpp"

#include "eval_detail.hpp"

#include "interplay/error.hpp"
#include "interplay/eval/metrics.hpp"
#include "interplay/predict/scene_predictor.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>

namespace interplay {

using nlohmann::json;

bool routesContinue(const std::vector<LaneId>& earlier, const std::vector<LaneId>& later) {
  // b, shifted by k lanes into a, agrees with a wherever both have a lane.
  auto aligned = [](const std::vector<LaneId>& a, const std::vector<LaneId>& b) {
    for (std::size_t k = 0; k < a.size(); ++k) {
      if (a[k] != b.front()) continue;
      bool same = true;
      for (std::size_t i = 0; same && k + i < a.size() && i < b.size(); ++i) same = a[k + i] == b[i];
      if (same) return true;
    }
    return false;
  };
  if (earlier.empty() || later.empty()) return false;
  return aligned(earlier, later) || aligned(later, earlier);
}

namespace {

std::int64_t cm(double metres) { return std::llround(metres * 100.0); }
std::int64_t e4(double probability) { return std::llround(std::clamp(probability, 0.0, 1.0) * 1e4); }

// A path in whole cm relative to the origin: x0, y0, then dx, dy of each following point.
class PathEncoder {
 public:
  explicit PathEncoder(Vec2 origin) : origin_(std::move(origin)) {}
  template <class Points, class Get>
  json encode(const Points& points, Get get) const {
    json out = json::array();
    std::int64_t px = 0, py = 0;
    for (const auto& p : points) {
      const Vec2 v = get(p);
      const std::int64_t x = cm(v.x() - origin_.x()), y = cm(v.y() - origin_.y());
      out.push_back(x - px);
      out.push_back(y - py);
      px = x;
      py = y;
    }
    return out;
  }
  json encode(const std::vector<Vec2>& points) const {
    return encode(points, [](const Vec2& p) { return p; });
  }

 private:
  Vec2 origin_;
};

// Differences of a sorted integer sequence (the first value absolute).
json deltas(const std::vector<std::int64_t>& values) {
  json out = json::array();
  std::int64_t prev = 0;
  for (const std::int64_t v : values) {
    out.push_back(v - prev);
    prev = v;
  }
  return out;
}

json mapJson(const Map& map, const PathEncoder& enc, const std::string& name) {
  json lanes = json::array(), conflicts = json::array(), lines = json::array();
  for (const Lane& lane : map.lanes())
    lanes.push_back({{"id", lane.id},
                     {"outline", enc.encode(lane.polygon)},
                     {"centre", enc.encode(lane.centerline.points())},
                     {"speed_limit", std::round(lane.speed_limit_mps * 10.0) / 10.0}});
  for (const LaneOverlap& ov : map.overlaps()) {
    if (ov.kind == OverlapKind::Diverging) continue;
    const Lane& a = map.lanes()[ov.a];
    const Lane& b = map.lanes()[ov.b];
    conflicts.push_back({{"kind", ov.kind == OverlapKind::Crossing ? "crossing" : "merging"},
                         {"lanes", {a.id, b.id}},
                         {"outlines", {enc.encode(a.outline(ov.a_entry_s_m, ov.a_exit_s_m)),
                                       enc.encode(b.outline(ov.b_entry_s_m, ov.b_exit_s_m))}}});
  }
  for (const Lane& lane : map.lanes())
    for (const StopLine& sl : lane.stop_lines) {
      const auto [l, r] = lane.crossSectionAt(sl.s_m);
      lines.push_back({{"kind", sl.must_stop ? "stop" : "yield"}, {"lane", lane.id}, {"id", sl.source_id},
                       {"ends", enc.encode(std::vector<Vec2>{l, r})}});
    }
  return {{"name", name}, {"lanes", lanes}, {"conflicts", conflicts}, {"lines", lines}};
}

}  // namespace

struct ViewRecorder::Impl {
  std::shared_ptr<const Map> map;
  ViewOptions options;
  PageSink sink;

  // Per file.
  const TrackFile* file = nullptr;
  Vec2 origin{0.0, 0.0};
  std::map<AgentId, std::vector<TrajectoryPoint>> truth;
  std::map<std::vector<LaneId>, std::size_t> route_ids;
  json routes = json::array();
  std::vector<json> predictions;  // per model: the predictions in time order
  struct RouteLine {
    std::vector<LaneId> lanes;
    double probability = 0.0;
    int key = 0;
  };
  struct AgentBeliefs {
    std::vector<std::int64_t> t_ms;
    json routes = json::array();  // per time: key, route id, P (1e-4) for each route
    std::vector<RouteLine> last;
    int next_key = 0;
  };
  std::vector<std::map<AgentId, AgentBeliefs>> beliefs;         // per model
  std::vector<std::vector<AgentIntention>> last_intentions;     // per model, of the last update

  std::size_t routeId(const std::vector<LaneId>& lanes) {
    const auto [it, added] = route_ids.emplace(lanes, route_ids.size());
    if (added) routes.push_back(lanes);
    return it->second;
  }

  // The routes of an agent at one time, each with the key of the line it continues.
  void addBeliefs(AgentBeliefs& b, std::int64_t t_ms, const AgentIntention& a) {
    std::vector<RouteLine> now;
    for (const RouteBelief& r : a.routes) now.push_back({r.lanes, r.probability, -1});
    std::vector<std::size_t> order(now.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return now[x].probability > now[y].probability; });
    std::vector<bool> claimed(b.last.size(), false);
    for (const std::size_t i : order) {
      std::optional<std::size_t> best;
      for (std::size_t j = 0; j < b.last.size(); ++j)
        if (!claimed[j] && routesContinue(b.last[j].lanes, now[i].lanes) &&
            (!best || b.last[j].probability > b.last[*best].probability))
          best = j;
      if (best) {
        claimed[*best] = true;
        now[i].key = b.last[*best].key;
      } else {
        now[i].key = b.next_key++;
      }
    }
    json row = json::array();
    for (const RouteLine& r : now) {
      row.push_back(r.key);
      row.push_back(routeId(r.lanes));
      row.push_back(e4(r.probability));
    }
    b.t_ms.push_back(t_ms);
    b.routes.push_back(std::move(row));
    b.last = std::move(now);
  }

  json trackJson(const Track& tr) const {
    std::vector<std::int64_t> t;
    json psi = json::array(), v = json::array();
    for (const TrackPoint& p : tr.points) {
      t.push_back(p.timestamp_ms);
      psi.push_back(std::llround(wrapAngle(p.psi_rad) * 1000.0));
      v.push_back(cm(p.speed()));
    }
    const PathEncoder enc(origin);
    return {{"id", tr.id},
            {"type", tr.agent_type},
            {"length", std::round(tr.length_m * 100.0) / 100.0},
            {"width", std::round(tr.width_m * 100.0) / 100.0},
            {"t_ms", deltas(t)},
            {"xy", enc.encode(tr.points, [](const TrackPoint& p) { return Vec2(p.x, p.y); })},
            {"psi_mrad", psi},
            {"v_cmps", v}};
  }

  json agentJson(const AgentPrediction& a, double t0_s, const std::vector<AgentIntention>& intentions) {
    const PathEncoder enc(origin);
    const std::size_t steps = static_cast<std::size_t>(std::llround(options.horizon_s / options.step_s));
    json modes = json::array();
    double hidden = 0.0;
    for (std::size_t m = 0; m < a.modes.size(); ++m) {
      const AgentMode& mode = a.modes[m];
      if (modes.size() >= options.max_modes || mode.probability < options.min_mode_probability) {
        hidden += mode.probability;
        continue;
      }
      const std::size_t n = std::min(steps, mode.points.size());
      const std::vector<TrajectoryPoint> points(mode.points.begin(), mode.points.begin() + static_cast<std::ptrdiff_t>(n));
      json sigma = json::array();
      for (std::size_t k = 0; k < n && k < mode.sigma_m.size(); ++k) sigma.push_back(cm(mode.sigma_m[k]));
      json j = {{"p", e4(mode.probability)},
                {"xy", enc.encode(points, [](const TrajectoryPoint& p) { return Vec2(p.x, p.y); })},
                {"sigma_cm", sigma}};
      if (!mode.route.empty()) j["route"] = routeId(mode.route);
      if (!mode.orders.empty()) {
        json orders = json::array();
        for (const PassingOrder& o : mode.orders) orders.push_back({o.other, o.before ? 1 : 0});
        j["orders"] = orders;
      }
      if (mode.left_map) j["left_map"] = true;
      modes.push_back(std::move(j));
    }
    json out = {{"id", a.id}, {"modes", modes}, {"hidden_p", e4(hidden)}};
    // The errors against the whole prediction (every mode), as `eval` computes them.
    if (const auto t = truth.find(a.id); t != truth.end()) {
      json ml = json::array(), mn = json::array();
      for (const double h : options.error_horizons_s) {
        const auto e1 = mlFde(a, t->second, t0_s, h);
        const auto e6 = minFde(a, t->second, t0_s, h, 6);
        ml.push_back(e1 ? json(cm(*e1)) : json(nullptr));
        mn.push_back(e6 ? json(cm(*e6)) : json(nullptr));
      }
      out["ml_fde_cm"] = ml;
      out["min_fde6_cm"] = mn;
    }
    const auto it = std::find_if(intentions.begin(), intentions.end(), [&](const AgentIntention& i) { return i.id == a.id; });
    if (it != intentions.end() && !it->maneuvers.empty()) {
      std::vector<ManeuverBelief> sorted = it->maneuvers;
      std::stable_sort(sorted.begin(), sorted.end(),
                       [](const ManeuverBelief& x, const ManeuverBelief& y) { return x.probability > y.probability; });
      json man = json::array();
      for (const ManeuverBelief& mb : sorted) {
        if (man.size() >= options.max_maneuvers || mb.probability < 0.5 * options.min_mode_probability) break;
        json orders = json::array();
        for (const PassingOrder& o : mb.orders) orders.push_back({o.other, o.before ? 1 : 0});
        man.push_back({{"p", e4(mb.probability)}, {"orders", orders}});
      }
      out["maneuvers"] = man;
    }
    return out;
  }
};

ViewRecorder::ViewRecorder(std::shared_ptr<const Map> map, ViewOptions options, PageSink sink)
    : impl_(std::make_unique<Impl>()) {
  if (options.models.empty()) throw InputError("view: no models given");
  for (const auto& [what, value] : {std::pair{"step", options.step_s}, std::pair{"prediction period", options.every_s},
                                    std::pair{"horizon", options.horizon_s}})
    if (!(value > 0.0) || !std::isfinite(value))
      throw InputError(std::string("view: the ") + what + " must be a positive number of seconds");
  impl_->map = std::move(map);
  impl_->options = std::move(options);
  impl_->sink = std::move(sink);
}

ViewRecorder::~ViewRecorder() = default;

void ViewRecorder::beginFile(std::size_t, const TrackFile& file) {
  Impl& d = *impl_;
  d.file = &file;
  d.truth.clear();
  d.route_ids.clear();
  d.routes = json::array();
  d.predictions.assign(d.options.models.size(), json::array());
  d.beliefs.assign(d.options.models.size(), {});
  d.last_intentions.assign(d.options.models.size(), {});
  Box2 box = d.map->bounds();
  for (const Track& tr : file.vehicles) {
    d.truth.emplace(tr.id, tr.trajectory());
    for (const TrackPoint& p : tr.points) box.extend(Vec2(p.x, p.y));
  }
  d.origin = box.empty() ? Vec2(0.0, 0.0) : Vec2(std::floor(box.min.x()), std::floor(box.min.y()));
}

void ViewRecorder::updated(double t_s, std::span<const Predictor* const> models) {
  Impl& d = *impl_;
  const std::int64_t t_ms = std::llround(t_s * 1000.0);
  for (std::size_t m = 0; m < models.size() && m < d.beliefs.size(); ++m) {
    const auto* scene = dynamic_cast<const ScenePredictor*>(models[m]);
    if (!scene) continue;
    d.last_intentions[m] = scene->filter().intentions();
    for (const AgentIntention& a : d.last_intentions[m])
      if (a.on_map) d.addBeliefs(d.beliefs[m][a.id], t_ms, a);
  }
}

void ViewRecorder::predicted(std::size_t model, const Predictor&, const ScenePrediction& prediction) {
  Impl& d = *impl_;
  if (model >= d.predictions.size()) return;
  json agents = json::array();
  for (const AgentPrediction& a : prediction.agents) agents.push_back(d.agentJson(a, prediction.t0_s, d.last_intentions[model]));
  d.predictions[model].push_back(
      {{"t_ms", std::llround(prediction.t0_s * 1000.0)}, {"pruned_p", e4(prediction.pruned_probability)}, {"agents", agents}});
}

void ViewRecorder::endFile(std::size_t index) {
  Impl& d = *impl_;
  if (!d.file) return;
  const TrackFile& file = *d.file;
  const PathEncoder enc(d.origin);
  json tracks = json::array();
  std::int64_t t_first = 0, t_last = 0;
  for (const Track& tr : file.vehicles) {
    tracks.push_back(d.trackJson(tr));
    t_first = tracks.size() == 1 ? tr.points.front().timestamp_ms : std::min(t_first, tr.points.front().timestamp_ms);
    t_last = std::max(t_last, tr.points.back().timestamp_ms);
  }
  json models = json::array();
  for (std::size_t m = 0; m < d.options.models.size(); ++m) {
    json beliefs = json::array();
    for (auto& [id, b] : d.beliefs[m]) beliefs.push_back({{"id", id}, {"t_ms", deltas(b.t_ms)}, {"routes", std::move(b.routes)}});
    models.push_back({{"name", d.options.models[m]},
                      {"scene_model", eval_detail::isSceneModel(d.options.models[m])},
                      {"predictions", std::move(d.predictions[m])},
                      {"beliefs", std::move(beliefs)}});
  }
  json horizons = json::array();
  for (const double h : d.options.error_horizons_s) horizons.push_back(h);
  const json page = {{"format", "interplay-view"},
                     {"version", 1},
                     {"title", std::filesystem::path(file.path).filename().string()},
                     {"tracks_file", std::filesystem::path(file.path).filename().string()},
                     {"origin_m", {d.origin.x(), d.origin.y()}},
                     {"step_ms", std::llround(d.options.step_s * 1000.0)},
                     {"every_ms", std::llround(d.options.every_s * 1000.0)},
                     {"frame_ms", file.frame_period_ms},
                     {"t_first_ms", t_first},
                     {"t_last_ms", t_last},
                     {"horizon_s", d.options.horizon_s},
                     {"error_horizons_s", horizons},
                     {"map", mapJson(*d.map, enc, d.options.map_name)},
                     {"routes", std::move(d.routes)},
                     {"tracks", std::move(tracks)},
                     {"models", std::move(models)},
                     {"warnings", file.warnings}};
  d.file = nullptr;
  if (d.sink) d.sink(index, page.dump());
}

}  // namespace interplay
