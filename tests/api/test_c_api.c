/* The C ABI (interplay_c.h) from a C program: create, update with flat arrays, read intentions
 * and predictions with the size-query pattern, and every kind of bad input as a status with a
 * message, never a crash. Prints "N passed, N failed". */
#include "interplay/interplay_c.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int passed = 0, failed = 0;

#define CHECK(cond)                                                                     \
  do {                                                                                  \
    if (cond) {                                                                         \
      ++passed;                                                                         \
    } else {                                                                            \
      ++failed;                                                                         \
      fprintf(stderr, "%s:%d: CHECK(%s) failed; last error: %s\n", __FILE__, __LINE__, #cond, \
              interplay_last_error());                                                  \
    }                                                                                   \
  } while (0)

static const double kPi = 3.14159265358979323846;

/* The paper's three vehicles at time t. */
static void scene(double t, int64_t ids[3], double states[12]) {
  const double s[12] = {1.75, -30.0 + 6.0 * t, kPi / 2, 6.0, -35.0 + 7.0 * t, -1.75, 0.0, 7.0,
                        35.0 - 7.0 * t, 1.75, kPi, 7.0};
  int i;
  for (i = 0; i < 3; ++i) ids[i] = i + 1;
  memcpy(states, s, sizeof s);
}

static interplay_engine* run(const char* config, int steps) {
  interplay_engine* e = NULL;
  int64_t ids[3];
  double states[12];
  int k;
  if (interplay_create("builtin:intersection4", config, &e) != INTERPLAY_OK) return NULL;
  for (k = 0; k < steps; ++k) {
    scene(0.2 * k, ids, states);
    if (interplay_update(e, 0.2 * k, ids, states, NULL, 3) != INTERPLAY_OK) return NULL;
  }
  return e;
}

static int contains(const char* text, const char* part) { return strstr(text, part) != NULL; }

int main(void) {
  interplay_engine* e = NULL;
  interplay_engine* one;
  interplay_engine* two;
  interplay_intention agents[8];
  interplay_route* routes;
  interplay_mode* modes;
  interplay_point* points;
  interplay_diagnostics d;
  int64_t ids[3];
  double states[12];
  double probs[8], probs2[8];
  size_t n = 0, n_routes = 0, n_modes = 0, n_points = 0, i;
  double sum;

  CHECK(strlen(interplay_version()) > 0);

  /* Bad creation. */
  CHECK(interplay_create("builtin:intersection4", NULL, NULL) == INTERPLAY_NULL_ARGUMENT);
  CHECK(interplay_create(NULL, NULL, &e) == INTERPLAY_NULL_ARGUMENT && e == NULL);
  CHECK(interplay_create("builtin:nowhere", NULL, &e) == INTERPLAY_INPUT_ERROR && e == NULL);
  CHECK(interplay_create("/no/such/map.osm", NULL, &e) == INTERPLAY_MAP_ERROR);
  CHECK(interplay_create("builtin:intersection4", "{\"particels\": 10}", &e) == INTERPLAY_INPUT_ERROR);
  CHECK(contains(interplay_last_error(), "particels"));
  CHECK(interplay_create("builtin:intersection4", "{not json", &e) == INTERPLAY_INPUT_ERROR);
  CHECK(interplay_create_from_config_file("builtin:intersection4", "/no/such/config.json", &e) == INTERPLAY_INPUT_ERROR);
  CHECK(interplay_create_from_config_file("builtin:intersection4", NULL, &e) == INTERPLAY_NULL_ARGUMENT);

  /* A working engine. */
  CHECK(interplay_create("builtin:intersection4", "{\"particles\": 300, \"threads\": 1}", &e) == INTERPLAY_OK);
  CHECK(e != NULL);
  CHECK(interplay_intentions(e, NULL, 0, &n) == INTERPLAY_OK && n == 0);
  CHECK(interplay_prediction_modes(e, NULL, 0, &n) == INTERPLAY_NO_RESULT);
  CHECK(interplay_predict(e, 3.0, 0.0, 0) == INTERPLAY_INPUT_ERROR); /* before the first update */
  scene(0.0, ids, states);
  CHECK(interplay_update(e, 0.0, NULL, states, NULL, 3) == INTERPLAY_NULL_ARGUMENT);
  CHECK(interplay_update(e, 0.0, ids, states, NULL, 3) == INTERPLAY_OK);
  scene(0.2, ids, states);
  states[3] = NAN;
  CHECK(interplay_update(e, 0.2, ids, states, NULL, 3) == INTERPLAY_INPUT_ERROR);
  CHECK(contains(interplay_last_error(), "agent 1"));
  scene(0.2, ids, states);
  ids[1] = 1;
  CHECK(interplay_update(e, 0.2, ids, states, NULL, 3) == INTERPLAY_INPUT_ERROR); /* duplicate id */
  scene(0.2, ids, states);
  CHECK(interplay_update(e, 0.2, ids, states, NULL, 3) == INTERPLAY_OK);
  CHECK(interplay_update(e, 0.1, ids, states, NULL, 3) == INTERPLAY_INPUT_ERROR); /* backwards */
  CHECK(interplay_update(e, 0.4, NULL, NULL, NULL, 0) == INTERPLAY_OK);           /* nobody measured */

  /* Intentions with the size-query pattern. */
  CHECK(interplay_intentions(e, NULL, 0, NULL) == INTERPLAY_NULL_ARGUMENT);
  CHECK(interplay_intentions(e, NULL, 0, &n) == INTERPLAY_OK && n == 3);
  CHECK(interplay_intentions(e, agents, 2, &n) == INTERPLAY_BUFFER_TOO_SMALL && n == 3);
  CHECK(interplay_intentions(e, NULL, 5, &n) == INTERPLAY_NULL_ARGUMENT);
  CHECK(interplay_intentions(e, agents, 8, &n) == INTERPLAY_OK && n == 3);
  CHECK(agents[0].id == 1 && agents[2].id == 3 && agents[0].route_count > 0);
  CHECK(interplay_routes(e, NULL, 0, &n_routes) == INTERPLAY_OK && n_routes >= 3);
  routes = (interplay_route*)malloc(n_routes * sizeof *routes);
  CHECK(interplay_routes(e, routes, n_routes, &n_routes) == INTERPLAY_OK);
  CHECK(interplay_route_lanes(e, NULL, 0, &n) == INTERPLAY_OK);
  CHECK(n == routes[n_routes - 1].lane_offset + routes[n_routes - 1].lane_count);
  sum = 0.0;
  for (i = 0; i < n_routes; ++i)
    if (routes[i].agent_id == 1) sum += routes[i].probability;
  CHECK(fabs(sum - 1.0) < 1e-9);
  free(routes);
  CHECK(interplay_route_probabilities(e, 1, probs, 8, &n) == INTERPLAY_OK && n == agents[0].route_count);
  CHECK(interplay_route_probabilities(e, 42, probs, 8, &n) == INTERPLAY_INPUT_ERROR);
  CHECK(contains(interplay_last_error(), "42"));
  CHECK(interplay_maneuvers(e, NULL, 0, &n) == INTERPLAY_OK && n >= 3);
  CHECK(interplay_maneuver_orders(e, NULL, 0, &n) == INTERPLAY_OK);

  /* Predictions. */
  CHECK(interplay_predict(e, 0.3, 0.0, 0) == INTERPLAY_INPUT_ERROR); /* not a multiple of dt */
  CHECK(interplay_predict(e, 3.0, 0.0, 0) == INTERPLAY_OK);
  CHECK(interplay_prediction_modes(e, NULL, 0, &n_modes) == INTERPLAY_OK && n_modes >= 3);
  modes = (interplay_mode*)malloc(n_modes * sizeof *modes);
  CHECK(interplay_prediction_modes(e, modes, n_modes, &n_modes) == INTERPLAY_OK);
  CHECK(modes[0].point_count == 15);
  CHECK(interplay_prediction_points(e, NULL, 0, &n_points) == INTERPLAY_OK);
  CHECK(n_points == modes[n_modes - 1].point_offset + modes[n_modes - 1].point_count);
  points = (interplay_point*)malloc(n_points * sizeof *points);
  CHECK(interplay_prediction_points(e, points, n_points - 1, &n) == INTERPLAY_BUFFER_TOO_SMALL && n == n_points);
  CHECK(interplay_prediction_points(e, points, n_points, &n) == INTERPLAY_OK);
  CHECK(fabs(points[14].t - 3.4) < 1e-9);
  free(points);
  free(modes);
  /* A failed predict discards the previous prediction: nothing stale to read. */
  CHECK(interplay_predict(e, -1.0, 0.0, 0) == INTERPLAY_INPUT_ERROR);
  CHECK(interplay_prediction_modes(e, NULL, 0, &n_modes) == INTERPLAY_NO_RESULT);
  CHECK(interplay_prediction_points(e, NULL, 0, &n_points) == INTERPLAY_NO_RESULT);
  CHECK(contains(interplay_last_error(), "no prediction yet"));
  CHECK(interplay_predict(e, 1.0, 0.0, 0) == INTERPLAY_OK);
  CHECK(interplay_prediction_modes(e, NULL, 0, &n_modes) == INTERPLAY_OK && n_modes >= 3);

  /* Diagnostics and the latency budget. */
  CHECK(interplay_diagnostics_get(e, NULL) == INTERPLAY_NULL_ARGUMENT);
  CHECK(interplay_diagnostics_get(e, &d) == INTERPLAY_OK && d.particles == 300 && d.agents == 3);
  CHECK(d.ms_total > 0.0);
  CHECK(interplay_set_time_budget(e, -1.0, 100) == INTERPLAY_INPUT_ERROR);
  CHECK(interplay_set_time_budget(e, 1e-6, 40) == INTERPLAY_OK);
  scene(0.6, ids, states);
  CHECK(interplay_update(e, 0.6, ids, states, NULL, 3) == INTERPLAY_OK);
  scene(0.8, ids, states);
  CHECK(interplay_update(e, 0.8, ids, states, NULL, 3) == INTERPLAY_OK);
  CHECK(interplay_diagnostics_get(e, &d) == INTERPLAY_OK && d.particles == 40);
  CHECK(interplay_remove(e, 2) == INTERPLAY_OK);
  CHECK(interplay_remove(e, 2) == INTERPLAY_INPUT_ERROR);

  /* Destroy; calls after destroy are errors. */
  CHECK(interplay_destroy(e) == INTERPLAY_OK);
  CHECK(interplay_destroy(e) == INTERPLAY_INVALID_HANDLE);
  CHECK(interplay_intentions(e, NULL, 0, &n) == INTERPLAY_INVALID_HANDLE);
  CHECK(interplay_update(e, 1.0, ids, states, NULL, 3) == INTERPLAY_INVALID_HANDLE);
  CHECK(interplay_destroy(NULL) == INTERPLAY_OK);
  CHECK(interplay_intentions(NULL, NULL, 0, &n) == INTERPLAY_NULL_ARGUMENT);

  /* A destroyed handle stays dead after its slot and memory are reused by a new engine, and the
   * new engine is untouched by calls through the old handle. */
  one = run("{\"particles\": 100, \"seed\": 5}", 2);
  CHECK(one != NULL && one != e);
  CHECK(interplay_destroy(e) == INTERPLAY_INVALID_HANDLE);
  CHECK(interplay_update(e, 1.0, ids, states, NULL, 3) == INTERPLAY_INVALID_HANDLE);
  CHECK(interplay_intentions(one, NULL, 0, &n) == INTERPLAY_OK && n == 3);
  CHECK(interplay_destroy(one) == INTERPLAY_OK);
  CHECK(interplay_intentions(one, NULL, 0, &n) == INTERPLAY_INVALID_HANDLE);
  /* A made-up handle is rejected, not dereferenced. */
  CHECK(interplay_intentions((const interplay_engine*)(void*)&n, NULL, 0, &n) == INTERPLAY_INVALID_HANDLE);
  CHECK(contains(interplay_last_error(), "not a live engine"));

  /* A 1-thread engine gives the same results as a 2-thread one. */
  one = run("{\"particles\": 300, \"threads\": 1, \"seed\": 5}", 6);
  two = run("{\"particles\": 300, \"threads\": 2, \"seed\": 5}", 6);
  CHECK(one != NULL && two != NULL);
  if (one != NULL && two != NULL) {
    CHECK(interplay_route_probabilities(one, 3, probs, 8, &n) == INTERPLAY_OK);
    CHECK(interplay_route_probabilities(two, 3, probs2, 8, &n) == INTERPLAY_OK);
    CHECK(memcmp(probs, probs2, n * sizeof probs[0]) == 0);
  }
  interplay_destroy(one);
  interplay_destroy(two);

  printf("%d passed, %d failed\n", passed, failed);
  return failed == 0 ? 0 : 1;
}
