/* The shortest C embedding (docs/embedding.md). */
#include <interplay/interplay_c.h>

#include <stdio.h>

int main(void) {
  interplay_engine* engine = NULL;
  int64_t id = 1;
  double probs[16];
  size_t n = 0, i;
  int k;
  if (interplay_create("builtin:intersection4", "{\"preset\": \"paper\"}", &engine) != INTERPLAY_OK) {
    fprintf(stderr, "%s\n", interplay_last_error());
    return 1;
  }
  for (k = 0; k < 10; ++k) {
    double state[4] = {1.75, -30.0 + 1.2 * k, 1.5708, 6.0}; /* x, y, theta, v */
    interplay_update(engine, 0.2 * k, &id, state, NULL, 1);
  }
  if (interplay_route_probabilities(engine, 1, probs, 16, &n) != INTERPLAY_OK) {
    fprintf(stderr, "%s\n", interplay_last_error());
    return 1;
  }
  for (i = 0; i < n; ++i) printf("route %zu: %.3f\n", i, probs[i]);
  interplay_destroy(engine);
  return n > 0 ? 0 : 1;
}
