// The breakdown of an evaluation: errors along/across the true heading, the binding influence of
// the first second, kinematics at t0, uniform route KL, the summary, the calibration, and all of
// it through evaluate() on a simulated recording.
#include "interplay/error.hpp"
#include "interplay/eval/breakdown.hpp"
#include "interplay/eval/evaluation.hpp"
#include "interplay/eval/metrics.hpp"
#include "sim_recording.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

namespace interplay {
namespace {

// A truth driving north (heading pi/2) at 5 m/s from (0, 0) at t = 10 s, 0.1 s frames.
std::vector<TrajectoryPoint> northbound(double v0 = 5.0, double accel = 0.0) {
  std::vector<TrajectoryPoint> out;
  for (int k = -20; k <= 40; ++k) {
    const double dt = 0.1 * k;
    out.push_back({10.0 + dt, 0.0, v0 * dt + 0.5 * accel * dt * dt, std::numbers::pi / 2, v0 + accel * dt});
  }
  return out;
}

// One mode with points every 0.2 s from t0 to t0 + 4 s at a fixed offset from the truth.
AgentMode offsetMode(double t0, double dx, double dy, double probability) {
  AgentMode m;
  m.probability = probability;
  for (int k = 1; k <= 20; ++k) {
    const double t = t0 + 0.2 * k;
    m.points.push_back({t, dx, 5.0 * (t - 10.0) + dy, std::numbers::pi / 2, 5.0});
    m.sigma_m.push_back(1.0);
  }
  return m;
}

TEST(Breakdown, ErrorAlongAndAcrossTheTrueHeading) {
  const auto truth = northbound();
  AgentPrediction p;
  p.id = 7;
  p.modes.push_back(offsetMode(10.0, 3.0, -1.0, 0.3));  // not the most probable: ignored
  p.modes.push_back(offsetMode(10.0, 1.0, 2.0, 0.7));   // 1 m east (right of north), 2 m ahead
  const auto e = mlErrorInTruthFrame(p, truth, 10.0, 1.0);
  ASSERT_TRUE(e);
  EXPECT_NEAR(e->along_m, 2.0, 1e-9);
  EXPECT_NEAR(e->across_m, -1.0, 1e-9);
  EXPECT_EQ(mostProbableMode(p), &p.modes[1]);
  EXPECT_FALSE(mlErrorInTruthFrame(p, truth, 10.0, 5.0)) << "the truth ends at 14 s";
}

TEST(Breakdown, BindingInfluenceOfTheFirstSecond) {
  AgentMode m = offsetMode(10.0, 0.0, 0.0, 1.0);
  EXPECT_FALSE(bindingInfluence(m, 10.0)) << "no explanation: no influence";
  m.explanation.assign(m.points.size(), ActionExplanation{});
  // First second = points 0..4 (t 10.2 .. 11.0): curvature twice, preceding twice, free once; the
  // tie goes to curvature, which binds first. Later points (all stop line) do not count.
  const Influence first[5] = {Influence::curvature, Influence::preceding, Influence::preceding, Influence::curvature,
                              Influence::free};
  for (std::size_t k = 0; k < m.explanation.size(); ++k) m.explanation[k].influence = k < 5 ? first[k] : Influence::stop_line;
  EXPECT_EQ(bindingInfluence(m, 10.0), Influence::curvature);
  m.explanation[4].influence = Influence::preceding;  // now preceding binds three of five
  EXPECT_EQ(bindingInfluence(m, 10.0), Influence::preceding);
  EXPECT_EQ(bindingInfluence(m, 10.0, 4.0), Influence::stop_line) << "15 of 20 points over 4 s";
  m.explanation.pop_back();
  EXPECT_THROW(bindingInfluence(m, 10.0), InputError);
}

TEST(Breakdown, SpeedAndCentralDifferenceAcceleration) {
  const auto truth = northbound(3.0, 1.5);
  const auto k = kinematicsAt(truth, 10.0);
  ASSERT_TRUE(k);
  EXPECT_NEAR(k->speed_mps, 3.0, 1e-12);
  ASSERT_TRUE(k->accel_mps2);
  EXPECT_NEAR(*k->accel_mps2, 1.5, 1e-9);
  EXPECT_NEAR(*kinematicsAt(truth, truth.front().t_s)->accel_mps2, 1.5, 1e-9) << "one-sided at the first point";
  EXPECT_FALSE(kinematicsAt(truth, 10.05)) << "no recorded point there";
  EXPECT_FALSE(kinematicsAt(std::span(truth).first(1), truth.front().t_s)->accel_mps2);
  EXPECT_STREQ(speedBand(0.49), "standing");
  EXPECT_STREQ(speedBand(0.5), "<4");
  EXPECT_STREQ(speedBand(4.0), "4-8");
  EXPECT_STREQ(speedBand(8.0), ">=8");
}

TEST(Breakdown, UniformRouteKl) {
  EXPECT_NEAR(uniformRouteKl(1, 3), std::log(3.0), 1e-12);
  EXPECT_NEAR(uniformRouteKl(2, 4), std::log(2.0), 1e-12);
  EXPECT_DOUBLE_EQ(uniformRouteKl(2, 2), 0.0);
  EXPECT_THROW(uniformRouteKl(0, 3), InputError);
  EXPECT_THROW(uniformRouteKl(4, 3), InputError);
}

// An AgentMode with a filled explanation, through the row and the summary.
TEST(Breakdown, SummaryGroupsRowsBySpeedInfluenceAndRoute) {
  const auto truth = northbound();
  const std::vector<double> horizons{1.0, 3.0};
  AgentPrediction p;
  p.id = 3;
  p.modes.push_back(offsetMode(10.0, 0.0, -2.0, 0.8));  // 2 m behind
  p.modes.back().route = {11, 12};
  p.modes.back().explanation.assign(20, ActionExplanation{Influence::conflict_after, -1.0, -1.0, AgentId{4}, 20.0});
  p.modes.push_back(offsetMode(10.0, 0.0, 0.0, 0.2));
  p.modes.back().route = {11, 13};
  BreakdownRow with = breakdownRow(p, truth, 10.0, horizons);
  with.model = "interactive";
  EXPECT_EQ(with.binding_1s, Influence::conflict_after);
  ASSERT_TRUE(with.along_m[1]);
  EXPECT_NEAR(*with.along_m[1], -2.0, 1e-9);
  EXPECT_NEAR(*with.ml_fde[0], 2.0, 1e-9);
  // Routes {11,12} and {11,13} with P 0.8 / 0.2; the truth drove the second.
  const std::vector<RouteBelief> routes{{{11, 12}, 0.8}, {{11, 13}, 0.2}};
  const std::vector<std::size_t> consistent{1};
  setRouteFields(with, p, routes, consistent);
  EXPECT_EQ(with.ml_route_true, false);
  EXPECT_NEAR(*with.p_true_route, 0.2, 1e-12);
  EXPECT_EQ(with.routes, 2u);
  EXPECT_EQ(with.routes_true, 1u);

  AgentPrediction q = p;
  for (AgentMode& m : q.modes) m.explanation.clear();
  BreakdownRow without = breakdownRow(q, northbound(0.2), 10.0, horizons);
  without.model = "interactive";
  BreakdownRow other = with;
  other.model = "ctrv";

  const std::vector<BreakdownRow> rows{with, without, other};
  const std::vector<std::string> models{"interactive", "ctrv"};
  const auto summary = summarizeBreakdown(rows, models, horizons.size());
  ASSERT_EQ(summary.size(), 2u);
  const BreakdownSummary& s = summary[0];
  ASSERT_EQ(s.speed_band.size(), 4u);
  EXPECT_EQ(s.speed_band[0].first, "standing");
  EXPECT_EQ(s.speed_band[0].second.samples, 1u);
  EXPECT_EQ(s.speed_band[2].first, "4-8");
  EXPECT_EQ(s.speed_band[2].second.samples, 1u);
  EXPECT_NEAR(s.speed_band[2].second.along[0].sum, -2.0, 1e-9);
  EXPECT_EQ(s.speed_band[2].second.p_true_route.n, 1u);
  ASSERT_EQ(s.binding_influence.size(), 2u);
  EXPECT_EQ(s.binding_influence[0].first, "conflict_after");
  EXPECT_EQ(s.binding_influence[1].first, "none");
  ASSERT_EQ(s.route.size(), 2u);
  EXPECT_EQ(s.route[0].first, "wrong");
  EXPECT_EQ(s.route[1].first, "undetermined");
  EXPECT_EQ(summary[1].speed_band[2].second.samples, 1u);
  EXPECT_EQ(summary[1].speed_band[0].second.samples, 0u);

  const std::string csv = breakdownCsv(rows, horizons);
  std::istringstream in(csv);
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("file,model,track_id,t0_s,speed_mps,accel_mps2,speed_band,", 0), 0u);
  EXPECT_NE(header.find(",along_3,across_3"), std::string::npos);
  std::getline(in, line);
  EXPECT_NE(line.find(",4-8,0,2,1,0.2000,0,conflict_after,"), std::string::npos) << line;
}

TEST(Breakdown, CalibrationBinsPairs) {
  RouteCalibration c;
  const std::vector<RouteBelief> routes{{{1}, 0.7}, {{2}, 0.25}, {{3}, 0.05}};
  c.add(routes, std::vector<std::size_t>{0});
  c.add(std::vector<RouteBelief>{{{1}, 1.0}, {{2}, 0.0}}, std::vector<std::size_t>{1});
  EXPECT_EQ(c.pairs(), 5u);
  EXPECT_EQ(c.bins[7].pairs, 1u);
  EXPECT_EQ(c.bins[7].driven, 1u);
  EXPECT_EQ(c.bins[2].pairs, 1u);
  EXPECT_EQ(c.bins[0].pairs, 2u);
  EXPECT_EQ(c.bins[0].driven, 1u);
  EXPECT_NEAR(c.bins[0].p_sum, 0.05, 1e-12);
  EXPECT_EQ(c.bins[9].pairs, 1u) << "P = 1 falls into the last bin";
  EXPECT_EQ(c.bins[9].driven, 0u);
  EXPECT_THROW(c.add(std::vector<RouteBelief>{{{1}, std::nan("")}}, std::vector<std::size_t>{}), InputError);
}

TEST(Breakdown, ThroughEvaluateOnASimulatedRecording) {
  const test::SimFiles sim = test::simulatedRecording("scene1", 2);
  EvalOptions o;
  o.filter = preset("interaction");
  o.filter.particles = 200;
  o.filter.threads = 1;
  o.models = {"interactive", "ctrv"};
  o.breakdown = true;
  const EvalReport r = evaluate(sim.map, {sim.file}, o);
  ASSERT_GT(r.samples, 10u);
  ASSERT_EQ(r.breakdown.size(), r.samples * o.models.size());

  std::size_t determined = 0, pairs = 0, driven = 0, three_way = 0;
  double uniform = 0.0, kl = 0.0;
  for (const BreakdownRow& row : r.breakdown) {
    ASSERT_EQ(row.along_m.size(), o.horizons_s.size());
    for (std::size_t h = 0; h < o.horizons_s.size(); ++h) {
      ASSERT_EQ(row.ml_fde[h].has_value(), row.along_m[h].has_value());
      if (!row.ml_fde[h]) continue;
      EXPECT_NEAR(std::hypot(*row.along_m[h], *row.across_m[h]), *row.ml_fde[h], 1e-9);
    }
    // The scene models explain their rollouts; CTRV has no action model.
    EXPECT_EQ(row.binding_1s.has_value(), row.model == "interactive") << row.model;
    if (row.model == "ctrv") {
      EXPECT_FALSE(row.p_true_route);
      continue;
    }
    if (!row.p_true_route) continue;
    ++determined;
    pairs += row.routes;
    driven += row.routes_true;
    three_way += row.routes == 3 && row.routes_true == 1 ? 1 : 0;
    uniform += std::log(static_cast<double>(row.routes) / static_cast<double>(row.routes_true));
    kl += -std::log(std::max(*row.p_true_route, 1e-3));
    EXPECT_TRUE(row.ml_route_true.has_value());
  }
  const ModelReport& interactive = r.models[0];
  EXPECT_EQ(determined, r.route_determined);
  ASSERT_EQ(interactive.all.route_kl_uniform.n, determined);
  EXPECT_GT(three_way, 0u) << "scene1 has left/straight/right hypotheses";
  EXPECT_NEAR(*interactive.all.route_kl_uniform.mean(), uniform / static_cast<double>(determined), 1e-9);
  EXPECT_NEAR(*interactive.all.route_kl.mean(), kl / static_cast<double>(determined), 1e-9);
  EXPECT_EQ(interactive.route_calibration.pairs(), pairs);
  std::size_t driven_bins = 0;
  for (const auto& b : interactive.route_calibration.bins) driven_bins += b.driven;
  EXPECT_EQ(driven_bins, driven);

  const std::string csv = breakdownCsv(r.breakdown, r.horizons_s);
  std::istringstream in(csv);
  std::string line;
  std::size_t lines = 0;
  const auto fields = [](const std::string& l) { return std::count(l.begin(), l.end(), ',') + 1; };
  std::getline(in, line);
  const auto columns = fields(line);
  EXPECT_EQ(columns, 13 + 3 * static_cast<long>(o.horizons_s.size()));
  while (std::getline(in, line)) {
    ++lines;
    ASSERT_EQ(fields(line), columns) << line;
  }
  EXPECT_EQ(lines, r.breakdown.size());

  const nlohmann::json j = nlohmann::json::parse(evalReportToJson(r));
  ASSERT_TRUE(j.contains("breakdown"));
  const nlohmann::json& b = j["breakdown"]["interactive"];
  std::size_t band_samples = 0;
  for (const char* band : {"standing", "<4", "4-8", ">=8"}) band_samples += b["speed_band"][band]["samples"].get<std::size_t>();
  EXPECT_EQ(band_samples, r.samples);
  // Every sample's first second is explained by some influence; the groups add up to all samples.
  std::size_t influence_samples = 0;
  for (const auto& [name, group] : b["binding_influence"].items()) {
    EXPECT_NE(name, "none");
    influence_samples += group["samples"].get<std::size_t>();
  }
  EXPECT_EQ(influence_samples, r.samples);
  EXPECT_EQ(j["models"]["interactive"]["route_calibration"]["pairs"].get<std::size_t>(), pairs);
  EXPECT_TRUE(j["models"]["interactive"]["all"]["route_kl_uniform"].is_number());
  EXPECT_TRUE(j["models"]["ctrv"]["all"]["route_kl_uniform"].is_null());
  EXPECT_NE(evalReportTable(r).find("Route calibration (interactive"), std::string::npos);

  // Without the option, no rows and no summary.
  o.breakdown = false;
  const EvalReport plain = evaluate(sim.map, {sim.file}, o);
  EXPECT_TRUE(plain.breakdown.empty());
  EXPECT_FALSE(nlohmann::json::parse(evalReportToJson(plain)).contains("breakdown"));
  EXPECT_DOUBLE_EQ(*plain.models[0].all.route_kl_uniform.mean(), *interactive.all.route_kl_uniform.mean());
}

}  // namespace
}  // namespace interplay
