// libFuzzer target: random sequences of C ABI calls (interplay_c.h) with random arrays. The input
// is a program: each byte picks a call, the following bytes its arguments (ids, states with NaN,
// infinities and huge values, times, capacities, made-up and destroyed handles). Every call must
// return a status of the enum, with a message when it fails; nothing may crash, leak or hang.
#include "interplay/interplay_c.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

namespace {

struct Input {
  const std::uint8_t* data;
  std::size_t size;
  std::size_t pos = 0;
  bool done() const { return pos >= size; }
  std::uint8_t byte() { return pos < size ? data[pos++] : 0; }
  // A double that is often a plausible value and sometimes a hostile one.
  double real(double scale) {
    const std::uint8_t kind = byte();
    switch (kind % 16) {
      case 0: return std::numeric_limits<double>::quiet_NaN();
      case 1: return std::numeric_limits<double>::infinity();
      case 2: return -1e308;
      case 3: {
        double d = 0.0;
        std::uint8_t raw[sizeof d];
        for (auto& b : raw) b = byte();
        std::memcpy(&d, raw, sizeof d);
        return d;
      }
      default: return scale * (static_cast<double>(byte()) - 128.0) / 128.0;
    }
  }
};

void check(interplay_status s) {
  if (s < INTERPLAY_OK || s > INTERPLAY_INTERNAL_ERROR) __builtin_trap();
  if (s != INTERPLAY_OK && interplay_last_error()[0] == '\0') __builtin_trap();
  if (s == INTERPLAY_INTERNAL_ERROR) __builtin_trap();  // bad input is an input error, never internal
}

// Reads a table with the size-query pattern; the count must be consistent between the calls.
template <class T, class F>
void readTable(Input& in, F&& call) {
  std::size_t n = 0;
  const interplay_status s = call(nullptr, 0, &n);
  check(s);
  if (s != INTERPLAY_OK) return;
  const std::size_t capacity = (in.byte() % 4 == 0 && n > 0) ? n - 1 : n;
  std::vector<T> buffer(capacity + 1);
  std::size_t m = 0;
  const interplay_status r = call(buffer.data(), capacity, &m);
  check(r);
  if (m != n) __builtin_trap();
  if ((r == INTERPLAY_BUFFER_TOO_SMALL) != (capacity < n)) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Input in{data, size};
  std::vector<interplay_engine*> live, dead;
  const char* config = R"({"particles": 40, "threads": 1, "seed": 1})";
  double t = 0.0;
  int steps = 0;
  while (!in.done() && steps++ < 64) {
    interplay_engine* e = live.empty() ? nullptr : live[in.byte() % live.size()];
    switch (in.byte() % 12) {
      case 0: {  // create (at most 2 at once, to keep an input cheap)
        if (live.size() >= 2) break;
        interplay_engine* fresh = nullptr;
        const char* map = in.byte() % 8 == 0 ? "builtin:nowhere" : "builtin:intersection4";
        const interplay_status s = interplay_create(map, in.byte() % 8 == 0 ? "{\"particles\": 0}" : config, &fresh);
        check(s);
        if ((s == INTERPLAY_OK) != (fresh != nullptr)) __builtin_trap();
        if (fresh != nullptr) live.push_back(fresh);
        break;
      }
      case 1: {  // destroy
        if (e == nullptr) break;
        check(interplay_destroy(e));
        live.erase(std::remove(live.begin(), live.end(), e), live.end());
        dead.push_back(e);
        break;
      }
      case 2: case 3: case 4: {  // update with n random agents
        const std::size_t n = in.byte() % 6;
        std::vector<int64_t> ids(n);
        std::vector<double> states(4 * n), sizes(2 * n);
        for (std::size_t i = 0; i < n; ++i) {
          ids[i] = in.byte() % 8;
          states[4 * i] = in.real(60.0);
          states[4 * i + 1] = in.real(60.0);
          states[4 * i + 2] = in.real(4.0);
          states[4 * i + 3] = std::abs(in.real(15.0));
          sizes[2 * i] = 4.5 + in.real(1.0);
          sizes[2 * i + 1] = 1.8 + in.real(0.5);
        }
        const std::uint8_t dt = in.byte();
        t += dt % 8 == 0 ? in.real(1.0) : 0.2 * (dt % 3);
        const bool with_sizes = in.byte() % 2 == 0;
        check(interplay_update(e, t, n > 0 ? ids.data() : nullptr, n > 0 ? states.data() : nullptr,
                               with_sizes && n > 0 ? sizes.data() : nullptr, n));
        break;
      }
      case 5:
        check(interplay_remove(e, in.byte() % 8));
        break;
      case 6:
        check(interplay_predict(e, 0.2 * (in.byte() % 12) + (in.byte() % 16 == 0 ? 0.05 : 0.0), in.real(1.0),
                                in.byte() % 5));
        break;
      case 7:
        readTable<interplay_intention>(in, [&](interplay_intention* o, size_t c, size_t* n) {
          return interplay_intentions(e, o, c, n);
        });
        readTable<interplay_route>(in, [&](interplay_route* o, size_t c, size_t* n) { return interplay_routes(e, o, c, n); });
        readTable<int64_t>(in, [&](int64_t* o, size_t c, size_t* n) { return interplay_route_lanes(e, o, c, n); });
        break;
      case 8:
        readTable<interplay_maneuver>(in, [&](interplay_maneuver* o, size_t c, size_t* n) {
          return interplay_maneuvers(e, o, c, n);
        });
        readTable<interplay_passing_order>(in, [&](interplay_passing_order* o, size_t c, size_t* n) {
          return interplay_maneuver_orders(e, o, c, n);
        });
        {
          const int64_t id = in.byte() % 8;
          readTable<double>(in, [&](double* o, size_t c, size_t* n) { return interplay_route_probabilities(e, id, o, c, n); });
        }
        break;
      case 9:
        readTable<interplay_mode>(in, [&](interplay_mode* o, size_t c, size_t* n) {
          return interplay_prediction_modes(e, o, c, n);
        });
        readTable<interplay_point>(in, [&](interplay_point* o, size_t c, size_t* n) {
          return interplay_prediction_points(e, o, c, n);
        });
        break;
      case 10: {
        interplay_diagnostics d;
        check(interplay_diagnostics_get(e, in.byte() % 8 == 0 ? nullptr : &d));
        check(interplay_set_time_budget(e, in.real(5.0), in.byte() % 4 * 50));
        break;
      }
      case 11: {  // a destroyed or made-up handle: rejected, never dereferenced
        interplay_engine* bogus = dead.empty() || in.byte() % 2 ? reinterpret_cast<interplay_engine*>(
                                                                      static_cast<std::uintptr_t>(in.byte()) << 12 | 8)
                                                                : dead[in.byte() % dead.size()];
        std::size_t n = 0;
        if (interplay_intentions(bogus, nullptr, 0, &n) != INTERPLAY_INVALID_HANDLE) __builtin_trap();
        if (interplay_destroy(bogus) != INTERPLAY_INVALID_HANDLE) __builtin_trap();
        break;
      }
    }
  }
  for (interplay_engine* e : live) check(interplay_destroy(e));
  return 0;
}
