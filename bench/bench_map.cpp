// Benchmarks of the map layer: loading, lane matching, route search and route relations.
// These run once per map or once per agent and step; they are not the particle hot loops.

#include "interplay/map/json_map.hpp"
#include "interplay/map/map_io.hpp"
#include "interplay/routing/lane_matching.hpp"
#include "interplay/routing/route_relations.hpp"
#include "interplay/routing/route_search.hpp"

#include <benchmark/benchmark.h>

#include <filesystem>
#include <numbers>
#include <string>

namespace {

using namespace interplay;

std::string sharedMap(const std::string& relative) {
  return std::string(INTERPLAY_SHARED_DATA_DIR) + "/" + relative;
}

void BM_LoadBuiltinMap(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(loadBuiltinMap("intersection4"));
}
BENCHMARK(BM_LoadBuiltinMap)->Unit(benchmark::kMillisecond);

void BM_LoadOsmMap(benchmark::State& state, const std::string& relative, double lat0, double lon0) {
  const std::string path = sharedMap(relative);
  MapLoadOptions options;
  options.origin_lat_deg = lat0;
  options.origin_lon_deg = lon0;
  if (!std::filesystem::exists(path)) {
    state.SkipWithError(("shared data absent: " + path).c_str());
    return;
  }
  std::size_t lanes = 0;
  for (auto _ : state) {
    const Map map = loadMap(path, options);
    lanes = map.size();
    benchmark::DoNotOptimize(lanes);
  }
  state.counters["lanes"] = static_cast<double>(lanes);
}
#define INTERPLAY_BENCH_INTERACTION_MAP(NAME) \
  BENCHMARK_CAPTURE(BM_LoadOsmMap, NAME, std::string("interaction/maps/original/" #NAME ".osm"), 0.0, 0.0) \
      ->Unit(benchmark::kMillisecond)
INTERPLAY_BENCH_INTERACTION_MAP(DR_USA_Intersection_EP0);
INTERPLAY_BENCH_INTERACTION_MAP(DR_USA_Roundabout_FT);
INTERPLAY_BENCH_INTERACTION_MAP(DR_DEU_Roundabout_OF);
INTERPLAY_BENCH_INTERACTION_MAP(TC_BGR_Intersection_VA);
INTERPLAY_BENCH_INTERACTION_MAP(DR_CHN_Merging_ZS);
INTERPLAY_BENCH_INTERACTION_MAP(DR_DEU_Merging_MT);
BENCHMARK_CAPTURE(BM_LoadOsmMap, mapping_example, std::string("lanelet2/mapping_example.osm"), 49.0, 8.4)
    ->Unit(benchmark::kMillisecond);

void BM_MatchLanes(benchmark::State& state) {
  const Map map = loadBuiltinMap("intersection4");
  for (auto _ : state) benchmark::DoNotOptimize(matchLanes(map, {1.75, -7.5}, std::numbers::pi / 2.0));
}
BENCHMARK(BM_MatchLanes);

void BM_RouteSearch(benchmark::State& state) {
  const Map map = loadBuiltinMap("intersection4");
  const LaneIndex start = *map.find(11);
  for (auto _ : state) benchmark::DoNotOptimize(searchRoutes(map, start, 90.0));
}
BENCHMARK(BM_RouteSearch);

void BM_RelateRoutes(benchmark::State& state) {
  const Map map = loadBuiltinMap("intersection4");
  const Route a = makeRoute(map, {*map.find(11), *map.find(114), *map.find(42)}, 90.0);
  const Route b = makeRoute(map, {*map.find(41), *map.find(142), *map.find(22)}, 90.0);
  for (auto _ : state) benchmark::DoNotOptimize(relateRoutes(map, a, b));
}
BENCHMARK(BM_RelateRoutes);

}  // namespace

BENCHMARK_MAIN();
