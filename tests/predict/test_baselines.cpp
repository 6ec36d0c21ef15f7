// The CV and CTRV baselines: closed-form motions are reproduced, spreads grow, bad input is
// rejected with the offending id or reason, agents time out and do not influence each other, and
// the output is deterministic.

#include "interplay/core/geometry.hpp"
#include "interplay/error.hpp"
#include "interplay/predict/baselines.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

using namespace interplay;

namespace {

constexpr double kPi = std::numbers::pi;

Measurement meas(AgentId id, double x, double y, double theta, double v) {
  Measurement m;
  m.id = id;
  m.x = x;
  m.y = y;
  m.theta = theta;
  m.v = v;
  return m;
}

// Own lookup: the test must not depend on ScenePrediction::agent, which lives elsewhere.
const AgentPrediction* findAgent(const ScenePrediction& p, AgentId id) {
  for (const AgentPrediction& a : p.agents)
    if (a.id == id) return &a;
  return nullptr;
}

// By value: callers often pass a temporary prediction.
AgentMode onlyMode(const ScenePrediction& p, AgentId id) {
  const AgentPrediction* a = findAgent(p, id);
  if (a == nullptr) throw std::runtime_error("agent " + std::to_string(id) + " missing from prediction");
  if (a->modes.size() != 1) throw std::runtime_error("expected exactly one mode");
  return a->modes.front();
}

PredictOptions horizon(double t_s) {
  PredictOptions o;
  o.horizon_s = t_s;
  return o;
}

// Feeds noise-free measurements of `state(t)` for agent `id` at t = 0, step, 2 step, ... <= t_end.
void drive(Predictor& p, AgentId id, double step, double t_end, const std::function<Measurement(double)>& state) {
  for (int k = 0; k * step <= t_end + 1e-9; ++k) {
    const double t = k * step;
    Measurement m = state(t);
    m.id = id;
    const Measurement ms[] = {m};
    p.update(t, ms);
  }
}

std::function<Measurement(double)> straight(double x0, double y0, double theta, double v) {
  return [=](double t) { return meas(0, x0 + v * t * std::cos(theta), y0 + v * t * std::sin(theta), theta, v); };
}

// Counter-clockwise circle of radius r about the origin at speed v, starting at angle phi0.
std::function<Measurement(double)> circle(double r, double v, double phi0) {
  return [=](double t) {
    const double phi = phi0 + v / r * t;
    return meas(0, r * std::cos(phi), r * std::sin(phi), wrapAngle(phi + 0.5 * kPi), v);
  };
}

template <class F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

void expectSame(const ScenePrediction& a, const ScenePrediction& b) {
  ASSERT_EQ(a.agents.size(), b.agents.size());
  EXPECT_EQ(a.t0_s, b.t0_s);
  for (std::size_t i = 0; i < a.agents.size(); ++i) {
    ASSERT_EQ(a.agents[i].id, b.agents[i].id);
    const AgentMode ma = a.agents[i].modes.at(0);
    const AgentMode mb = b.agents[i].modes.at(0);
    ASSERT_EQ(ma.points.size(), mb.points.size());
    for (std::size_t k = 0; k < ma.points.size(); ++k) {
      EXPECT_EQ(ma.points[k].t_s, mb.points[k].t_s);
      EXPECT_EQ(ma.points[k].x, mb.points[k].x);
      EXPECT_EQ(ma.points[k].y, mb.points[k].y);
      EXPECT_EQ(ma.points[k].theta, mb.points[k].theta);
      EXPECT_EQ(ma.points[k].v, mb.points[k].v);
      EXPECT_EQ(ma.sigma_m[k], mb.sigma_m[k]);
    }
  }
}

const BaselineModel kBoth[] = {BaselineModel::ConstantVelocity, BaselineModel::ConstantTurnRateAndVelocity};

}  // namespace

TEST(Baselines, NamesAndResultLayout) {
  auto cv = makeBaseline(BaselineModel::ConstantVelocity);
  auto ctrv = makeBaseline(BaselineModel::ConstantTurnRateAndVelocity);
  EXPECT_EQ(cv->name(), "cv");
  EXPECT_EQ(ctrv->name(), "ctrv");
  for (auto* p : {cv.get(), ctrv.get()}) {
    const Measurement ms[] = {meas(3, 0, 0, 0, 5), meas(9, 10, 0, kPi, 2)};
    p->update(2.5, ms);
    const ScenePrediction pred = p->predict(horizon(3.0));
    EXPECT_EQ(pred.model, p->name());
    EXPECT_DOUBLE_EQ(pred.t0_s, 2.5);
    EXPECT_DOUBLE_EQ(pred.dt_s, 0.2);
    EXPECT_NEAR(pred.horizon_s, 3.0, 1e-12);
    EXPECT_EQ(pred.combinations_total, 1u);
    EXPECT_EQ(pred.pruned_probability, 0.0);
    ASSERT_EQ(pred.combinations.size(), 1u);
    const SceneMode& scene = pred.combinations.front();
    EXPECT_EQ(scene.probability, 1.0);
    ASSERT_EQ(scene.agents, (std::vector<AgentId>{3, 9}));
    ASSERT_EQ(scene.trajectories.size(), 2u);
    EXPECT_EQ(scene.left_map, (std::vector<std::uint8_t>{0, 0}));
    ASSERT_EQ(pred.agents.size(), 2u);
    for (std::size_t i = 0; i < 2; ++i) {
      const AgentMode mode = onlyMode(pred, scene.agents[i]);
      EXPECT_EQ(mode.probability, 1.0);
      EXPECT_TRUE(mode.route.empty());
      EXPECT_TRUE(mode.orders.empty());
      EXPECT_FALSE(mode.left_map);
      ASSERT_EQ(mode.points.size(), 15u);
      ASSERT_EQ(mode.sigma_m.size(), 15u);
      for (std::size_t k = 0; k < 15; ++k) {
        EXPECT_NEAR(mode.points[k].t_s, 2.5 + 0.2 * static_cast<double>(k + 1), 1e-12);
        EXPECT_EQ(scene.trajectories[i][k].x, mode.points[k].x);
        EXPECT_EQ(scene.trajectories[i][k].t_s, mode.points[k].t_s);
      }
    }
  }
}

TEST(Baselines, CvStraightLineMatchesClosedForm) {
  const double x0 = 3.0, y0 = -2.0, th = 0.6, v = 7.5;
  auto p = makeBaseline(BaselineModel::ConstantVelocity);
  drive(*p, 1, 0.1, 4.0, straight(x0, y0, th, v));
  const ScenePrediction pred = p->predict(horizon(6.0));
  const AgentMode m = onlyMode(pred, 1);
  ASSERT_EQ(m.points.size(), 30u);
  for (const TrajectoryPoint& q : m.points) {
    EXPECT_NEAR(q.x, x0 + v * q.t_s * std::cos(th), 1e-6);
    EXPECT_NEAR(q.y, y0 + v * q.t_s * std::sin(th), 1e-6);
    EXPECT_NEAR(q.theta, th, 1e-9);
    EXPECT_NEAR(q.v, v, 1e-9);
  }
}

TEST(Baselines, CtrvStraightLineMatchesClosedForm) {
  const double x0 = -5.0, y0 = 1.0, th = -2.5, v = 4.0;
  auto p = makeBaseline(BaselineModel::ConstantTurnRateAndVelocity);
  drive(*p, 1, 0.1, 4.0, straight(x0, y0, th, v));
  const AgentMode m = onlyMode(p->predict(horizon(6.0)), 1);
  for (const TrajectoryPoint& q : m.points) {
    EXPECT_NEAR(q.x, x0 + v * q.t_s * std::cos(th), 1e-6);
    EXPECT_NEAR(q.y, y0 + v * q.t_s * std::sin(th), 1e-6);
    EXPECT_NEAR(q.theta, th, 1e-9);
    EXPECT_NEAR(q.v, v, 1e-9);
  }
}

TEST(Baselines, CtrvLearnsTurnRateOnCircleAndPredictsTheArc) {
  const double r = 20.0, v = 5.0, phi0 = 0.3, w = v / r;
  auto p = makeBaseline(BaselineModel::ConstantTurnRateAndVelocity);
  // 10 Hz measurements, not multiples of dt; 30 s is more than one full lap, so the heading crosses
  // +-pi several times and the residual wrapping is exercised.
  drive(*p, 4, 0.1, 30.0, circle(r, v, phi0));
  const ScenePrediction pred = p->predict(horizon(5.0));
  const AgentMode m = onlyMode(pred, 4);
  ASSERT_EQ(m.points.size(), 25u);
  const auto truth = circle(r, v, phi0);
  double prev_theta = truth(pred.t0_s).theta;
  for (const TrajectoryPoint& q : m.points) {
    const Measurement z = truth(q.t_s);
    // After 30 s of noise-free circle measurements the filter has converged far below these
    // tolerances (about 1e-13 m); they only leave room for different floating-point code paths.
    EXPECT_NEAR(q.x, z.x, 1e-6) << "t = " << q.t_s;
    EXPECT_NEAR(q.y, z.y, 1e-6) << "t = " << q.t_s;
    EXPECT_NEAR(std::hypot(q.x, q.y), r, 1e-6);
    EXPECT_NEAR(wrapAngle(q.theta - z.theta), 0.0, 1e-8);
    EXPECT_GT(q.theta, -kPi);
    EXPECT_LE(q.theta, kPi);
    EXPECT_NEAR(q.v, v, 1e-8);
    // The turn rate the filter converged on, read off consecutive headings.
    EXPECT_NEAR(wrapAngle(q.theta - prev_theta) / pred.dt_s, w, 1e-8);
    prev_theta = q.theta;
  }
}

TEST(Baselines, CvOnCircleDoesNotTurn) {
  // CV has no turn rate: its prediction on the same circle is a straight tangent line, which is why
  // it is the weakest baseline on curves.
  auto p = makeBaseline(BaselineModel::ConstantVelocity);
  drive(*p, 4, 0.1, 10.0, circle(20.0, 5.0, 0.0));
  const AgentMode m = onlyMode(p->predict(horizon(4.0)), 4);
  for (std::size_t k = 1; k < m.points.size(); ++k) EXPECT_NEAR(m.points[k].theta, m.points[0].theta, 1e-9);
}

TEST(Baselines, SpreadsGrowMonotonically) {
  for (BaselineModel model : kBoth) {
    auto p = makeBaseline(model);
    drive(*p, 1, 0.2, 3.0, circle(30.0, 6.0, 1.0));
    const AgentMode m = onlyMode(p->predict(horizon(10.0)), 1);
    ASSERT_EQ(m.sigma_m.size(), 50u);
    EXPECT_GT(m.sigma_m.front(), 0.0);
    for (std::size_t k = 1; k < m.sigma_m.size(); ++k) EXPECT_GT(m.sigma_m[k], m.sigma_m[k - 1]) << "k = " << k;
    // Also right after the very first measurement (the initial covariance).
    auto fresh = makeBaseline(model);
    const Measurement ms[] = {meas(1, 0, 0, 0.2, 3)};
    fresh->update(0.0, ms);
    const AgentMode f = onlyMode(fresh->predict(horizon(5.0)), 1);
    for (std::size_t k = 1; k < f.sigma_m.size(); ++k) EXPECT_GT(f.sigma_m[k], f.sigma_m[k - 1]);
    // More measurements make the first step more certain than a single one.
    EXPECT_LT(m.sigma_m.front(), f.sigma_m.front());
  }
}

TEST(Baselines, BadInputNamesAgentOrReason) {
  for (BaselineModel model : kBoth) {
    auto p = makeBaseline(model);
    const Measurement ok[] = {meas(1, 0, 0, 0, 5)};
    p->update(0.0, ok);
    const ScenePrediction before = p->predict(horizon(2.0));
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();

    auto reject = [&](std::vector<Measurement> ms, double t) {
      return errorOf([&] { p->update(t, ms); });
    };
    Measurement bad = meas(42, nan, 0, 0, 5);
    EXPECT_NE(reject({bad}, 0.2).find("agent 42"), std::string::npos);
    EXPECT_NE(reject({bad}, 0.2).find("non-finite"), std::string::npos);
    bad = meas(43, 0, 0, inf, 5);
    EXPECT_NE(reject({bad}, 0.2).find("agent 43"), std::string::npos);
    bad = meas(44, 0, 0, 0, -1);
    EXPECT_NE(reject({bad}, 0.2).find("agent 44"), std::string::npos);
    EXPECT_NE(reject({bad}, 0.2).find("negative speed"), std::string::npos);
    bad = meas(45, 0, 0, 0, 1);
    bad.length_m = 0.0;
    EXPECT_NE(reject({bad}, 0.2).find("agent 45"), std::string::npos);
    EXPECT_NE(reject({bad}, 0.2).find("size"), std::string::npos);
    bad.length_m = 4.0;
    bad.width_m = -1.0;
    EXPECT_NE(reject({bad}, 0.2).find("agent 45"), std::string::npos);
    const std::string dup = reject({meas(46, 0, 0, 0, 1), meas(46, 1, 0, 0, 1)}, 0.2);
    EXPECT_NE(dup.find("agent 46"), std::string::npos);
    EXPECT_NE(dup.find("twice"), std::string::npos);
    // A good agent alongside a bad one: the whole update is rejected.
    EXPECT_NE(reject({meas(1, 1, 0, 0, 5), meas(47, 0, nan, 0, 5)}, 0.2).find("agent 47"), std::string::npos);
    EXPECT_NE(reject({meas(1, 0, 0, 0, 5)}, 0.0).find("does not increase"), std::string::npos);
    EXPECT_NE(reject({meas(1, 0, 0, 0, 5)}, -1.0).find("does not increase"), std::string::npos);
    EXPECT_NE(reject({meas(1, 0, 0, 0, 5)}, nan).find("not finite"), std::string::npos);

    // Rejected updates changed nothing: same t0, same agents, same numbers.
    expectSame(before, p->predict(horizon(2.0)));
    EXPECT_EQ(findAgent(p->predict(horizon(2.0)), 47), nullptr);
  }
}

TEST(Baselines, TimesNeedNotBeMultiplesOfDt) {
  for (BaselineModel model : kBoth) {
    auto p = makeBaseline(model);
    const auto truth = straight(0, 0, 0.0, 10.0);
    for (double t : {0.0, 0.037, 0.31, 0.5}) {
      Measurement z = truth(t);
      z.id = 1;
      const Measurement ms[] = {z};
      EXPECT_NO_THROW(p->update(t, ms));
    }
    const AgentMode m = onlyMode(p->predict(horizon(0.4)), 1);
    ASSERT_EQ(m.points.size(), 2u);
    EXPECT_NEAR(m.points[0].t_s, 0.7, 1e-12);
    EXPECT_NEAR(m.points[1].x, 9.0, 1e-6);
  }
}

TEST(Baselines, PredictBeforeUpdateThrows) {
  for (BaselineModel model : kBoth) {
    auto p = makeBaseline(model);
    EXPECT_NE(errorOf([&] { p->predict(horizon(1.0)); }).find("no update"), std::string::npos);
    // An update without agents is an update: the prediction is then simply empty.
    p->update(0.0, {});
    const ScenePrediction pred = p->predict(horizon(1.0));
    EXPECT_TRUE(pred.agents.empty());
    ASSERT_EQ(pred.combinations.size(), 1u);
    EXPECT_TRUE(pred.combinations.front().agents.empty());
  }
}

TEST(Baselines, HorizonChecks) {
  for (BaselineModel model : kBoth) {
    auto p = makeBaseline(model);
    const Measurement ms[] = {meas(1, 0, 0, 0, 5)};
    p->update(0.0, ms);
    for (double h : {0.0, -0.2, 0.3, 0.1, 1.0 + 1e-5, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity(), 1e9})
      EXPECT_NE(errorOf([&] { p->predict(horizon(h)); }).find("horizon"), std::string::npos) << "h = " << h;
    // Decimal round-off within 1e-6 s is accepted.
    EXPECT_EQ(onlyMode(p->predict(horizon(1.0 + 1e-9)), 1).points.size(), 5u);
    EXPECT_EQ(onlyMode(p->predict(horizon(3 * 0.2)), 1).points.size(), 3u);
    EXPECT_EQ(onlyMode(p->predict(horizon(10.0)), 1).points.size(), 50u);
  }
}

TEST(Baselines, EgoConditioningIsNotSupported) {
  for (BaselineModel model : kBoth) {
    auto p = makeBaseline(model);
    const Measurement ms[] = {meas(1, 0, 0, 0, 5)};
    p->update(0.0, ms);
    PredictOptions o = horizon(2.0);
    o.ego = 1;
    o.ego_plan = {{0.2, 1, 0, 0, 5}};
    EXPECT_NE(errorOf([&] { p->predict(o); }).find("not supported"), std::string::npos);
  }
}

TEST(Baselines, AgentTimeout) {
  for (BaselineModel model : kBoth) {
    BaselineConfig c;
    c.agent_timeout_s = 1.0;
    auto p = makeBaseline(model, c);
    const Measurement both[] = {meas(1, 0, 0, 0, 5), meas(2, 0, 10, 0, 3)};
    p->update(0.0, both);
    const Measurement two_only[] = {meas(2, 0.6, 10, 0, 3)};
    p->update(0.2, two_only);
    // Agent 1, last measured at t = 0, is predicted from its own state carried to t0 = 0.2.
    const AgentMode m1 = onlyMode(p->predict(horizon(1.0)), 1);
    EXPECT_NEAR(m1.points[0].t_s, 0.4, 1e-12);
    EXPECT_NEAR(m1.points[0].x, 5.0 * 0.4, 1e-9);
    EXPECT_NEAR(m1.points[4].x, 5.0 * 1.2, 1e-9);
    // Carrying over the gap widened its spread beyond that of a freshly measured, identical agent.
    auto fresh = makeBaseline(model, c);
    const Measurement one[] = {meas(1, 1.0, 0, 0, 5)};
    fresh->update(0.2, one);
    EXPECT_GT(m1.sigma_m[0], onlyMode(fresh->predict(horizon(1.0)), 1).sigma_m[0]);

    const Measurement later[] = {meas(2, 3.0, 10, 0, 3)};
    p->update(1.0, later);  // exactly the timeout: still tracked
    EXPECT_NE(findAgent(p->predict(horizon(1.0)), 1), nullptr);
    const Measurement last[] = {meas(2, 3.6, 10, 0, 3)};
    p->update(1.2, last);  // more than the timeout: dropped
    const ScenePrediction pred = p->predict(horizon(1.0));
    EXPECT_EQ(findAgent(pred, 1), nullptr);
    EXPECT_NE(findAgent(pred, 2), nullptr);
    EXPECT_EQ(pred.combinations.front().agents, (std::vector<AgentId>{2}));

    // Returning after the timeout starts a new track from the new measurement alone.
    const Measurement back[] = {meas(1, 50.0, 0, kPi / 2, 1), meas(2, 4.2, 10, 0, 3)};
    p->update(1.4, back);
    const AgentMode m1b = onlyMode(p->predict(horizon(0.2)), 1);
    EXPECT_NEAR(m1b.points[0].x, 50.0, 1e-9);
    EXPECT_NEAR(m1b.points[0].y, 0.2, 1e-9);
  }
}

TEST(Baselines, AgentsAreIndependent) {
  for (BaselineModel model : kBoth) {
    auto together = makeBaseline(model);
    auto alone = makeBaseline(model);
    const auto a = circle(25.0, 6.0, 0.0);
    const auto b = straight(5.0, 5.0, 2.0, 4.0);
    for (int k = 0; k <= 30; ++k) {
      const double t = 0.1 * k;
      Measurement za = a(t), zb = b(t);
      za.id = 1;
      zb.id = 2;
      const Measurement ms[] = {zb, za};
      together->update(t, ms);
      const Measurement ma[] = {za};
      alone->update(t, ma);
    }
    const ScenePrediction pt = together->predict(horizon(4.0));
    const ScenePrediction pa = alone->predict(horizon(4.0));
    const AgentMode mt = onlyMode(pt, 1);
    const AgentMode ma = onlyMode(pa, 1);
    ASSERT_EQ(mt.points.size(), ma.points.size());
    for (std::size_t k = 0; k < mt.points.size(); ++k) {
      EXPECT_EQ(mt.points[k].x, ma.points[k].x);
      EXPECT_EQ(mt.points[k].y, ma.points[k].y);
      EXPECT_EQ(mt.sigma_m[k], ma.sigma_m[k]);
    }
    // Agents appear in order of first appearance.
    EXPECT_EQ(pt.agents.at(0).id, 2);
    EXPECT_EQ(pt.agents.at(1).id, 1);
  }
}

TEST(Baselines, Deterministic) {
  for (BaselineModel model : kBoth) {
    ScenePrediction out[2];
    for (ScenePrediction& o : out) {
      auto p = makeBaseline(model);
      for (int k = 0; k <= 40; ++k) {
        const double t = 0.1 * k;
        // Slightly noisy-looking but fixed inputs, so the filter actually corrects.
        const double e = 0.3 * std::sin(3.7 * k);
        const Measurement ms[] = {meas(1, 5 * t + e, 0.5 * e, 0.05 * e, 5 + e), meas(2, -t, 3 * t - e, 1.9, 3.2)};
        p->update(t, ms);
      }
      o = p->predict(horizon(8.0));
    }
    expectSame(out[0], out[1]);
  }
}

TEST(Baselines, ConfigIsValidated) {
  auto bad = [](auto set) {
    BaselineConfig c;
    set(c);
    return errorOf([&] { makeBaseline(BaselineModel::ConstantTurnRateAndVelocity, c); });
  };
  EXPECT_NE(bad([](BaselineConfig& c) { c.dt_s = 0.0; }).find("dt_s"), std::string::npos);
  EXPECT_NE(bad([](BaselineConfig& c) { c.agent_timeout_s = -1.0; }).find("agent_timeout_s"), std::string::npos);
  EXPECT_NE(bad([](BaselineConfig& c) { c.accel_noise_mps2 = -0.1; }).find("accel_noise_mps2"), std::string::npos);
  EXPECT_NE(bad([](BaselineConfig& c) { c.meas_sigma_xy_m = 0.0; }).find("meas_sigma_xy_m"), std::string::npos);
  EXPECT_NE(bad([](BaselineConfig& c) { c.meas_sigma_v_mps = std::nan(""); }).find("meas_sigma_v_mps"),
            std::string::npos);
  BaselineConfig rigid;
  rigid.accel_noise_mps2 = 0.0;
  rigid.yaw_accel_noise_rps2 = 0.0;
  EXPECT_NO_THROW(makeBaseline(BaselineModel::ConstantVelocity, rigid));
  // A different dt changes the grid of the prediction.
  BaselineConfig fine;
  fine.dt_s = 0.1;
  auto p = makeBaseline(BaselineModel::ConstantVelocity, fine);
  const Measurement ms[] = {meas(1, 0, 0, 0, 5)};
  p->update(0.0, ms);
  EXPECT_EQ(onlyMode(p->predict(horizon(1.0)), 1).points.size(), 10u);
  EXPECT_NE(errorOf([&] { p->predict(horizon(0.25)); }).find("horizon"), std::string::npos);
}
