// The C ABI (interplay_c.h) over the Engine: every entry point catches every exception, maps it to
// a status and keeps its message in a thread-local last-error string. A handle is not the engine's
// address but a slot number and that slot's generation, so a destroyed handle stays invalid after
// its slot is reused, and a handle that was never created is rejected without being dereferenced.

#include "interplay/interplay_c.h"

#include "interplay/engine.hpp"
#include "interplay/error.hpp"

#include <algorithm>
#include <cstdint>
#include <memory>
#include <mutex>
#include <new>
#include <string>
#include <vector>

// The results in the flat layout of the ABI, built once per update (intentions) and per predict,
// so that every reading call is a copy.
struct interplay_engine {
  interplay::Engine engine;
  std::vector<interplay::AgentIntention> intentions;  // of the last update
  std::vector<interplay_intention> agents;
  std::vector<interplay_route> routes;
  std::vector<int64_t> lanes;
  std::vector<interplay_maneuver> maneuvers;
  std::vector<interplay_passing_order> orders;
  bool predicted = false;  // of the last interplay_predict:
  std::vector<interplay_mode> modes;
  std::vector<interplay_point> points;
  explicit interplay_engine(interplay::Engine e) : engine(std::move(e)) {}

  void readIntentions() {
    intentions = engine.intentions();
    agents.clear();
    routes.clear();
    lanes.clear();
    maneuvers.clear();
    orders.clear();
    for (const auto& it : intentions) {
      agents.push_back({it.id, it.on_map ? 1 : 0, it.mean_x, it.mean_y, it.mean_theta, it.mean_v, it.routes.size(),
                        it.maneuvers.size()});
      for (std::size_t k = 0; k < it.routes.size(); ++k) {
        routes.push_back({it.id, k, it.routes[k].probability, lanes.size(), it.routes[k].lanes.size()});
        lanes.insert(lanes.end(), it.routes[k].lanes.begin(), it.routes[k].lanes.end());
      }
      for (const auto& m : it.maneuvers) {
        maneuvers.push_back({it.id, m.probability, orders.size(), m.orders.size()});
        for (const auto& p : m.orders) orders.push_back({p.other, p.before ? 1 : 0});
      }
    }
  }

  void clearPrediction() {
    predicted = false;
    modes.clear();
    points.clear();
  }

  void readPrediction(const interplay::ScenePrediction& p) {
    clearPrediction();
    for (const auto& a : p.agents)
      for (const auto& m : a.modes) {
        modes.push_back({a.id, m.probability, points.size(), m.points.size(), m.left_map ? 1 : 0, a.fallback ? 1 : 0});
        for (std::size_t k = 0; k < m.points.size(); ++k) {
          const auto& q = m.points[k];
          points.push_back({q.t_s, q.x, q.y, q.theta, q.v, k < m.sigma_m.size() ? m.sigma_m[k] : 0.0});
        }
      }
    predicted = true;
  }
};

namespace {

thread_local std::string last_error;

// The live engines by slot. A handle is (generation << 32) | (slot + 1); destroying an engine
// bumps its slot's generation, so every handle to it is recognised as dead from then on.
struct Slot {
  std::unique_ptr<interplay_engine> engine;
  std::uint32_t generation = 1;
};
std::mutex live_mutex;
std::vector<Slot> slots;
std::vector<std::size_t> free_slots;

static_assert(sizeof(std::uintptr_t) >= sizeof(std::uint64_t), "a handle holds a 32-bit slot and a 32-bit generation");

std::uintptr_t handleBits(const interplay_engine* h) { return reinterpret_cast<std::uintptr_t>(h); }

// The slot a handle names if it is live (under live_mutex), else nullptr.
Slot* liveSlot(const interplay_engine* h) {
  const std::uint64_t bits = handleBits(h);
  const std::uint64_t slot = (bits & 0xffffffffu) - 1;
  if ((bits & 0xffffffffu) == 0 || slot >= slots.size()) return nullptr;
  Slot& s = slots[slot];
  return s.engine && s.generation == static_cast<std::uint32_t>(bits >> 32) ? &s : nullptr;
}

interplay_engine* handleOf(std::size_t slot) {
  const std::uint64_t bits = (static_cast<std::uint64_t>(slots[slot].generation) << 32) | (slot + 1);
  return reinterpret_cast<interplay_engine*>(static_cast<std::uintptr_t>(bits));
}

interplay_status fail(interplay_status s, std::string message) {
  last_error = std::move(message);
  return s;
}

// Runs f, mapping exceptions to statuses.
template <class F>
interplay_status guarded(const char* what, F&& f) {
  try {
    return f();
  } catch (const interplay::MapError& e) {
    return fail(INTERPLAY_MAP_ERROR, std::string(what) + ": " + e.what());
  } catch (const interplay::Error& e) {
    return fail(INTERPLAY_INPUT_ERROR, std::string(what) + ": " + e.what());
  } catch (const std::bad_alloc&) {
    return fail(INTERPLAY_INTERNAL_ERROR, std::string(what) + ": out of memory");
  } catch (const std::exception& e) {
    return fail(INTERPLAY_INTERNAL_ERROR, std::string(what) + ": " + e.what());
  } catch (...) {
    return fail(INTERPLAY_INTERNAL_ERROR, std::string(what) + ": unknown error");
  }
}

// Resolves a handle to its engine (the contract keeps interplay_destroy from overlapping calls on
// the same engine, so the engine outlives the call once resolved).
interplay_status resolve(const char* what, const interplay_engine* h, interplay_engine** out) {
  if (h == nullptr) return fail(INTERPLAY_NULL_ARGUMENT, std::string(what) + ": engine is NULL");
  std::lock_guard<std::mutex> lock(live_mutex);
  Slot* s = liveSlot(h);
  if (s == nullptr)
    return fail(INTERPLAY_INVALID_HANDLE, std::string(what) + ": not a live engine (destroyed, or never created)");
  *out = s->engine.get();
  return INTERPLAY_OK;
}

// The size-query pattern: NULL/0 asks for the count; a buffer must hold every element.
interplay_status checkBuffer(const char* what, const void* out, std::size_t capacity, std::size_t* count,
                             std::size_t needed) {
  if (count == nullptr) return fail(INTERPLAY_NULL_ARGUMENT, std::string(what) + ": count is NULL");
  *count = needed;
  if (out == nullptr && capacity == 0) return INTERPLAY_OK;
  if (out == nullptr) return fail(INTERPLAY_NULL_ARGUMENT, std::string(what) + ": buffer is NULL but capacity is not 0");
  if (capacity < needed)
    return fail(INTERPLAY_BUFFER_TOO_SMALL, std::string(what) + ": buffer holds " + std::to_string(capacity) +
                                                " elements, " + std::to_string(needed) + " needed");
  return INTERPLAY_OK;
}

// Copies one of the engine's tables into a caller buffer (size-query pattern).
template <class T>
interplay_status copyOut(const char* what, const std::vector<T>& table, T* out, std::size_t capacity,
                         std::size_t* count) {
  const interplay_status s = checkBuffer(what, out, capacity, count, table.size());
  if (s == INTERPLAY_OK && out != nullptr) std::copy(table.begin(), table.end(), out);
  return s;
}

// The same for a table of the engine, after checking the handle (`table` is only read then).
template <class T, class Table>
interplay_status readInto(const char* what, const interplay_engine* handle, Table&& table, T* out,
                          std::size_t capacity, std::size_t* count) {
  interplay_engine* e = nullptr;
  if (const interplay_status s = resolve(what, handle, &e); s != INTERPLAY_OK) return s;
  return copyOut(what, table(*e), out, capacity, count);
}

interplay_status create(const char* what, const char* map, const char* config, bool config_is_file,
                        interplay_engine** out) {
  if (out == nullptr) return fail(INTERPLAY_NULL_ARGUMENT, std::string(what) + ": out is NULL");
  *out = nullptr;
  if (map == nullptr) return fail(INTERPLAY_NULL_ARGUMENT, std::string(what) + ": map is NULL");
  if (config_is_file && config == nullptr)
    return fail(INTERPLAY_NULL_ARGUMENT, std::string(what) + ": config_path is NULL");
  return guarded(what, [&] {
    interplay::EngineOptions o;
    o.map = map;
    if (config_is_file) o.config_file = config;
    else if (config != nullptr) o.config_json = config;
    auto e = std::make_unique<interplay_engine>(interplay::Engine(o));
    std::lock_guard<std::mutex> lock(live_mutex);
    std::size_t slot = slots.size();
    if (!free_slots.empty()) {
      slot = free_slots.back();
      free_slots.pop_back();
    } else {
      if (slot >= 0xffffffffu) throw std::bad_alloc();
      slots.emplace_back();
    }
    slots[slot].engine = std::move(e);
    *out = handleOf(slot);
    return INTERPLAY_OK;
  });
}

}  // namespace

extern "C" {

const char* interplay_version(void) { return interplay::version(); }
const char* interplay_last_error(void) { return last_error.c_str(); }

interplay_status interplay_create(const char* map, const char* config_json, interplay_engine** out) {
  return create("interplay_create", map, config_json, false, out);
}

interplay_status interplay_create_from_config_file(const char* map, const char* config_path, interplay_engine** out) {
  return create("interplay_create_from_config_file", map, config_path, true, out);
}

interplay_status interplay_destroy(interplay_engine* engine) {
  if (engine == nullptr) return INTERPLAY_OK;
  std::unique_ptr<interplay_engine> doomed;
  {
    std::lock_guard<std::mutex> lock(live_mutex);
    Slot* s = liveSlot(engine);
    if (s == nullptr) return fail(INTERPLAY_INVALID_HANDLE, "interplay_destroy: not a live engine (destroyed twice?)");
    doomed = std::move(s->engine);
    // A slot whose generation would wrap is retired rather than reused.
    if (++s->generation != 0) free_slots.push_back(static_cast<std::size_t>(s - slots.data()));
  }
  return INTERPLAY_OK;
}

interplay_status interplay_update(interplay_engine* engine, double t_s, const int64_t* ids, const double* states,
                                  const double* sizes, size_t n) {
  const char* what = "interplay_update";
  interplay_engine* e = nullptr;
  if (const interplay_status s = resolve(what, engine, &e); s != INTERPLAY_OK) return s;
  if (n > 0 && (ids == nullptr || states == nullptr))
    return fail(INTERPLAY_NULL_ARGUMENT, std::string(what) + ": ids or states is NULL with n = " + std::to_string(n));
  return guarded(what, [&] {
    std::vector<interplay::Measurement> z(n);
    for (std::size_t i = 0; i < n; ++i) {
      z[i].id = ids[i];
      z[i].x = states[4 * i];
      z[i].y = states[4 * i + 1];
      z[i].theta = states[4 * i + 2];
      z[i].v = states[4 * i + 3];
      if (sizes != nullptr) {
        z[i].length_m = sizes[2 * i];
        z[i].width_m = sizes[2 * i + 1];
      }
    }
    e->engine.update(t_s, z);
    e->readIntentions();
    return INTERPLAY_OK;
  });
}

interplay_status interplay_remove(interplay_engine* engine, int64_t id) {
  interplay_engine* e = nullptr;
  if (const interplay_status s = resolve("interplay_remove", engine, &e); s != INTERPLAY_OK) return s;
  return guarded("interplay_remove", [&] {
    e->engine.remove(id);
    e->readIntentions();
    return INTERPLAY_OK;
  });
}

interplay_status interplay_intentions(const interplay_engine* engine, interplay_intention* out, size_t capacity,
                                      size_t* count) {
  return readInto("interplay_intentions", engine, [](const interplay_engine& x) -> auto& { return x.agents; }, out, capacity, count);
}

interplay_status interplay_routes(const interplay_engine* engine, interplay_route* out, size_t capacity, size_t* count) {
  return readInto("interplay_routes", engine, [](const interplay_engine& x) -> auto& { return x.routes; }, out, capacity, count);
}

interplay_status interplay_route_lanes(const interplay_engine* engine, int64_t* out, size_t capacity, size_t* count) {
  return readInto("interplay_route_lanes", engine, [](const interplay_engine& x) -> auto& { return x.lanes; }, out, capacity, count);
}

interplay_status interplay_maneuvers(const interplay_engine* engine, interplay_maneuver* out, size_t capacity,
                                     size_t* count) {
  return readInto("interplay_maneuvers", engine, [](const interplay_engine& x) -> auto& { return x.maneuvers; }, out, capacity, count);
}

interplay_status interplay_maneuver_orders(const interplay_engine* engine, interplay_passing_order* out,
                                           size_t capacity, size_t* count) {
  return readInto("interplay_maneuver_orders", engine, [](const interplay_engine& x) -> auto& { return x.orders; }, out, capacity,
                  count);
}

interplay_status interplay_route_probabilities(const interplay_engine* engine, int64_t id, double* out,
                                               size_t capacity, size_t* count) {
  const char* what = "interplay_route_probabilities";
  interplay_engine* e = nullptr;
  if (const interplay_status s = resolve(what, engine, &e); s != INTERPLAY_OK) return s;
  for (const auto& it : e->intentions)
    if (it.id == id) {
      std::vector<double> p;
      for (const auto& r : it.routes) p.push_back(r.probability);
      return guarded(what, [&] { return copyOut(what, p, out, capacity, count); });
    }
  if (count != nullptr) *count = 0;
  return fail(INTERPLAY_INPUT_ERROR, std::string(what) + ": agent " + std::to_string(id) + " is not tracked");
}

interplay_status interplay_predict(interplay_engine* engine, double horizon_s, double min_probability,
                                   size_t max_combinations) {
  interplay_engine* e = nullptr;
  if (const interplay_status s = resolve("interplay_predict", engine, &e); s != INTERPLAY_OK) return s;
  return guarded("interplay_predict", [&] {
    interplay::PredictOptions o;
    o.horizon_s = horizon_s;
    o.min_probability = min_probability;
    o.max_combinations = max_combinations;
    e->clearPrediction();  // a failed predict leaves no stale result behind
    e->readPrediction(e->engine.predict(o));
    return INTERPLAY_OK;
  });
}

interplay_status interplay_prediction_modes(const interplay_engine* engine, interplay_mode* out, size_t capacity,
                                            size_t* count) {
  const char* what = "interplay_prediction_modes";
  interplay_engine* e = nullptr;
  if (const interplay_status s = resolve(what, engine, &e); s != INTERPLAY_OK) return s;
  if (!e->predicted) return fail(INTERPLAY_NO_RESULT, std::string(what) + ": no prediction yet (call interplay_predict)");
  return copyOut(what, e->modes, out, capacity, count);
}

interplay_status interplay_prediction_points(const interplay_engine* engine, interplay_point* out, size_t capacity,
                                             size_t* count) {
  const char* what = "interplay_prediction_points";
  interplay_engine* e = nullptr;
  if (const interplay_status s = resolve(what, engine, &e); s != INTERPLAY_OK) return s;
  if (!e->predicted) return fail(INTERPLAY_NO_RESULT, std::string(what) + ": no prediction yet (call interplay_predict)");
  return copyOut(what, e->points, out, capacity, count);
}

interplay_status interplay_diagnostics_get(const interplay_engine* engine, interplay_diagnostics* out) {
  const char* what = "interplay_diagnostics_get";
  interplay_engine* e = nullptr;
  if (const interplay_status s = resolve(what, engine, &e); s != INTERPLAY_OK) return s;
  if (out == nullptr) return fail(INTERPLAY_NULL_ARGUMENT, std::string(what) + ": out is NULL");
  return guarded(what, [&] {
    const interplay::FilterDiagnostics d = e->engine.diagnostics();
    *out = {d.step, d.time_s, d.agents, d.particles, d.ess, d.reinjected, d.ms_hypotheses,
            d.ms_propagate, d.ms_weight, d.ms_resample, d.ms_total, d.fallback_agents,
            d.agent_reinitialisations, d.tracks_resumed, d.steps_without_update, d.duplicates_dropped};
    return INTERPLAY_OK;
  });
}

interplay_status interplay_set_time_budget(interplay_engine* engine, double budget_ms, size_t min_particles) {
  interplay_engine* e = nullptr;
  if (const interplay_status s = resolve("interplay_set_time_budget", engine, &e); s != INTERPLAY_OK) return s;
  return guarded("interplay_set_time_budget", [&] {
    e->engine.setTimeBudget(budget_ms, min_particles);
    return INTERPLAY_OK;
  });
}

}  // extern "C"
