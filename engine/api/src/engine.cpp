#include "interplay/engine.hpp"

#include "interplay/error.hpp"
#include "interplay/filter/config.hpp"
#include "interplay/map/map_io.hpp"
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
  ScenePredictor predictor;
  std::size_t configured;
  double budget_ms = 0.0;
  std::size_t min_particles = 100;

  Impl(std::shared_ptr<const Map> m, FilterConfig c)
      : map(m), predictor(std::move(m), c), configured(c.particles) {}

  std::size_t particles() const { return predictor.filter().config().particles; }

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
    if (next != n) predictor.setParticleCount(next);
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
  impl_ = std::make_unique<Impl>(std::move(map), configOf(options));
  impl_->budget_ms = options.time_budget_ms;
  impl_->min_particles = options.min_particles;
}

Engine::~Engine() = default;
Engine::Engine(Engine&&) noexcept = default;
Engine& Engine::operator=(Engine&&) noexcept = default;

void Engine::update(double t_s, std::span<const Measurement> measurements) {
  const ChangeGuard guard(impl_->queries, impl_->changing, "update");
  impl_->predictor.update(t_s, measurements);
  if (impl_->budget_ms > 0.0) impl_->adapt(impl_->predictor.filter().diagnostics().ms_total);
}

void Engine::remove(AgentId id) {
  const ChangeGuard guard(impl_->queries, impl_->changing, "remove");
  impl_->predictor.remove(id);
}

std::vector<AgentIntention> Engine::intentions() const {
  const QueryGuard guard(impl_->queries, impl_->changing, "intentions");
  return impl_->predictor.filter().intentions();
}

std::vector<Combination> Engine::combinations() const {
  const QueryGuard guard(impl_->queries, impl_->changing, "combinations");
  return impl_->predictor.filter().combinations();
}

ScenePrediction Engine::predict(const PredictOptions& options) const {
  const QueryGuard guard(impl_->queries, impl_->changing, "predict");
  return impl_->predictor.predict(options);
}

FilterDiagnostics Engine::diagnostics() const {
  const QueryGuard guard(impl_->queries, impl_->changing, "diagnostics");
  return impl_->predictor.filter().diagnostics();
}

double Engine::time() const {
  const QueryGuard guard(impl_->queries, impl_->changing, "time");
  return impl_->predictor.filter().time();
}

const Map& Engine::map() const { return *impl_->map; }
std::shared_ptr<const Map> Engine::sharedMap() const { return impl_->map; }

EngineInfo Engine::info() const {
  const QueryGuard guard(impl_->queries, impl_->changing, "info");
  const FilterConfig& c = impl_->predictor.filter().config();
  EngineInfo i;
  i.preset = c.preset;
  i.config_json = toJson(c);
  i.configured_particles = impl_->configured;
  i.particles = c.particles;
  i.threads = c.threads;
  i.dt_s = c.action.dt_s;
  i.map_lanes = impl_->map->lanes().size();
  return i;
}

void Engine::setTimeBudget(double budget_ms, std::size_t min_particles) {
  checkBudget(budget_ms, min_particles);
  const ChangeGuard guard(impl_->queries, impl_->changing, "setTimeBudget");
  impl_->budget_ms = budget_ms;
  impl_->min_particles = min_particles;
  if (budget_ms == 0.0 && impl_->particles() != impl_->configured) impl_->predictor.setParticleCount(impl_->configured);
}

double Engine::timeBudget() const {
  const QueryGuard guard(impl_->queries, impl_->changing, "timeBudget");
  return impl_->budget_ms;
}

const char* version() { return INTERPLAY_VERSION; }

}  // namespace interplay
