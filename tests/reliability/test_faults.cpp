// Faults in the measurements of a real recording: 20 s of DR_USA_Intersection_EP0's
// vehicle_tracks_000 (about 8 vehicles at once) replayed through an Engine (the `fitted` preset, as
// `interplay eval`, with N = 150), once clean and once with each fault injected. Nothing may
// crash, the recovery must be counted and named in the diagnostics, and the ML-FDE at 2 s of the
// vehicles the fault does not touch must stay within a bound of the clean run's
// (kUntouchedBound_m below says which and why).
#include "interplay/engine.hpp"
#include "interplay/error.hpp"
#include "interplay/eval/metrics.hpp"
#include "interplay/eval/tracks.hpp"
#include "interplay/map/map_io.hpp"
#include "support/test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace interplay {
namespace {

constexpr const char* kRecording = "interaction/tracks/DR_USA_Intersection_EP0/vehicle_tracks_000.csv";
constexpr const char* kMapFile = "interaction/maps/original/DR_USA_Intersection_EP0.osm";
constexpr std::int64_t kFrom_ms = 40000, kTo_ms = 60000;  // the window (frames 400..600)
constexpr AgentId kSubject = 14;                          // tracked over the whole window
constexpr double kHorizon_s = 2.0;
// The joint filter resamples all agents together, so a fault on one vehicle changes the random
// path of every other one: the untouched vehicles' errors then differ from the clean run about as
// much as a run with another seed does. Measured here (seed 5 against seeds 6..9, the test below):
// the mean ML-FDE@2s of the window's samples moves by up to 0.095 m on a clean mean of 1.0 m. The
// bound is about 2.5 times that: a fault that really degraded the other vehicles (their particles
// re-drawn, a weight collapse) moves it by more.
constexpr double kUntouchedBound_m = 0.25;

struct Frame {
  std::int64_t t_ms = 0;
  std::vector<Measurement> z;
};

struct Recording {
  std::shared_ptr<const Map> map;
  TrackFile file;
  std::vector<Frame> frames;  // every 200 ms (the filter's step) of the window
  std::map<AgentId, std::vector<TrajectoryPoint>> truth;
  std::map<AgentId, double> start_s;
};

std::vector<Frame> framesOf(const TrackFile& file) {
  std::map<std::int64_t, std::vector<Measurement>> at;
  for (const Track& t : file.vehicles)
    for (const TrackPoint& p : t.points)
      if (p.timestamp_ms >= kFrom_ms && p.timestamp_ms <= kTo_ms && (p.timestamp_ms - kFrom_ms) % 200 == 0)
        at[p.timestamp_ms].push_back({t.id, p.x, p.y, p.psi_rad, p.speed(), t.length_m, t.width_m});
  std::vector<Frame> out;
  for (auto& [t, z] : at) out.push_back({t, std::move(z)});
  return out;
}

const Recording& recording() {
  static const Recording r = [] {
    Recording rec;
    rec.map = std::make_shared<const Map>(loadMap(test::sharedData(kMapFile)));
    rec.file = readTrackCsv(test::sharedData(kRecording));
    rec.frames = framesOf(rec.file);
    for (const Track& t : rec.file.vehicles) {
      rec.truth[t.id] = t.trajectory();
      rec.start_s[t.id] = t.startS();
    }
    return rec;
  }();
  return r;
}

struct Replay {
  std::map<std::pair<AgentId, std::int64_t>, double> fde;  // (agent, sample time ms) -> ML-FDE@2s
  FilterDiagnostics last;
  std::vector<std::string> notes;  // every update's
  std::size_t updates = 0;
};

Replay replay(const std::vector<Frame>& frames, std::uint64_t seed = 5) {
  const Recording& rec = recording();
  EngineOptions o;
  o.config_json = R"({"preset": "fitted", "particles": 150, "seed": )" + std::to_string(seed) + "}";
  o.threads = 1;
  Engine e(rec.map, o);
  Replay run;
  PredictOptions po;
  po.horizon_s = kHorizon_s;
  po.max_combinations = 8;
  for (const Frame& f : frames) {
    const double t = static_cast<double>(f.t_ms) / 1000.0;
    e.update(t, f.z);
    ++run.updates;
    const FilterDiagnostics d = e.diagnostics();
    run.notes.insert(run.notes.end(), d.notes.begin(), d.notes.end());
    for (const AgentIntention& it : e.intentions())
      EXPECT_TRUE(std::isfinite(it.mean_x) && std::isfinite(it.mean_y) && std::isfinite(it.mean_v)) << it.id << " at " << t;
    if ((f.t_ms - kFrom_ms) % 1000 != 0) continue;
    const ScenePrediction p = e.predict(po);
    for (const Measurement& m : f.z) {
      if (t - rec.start_s.at(m.id) < 1.0 - 1e-9) continue;
      const AgentPrediction* a = p.agent(m.id);
      if (a == nullptr) continue;
      if (const auto fde = mlFde(*a, rec.truth.at(m.id), t, kHorizon_s)) {
        EXPECT_TRUE(std::isfinite(*fde));
        run.fde[{m.id, f.t_ms}] = *fde;
      }
    }
  }
  run.last = e.diagnostics();
  return run;
}

const Replay& cleanRun() {
  static const Replay r = replay(recording().frames);
  return r;
}

std::size_t notesWith(const Replay& r, const std::string& part) {
  std::size_t n = 0;
  for (const std::string& s : r.notes) n += s.find(part) != std::string::npos ? 1 : 0;
  return n;
}

// Mean ML-FDE over the samples both runs have that `keep` accepts: (clean, faulty, count).
struct Compared {
  double clean = 0.0, faulty = 0.0;
  std::size_t samples = 0;
};
Compared compare(const Replay& faulty, const std::function<bool(AgentId, std::int64_t)>& keep) {
  Compared c;
  for (const auto& [key, fde] : cleanRun().fde) {
    if (!keep(key.first, key.second)) continue;
    const auto it = faulty.fde.find(key);
    if (it == faulty.fde.end()) continue;
    c.clean += fde;
    c.faulty += it->second;
    ++c.samples;
  }
  if (c.samples > 0) {
    c.clean /= static_cast<double>(c.samples);
    c.faulty /= static_cast<double>(c.samples);
  }
  return c;
}

void expectWithinBound(const Compared& c, std::size_t min_samples, const char* fault) {
  EXPECT_GE(c.samples, min_samples) << fault;
  EXPECT_LE(std::abs(c.faulty - c.clean), kUntouchedBound_m) << fault << ": mean ML-FDE@2s " << c.faulty << " m against "
                                                              << c.clean << " m clean over " << c.samples << " samples";
  std::cout << "[fault] " << fault << ": untouched mean ML-FDE@2s " << c.faulty << " m (clean " << c.clean << " m, "
            << c.samples << " samples)\n";
}

bool untouchedBy(AgentId id, std::int64_t) { return id != kSubject; }

TEST(Faults, CleanRunIsReproducibleAndSeedToSeedChangeIsWithinTheBound) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  const Replay& clean = cleanRun();
  ASSERT_GT(clean.fde.size(), 60u);
  EXPECT_EQ(replay(recording().frames).fde, clean.fde);  // same seed, same result
  for (const std::uint64_t seed : {6, 7, 8, 9}) {
    const Replay other = replay(recording().frames, seed);
    const Compared c = compare(other, [](AgentId, std::int64_t) { return true; });
    EXPECT_LE(std::abs(c.faulty - c.clean), kUntouchedBound_m) << "seed " << seed << " moves the mean by " << c.faulty - c.clean;
    const Compared u = compare(other, untouchedBy);
    std::cout << "[fault] seed " << seed << " instead of 5: mean ML-FDE@2s " << c.faulty << " m (seed 5: " << c.clean << " m, "
              << c.samples << " samples); without track 14: " << u.faulty << " m (" << u.clean << " m)\n";
  }
}

// 10 % of the updates lost at random (fixed seed): the filter predicts through each gap.
TEST(Faults, DroppedFrames) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  std::vector<Frame> frames;
  std::mt19937_64 rng(16);
  std::set<std::int64_t> dropped;
  const auto& all = recording().frames;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (i > 0 && i + 1 < all.size() && rng() % 10 == 0) {
      dropped.insert(all[i].t_ms);
      continue;
    }
    frames.push_back(all[i]);
  }
  ASSERT_GE(dropped.size(), 5u);
  const Replay r = replay(frames);
  EXPECT_EQ(r.last.steps_without_update, dropped.size());
  EXPECT_GE(notesWith(r, "without an update"), 1u);
  // Every vehicle is touched: compare the sample times that were not dropped.
  expectWithinBound(compare(r, [](AgentId, std::int64_t) { return true; }), 60, "dropped frames");
}

// The subject vanishes for 3 s and comes back with the same id: it timed out (1 s) and is drawn
// anew from its first measurement back.
TEST(Faults, VehicleVanishesForThreeSecondsAndComesBack) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  std::vector<Frame> frames = recording().frames;
  for (Frame& f : frames)
    if (f.t_ms >= 45000 && f.t_ms < 48000) std::erase_if(f.z, [](const Measurement& m) { return m.id == kSubject; });
  const Replay r = replay(frames);
  EXPECT_EQ(r.last.tracks_resumed, 1u);
  EXPECT_EQ(notesWith(r, "agent 14: track resumed after 3.20 s without measurement"), 1u);
  EXPECT_EQ(notesWith(r, "agent 14 removed after"), 1u);
  expectWithinBound(compare(r, untouchedBy), 40, "vanish 3 s");
}

// The recording with the subject's measurement at t = 50 s changed; the replay must re-initialise
// the subject at least `reinits` times more than the clean run, and say so.
void expectReinitialisedAfter(const std::function<void(Measurement&)>& fault, std::size_t reinits, const char* name) {
  std::vector<Frame> frames = recording().frames;
  for (Frame& f : frames)
    if (f.t_ms == 50000)
      for (Measurement& m : f.z)
        if (m.id == kSubject) fault(m);
  const Replay r = replay(frames);
  EXPECT_GE(r.last.agent_reinitialisations, cleanRun().last.agent_reinitialisations + reinits) << name;
  EXPECT_GE(notesWith(r, "agent 14 re-initialised from its measurement"), notesWith(cleanRun(), "agent 14 re-initialised") + reinits)
      << name;
  expectWithinBound(compare(r, untouchedBy), 40, name);
}

// One measurement of the subject 50 m off: it is re-initialised there, and again when it is back.
TEST(Faults, FiftyMetreJumpInOneMeasurement) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  expectReinitialisedAfter([](Measurement& m) { m.x += 50.0; }, 2, "50 m jump");
}

// One measurement of the subject with its heading flipped by pi: re-initialised there.
TEST(Faults, HeadingFlippedByPi) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  expectReinitialisedAfter(
      [](Measurement& m) { m.theta = std::atan2(std::sin(m.theta + std::numbers::pi), std::cos(m.theta + std::numbers::pi)); }, 1,
      "heading flipped");
}

// No update at all for 5 s: the next one predicts through 24 steps; every vehicle has timed out
// and is drawn anew from its measurement (a resumed track when it was there before the gap).
TEST(Faults, FiveSecondGapForTheWholeScene) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  std::vector<Frame> frames = recording().frames;
  std::set<AgentId> before, after;
  for (const Frame& f : frames) {
    if (f.t_ms == 44000)
      for (const Measurement& m : f.z) before.insert(m.id);
    if (f.t_ms == 49000)
      for (const Measurement& m : f.z) after.insert(m.id);
  }
  std::size_t both = 0;
  for (AgentId id : after) both += before.contains(id) ? 1 : 0;
  ASSERT_GT(both, 2u);
  std::erase_if(frames, [](const Frame& f) { return f.t_ms > 44000 && f.t_ms < 49000; });
  const Replay r = replay(frames);
  EXPECT_EQ(r.last.steps_without_update, 24u);
  EXPECT_EQ(r.last.tracks_resumed, both);
  EXPECT_EQ(notesWith(r, "24 step(s) of 0.20 s without an update since t = 44.00 s"), 1u);
  // Every vehicle is touched; after 2 s back the errors are the clean run's again, within the bound.
  expectWithinBound(compare(r, [](AgentId, std::int64_t t_ms) { return t_ms >= 51000; }), 30, "5 s gap");
}

// Duplicated rows: in the file they are dropped by the reader; in an update they are dropped by
// the Engine. Either way the run is exactly the clean one.
TEST(Faults, DuplicateRows) {
  INTERPLAY_REQUIRE_SHARED_DATA();
  std::ifstream in(test::sharedData(kRecording));
  std::string header, line;
  std::getline(in, header);
  std::ostringstream text;
  text << header << '\n';
  std::size_t rows = 0, copies = 0;
  while (std::getline(in, line)) {
    text << line << '\n';
    if (++rows % 20 == 0) {
      text << line << '\n';
      ++copies;
    }
  }
  std::istringstream doubled(text.str());
  const TrackFile f = parseTrackCsv(doubled, "doubled.csv");
  EXPECT_EQ(f.duplicate_rows, copies);
  ASSERT_EQ(f.vehicles.size(), recording().file.vehicles.size());
  for (std::size_t v = 0; v < f.vehicles.size(); ++v) EXPECT_EQ(f.vehicles[v].points.size(), recording().file.vehicles[v].points.size());
  EXPECT_EQ(replay(framesOf(f)).fde, cleanRun().fde);

  std::vector<Frame> frames = recording().frames;
  std::size_t doubled_updates = 0;
  for (Frame& fr : frames)
    if (!fr.z.empty() && (fr.t_ms / 200) % 5 == 0) {
      fr.z.push_back(fr.z.front());
      ++doubled_updates;
    }
  const Replay r = replay(frames);
  EXPECT_EQ(r.last.duplicates_dropped, doubled_updates);
  EXPECT_EQ(notesWith(r, "duplicate measurement dropped"), doubled_updates);
  EXPECT_EQ(r.fde, cleanRun().fde);
  // Two different measurements of one id stay an error naming it, and change nothing.
  EngineOptions o;
  o.config_json = R"({"preset": "fitted", "particles": 50})";
  Engine e(recording().map, o);
  std::vector<Measurement> z = recording().frames.front().z;
  z.push_back(z.front());
  z.back().x += 1.0;
  try {
    e.update(40.0, z);
    ADD_FAILURE() << "two different measurements of one id were accepted";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("measured twice in one update"), std::string::npos) << err.what();
  }
  EXPECT_THROW((void)e.time(), InputError);  // still no update
}

}  // namespace
}  // namespace interplay
