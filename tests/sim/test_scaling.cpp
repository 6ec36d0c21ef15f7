// The scaling study on a tiny grid (K <= 4, N <= 200, S = 2): every configuration is measured and
// reported, the JSON and CSV are well formed, and the cap skips what would take too long.

#include "interplay/error.hpp"
#include "interplay/filter/config.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/sim/scaling.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sstream>

using namespace interplay;

namespace {

ScaleOptions tiny() {
  ScaleOptions o;
  o.agents = {1, 4};
  o.particles = {50, 200};
  o.threads = {1, 2};
  o.steps = 2;
  o.predictions = 1;
  o.horizon_s = 2.0;
  return o;
}

}  // namespace

TEST(Scaling, TinyStudyMeasuresEveryConfiguration) {
  std::size_t calls = 0;
  const ScaleReport rep = runScaleStudy(tiny(), [&](std::size_t, std::size_t total, const ScaleResult&) {
    EXPECT_EQ(total, 8u);
    ++calls;
  });
  EXPECT_EQ(calls, 9u);  // before each configuration, and once when done
  ASSERT_EQ(rep.results.size(), 8u);
  for (const ScaleResult& r : rep.results) {
    EXPECT_FALSE(r.skipped);
    EXPECT_GT(r.filter_ms_median, 0.0);
    EXPECT_GE(r.filter_ms_p90, r.filter_ms_median);
    EXPECT_GT(r.predict_ms_median, 0.0);
    EXPECT_GT(r.updates_per_s, 0.0);
    EXPECT_GT(r.ess_median, 0.0);
    EXPECT_LE(r.ess_median, static_cast<double>(r.particles) + 1e-9);
    EXPECT_GE(r.combinations_total, r.combinations_rolled);
    EXPECT_GE(r.combinations_rolled, 1u);
    if (r.threads == 2) {
      EXPECT_GT(r.speedup_filter, 0.0);
    }
    if (r.agents == 4) {
      EXPECT_GT(r.related_mean, 0.0) << "four vehicles at the centre junction interact";
    }
  }
}

TEST(Scaling, JsonAndCsvAreWellFormed) {
  ScaleOptions o = tiny();
  o.threads = {1};
  o.particles = {100};
  const ScaleReport rep = runScaleStudy(o);
  const nlohmann::json j = nlohmann::json::parse(toJson(rep));
  EXPECT_EQ(j["budget_ms"].get<double>(), 200.0);
  ASSERT_EQ(j["results"].size(), 2u);
  for (const char* key : {"agents", "particles", "threads", "filter_ms_median", "filter_ms_p90", "predict_ms_median",
                          "predict_ms_p90", "agent_particle_updates_per_s", "ess_median", "combinations_total",
                          "combinations_rolled_out", "speedup_filter", "fits_budget"})
    EXPECT_TRUE(j["results"][0].contains(key)) << key;
  std::istringstream csv(toCsv(rep));
  std::string line;
  std::size_t lines = 0, columns = 0;
  while (std::getline(csv, line)) {
    const auto commas = static_cast<std::size_t>(std::count(line.begin(), line.end(), ','));
    if (lines++ == 0) columns = commas;
    EXPECT_EQ(commas, columns) << line;
  }
  EXPECT_EQ(lines, 3u);
  EXPECT_NE(toMarkdown(rep).find("| 4 | 100 | 1 |"), std::string::npos);
}

TEST(Scaling, CapSkipsConfigurationsEstimatedTooSlow) {
  ScaleOptions o = tiny();
  o.threads = {1};
  o.cap_ms = 1e-6;  // everything after the first measurement is estimated above it
  const ScaleReport rep = runScaleStudy(o);
  ASSERT_EQ(rep.results.size(), 4u);
  EXPECT_FALSE(rep.results[0].skipped);
  for (std::size_t k = 1; k < 4; ++k) {
    EXPECT_TRUE(rep.results[k].skipped);
    EXPECT_NE(rep.results[k].skip_reason.find("cap"), std::string::npos);
  }
  const nlohmann::json j = nlohmann::json::parse(toJson(rep));
  EXPECT_TRUE(j["results"][1]["skipped"].get<bool>());
}

TEST(Scaling, SceneHasRoomForSixtyFourVehiclesOnTheGrid) {
  const auto grid = std::make_shared<const Map>(loadBuiltinMap("grid"));
  const ScaleScene scene(grid, 64);
  const auto z = scene.measurements(1.0);
  ASSERT_EQ(z.size(), 64u);
  for (std::size_t a = 0; a < z.size(); ++a)
    for (std::size_t b = a + 1; b < z.size(); ++b)
      EXPECT_GT(std::hypot(z[a].x - z[b].x, z[a].y - z[b].y), 5.0) << a << " " << b;
  const auto small = std::make_shared<const Map>(loadBuiltinMap("intersection4"));
  EXPECT_THROW(ScaleScene(small, 64), InputError);
}

TEST(Scaling, BadOptionsAreInputErrors) {
  ScaleOptions o = tiny();
  o.agents = {};
  EXPECT_THROW(runScaleStudy(o), InputError);
  o = tiny();
  o.agents = {65};
  EXPECT_THROW(runScaleStudy(o), InputError);
  o = tiny();
  o.map = "nowhere";
  EXPECT_THROW(runScaleStudy(o), InputError);
}

TEST(Scaling, GridSceneFilterIsBitIdenticalForOneAndTwoThreads) {
  // Many agents exercise the related-agents lists, the grouped P(R, M) and its parallel parts.
  const auto grid = std::make_shared<const Map>(loadBuiltinMap("grid"));
  const ScaleScene scene(grid, 12);
  auto run = [&](unsigned threads) {
    FilterConfig c = preset("paper");
    c.particles = 300;
    c.threads = threads;
    auto f = std::make_unique<SceneFilter>(grid, c);
    for (int k = 0; k <= 4; ++k) f->update(0.2 * k, scene.measurements(0.2 * k));
    return f;
  };
  const auto one = run(1), two = run(2);
  const auto& p1 = one->particles();
  const auto& p2 = two->particles();
  EXPECT_EQ(p1.x, p2.x);
  EXPECT_EQ(p1.v, p2.v);
  EXPECT_EQ(p1.route, p2.route);
  EXPECT_EQ(p1.maneuver, p2.maneuver);
  const auto& c1 = one->combinationStates();
  const auto& c2 = two->combinationStates();
  ASSERT_EQ(c1.size(), c2.size());
  ASSERT_GT(c1.size(), 1u);
  for (std::size_t k = 0; k < c1.size(); ++k) {
    EXPECT_EQ(c1[k].probability, c2[k].probability);
    ASSERT_EQ(c1[k].agents.size(), c2[k].agents.size());
    for (std::size_t q = 0; q < c1[k].agents.size(); ++q) {
      EXPECT_EQ(c1[k].agents[q].x, c2[k].agents[q].x);
      EXPECT_EQ(c1[k].agents[q].var_pos_m2, c2[k].agents[q].var_pos_m2);
      EXPECT_EQ(c1[k].agents[q].bits, c2[k].agents[q].bits);
    }
  }
  const auto i1 = one->intentions(), i2 = two->intentions();
  ASSERT_EQ(i1.size(), i2.size());
  for (std::size_t q = 0; q < i1.size(); ++q) {
    ASSERT_EQ(i1[q].maneuvers.size(), i2[q].maneuvers.size());
    for (std::size_t m = 0; m < i1[q].maneuvers.size(); ++m)
      EXPECT_EQ(i1[q].maneuvers[m].probability, i2[q].maneuvers[m].probability);
    EXPECT_EQ(i1[q].mean_x, i2[q].mean_x);
  }
  // The selection used by predictions is the head of the full list.
  const CombinationSelection sel = one->selectCombinations(0.0, 5);
  ASSERT_EQ(sel.states.size(), std::min<std::size_t>(5, c1.size()));
  EXPECT_EQ(sel.total, c1.size());
  for (std::size_t k = 0; k < sel.states.size(); ++k) EXPECT_EQ(sel.states[k].probability, c1[k].probability);
}
