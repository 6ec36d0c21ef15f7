/* interplay's C ABI: what other languages bind to. C99 declarations, plain structs and
 * flat arrays only. docs/embedding.md has the contract; the short of it:
 *
 * - Every function returns an interplay_status; on failure interplay_last_error() gives a one-line
 *   message (thread-local, valid until the next failing call on the same thread). No function
 *   throws or aborts on bad input; the engine is unchanged after a failed call, except that a
 *   failed interplay_predict discards the previous prediction (the reading functions then give
 *   INTERPLAY_NO_RESULT rather than a stale result).
 * - Units and frames: metres in the map's frame, radians counter-clockwise from +x, m/s, seconds.
 * - Ownership: interplay_create* allocates an engine that the caller releases with
 *   interplay_destroy (NULL is allowed). Output goes into caller-provided buffers: pass NULL and
 *   capacity 0 to query the count, then call again with a buffer of at least that many elements;
 *   a smaller buffer gives INTERPLAY_BUFFER_TOO_SMALL and the needed count. Results read after an
 *   update describe that update; prediction results describe the last interplay_predict.
 * - Threads: one engine per caller thread; the reading functions may run concurrently on one
 *   engine, but not with interplay_update, interplay_predict, interplay_remove or
 *   interplay_set_time_budget on it, nor interplay_destroy with any call on it. A handle is an
 *   opaque token, never an address: a destroyed handle stays INTERPLAY_INVALID_HANDLE for good,
 *   even after its engine's memory and slot are reused (a generation counter), and a made-up
 *   handle is rejected without being dereferenced.
 */
#ifndef INTERPLAY_C_H
#define INTERPLAY_C_H

#include "interplay/export.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum interplay_status {
  INTERPLAY_OK = 0,
  INTERPLAY_NULL_ARGUMENT = 1,     /* a required pointer was NULL */
  INTERPLAY_INVALID_HANDLE = 2,    /* not a live engine (destroyed, or never created) */
  INTERPLAY_INPUT_ERROR = 3,       /* invalid config (unknown key, bad value), measurement or time */
  INTERPLAY_MAP_ERROR = 4,         /* the map cannot be read or used */
  INTERPLAY_BUFFER_TOO_SMALL = 5,  /* *count holds the number of elements needed */
  INTERPLAY_NO_RESULT = 6,         /* nothing to read yet (no update, or no prediction) */
  INTERPLAY_INTERNAL_ERROR = 7     /* anything else (e.g. out of memory); see the message */
} interplay_status;

typedef struct interplay_engine interplay_engine;

/* One agent's intentions: route_count routes and maneuver_count maneuvers follow in
 * interplay_routes / interplay_maneuvers, in the same agent order. */
typedef struct interplay_intention {
  int64_t id;
  int32_t on_map;  /* 0: no lane matched, no routes */
  double mean_x, mean_y, mean_theta, mean_v;
  size_t route_count, maneuver_count;
} interplay_intention;

/* One route hypothesis; its lane ids are lanes[lane_offset .. lane_offset + lane_count) of
 * interplay_route_lanes. */
typedef struct interplay_route {
  int64_t agent_id;
  size_t index;  /* within the agent */
  double probability;
  size_t lane_offset, lane_count;
} interplay_route;

/* One maneuver hypothesis; its passing orders are orders[order_offset .. + order_count) of
 * interplay_maneuver_orders. */
typedef struct interplay_maneuver {
  int64_t agent_id;
  double probability;
  size_t order_offset, order_count;
} interplay_maneuver;

typedef struct interplay_passing_order {
  int64_t other;   /* the other agent's id */
  int32_t before;  /* 1: passes the conflict areas before the other, 0: after */
} interplay_passing_order;

/* One predicted mode of one agent (most probable first within the agent); its points are
 * points[point_offset .. + point_count) of interplay_prediction_points. */
typedef struct interplay_mode {
  int64_t agent_id;
  double probability;
  size_t point_offset, point_count;
  int32_t left_map;
  int32_t fallback; /* 1: the agent is beyond the joint filter's capacity (64 agents at once) and this
                       mode is lane-cv's (constant speed along a route), not the scene model's */
} interplay_mode;

typedef struct interplay_point {
  double t, x, y, theta, v;
  double sigma_m;  /* isotropic positional standard deviation */
} interplay_point;

/* What the last update did; wall times in milliseconds. */
typedef struct interplay_diagnostics {
  uint64_t step;
  double time_s;
  size_t agents, particles;
  double ess;
  size_t reinjected;
  double ms_hypotheses, ms_propagate, ms_weight, ms_resample, ms_total;
  size_t fallback_agents; /* agents predicted by the lane-cv fallback (beyond the joint filter's 64) */
  /* Recoveries, cumulative (docs/reliability.md): agents re-drawn from their measurement (e.g. after
   * a jump), tracks back with the same id after a timeout, steps without an update, exact duplicate
   * measurements dropped. */
  size_t agent_reinitialisations, tracks_resumed, steps_without_update, duplicates_dropped;
} interplay_diagnostics;

/* "MAJOR.MINOR.PATCH"; never NULL. */
INTERPLAY_API const char* interplay_version(void);

/* The message of the last failed call on this thread ("" when none); never NULL. */
INTERPLAY_API const char* interplay_last_error(void);

/* Creates an engine. map: "builtin:NAME", a .osm or a .json map file (OSM origin (0, 0)).
 * config_json: JSON text as in docs/config.md (NULL or "" = the "paper" preset); unknown keys are
 * rejected with the key's name. The thread count is the config's "threads" (0 = all cores). */
INTERPLAY_API interplay_status interplay_create(const char* map, const char* config_json, interplay_engine** out);
/* The same with the configuration read from a JSON file. */
INTERPLAY_API interplay_status interplay_create_from_config_file(const char* map, const char* config_path, interplay_engine** out);
/* Releases the engine; NULL is a no-op, a handle that is not live gives INTERPLAY_INVALID_HANDLE. */
INTERPLAY_API interplay_status interplay_destroy(interplay_engine* engine);

/* One update with n measurements of time t_s: ids[n], states[4 n] = x, y, theta, v per agent
 * (row-major), sizes[2 n] = length, width per agent or NULL for 4.5 m x 1.8 m. With n = 0 the
 * arrays may be NULL. */
INTERPLAY_API interplay_status interplay_update(interplay_engine* engine, double t_s, const int64_t* ids, const double* states,
                                  const double* sizes, size_t n);
/* Drops a tracked agent at once. */
INTERPLAY_API interplay_status interplay_remove(interplay_engine* engine, int64_t id);

/* Intentions of the last update (size-query pattern, see above). */
INTERPLAY_API interplay_status interplay_intentions(const interplay_engine* engine, interplay_intention* out, size_t capacity,
                                      size_t* count);
INTERPLAY_API interplay_status interplay_routes(const interplay_engine* engine, interplay_route* out, size_t capacity, size_t* count);
INTERPLAY_API interplay_status interplay_route_lanes(const interplay_engine* engine, int64_t* out, size_t capacity, size_t* count);
INTERPLAY_API interplay_status interplay_maneuvers(const interplay_engine* engine, interplay_maneuver* out, size_t capacity,
                                     size_t* count);
INTERPLAY_API interplay_status interplay_maneuver_orders(const interplay_engine* engine, interplay_passing_order* out,
                                           size_t capacity, size_t* count);
/* The route probabilities of one agent, in route order (size-query pattern). */
INTERPLAY_API interplay_status interplay_route_probabilities(const interplay_engine* engine, int64_t id, double* out,
                                               size_t capacity, size_t* count);

/* Rolls out every combination from the last update to horizon_s (a positive multiple of dt_s),
 * skipping combinations below min_probability and keeping at most max_combinations (0 = all);
 * the result is kept in the engine for the reading functions below. On failure the previous
 * result is discarded (interplay_prediction_modes/points give INTERPLAY_NO_RESULT). */
INTERPLAY_API interplay_status interplay_predict(interplay_engine* engine, double horizon_s, double min_probability,
                                   size_t max_combinations);
INTERPLAY_API interplay_status interplay_prediction_modes(const interplay_engine* engine, interplay_mode* out, size_t capacity,
                                            size_t* count);
INTERPLAY_API interplay_status interplay_prediction_points(const interplay_engine* engine, interplay_point* out, size_t capacity,
                                             size_t* count);

INTERPLAY_API interplay_status interplay_diagnostics_get(const interplay_engine* engine, interplay_diagnostics* out);

/* Latency control (off by default): see Engine::setTimeBudget in engine.hpp. budget_ms 0 = off. */
INTERPLAY_API interplay_status interplay_set_time_budget(interplay_engine* engine, double budget_ms, size_t min_particles);

#ifdef __cplusplus
}
#endif

#endif /* INTERPLAY_C_H */
