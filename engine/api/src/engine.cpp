#include "interplay/engine.hpp"

#include "interplay/error.hpp"
#include "interplay/filter/config.hpp"
#include "interplay/map/map_io.hpp"
#include "interplay/predict/baselines.hpp"
#include "interplay/predict/scene_predictor.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <string>

#ifndef INTERPLAY_VERSION
#define INTERPLAY_VERSION "0.0.0"
#endif

namespace interplay {

namespace {

FilterConfig configOf(const EngineOptions& o) {
  FilterConfig c = !o.config_json.empty()   ? parseFilterConfig(o.config_json, "config")
                   : !o.config_file.empty() ? loadFilterConfig(o.config_file)
                                            : preset("paper");
  if (o.threads < -1) throw InputError("Engine: threads must be -1 (from the config), 0 (all cores) or positive");
  if (o.threads >= 0) c.threads = static_cast<unsigned>(o.threads);
  validate(c);
  return c;
}

std::shared_ptr<const Map> mapOf(const EngineOptions& o) {
  MapLoadOptions mo;
  mo.origin_lat_deg = o.origin_lat_deg;
  mo.origin_lon_deg = o.origin_lon_deg;
  return std::make_shared<const Map>(loadMap(o.map, mo));
}

bool isSceneModel(const std::string& model) { return model == "interactive" || model == "map-based"; }

void checkModel(const std::string& model) {
  if (isSceneModel(model) || model == "lane-cv" || model == "ctrv" || model == "cv") return;
  throw InputError("Engine: unknown model \"" + model + "\" (the models are: interactive, map-based, lane-cv, ctrv, cv)");
}

// The baselines on the configuration's step and agent timeout, with their own default noise.
std::unique_ptr<Predictor> baselineOf(const std::string& model, std::shared_ptr<const Map> map, const FilterConfig& c) {
  BaselineConfig b;
  b.dt_s = c.action.dt_s;
  b.agent_timeout_s = c.agent_timeout_s;
  if (model == "lane-cv") {
    LaneCvConfig lc;
    lc.route_horizon_m = c.route_horizon_m;
    return makeLaneCv(std::move(map), lc, b);
  }
  return makeBaseline(model == "ctrv" ? BaselineModel::ConstantTurnRateAndVelocity : BaselineModel::ConstantVelocity, b);
}

void checkBudget(double budget_ms, std::size_t min_particles) {
  if (!std::isfinite(budget_ms) || budget_ms < 0.0)
    throw InputError("Engine: time budget must be >= 0 ms and finite (0 = off), got " + std::to_string(budget_ms));
  if (min_particles == 0) throw InputError("Engine: min_particles must be positive");
}

}  // namespace

struct Engine::Impl {
  // The thread contract (engine.hpp), checked: queries in flight, and whether a change is.
  std::atomic<int> queries{0};
  std::atomic<bool> changing{false};
  std::shared_ptr<const Map> map;
  std::string model;
  FilterConfig config;
  std::unique_ptr<ScenePredictor> scene;  // interactive, map-based
  std::unique_ptr<Predictor> baseline;    // lane-cv, ctrv, cv
  std::size_t configured;
  double budget_ms = 0.0;
  std::size_t min_particles = 100;
  bool updated = false;
  double t_last_s = 0.0;  // of a baseline (the scene filter keeps its own)

  Impl(std::shared_ptr<const Map> m, FilterConfig c, std::string name)
      : map(m), model(std::move(name)), config(std::move(c)), configured(isSceneModel(model) ? config.particles : 0) {
    if (isSceneModel(model)) {
      if (model == "map-based") {
        config.action.interactions = false;
        config.preset = "map-based";
      }
      scene = std::make_unique<ScenePredictor>(std::move(m), config);
    } else {
      baseline = baselineOf(model, std::move(m), config);
    }
  }

  Predictor& predictor() const { return scene ? static_cast<Predictor&>(*scene) : *baseline; }

  // The filter of a scene model; the baselines have none.
  const SceneFilter& filter(const char* query) const {
    if (!scene)
      throw InputError(std::string("Engine: ") + query + " needs a scene model (interactive, map-based); this Engine runs \"" +
                       model + "\"");
    return scene->filter();
  }

  std::size_t particles() const { return scene ? scene->filter().config().particles : 0; }

  // Lowers N after an update over the budget, raises it back after updates well inside it.
  void adapt(double ms) {
    const std::size_t n = particles();
    std::size_t next = n;
    if (ms > budget_ms) {
      const double fit = 0.9 * static_cast<double>(n) * budget_ms / ms;
      next = std::max(min_particles, static_cast<std::size_t>(fit));
    } else if (ms < 0.5 * budget_ms && n < configured) {
      next = std::min(configured, std::max(n + 1, n + n / 4));
    }
    next = std::min(next, std::max(configured, min_particles));
    if (next != n) scene->setParticleCount(next);
  }
};

namespace {

// A change (update, remove, setTimeBudget) that overlaps another change or a query is rejected,
// and so is a query that overlaps a change; sequentially consistent atomics make at least one of
// two overlapping calls see the other, so the data is never read and written at once.
class ChangeGuard {
 public:
  ChangeGuard(std::atomic<int>& queries, std::atomic<bool>& changing, const char* what) : changing_(changing) {
    if (changing_.exchange(true))
      throw InputError(std::string("Engine::") + what + ": overlaps another update/remove/setTimeBudget on this "
                       "Engine (one thread drives an Engine; engine.hpp)");
    if (queries.load() > 0) {
      changing_.store(false);
      throw InputError(std::string("Engine::") + what + ": overlaps a query on this Engine from another thread "
                       "(changes must not overlap queries; engine.hpp)");
    }
  }
  ~ChangeGuard() { changing_.store(false); }
  ChangeGuard(const ChangeGuard&) = delete;
  ChangeGuard& operator=(const ChangeGuard&) = delete;

 private:
  std::atomic<bool>& changing_;
};

class QueryGuard {
 public:
  QueryGuard(std::atomic<int>& queries, const std::atomic<bool>& changing, const char* what) : queries_(queries) {
    queries_.fetch_add(1);
    if (changing.load()) {
      queries_.fetch_sub(1);
      throw InputError(std::string("Engine::") + what + ": overlaps an update/remove/setTimeBudget on this Engine "
                       "from another thread (queries must not overlap changes; engine.hpp)");
    }
  }
  ~QueryGuard() { queries_.fetch_sub(1); }
  QueryGuard(const QueryGuard&) = delete;
  QueryGuard& operator=(const QueryGuard&) = delete;

 private:
  std::atomic<int>& queries_;
};

}  // namespace

Engine::Engine(const EngineOptions& options) : Engine(mapOf(options), options) {}

Engine::Engine(std::shared_ptr<const Map> map, const EngineOptions& options) {
  if (!map) throw InputError("Engine: no map");
  checkBudget(options.time_budget_ms, options.min_particles);
  checkModel(options.model);
  if (options.time_budget_ms > 0.0 && !isSceneModel(options.model))
    throw InputError("Engine: a time budget needs a scene model (interactive, map-based); model \"" + options.model +
                     "\" has no particles to lower");
  impl_ = std::make_unique<Impl>(std::move(map), configOf(options), options.model);
  impl_->budget_ms = options.time_budget_ms;
  impl_->min_particles = options.min_particles;
}

Engine::~Engine() = default;
Engine::Engine(Engine&&) noexcept = default;
Engine& Engine::operator=(Engine&&) noexcept = default;

void Engine::update(double t_s, std::span<const Measurement> measurements) {
  const ChangeGuard guard(impl_->queries, impl_->changing, "update");
  impl_->predictor().update(t_s, measurements);
  impl_->updated = true;
  impl_->t_last_s = t_s;
  if (impl_->budget_ms > 0.0) impl_->adapt(impl_->scene->filter().diagnostics().ms_total);
}

void Engine::remove(AgentId id) {
  const ChangeGuard guard(impl_->queries, impl_->changing, "remove");
  impl_->predictor().remove(id);
}

std::vector<AgentIntention> Engine::intentions() const {
  const QueryGuard guard(impl_->queries, impl_->changing, "intentions");
  return impl_->filter("intentions()").intentions();
}

std::vector<Combination> Engine::combinations() const {
  const QueryGuard guard(impl_->queries, impl_->changing, "combinations");
  return impl_->filter("combinations()").combinations();
}

ScenePrediction Engine::predict(const PredictOptions& options) const {
  const QueryGuard guard(impl_->queries, impl_->changing, "predict");
  return impl_->predictor().predict(options);
}

FilterDiagnostics Engine::diagnostics() const {
  const QueryGuard guard(impl_->queries, impl_->changing, "diagnostics");
  (void)impl_->filter("diagnostics()");  // throws for the baselines
  return impl_->scene->diagnostics();
}

double Engine::time() const {
  const QueryGuard guard(impl_->queries, impl_->changing, "time");
  if (impl_->scene) return impl_->scene->filter().time();
  if (!impl_->updated) throw InputError("Engine: time(): no update yet");
  return impl_->t_last_s;
}

const Map& Engine::map() const { return *impl_->map; }
std::shared_ptr<const Map> Engine::sharedMap() const { return impl_->map; }

EngineInfo Engine::info() const {
  const QueryGuard guard(impl_->queries, impl_->changing, "info");
  const FilterConfig& c = impl_->scene ? impl_->scene->filter().config() : impl_->config;
  EngineInfo i;
  i.model = impl_->model;
  i.preset = c.preset;
  i.config_json = toJson(c);
  i.configured_particles = impl_->configured;
  i.particles = impl_->particles();
  i.threads = c.threads;
  i.dt_s = c.action.dt_s;
  i.map_lanes = impl_->map->lanes().size();
  return i;
}

void Engine::setTimeBudget(double budget_ms, std::size_t min_particles) {
  checkBudget(budget_ms, min_particles);
  const ChangeGuard guard(impl_->queries, impl_->changing, "setTimeBudget");
  if (budget_ms > 0.0 && !impl_->scene)
    throw InputError("Engine: a time budget needs a scene model (interactive, map-based); model \"" + impl_->model +
                     "\" has no particles to lower");
  impl_->budget_ms = budget_ms;
  impl_->min_particles = min_particles;
  if (budget_ms == 0.0 && impl_->particles() != impl_->configured) impl_->scene->setParticleCount(impl_->configured);
}

double Engine::timeBudget() const {
  const QueryGuard guard(impl_->queries, impl_->changing, "timeBudget");
  return impl_->budget_ms;
}

const char* version() { return INTERPLAY_VERSION; }

}  // namespace interplay
