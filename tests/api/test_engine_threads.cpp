// The Engine's thread contract (engine.hpp): const queries from four threads at once on one
// Engine give the single-threaded answers, Engines in different threads do not disturb each other,
// and a change overlapping a query is rejected without touching the Engine. Meant to run under
// ThreadSanitizer too (tools/sanitize.sh tsan), which turns any data race here into a failure.

#include "interplay/engine.hpp"
#include "interplay/error.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

namespace interplay {
namespace {

std::vector<Measurement> scene(double t, double shift = 0.0) {
  return {{1, 1.75, -30.0 + 6.0 * t, std::numbers::pi / 2, 6.0},
          {2, -35.0 + shift + 7.0 * t, -1.75, 0.0, 7.0},
          {3, 35.0 - 7.0 * t, 1.75, std::numbers::pi, 7.0}};
}

EngineOptions options() {
  EngineOptions o;
  o.config_json = R"({"particles": 200, "seed": 5})";
  o.threads = 1;
  return o;
}

PredictOptions horizon(double s) {
  PredictOptions p;
  p.horizon_s = s;
  return p;
}

// Everything the const queries return, flattened to numbers that must match exactly.
std::vector<double> answers(const Engine& e) {
  std::vector<double> v;
  for (const AgentIntention& a : e.intentions()) {
    v.push_back(a.mean_x);
    v.push_back(a.mean_v);
    for (const auto& r : a.routes) v.push_back(r.probability);
    for (const auto& m : a.maneuvers) v.push_back(m.probability);
  }
  for (const Combination& c : e.combinations()) v.push_back(c.probability);
  for (const auto& a : e.predict(horizon(2.0)).agents)
    for (const auto& m : a.modes) {
      v.push_back(m.probability);
      v.push_back(m.points.back().x);
      v.push_back(m.points.back().y);
    }
  const FilterDiagnostics d = e.diagnostics();
  v.push_back(static_cast<double>(d.step));
  v.push_back(d.ess);
  v.push_back(e.time());
  return v;
}

TEST(EngineThreads, ConstQueriesFromFourThreadsAgreeWithOneThread) {
  Engine e(options());
  for (int k = 0; k < 6; ++k) e.update(0.2 * k, scene(0.2 * k));
  const std::vector<double> expected = answers(e);
  ASSERT_GT(expected.size(), 10u);
  std::vector<std::vector<double>> got(4);
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < got.size(); ++i)
    threads.emplace_back([&, i] {
      for (int round = 0; round < 3; ++round) got[i] = answers(e);
    });
  for (auto& t : threads) t.join();
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], expected) << "thread " << i;
}

TEST(EngineThreads, EnginesInDifferentThreadsMatchSequentialRuns) {
  // Four engines on four slightly different scenes, run one after the other, then all at once.
  constexpr int kEngines = 4;
  auto drive = [](int which) {
    Engine e(options());
    for (int k = 0; k < 6; ++k) e.update(0.2 * k, scene(0.2 * k, 1.5 * which));
    return answers(e);
  };
  std::vector<std::vector<double>> sequential, parallel(kEngines);
  for (int i = 0; i < kEngines; ++i) sequential.push_back(drive(i));
  std::vector<std::thread> threads;
  for (int i = 0; i < kEngines; ++i) threads.emplace_back([&, i] { parallel[static_cast<std::size_t>(i)] = drive(i); });
  for (auto& t : threads) t.join();
  for (std::size_t i = 0; i < sequential.size(); ++i) EXPECT_EQ(parallel[i], sequential[i]) << "engine " << i;
  EXPECT_NE(sequential[0], sequential[1]) << "the scenes should differ";
}

TEST(EngineThreads, ChangeOverlappingAQueryIsRejectedAndLeavesTheEngineUnchanged) {
  Engine e(options());
  for (int k = 0; k < 3; ++k) e.update(0.2 * k, scene(0.2 * k));
  // One thread predicts without pause; this one tries updates until enough of them have collided.
  std::atomic<bool> stop{false};
  std::atomic<int> predictions{0}, rejected_queries{0};
  std::thread querier([&] {
    while (!stop.load()) {
      try {
        const ScenePrediction p = e.predict(horizon(4.0));
        if (p.agents.size() != 3u) ADD_FAILURE() << "prediction of " << p.agents.size() << " agents";
        predictions.fetch_add(1);
      } catch (const InputError& err) {
        if (std::string(err.what()).find("overlaps") == std::string::npos) ADD_FAILURE() << err.what();
        rejected_queries.fetch_add(1);
      }
    }
  });
  int accepted = 0, rejected = 0;
  double t = 0.4;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  // Until 20 updates were rejected and at least one prediction got through (under ThreadSanitizer
  // one prediction takes longer than 20 attempts).
  while ((rejected < 20 || predictions.load() == 0) && std::chrono::steady_clock::now() < deadline) {
    const double before = e.time();  // only this thread changes the Engine: never rejected
    try {
      e.update(t + 0.2, scene(t + 0.2));
      t += 0.2;
      ++accepted;
    } catch (const InputError& err) {
      EXPECT_NE(std::string(err.what()).find("Engine::update: overlaps a query"), std::string::npos) << err.what();
      EXPECT_EQ(e.time(), before) << "a rejected update changed the Engine";
      ++rejected;
    }
  }
  stop.store(true);
  querier.join();
  EXPECT_GE(rejected, 20) << "updates never collided with the predicting thread (" << predictions.load()
                          << " predictions)";
  EXPECT_GT(predictions.load(), 0);
  // Whatever got through, the Engine is consistent: it took exactly the accepted updates.
  EXPECT_NEAR(e.time(), 0.4 + 0.2 * accepted, 1e-9);
  EXPECT_EQ(e.predict(horizon(2.0)).agents.size(), 3u);
}

TEST(EngineThreads, OverlappingChangesAreRejected) {
  // Two threads updating one Engine break the contract; each call either completes or is rejected
  // with "overlaps", and the Engine's time is that of the last accepted update.
  Engine e(options());
  e.update(0.0, scene(0.0));
  std::atomic<int> accepted{0}, rejected{0};
  auto hammer = [&](int parity) {
    for (int k = 1; k <= 40; ++k) {
      try {
        e.setTimeBudget(parity == 0 ? 0.0 : 1000.0);
        accepted.fetch_add(1);
      } catch (const InputError& err) {
        if (std::string(err.what()).find("overlaps") == std::string::npos) ADD_FAILURE() << err.what();
        rejected.fetch_add(1);
      }
    }
  };
  std::thread a(hammer, 0), b(hammer, 1);
  a.join();
  b.join();
  EXPECT_EQ(accepted.load() + rejected.load(), 80);
  EXPECT_GT(accepted.load(), 0);
  const double budget = e.timeBudget();
  EXPECT_TRUE(budget == 0.0 || budget == 1000.0) << budget;
}

}  // namespace
}  // namespace interplay
