// `interplay fit`: the optimiser, and the fit on synthetic recordings whose drivers follow the
// action model with known parameters (so the fit has a known answer).

#include "interplay/error.hpp"
#include "interplay/eval/fit.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/routing/route.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <thread>
#include <fstream>
#include <sstream>

using namespace interplay;

TEST(FitOptimiser, NelderMeadFindsTheMinimumOfARotatedQuadratic) {
  const auto f = [](const std::vector<double>& x) {
    const double a = x[0] - 1.0, b = x[1] + 2.0, c = x[2] - 0.5;
    return 3.0 * a * a + 2.0 * b * b + c * c + a * b;
  };
  std::size_t evals = 0, evals2 = 0;
  const std::vector<double> x = fit_detail::nelderMead(f, {0.0, 0.0, 0.0}, 0.5, 2000, 1e-14, evals);
  EXPECT_NEAR(x[0], 1.0, 1e-4);
  EXPECT_NEAR(x[1], -2.0, 1e-4);
  EXPECT_NEAR(x[2], 0.5, 1e-4);
  EXPECT_LE(evals, 2000u);
  // Deterministic, and the evaluation budget is respected.
  EXPECT_EQ(fit_detail::nelderMead(f, {0.0, 0.0, 0.0}, 0.5, 2000, 1e-14, evals2), x);
  std::size_t few = 0;
  fit_detail::nelderMead(f, {0.0, 0.0, 0.0}, 0.5, 20, 1e-14, few);
  EXPECT_LE(few, 20u + 3u);  // a shrink step may finish the iteration it started
}

namespace {

// Vehicles on the built-in intersection's eastbound main road (lanes 41, 142, 22), each entering
// 12 s after the previous one (never close enough to follow), driving by the IDM free-road law
// towards factor * the speed limit with acceleration a_d, 10 Hz like INTERACTION; vehicle k starts
// at 3 + k m/s, or at that desired speed when `cruising`.
TrackFile idmRecording(const Map& map, double a_d, double factor, int vehicles, const std::string& name, bool cruising = false) {
  std::vector<LaneIndex> lanes;
  for (LaneId id : {41, 142, 22}) lanes.push_back(*map.find(id));
  const Route route = makeRoute(map, lanes);
  const double v_lim = map.lane(lanes.front()).speed_limit_mps * factor;
  std::ostringstream csv;
  csv << "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n";
  for (int k = 0; k < vehicles; ++k) {
    double s = 5.0, v = cruising ? v_lim : 3.0 + k;
    const int first = 1 + 120 * k;
    for (int f = first; s < route.length() - 5.0; ++f) {
      const Vec2 p = route.path.pointAt(s);
      const double h = route.path.headingAt(s);
      csv << k + 1 << "," << f << "," << 100 * f << ",car," << p.x() << "," << p.y() << "," << v * std::cos(h) << ","
          << v * std::sin(h) << "," << h << ",4.5,1.8\n";
      const double r = v / v_lim;
      const double a = a_d * (1.0 - r * r * r * r);
      s += v * 0.1 + 0.5 * a * 0.01;
      v += a * 0.1;
    }
  }
  std::istringstream in(csv.str());
  return parseTrackCsv(in, name);
}

FitOptions quickOptions() {
  FitOptions o;
  o.start = preset("interaction");
  o.likelihood_powers.clear();  // no filter replays in the unit test
  o.max_evaluations = 800;
  return o;
}

}  // namespace

TEST(Fit, RecoversTheDesiredSpeedFactorAndComfortableAcceleration) {
  const auto map = std::make_shared<const Map>(loadBuiltinMap("intersection4"));
  const std::vector<FitFile> files{{map, idmRecording(*map, 1.2, 0.8, 4, "synthetic_idm.csv")}};
  const FitReport r = fitModel(files, quickOptions());
  EXPECT_GT(r.samples, 300u);
  ASSERT_FALSE(r.stages.empty());
  const FitStage& action = r.stages.front();
  EXPECT_EQ(action.name, "action");
  EXPECT_GE(action.loglik_after, action.loglik_before);
  EXPECT_NEAR(r.config.action.desired_speed_factor, 0.8, 0.05);
  EXPECT_NEAR(r.config.action.idm_accel_mps2, 1.2, 0.25);
  // The drivers follow the law exactly: the fitted noise is far below the starting 0.5 m/s^2.
  EXPECT_LT(r.config.action.sigma_accel_mps2, 0.2);
  // Free driving explains (nearly) every sample after the fit.
  const InfluenceFit& free = r.influences[static_cast<std::size_t>(Influence::free)];
  const InfluenceFit& limit = r.influences[static_cast<std::size_t>(Influence::speed_limit)];
  EXPECT_GT(free.samples_after + limit.samples_after, r.samples * 9 / 10);
  // Every fitted key is a configuration key, and the configuration validates and round-trips.
  EXPECT_NO_THROW(validate(r.config));
  const FilterConfig back = parseFilterConfig(toJson(r.config), "fitted.json");
  EXPECT_EQ(toJson(back), toJson(r.config));
  const std::string json = fitReportJson(r);
  EXPECT_NE(json.find("\"desired_speed_factor\""), std::string::npos);
  EXPECT_NE(fitReportText(r).find("action"), std::string::npos);
}

TEST(Fit, DeterministicAndIndependentOfTheFileOrderWithinAMap) {
  const auto map = std::make_shared<const Map>(loadBuiltinMap("intersection4"));
  FitOptions o = quickOptions();
  o.max_evaluations = 150;
  const TrackFile a = idmRecording(*map, 1.0, 1.1, 2, "a.csv"), b = idmRecording(*map, 0.8, 0.9, 2, "b.csv");
  const FitReport r1 = fitModel({{map, a}, {map, b}}, o);
  const FitReport r2 = fitModel({{map, a}, {map, b}}, o);
  EXPECT_EQ(toJson(r1.config), toJson(r2.config));
  EXPECT_EQ(fitReportJson(r1), fitReportJson(r2));
}

TEST(Fit, StandingVehiclesGiveTheStartRate) {
  // One vehicle stands for 10 s and then drives off: one start in 10 s standing.
  const auto map = std::make_shared<const Map>(loadBuiltinMap("intersection4"));
  std::vector<LaneIndex> lanes;
  for (LaneId id : {41, 142, 22}) lanes.push_back(*map->find(id));
  const Route route = makeRoute(*map, lanes);
  std::ostringstream csv;
  csv << "track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n";
  double s = 20.0, v = 0.0;
  for (int f = 1; f <= 200; ++f) {
    const Vec2 p = route.path.pointAt(s);
    const double h = route.path.headingAt(s);
    csv << "1," << f << "," << 100 * f << ",car," << p.x() << "," << p.y() << "," << v * std::cos(h) << "," << v * std::sin(h)
        << "," << h << ",4.5,1.8\n";
    if (f > 100) {
      s += v * 0.1 + 0.5 * 1.0 * 0.01;
      v += 0.1;
    }
  }
  std::istringstream in(csv.str());
  const FitReport r = fitModel({{map, parseTrackCsv(in, "standing.csv")}}, quickOptions());
  EXPECT_NEAR(r.config.standing_start_rate_per_s, 1.0 / 10.0, 0.02);
}

TEST(Fit, AReplayGridTakesTheValueWhoseReplaysPredictBest) {
  // Drivers cruise at 0.8 x the limit. The action stage gets one evaluation, so the desired speed
  // factor stays at the start's 1 and the sampling offset at its range's guess, 1 sigma_a
  // (0.75 m/s^2 after the fit). The model's mean action sits that offset below the free-road law,
  // so it cruises where a_d (1 - (v / v0)^4) = 0.75 m/s^2: v = 0.707 v0, and the factor that
  // predicts 0.8 x the limit is 0.8 / 0.707 = 1.13, not the drivers' 0.8.
  const auto map = std::make_shared<const Map>(loadBuiltinMap("intersection4"));
  FitOptions o = quickOptions();
  o.max_evaluations = 1;
  o.start.action.desired_speed_factor = 1.0;
  o.start.action.idm_accel_mps2 = 1.0;
  o.start.particles = 200;
  o.start.threads = 1;
  o.filter_duration_s = 0.0;
  o.replay_grids = {{"/action/desired_speed_factor", {2.0, 0.8, 1.0, 2.0, 1.13}}};
  const FitReport r = fitModel({{map, idmRecording(*map, 1.0, 0.8, 3, "cruising.csv", true)}}, o);
  ASSERT_EQ(r.grid.size(), 4u);  // the current value (1) first, then 2, 0.8 and 1.13, each once
  EXPECT_TRUE(r.grid[0].current);
  EXPECT_EQ(r.grid[0].value, 1.0);
  EXPECT_EQ(r.grid[1].value, 2.0);
  EXPECT_EQ(r.grid[2].value, 0.8);
  EXPECT_EQ(r.grid[3].value, 1.13);
  for (const GridScore& g : r.grid) {
    EXPECT_EQ(g.key, "/action/desired_speed_factor");
    EXPECT_GT(g.predictions_3s, 30u);  // three vehicles, once a second
  }
  EXPECT_LT(r.grid[3].ml_fde_3s, 0.2);
  for (std::size_t k = 0; k < 3; ++k) EXPECT_GT(r.grid[k].ml_fde_3s, 2.0 * r.grid[3].ml_fde_3s) << r.grid[k].value;
  EXPECT_EQ(r.config.action.desired_speed_factor, 1.13);
  const auto stage = std::find_if(r.stages.begin(), r.stages.end(), [](const FitStage& s) { return s.name == "replay grid"; });
  ASSERT_NE(stage, r.stages.end());
  ASSERT_EQ(stage->parameters.size(), 1u);
  EXPECT_EQ(stage->parameters[0].before, 1.0);
  EXPECT_EQ(stage->parameters[0].value, 1.13);
  EXPECT_NE(fitReportText(r).find("replay grid /action/desired_speed_factor"), std::string::npos);
  EXPECT_NE(fitReportJson(r).find("\"current\": true"), std::string::npos);  // only grid rows have it
}

TEST(Fit, AReplayGridOnAKeyThatIsNoRealNumberIsAClearError) {
  const auto map = std::make_shared<const Map>(loadBuiltinMap("intersection4"));
  const FitFile file{map, idmRecording(*map, 1.0, 0.8, 1, "one.csv")};
  for (const std::string key : {"/action/no_such_key", "/particles", "/maneuvers", "action/dt_s", "/action/dt_s/x"}) {
    FitOptions o = quickOptions();
    o.replay_grids = {{key, {1.0}}};
    try {
      (void)fitModel({file}, o);
      ADD_FAILURE() << key << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
  // A value the configuration or the replays do not allow fails before any stage: a negative
  // sigma, a step that the horizons are no multiple of; and the tempering's own key.
  for (const ReplayGrid& g : std::vector<ReplayGrid>{{"/action/sigma_accel_mps2", {-1.0}}, {"/action/dt_s", {0.3}}}) {
    FitOptions o = quickOptions();
    o.replay_grids = {g};
    EXPECT_THROW((void)fitModel({file}, o), InputError) << g.key;
  }
  FitOptions o = quickOptions();
  o.likelihood_powers = {1.0, 0.1};
  o.replay_grids = {{"/likelihood_power", {0.5}}};
  EXPECT_THROW((void)fitModel({file}, o), InputError);
  EXPECT_EQ(fit_detail::configValue(preset("fitted"), "/action/idm_time_headway_s"), preset("fitted").action.idm_time_headway_s);
  EXPECT_EQ(fit_detail::withConfigValue(preset("fitted"), "/action/idm_time_headway_s", 1.5).action.idm_time_headway_s, 1.5);
}

TEST(Fit, TooFewSamplesIsAClearError) {
  const auto map = std::make_shared<const Map>(loadBuiltinMap("intersection4"));
  std::istringstream in("track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n"
                        "1,1,100,car,500,500,1,0,0,4.5,1.8\n1,2,200,car,500.1,500,1,0,0,4.5,1.8\n");
  try {
    fitModel({{map, parseTrackCsv(in, "offmap.csv")}}, quickOptions());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("usable vehicle steps"), std::string::npos);
  }
}

namespace {

// Two "processes" (threads) that exchange their rows the way MPI's allgather does: every call of
// combine waits for the other, then both sum all rows in file order.
class TwoProcessExchange {
 public:
  std::vector<double> combine(int who, const std::vector<double>& rows, std::size_t width) {
    std::unique_lock<std::mutex> lock(m_);
    const std::size_t round = round_;
    rows_[static_cast<std::size_t>(who)] = rows;
    if (++arrived_ == 2) {
      std::vector<double> all = rows_[0];
      all.insert(all.end(), rows_[1].begin(), rows_[1].end());
      result_ = fit_detail::sumRowsInFileOrder(all, width);
      arrived_ = 0;
      ++round_;
      ++calls_;
      cv_.notify_all();
    } else {
      cv_.wait(lock, [&] { return round_ != round; });
    }
    return result_;
  }
  std::size_t calls() const { return calls_; }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  std::array<std::vector<double>, 2> rows_;
  std::vector<double> result_;
  std::size_t arrived_ = 0, round_ = 0, calls_ = 0;
};

}  // namespace

TEST(Fit, SpreadOverTwoProcessesItFitsWhatOneProcessFits) {
  const auto map = std::make_shared<const Map>(loadBuiltinMap("intersection4"));
  FitOptions o = quickOptions();
  o.max_evaluations = 120;
  o.likelihood_powers = {1.0, 0.1};  // the tempering's replays are spread too
  o.filter_duration_s = 8.0;
  o.start.particles = 100;
  o.start.threads = 1;
  const std::vector<TrackFile> t{idmRecording(*map, 1.0, 1.1, 2, "a.csv"), idmRecording(*map, 0.8, 0.9, 3, "b.csv"),
                                 idmRecording(*map, 1.3, 0.7, 1, "c.csv")};
  const FitReport one = fitModel({{map, t[0]}, {map, t[1]}, {map, t[2]}}, o);

  TwoProcessExchange exchange;
  std::array<FitReport, 2> part;
  const std::array<std::vector<std::size_t>, 2> own{std::vector<std::size_t>{1}, std::vector<std::size_t>{0, 2}};
  std::vector<std::thread> procs;
  for (int who = 0; who < 2; ++who)
    procs.emplace_back([&, who] {
      FitOptions po = o;
      po.file_indices = own[static_cast<std::size_t>(who)];
      po.combine = [&, who](const std::vector<double>& rows, std::size_t width) { return exchange.combine(who, rows, width); };
      std::vector<FitFile> files;
      for (const std::size_t i : po.file_indices) files.push_back({map, t[i]});
      part[static_cast<std::size_t>(who)] = fitModel(files, po);
    });
  for (std::thread& p : procs) p.join();
  EXPECT_GT(exchange.calls(), 50u);
  for (const FitReport& r : part) {
    EXPECT_EQ(toJson(r.config), toJson(one.config));
    EXPECT_EQ(r.samples, one.samples);
    ASSERT_EQ(r.stages.size(), one.stages.size());
    for (std::size_t s = 0; s < one.stages.size(); ++s) {
      EXPECT_EQ(r.stages[s].loglik_after, one.stages[s].loglik_after) << one.stages[s].name;
      EXPECT_EQ(r.stages[s].evaluations, one.stages[s].evaluations) << one.stages[s].name;
    }
    ASSERT_EQ(r.powers.size(), one.powers.size());
    for (std::size_t g = 0; g < one.powers.size(); ++g) {
      EXPECT_EQ(r.powers[g].ml_fde_1s, one.powers[g].ml_fde_1s);
      EXPECT_GT(r.powers[g].ml_fde_1s, 0.0);
    }
    FitReport same_files = r;
    same_files.files = one.files;  // each process lists its own files
    EXPECT_EQ(fitReportJson(same_files), fitReportJson(one));
  }
}

TEST(Fit, RowsAreSummedInFileOrder) {
  // Rows of files 2, 0, 1 (two values each): summed as file 0, then 1, then 2.
  const std::vector<double> rows{2, 1.0, 1.0, 0, 1e16, 2.0, 1, -1e16, 3.0};
  const std::vector<double> s = fit_detail::sumRowsInFileOrder(rows, 2);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0], 1.0);  // (1e16 - 1e16) + 1; in row order (1 + 1e16) - 1e16 would be 0
  EXPECT_EQ(s[1], 6.0);
  EXPECT_THROW(fit_detail::sumRowsInFileOrder({1.0, 2.0}, 2), Error);
}
