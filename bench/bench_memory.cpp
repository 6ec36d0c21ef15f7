// The memory-bandwidth roof of this machine, for the roofline in docs/performance.md: STREAM-like
// copy (c = a) and triad (a = b + s c) over arrays far larger than the caches, split statically
// over 1 or 2 threads. Bytes are counted as STREAM counts them (copy 16, triad 24 per element; the
// write-allocate read of the destination is not counted), so the figures compare with STREAM's.

#include <benchmark/benchmark.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/partitioner.h>
#include <oneapi/tbb/task_arena.h>

#include <cstddef>
#include <vector>

namespace {

constexpr std::size_t kElements = std::size_t{1} << 24;  // 16 M doubles = 128 MiB per array

struct Arrays {
  std::vector<double> a = std::vector<double>(kElements, 1.0), b = std::vector<double>(kElements, 2.0),
                      c = std::vector<double>(kElements, 0.5);
};

Arrays& arrays() {
  static Arrays arr;
  return arr;
}

template <class Body>
void runStream(benchmark::State& state, double bytes_per_element, Body body) {
  Arrays& arr = arrays();
  tbb::task_arena arena(static_cast<int>(state.range(0)));
  const std::size_t chunk = kElements / static_cast<std::size_t>(state.range(0) * 8);
  for (auto _ : state) {
    arena.execute([&] {
      tbb::parallel_for(
          tbb::blocked_range<std::size_t>(0, kElements, chunk),
          [&](const tbb::blocked_range<std::size_t>& r) { body(arr, r.begin(), r.end()); }, tbb::static_partitioner());
    });
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(bytes_per_element * static_cast<double>(kElements)));
}

void BM_StreamCopy(benchmark::State& state) {
  runStream(state, 16.0, [](Arrays& arr, std::size_t lo, std::size_t hi) {
    double* __restrict c = arr.c.data();
    const double* __restrict a = arr.a.data();
    for (std::size_t i = lo; i < hi; ++i) c[i] = a[i];
  });
}
BENCHMARK(BM_StreamCopy)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_StreamTriad(benchmark::State& state) {
  runStream(state, 24.0, [](Arrays& arr, std::size_t lo, std::size_t hi) {
    double* __restrict a = arr.a.data();
    const double* __restrict b = arr.b.data();
    const double* __restrict c = arr.c.data();
    for (std::size_t i = lo; i < hi; ++i) a[i] = b[i] + 3.0 * c[i];
  });
}
BENCHMARK(BM_StreamTriad)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
