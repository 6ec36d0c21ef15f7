// Per-call cost of the embedding interfaces on the paper's configuration (3 vehicles with 3 routes
// each on the built-in 4-way intersection, N = 1000, `paper` preset, 2 threads): one whole update
// plus reading the intentions, through the C++ Engine (engine.hpp) and through the C ABI
// (interplay_c.h); and the reading calls alone, where the interfaces differ most. Links only the
// installed-style target interplay::interplay, as an embedding application would.

#include "interplay/engine.hpp"
#include "interplay/interplay_c.h"

#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

// The same three vehicles as BM_PaperStep (bench_filter.cpp), as measurements and flat arrays.
std::vector<interplay::Measurement> paperScene(double t) {
  return {{1, 1.75, -30.0 + 6.0 * t, std::numbers::pi / 2, 6.0},
          {2, -35.0 + 7.0 * t, -1.75, 0.0, 7.0},
          {3, 35.0 - 7.0 * t, 1.75, std::numbers::pi, 7.0}};
}

void flat(double t, std::array<std::int64_t, 3>& ids, std::array<double, 12>& states) {
  const auto z = paperScene(t);
  for (std::size_t i = 0; i < 3; ++i) {
    ids[i] = z[i].id;
    states[4 * i] = z[i].x;
    states[4 * i + 1] = z[i].y;
    states[4 * i + 2] = z[i].theta;
    states[4 * i + 3] = z[i].v;
  }
}

// The paper's configuration; the argument of the step benchmarks is N: 1000 (the paper) and 10,
// where the step is cheap and the interface's own cost (independent of N) stands out of the noise.
std::string config(std::int64_t particles) {
  return R"({"preset": "paper", "threads": 2, "particles": )" + std::to_string(particles) + "}";
}

struct CppScene {
  std::unique_ptr<interplay::Engine> engine;
  double t = 0.0;
  std::int64_t particles;
  explicit CppScene(std::int64_t n = 1000) : particles(n) { reset(); }
  void reset() {
    interplay::EngineOptions o;
    o.config_json = config(particles);
    engine = std::make_unique<interplay::Engine>(o);
    t = 0.0;
    for (int k = 0; k < 10; ++k) step();  // into the 3-route part of the approaches
  }
  void step() {
    engine->update(t, paperScene(t));
    t += 0.2;
  }
};

struct CScene {
  interplay_engine* engine = nullptr;
  double t = 0.0;
  std::array<std::int64_t, 3> ids{};
  std::array<double, 12> states{};
  std::int64_t particles;
  explicit CScene(std::int64_t n = 1000) : particles(n) { reset(); }
  ~CScene() { interplay_destroy(engine); }
  CScene(const CScene&) = delete;
  CScene& operator=(const CScene&) = delete;
  void reset() {
    interplay_destroy(engine);
    engine = nullptr;
    if (interplay_create("builtin:intersection4", config(particles).c_str(), &engine) != INTERPLAY_OK)
      throw std::runtime_error(interplay_last_error());
    t = 0.0;
    for (int k = 0; k < 10; ++k) step();
  }
  void step() {
    flat(t, ids, states);
    if (interplay_update(engine, t, ids.data(), states.data(), nullptr, 3) != INTERPLAY_OK)
      throw std::runtime_error(interplay_last_error());
    t += 0.2;
  }
};

// What a caller reads every cycle through C: agents, routes and their lanes.
std::size_t readC(const interplay_engine* e, std::vector<interplay_intention>& a, std::vector<interplay_route>& r,
                  std::vector<std::int64_t>& lanes) {
  std::size_t n = 0;
  interplay_intentions(e, nullptr, 0, &n);
  a.resize(n);
  interplay_intentions(e, a.data(), a.size(), &n);
  interplay_routes(e, nullptr, 0, &n);
  r.resize(n);
  interplay_routes(e, r.data(), r.size(), &n);
  interplay_route_lanes(e, nullptr, 0, &n);
  lanes.resize(n);
  interplay_route_lanes(e, lanes.data(), lanes.size(), &n);
  return a.size() + r.size() + lanes.size();
}

// Updates from t = 2 s to 5 s (then a fresh scene, untimed), each followed by `read`.
template <class Scene, class Read>
void stepLoop(benchmark::State& state, Scene& s, Read&& read) {
  for (auto _ : state) {
    if (s.t > 5.0) {
      state.PauseTiming();
      s.reset();
      state.ResumeTiming();
    }
    s.step();
    read();
  }
}

void BM_ApiStep_Cpp(benchmark::State& state) {
  CppScene s(state.range(0));
  stepLoop(state, s, [&] { benchmark::DoNotOptimize(s.engine->intentions()); });
}
BENCHMARK(BM_ApiStep_Cpp)->Arg(1000)->Arg(10)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_ApiStep_C(benchmark::State& state) {
  CScene s(state.range(0));
  std::vector<interplay_intention> a;
  std::vector<interplay_route> r;
  std::vector<std::int64_t> lanes;
  stepLoop(state, s, [&] { benchmark::DoNotOptimize(readC(s.engine, a, r, lanes)); });
}
BENCHMARK(BM_ApiStep_C)->Arg(1000)->Arg(10)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_ApiRead_Cpp(benchmark::State& state) {
  CppScene s;
  for (auto _ : state) benchmark::DoNotOptimize(s.engine->intentions());
}
BENCHMARK(BM_ApiRead_Cpp)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_ApiRead_C(benchmark::State& state) {
  CScene s;
  std::vector<interplay_intention> a;
  std::vector<interplay_route> r;
  std::vector<std::int64_t> lanes;
  for (auto _ : state) benchmark::DoNotOptimize(readC(s.engine, a, r, lanes));
}
BENCHMARK(BM_ApiRead_C)->Unit(benchmark::kMicrosecond)->UseRealTime();

// A 5 s prediction and reading every mode's points.
void BM_ApiPredict_Cpp(benchmark::State& state) {
  CppScene s;
  interplay::PredictOptions o;
  o.horizon_s = 5.0;
  for (auto _ : state) benchmark::DoNotOptimize(s.engine->predict(o));
}
BENCHMARK(BM_ApiPredict_Cpp)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_ApiPredict_C(benchmark::State& state) {
  CScene s;
  std::vector<interplay_mode> modes;
  std::vector<interplay_point> points;
  for (auto _ : state) {
    std::size_t n = 0;
    interplay_predict(s.engine, 5.0, 0.0, 0);
    interplay_prediction_modes(s.engine, nullptr, 0, &n);
    modes.resize(n);
    interplay_prediction_modes(s.engine, modes.data(), n, &n);
    interplay_prediction_points(s.engine, nullptr, 0, &n);
    points.resize(n);
    interplay_prediction_points(s.engine, points.data(), n, &n);
    benchmark::DoNotOptimize(points.data());
  }
}
BENCHMARK(BM_ApiPredict_C)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
