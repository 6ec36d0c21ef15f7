// The embedding API (engine.hpp): results independent of the arena's thread count, the latency
// budget, configuration errors naming the key, and an engine that is unchanged after an error.

#include "interplay/engine.hpp"
#include "interplay/error.hpp"
#include "interplay/filter/config.hpp"
#include "interplay/filter/scene_filter.hpp"
#include "interplay/map/json_map.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <vector>

namespace interplay {
namespace {

std::vector<Measurement> scene(double t) {
  return {{1, 1.75, -30.0 + 6.0 * t, std::numbers::pi / 2, 6.0},
          {2, -35.0 + 7.0 * t, -1.75, 0.0, 7.0},
          {3, 35.0 - 7.0 * t, 1.75, std::numbers::pi, 7.0}};
}

EngineOptions options(int threads, const std::string& config = R"({"particles": 400, "seed": 3})") {
  EngineOptions o;
  o.config_json = config;
  o.threads = threads;
  return o;
}

void run(Engine& e, int steps) {
  for (int k = 0; k < steps; ++k) e.update(0.2 * k, scene(0.2 * k));
}

TEST(Engine, OneThreadArenaGivesTheSameResultsAsTwo) {
  Engine one(options(1)), two(options(2));
  EXPECT_EQ(one.info().threads, 1u);
  EXPECT_EQ(two.info().threads, 2u);
  run(one, 8);
  run(two, 8);
  const auto a = one.intentions(), b = two.intentions();
  ASSERT_EQ(a.size(), 3u);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].routes.size(), b[i].routes.size());
    for (std::size_t k = 0; k < a[i].routes.size(); ++k) EXPECT_EQ(a[i].routes[k].probability, b[i].routes[k].probability);
    EXPECT_EQ(a[i].mean_x, b[i].mean_x);
    EXPECT_EQ(a[i].mean_v, b[i].mean_v);
  }
  PredictOptions po;
  po.horizon_s = 2.0;
  const ScenePrediction pa = one.predict(po), pb = two.predict(po);
  ASSERT_EQ(pa.agents.size(), pb.agents.size());
  for (std::size_t i = 0; i < pa.agents.size(); ++i) {
    ASSERT_EQ(pa.agents[i].modes.size(), pb.agents[i].modes.size());
    for (std::size_t m = 0; m < pa.agents[i].modes.size(); ++m) {
      EXPECT_EQ(pa.agents[i].modes[m].probability, pb.agents[i].modes[m].probability);
      EXPECT_EQ(pa.agents[i].modes[m].points.back().x, pb.agents[i].modes[m].points.back().x);
    }
  }
}

TEST(Engine, ThreadsOptionOverridesTheConfig) {
  Engine e(options(-1, R"({"threads": 1})"));
  EXPECT_EQ(e.info().threads, 1u);
  EXPECT_THROW(Engine(options(-2)), InputError);
}

TEST(Engine, UnknownConfigKeyIsRejectedWithItsName) {
  try {
    Engine e(options(1, R"({"particels": 10})"));
    FAIL() << "no error";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("particels"), std::string::npos) << err.what();
  }
}

TEST(Engine, BadMapAndBadInputAreErrorsAndLeaveTheEngineUnchanged) {
  EngineOptions bad = options(1);
  bad.map = "builtin:nowhere";
  EXPECT_THROW(Engine{bad}, Error);
  Engine e(options(1));
  EXPECT_THROW(e.time(), InputError);
  EXPECT_THROW(e.predict(), InputError);
  run(e, 3);
  const auto before = e.intentions();
  std::vector<Measurement> z = scene(0.6);
  z[1].v = -1.0;
  EXPECT_THROW(e.update(0.6, z), InputError);
  EXPECT_THROW(e.update(0.4, scene(0.4)), InputError);  // time does not increase
  EXPECT_EQ(e.time(), 0.4);
  EXPECT_EQ(e.intentions()[0].routes[0].probability, before[0].routes[0].probability);
  EXPECT_THROW(e.remove(99), InputError);
  EXPECT_THROW(e.setTimeBudget(-1.0), InputError);
}

TEST(Engine, TimeBudgetLowersTheParticleCountAndOffRestoresIt) {
  Engine e(options(1));
  EXPECT_EQ(e.timeBudget(), 0.0);
  e.setTimeBudget(1e-6, 50);  // no step fits: N drops to the floor
  run(e, 4);
  EXPECT_EQ(e.info().particles, 50u);
  EXPECT_EQ(e.info().configured_particles, 400u);
  EXPECT_EQ(e.diagnostics().particles, 50u);
  EXPECT_GT(e.diagnostics().ms_total, 0.0);
  double sum = 0.0;
  const std::vector<AgentIntention> intentions = e.intentions();  // not a temporary in the range-for
  for (const auto& r : intentions[0].routes) sum += r.probability;
  EXPECT_NEAR(sum, 1.0, 1e-9);
  e.setTimeBudget(0.0);
  EXPECT_EQ(e.info().particles, 400u);
  e.update(0.8, scene(0.8));
  EXPECT_EQ(e.diagnostics().particles, 400u);
}

TEST(Engine, TimeBudgetGrowsNBackByAQuarterPerFastUpdateUpToTheConfiguredN) {
  Engine e(options(1));
  e.setTimeBudget(1e-6, 50);
  run(e, 2);
  ASSERT_EQ(e.info().particles, 50u);
  // A budget no update comes near: every update takes less than half of it, so N grows by a
  // quarter (at least 1) per update, and stops at the configured 400.
  e.setTimeBudget(1e6, 50);
  const std::vector<std::size_t> expected{62, 77, 96, 120, 150, 187, 233, 291, 363, 400, 400};
  std::vector<std::size_t> got;
  for (std::size_t k = 0; k < expected.size(); ++k) {
    const double t = 0.4 + 0.2 * static_cast<double>(k);
    e.update(t, scene(t));
    got.push_back(e.info().particles);
    EXPECT_EQ(e.diagnostics().particles, k == 0 ? 50u : expected[k - 1]) << "the update ran with the previous N";
  }
  EXPECT_EQ(got, expected);
  // And an over-budget update lowers it again.
  e.setTimeBudget(1e-6, 50);
  e.update(3.0, scene(3.0));
  EXPECT_EQ(e.info().particles, 50u);
}

TEST(Engine, ChangingTheParticleCountIsDeterministic) {
  auto map = std::make_shared<const Map>(loadBuiltinMap("intersection4"));
  FilterConfig c = preset("paper");
  c.particles = 300;
  c.threads = 1;
  SceneFilter a(map, c), b(map, c);
  for (SceneFilter* f : {&a, &b}) {
    for (int k = 0; k < 3; ++k) f->update(0.2 * k, scene(0.2 * k));
    f->setParticleCount(120);
    for (int k = 3; k < 6; ++k) f->update(0.2 * k, scene(0.2 * k));
  }
  EXPECT_EQ(a.diagnostics().particles, 120u);
  EXPECT_EQ(a.particles().particles(), 120u);
  EXPECT_EQ(a.intentions()[0].routes[0].probability, b.intentions()[0].routes[0].probability);
  EXPECT_EQ(a.intentions()[2].mean_x, b.intentions()[2].mean_x);
  EXPECT_THROW(a.setParticleCount(0), InputError);
}

TEST(Engine, SharesALoadedMap) {
  auto map = std::make_shared<const Map>(loadBuiltinMap("intersection4"));
  Engine a(map, options(1)), b(map, options(1));
  EXPECT_EQ(&a.map(), &b.map());
  EXPECT_EQ(a.info().map_lanes, map->size());
  EXPECT_THROW(Engine(nullptr, options(1)), InputError);
  EXPECT_FALSE(std::string(version()).empty());
}

TEST(Engine, ModelOptionRunsTheBaselines) {
  for (const std::string model : {"lane-cv", "ctrv", "cv"}) {
    EngineOptions o = options(1);
    o.model = model;
    Engine e(o);
    EXPECT_EQ(e.info().model, model);
    EXPECT_EQ(e.info().particles, 0u);
    EXPECT_THROW(e.time(), InputError);
    run(e, 5);
    EXPECT_DOUBLE_EQ(e.time(), 0.8);
    PredictOptions po;
    po.horizon_s = 2.0;
    const ScenePrediction p = e.predict(po);
    EXPECT_EQ(p.model, model);
    ASSERT_EQ(p.agents.size(), 3u);
    // Agent 1 approaches the box from the south on lane 11: lane-cv gives it one mode per route.
    EXPECT_EQ(p.agents[0].modes.size(), model == "lane-cv" ? 3u : 1u) << model;
    try {
      (void)e.intentions();
      ADD_FAILURE() << model << ": intentions() should throw";
    } catch (const InputError& err) {
      EXPECT_NE(std::string(err.what()).find(model), std::string::npos) << err.what();
    }
    EXPECT_THROW((void)e.combinations(), InputError);
    EXPECT_THROW((void)e.diagnostics(), InputError);
    EXPECT_THROW(e.setTimeBudget(10.0), InputError);
    e.remove(2);
    EXPECT_EQ(e.predict(po).agents.size(), 2u);
  }
}

TEST(Engine, MapBasedModelSwitchesInteractionsOff) {
  EngineOptions o = options(1);
  o.model = "map-based";
  Engine e(o);
  EXPECT_EQ(e.info().model, "map-based");
  EXPECT_FALSE(parseFilterConfig(e.info().config_json, "info").action.interactions);
  EXPECT_TRUE(parseFilterConfig(Engine(options(1)).info().config_json, "info").action.interactions);
  run(e, 3);
  EXPECT_EQ(e.intentions().size(), 3u);
  EXPECT_EQ(Engine(options(1)).info().model, "interactive");
}

TEST(Engine, UnknownModelIsAnErrorListingTheModels) {
  EngineOptions o = options(1);
  o.model = "lane_cv";
  try {
    Engine e(o);
    ADD_FAILURE() << "no error";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("\"lane_cv\""), std::string::npos) << err.what();
    EXPECT_NE(std::string(err.what()).find("lane-cv"), std::string::npos) << err.what();
  }
  o.model = "lane-cv";
  o.time_budget_ms = 5.0;
  EXPECT_THROW(Engine{o}, InputError);
}

}  // namespace
}  // namespace interplay
