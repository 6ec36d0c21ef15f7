// Benchmarks of the scene filter: its kernels (propagate, weight, resample, rollout) and the whole
// step, on the paper's configuration: 3 vehicles with 3 routes each at the built-in 4-way
// intersection, N = 1000 (or the N argument), for 1 and 2 threads; plus the random-number floor of
// one agent-particle update and a large scene (K = 32 on the grid map).

#include "interplay/filter/scene_filter.hpp"
#include "interplay/kernels/propagate.hpp"
#include "interplay/kernels/random.hpp"
#include "interplay/kernels/random_batch.hpp"
#include "interplay/kernels/resample.hpp"
#include "interplay/kernels/rollout.hpp"
#include "interplay/kernels/weight.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/predict/scene_predictor.hpp"
#include "interplay/sim/scaling.hpp"

#include <benchmark/benchmark.h>
#include <oneapi/tbb/task_arena.h>

#include <cmath>
#include <numbers>

namespace {

using namespace interplay;

// Three vehicles approaching the box: south (minor road), west and east (main road).
std::vector<Measurement> paperScene(double t) {
  return {{1, 1.75, -30.0 + 6.0 * t, std::numbers::pi / 2, 6.0},
          {2, -35.0 + 7.0 * t, -1.75, 0.0, 7.0},
          {3, 35.0 - 7.0 * t, 1.75, std::numbers::pi, 7.0}};
}

struct PaperFilter {
  std::shared_ptr<const Map> map = std::make_shared<const Map>(loadBuiltinMap("intersection4"));
  SceneFilter filter;
  double t = 0.0;
  explicit PaperFilter(unsigned threads, std::size_t particles = 1000) : filter(map, config(threads, particles)) {
    for (int k = 0; k < 10; ++k) advance();  // into the 3-route part of the approaches
  }
  static FilterConfig config(unsigned threads, std::size_t particles) {
    FilterConfig c = preset("paper");
    c.threads = threads;
    c.particles = particles;
    return c;
  }
  void advance() {
    filter.update(t, paperScene(t));
    t += 0.2;
  }
};

std::size_t activeAgents(const PaperFilter& pf) {
  std::size_t k = 0;
  for (std::uint8_t a : pf.filter.tables().active) k += a;
  return k;
}

void setCounters(benchmark::State& state, const PaperFilter& pf) {
  const double updates = static_cast<double>(activeAgents(pf) * pf.filter.particles().particles());
  state.counters["agent_particle_updates_per_s"] =
      benchmark::Counter(updates * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  const double bytes_per_particle = static_cast<double>(pf.filter.particles().bytesPerParticle());
  state.counters["bytes_per_particle"] = bytes_per_particle;
  // The store traffic of one agent-particle update if every field is read once and written once
  // (the roofline's denominator; docs/performance.md): 2 x the bytes of one agent's entry.
  const double bytes_per_update = 2.0 * bytes_per_particle / static_cast<double>(pf.filter.particles().agents());
  state.counters["store_bytes_per_s"] = benchmark::Counter(bytes_per_update * updates * static_cast<double>(state.iterations()),
                                                           benchmark::Counter::kIsRate, benchmark::Counter::kIs1024);
  std::size_t routes = 0;
  for (const auto& it : pf.filter.intentions()) routes += it.routes.size();
  state.counters["routes"] = static_cast<double>(routes);
}

void BM_Propagate(benchmark::State& state) {
  PaperFilter pf(static_cast<unsigned>(state.range(0)), static_cast<std::size_t>(state.range(1)));
  kernels::ParticleStore out = pf.filter.particles();
  kernels::PropagateParams p;
  p.action = pf.filter.config().action;
  tbb::task_arena arena(static_cast<int>(state.range(0)));
  for (auto _ : state) arena.execute([&] { kernels::propagate(pf.filter.particles(), out, pf.filter.tables(), p); });
  setCounters(state, pf);
}
// Arguments: threads, particles.
BENCHMARK(BM_Propagate)
    ->ArgsProduct({{1, 2}, {1000, 10000, 100000}})
    ->ArgNames({"threads", "N"})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

void BM_Weight(benchmark::State& state) {
  PaperFilter pf(static_cast<unsigned>(state.range(0)), static_cast<std::size_t>(state.range(1)));
  kernels::ParticleStore store = pf.filter.particles();
  std::vector<kernels::AgentMeasurement> z(store.agents());
  for (const auto& m : paperScene(pf.t)) z[pf.filter.slot(m.id)] = {m.x, m.y, m.theta, m.v, true};
  tbb::task_arena arena(static_cast<int>(state.range(0)));
  for (auto _ : state)
    arena.execute([&] { kernels::addMeasurementLogLikelihood(store, z, kernels::MeasurementSigma{}); });
  setCounters(state, pf);
}
BENCHMARK(BM_Weight)
    ->ArgsProduct({{1, 2}, {1000, 10000, 100000}})
    ->ArgNames({"threads", "N"})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

void BM_Resample(benchmark::State& state) {
  PaperFilter pf(static_cast<unsigned>(state.range(0)), static_cast<std::size_t>(state.range(1)));
  kernels::ParticleStore store = pf.filter.particles(), out = pf.filter.particles();
  for (std::size_t n = 0; n < store.particles(); ++n) store.log_weight[n] = -0.001 * static_cast<double>(n % 97);
  std::vector<std::uint32_t> ancestors(store.particles());
  tbb::task_arena arena(static_cast<int>(state.range(0)));
  for (auto _ : state)
    arena.execute([&] {
      kernels::ParticleStore& s = store;
      const double total = kernels::normalizeLogWeights(s.log_weight);
      benchmark::DoNotOptimize(total);
      benchmark::DoNotOptimize(kernels::effectiveSampleSize(s.log_weight));
      kernels::systematicResample(s.log_weight, 0.37, ancestors);
      kernels::gatherParticles(s, ancestors, out);
    });
  setCounters(state, pf);
}
BENCHMARK(BM_Resample)
    ->ArgsProduct({{1, 2}, {1000, 10000, 100000}})
    ->ArgNames({"threads", "N"})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

// The random-number floor of one agent-particle update: the six normals propagate draws (action,
// yaw rate, Q), drawn as propagate draws them, 64 particles of one agent at a time (batched Philox-
// 4x32 and single-precision Box-Muller, vectorised; random_batch.hpp). Reported per update.
void BM_RandomPerUpdate(benchmark::State& state) {
  constexpr std::uint32_t kBatch = 64;
  alignas(64) float z[6][kBatch];
  std::uint32_t first = 0;
  for (auto _ : state) {
    kernels::normalBatch({1, kernels::RandomPurpose::Propagate, 3, 1}, first, kBatch, 6, &z[0][0], kBatch);
    benchmark::DoNotOptimize(z);
    first += kBatch;
  }
  state.SetItemsProcessed(state.iterations() * kBatch);
  state.counters["ns_per_update"] =
      benchmark::Counter(static_cast<double>(state.iterations() * kBatch), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["agent_particle_updates_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * kBatch), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RandomPerUpdate)->Unit(benchmark::kNanosecond);

// The same six normals from the scalar stream the other purposes use (Philox-4x64, double
// Box-Muller with libm), one update at a time: what propagate drew before the batched normals.
void BM_RandomPerUpdateScalar(benchmark::State& state) {
  std::uint32_t n = 0;
  double sum = 0.0;
  for (auto _ : state) {
    kernels::RandomStream rng(1, kernels::RandomPurpose::Propagate, 3, 1, n++);
    for (int k = 0; k < 6; ++k) sum += rng.normal();
  }
  benchmark::DoNotOptimize(sum);
  state.counters["agent_particle_updates_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RandomPerUpdateScalar)->Unit(benchmark::kNanosecond);

// One rollout (the most probable combination of the paper scene) to T = 10 s: 50 steps x 3 agents.
void BM_Rollout(benchmark::State& state) {
  PaperFilter pf(1);
  const auto& states = pf.filter.combinationStates();
  const kernels::ParticleStore& particles = pf.filter.particles();
  kernels::ParticleStore start(particles.agents(), 1), scratch(particles.agents(), 1);
  std::vector<kernels::ManeuverBits> known(particles.agents(), 0);
  loadRolloutStart(states.front(), start, known);
  kernels::PropagateParams p;
  p.action = pf.filter.config().action;
  p.maneuver_known = known.data();
  for (auto _ : state) {
    const kernels::RolloutResult r = kernels::rollout(start, scratch, pf.filter.tables(), p, 50);
    benchmark::DoNotOptimize(r.states.data());
  }
  state.counters["agent_steps_per_s"] =
      benchmark::Counter(static_cast<double>(states.front().agents.size() * 50 * state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Rollout)->Unit(benchmark::kMicrosecond);

// The whole filter update (hypotheses, propagate, weight, intentions, resample, re-injection).
void BM_PaperStep(benchmark::State& state) {
  auto pf = std::make_unique<PaperFilter>(static_cast<unsigned>(state.range(0)));
  for (auto _ : state) {
    if (pf->t > 5.0) {
      state.PauseTiming();
      pf = std::make_unique<PaperFilter>(static_cast<unsigned>(state.range(0)));
      state.ResumeTiming();
    }
    pf->advance();
  }
  setCounters(state, *pf);
}
BENCHMARK(BM_PaperStep)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond)->UseRealTime();

// Rollouts of every combination of the paper scene to T = 10 s.
void BM_PaperPredict(benchmark::State& state) {
  const auto map = std::make_shared<const Map>(loadBuiltinMap("intersection4"));
  ScenePredictor p(map, PaperFilter::config(static_cast<unsigned>(state.range(0)), 1000));
  for (int k = 0; k < 10; ++k) p.update(0.2 * k, paperScene(0.2 * k));
  PredictOptions o;
  o.horizon_s = 10.0;
  std::size_t combinations = 0;
  for (auto _ : state) {
    const ScenePrediction pr = p.predict(o);
    combinations = pr.combinations.size();
    benchmark::DoNotOptimize(pr.agents.data());
  }
  state.counters["combinations"] = static_cast<double>(combinations);
}
BENCHMARK(BM_PaperPredict)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// A large scene: K = 32 vehicles on the built-in grid map (interplay scale's scene), N = 1000,
// the whole filter update; the argument is the thread count.
void BM_ScaleStep32(benchmark::State& state) {
  const auto map = std::make_shared<const Map>(loadBuiltinMap("grid"));
  const ScaleScene scene(map, 32);
  FilterConfig c = preset("paper");
  c.threads = static_cast<unsigned>(state.range(0));
  c.particles = 1000;
  auto filter = std::make_unique<SceneFilter>(map, c);
  double t = 0.0;
  for (auto _ : state) {
    if (t > 4.0) {
      state.PauseTiming();
      filter = std::make_unique<SceneFilter>(map, c);
      t = 0.0;
      state.ResumeTiming();
    }
    filter->update(t, scene.measurements(t));
    t += 0.2;
  }
  state.counters["agent_particle_updates_per_s"] =
      benchmark::Counter(32.0 * 1000.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["bytes_per_particle"] = static_cast<double>(filter->particles().bytesPerParticle());
}
BENCHMARK(BM_ScaleStep32)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
