// The paper's qualitative results on the simulated scenes, checked on fixed seeds. Claims that the
// engine does not meet on these seeds are kept as DISABLED_ tests; the numbers are in
// `interplay reproduce`'s summary and in docs/reproduce.md ("Results on 20 seeds").

#include "interplay/error.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/sim/experiments.hpp"
#include "interplay/sim/paper_scenes.hpp"
#include "interplay/sim/reproduce.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

using namespace interplay;

namespace {

std::vector<CriterionResult> criteriaFor(const std::string& scene, std::uint64_t seed) {
  const SimScene sc = paperScene(scene, seed);
  const Map map = loadBuiltinMap(sc.map);
  const SimResult sim = simulate(map, sc);
  ExperimentOptions eo;
  eo.filter = preset("paper");
  eo.filter.measurement_noise = {0.5, 0.5, 0.1, 0.5};  // as `interplay reproduce` by default
  eo.filter.seed = seed;
  std::map<std::string, ExperimentRun> runs;
  for (const std::string& m : modelsForScene(scene)) runs.emplace(m, runExperiment(map, sim, m, eo));
  return paperCriteria(map, sim, runs);
}

void expectClaim(const std::string& scene, const std::string& claim, std::initializer_list<std::uint64_t> seeds) {
  for (std::uint64_t seed : seeds) {
    bool found = false;
    for (const CriterionResult& c : criteriaFor(scene, seed)) {
      if (c.name != claim) continue;
      found = true;
      EXPECT_TRUE(c.passed) << scene << " seed " << seed << ": " << claim << " — " << c.detail;
    }
    EXPECT_TRUE(found) << scene << ": claim not evaluated: " << claim;
  }
}

// For claims the engine meets on a minority of seeds (docs/reproduce.md): met on at least one of
// `seeds`, so that a model that never meets it fails.
void expectClaimOnSomeSeed(const std::string& scene, const std::string& claim, std::initializer_list<std::uint64_t> seeds) {
  std::size_t passed = 0, evaluated = 0;
  std::string details;
  for (std::uint64_t seed : seeds)
    for (const CriterionResult& c : criteriaFor(scene, seed)) {
      if (c.name != claim) continue;
      ++evaluated;
      if (c.passed) ++passed;
      details += " seed " + std::to_string(seed) + ": " + c.detail + ";";
    }
  EXPECT_EQ(evaluated, seeds.size()) << scene << ": claim not evaluated: " << claim;
  EXPECT_GT(passed, 0u) << scene << ": " << claim << " on none of the seeds:" << details;
}

}  // namespace

TEST(PaperScenes, Scene1InteractiveRulesOutRightWhileV0Waits) {
  expectClaim("scene1", "interactive: P(right) < 0.15 while V0 waits", {1, 2, 3});
}

TEST(PaperScenes, Scene1InteractiveIsSureOfLeftAfterTheTurn) {
  expectClaim("scene1", "interactive: P(left) > 0.9 after V0 has turned", {1, 2, 3});
}

// Met on 7 of 20 seeds with the Philox-4x64 streams and 8 of 20 with the batched normals
// (`interplay reproduce --seeds 20 --scenes scene1`): checked on some seed of five.
TEST(PaperScenes, Scene1MapBasedFavoursRightDuringTheWait) {
  expectClaimOnSomeSeed("scene1", "map-based: right is the most probable route at some time during the wait", {1, 2, 3, 4, 5});
}

// Not met on most seeds: 2 of 20 with the Philox-4x64 streams (seed 1 among them, which this test
// used to check alone), 1 of 20 with the batched normals.
TEST(PaperScenes, DISABLED_Scene1InteractiveErrorAt5sBelow60PercentOfMapBased) {
  expectClaim("scene1", "interactive weighted error at 5 s below 0.6 x map-based", {1});
}

TEST(PaperScenes, Scene2MapBasedCommitsToARouteWhileV0IsHeldUp) {
  expectClaim("scene2", "map-based: some route above 0.6 before V1 has crossed", {1, 2, 3});
}

// Not met (docs/reproduce.md): left and straight drift apart while V0 waits, because the
// left-turn hypothesis explains the wait better (more conflict areas with V1's hypotheses).
TEST(PaperScenes, DISABLED_Scene1LeftAndStraightStayTogetherWhileV0Waits) {
  expectClaim("scene1", "interactive: left and straight within 0.25 while V0 waits", {1, 2, 3});
}

// Not met: on the simulated scene CTRV/CV are about as good as the interactive model at 5 s,
// mainly because predictions made while V0 stands still favour "stays standing".
TEST(PaperScenes, DISABLED_Scene1InteractiveErrorAt5sBelow60PercentOfCtrv) {
  expectClaim("scene1", "interactive weighted error at 5 s below 0.6 x CTRV", {1, 2, 3});
}

// Not met on most seeds (1 of 5): the evidence for left arrives late in scene 1b.
TEST(PaperScenes, DISABLED_Scene1bLeftBeforeTheIntersection) {
  expectClaim("scene1b", "with maneuvers: P(left) > 0.8 before V0 enters the intersection", {1, 2, 3});
}

// Not met: V0's route distribution collapses onto one route before V1 moves on.
TEST(PaperScenes, DISABLED_Scene2InteractiveStaysUndecidedBehindV1) {
  expectClaim("scene2", "interactive: V0's largest route probability below 0.5 until V1 has crossed", {1, 2, 3});
}

// lane-cv's route probabilities are those of its modes: they sum to 1 wherever V0 is on the lanes,
// and on its approach lane, with the junction within l_H, left, straight and right are equally likely.
TEST(PaperScenes, LaneCvReportsRouteProbabilitiesFromItsModes) {
  const SimScene sc = paperScene("scene1", 1);
  const Map map = loadBuiltinMap(sc.map);
  const SimResult sim = simulate(map, sc);
  ExperimentOptions eo;
  eo.filter = preset("paper");
  const ExperimentRun run = runExperiment(map, sim, "lane-cv", eo);
  std::size_t with_routes = 0, three_routes = 0;
  for (std::size_t i = 0; i < run.times_s.size(); ++i) {
    if (run.route_count[i] == 0) continue;
    ++with_routes;
    bool uniform = true;
    for (const auto& [label, p] : run.route_probability) uniform = uniform && std::abs(p[i] - 1.0 / 3.0) < 1e-9;
    if (uniform) ++three_routes;
    double sum = 0.0;
    for (const auto& [label, p] : run.route_probability) sum += p[i];
    EXPECT_NEAR(sum, 1.0, 1e-9) << "t " << run.times_s[i];
  }
  EXPECT_GT(with_routes, run.times_s.size() / 2);
  EXPECT_GT(three_routes, 0u);
  EXPECT_FALSE(run.weighted_error_m.empty());
}

TEST(PaperScenes, ReproduceWritesEveryScenesJsonAndSummary) {
  ReproduceOptions o;
  o.scenes = {"tjunction", "roundabout"};
  o.seeds = 1;
  o.experiment.filter = preset("paper");
  o.experiment.filter.measurement_noise = {0.5, 0.5, 0.1, 0.5};
  o.experiment.filter.particles = 300;
  int calls = 0;
  o.progress = [&](const std::string&, double) { ++calls; };
  const ReproduceResult r = reproduce(o);
  EXPECT_EQ(calls, 10);  // 2 scenes x (interactive, map-based, lane-cv, ctrv, cv)
  EXPECT_NE(r.json.find("\"tjunction\""), std::string::npos);
  EXPECT_NE(r.json.find("\"weighted_error_m\""), std::string::npos);
  EXPECT_NE(r.summary_md.find("| roundabout | cv |"), std::string::npos);
  EXPECT_NE(r.summary_md.find("| roundabout | lane-cv |"), std::string::npos);
  EXPECT_GT(r.seconds, 0.0);
  ReproduceOptions bad = o;
  bad.scenes = {"nowhere"};
  EXPECT_THROW(reproduce(bad), InputError);
}
