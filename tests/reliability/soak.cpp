// interplay_soak: long runs (docs/reliability.md, "Long runs"). Replays every shared recording
// back to back, one Engine per file, then a synthetic scene on the built-in intersection4 with
// vehicles entering and leaving all the time; predicts every second; fails on any non-finite
// number in the intentions or predictions, and when the resident memory (RSS) grows over the run
// beyond the slack given below. ctest runs a short form (label `soak`); tools/soak.sh the long one.
#include "interplay/engine.hpp"
#include "interplay/error.hpp"
#include "interplay/eval/tracks.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/map/map_io.hpp"
#include "interplay/sim/simulator.hpp"
#include "support/test_support.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace interplay {
namespace {

struct Options {
  double recording_s = 0.0;    // per file; 0 = the whole file
  double synthetic_s = 3600.0;
  std::size_t particles = 300;
  double slack_mb = 16.0;      // RSS growth allowed (beyond 10 % of the reference for the recordings)
};

// Resident and peak resident memory of this process (MB), from /proc/self/status.
struct Memory {
  double rss_mb = 0.0, peak_mb = 0.0;
};
Memory memory() {
  Memory m;
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    double kb = 0.0;
    if (key == "VmRSS:" && in >> kb) m.rss_mb = kb / 1024.0;
    else if (key == "VmHWM:" && in >> kb) m.peak_mb = kb / 1024.0;
    in.ignore(1 << 20, '\n');
  }
  return m;
}

struct Counts {
  std::size_t updates = 0, predictions = 0, points = 0;
};

void requireFinite(bool ok, const std::string& where, const std::string& what) {
  if (!ok) throw std::runtime_error("soak: " + where + ": non-finite " + what);
}

// One update and, every whole second, one prediction; every number checked.
void step(Engine& e, double t, const std::vector<Measurement>& z, bool predict, const std::string& where, Counts& c) {
  e.update(t, z);
  ++c.updates;
  const std::string at = where + " at t = " + std::to_string(t) + " s";
  for (const AgentIntention& it : e.intentions()) {
    requireFinite(std::isfinite(it.mean_x) && std::isfinite(it.mean_y) && std::isfinite(it.mean_theta) && std::isfinite(it.mean_v),
                  at, "mean state of agent " + std::to_string(it.id));
    for (const RouteBelief& r : it.routes) requireFinite(std::isfinite(r.probability), at, "route probability");
  }
  requireFinite(std::isfinite(e.diagnostics().ess), at, "ESS");
  if (!predict) return;
  PredictOptions po;
  po.horizon_s = 3.0;
  po.max_combinations = 8;
  const ScenePrediction p = e.predict(po);
  ++c.predictions;
  for (const AgentPrediction& a : p.agents)
    for (const AgentMode& m : a.modes) {
      requireFinite(std::isfinite(m.probability), at, "mode probability of agent " + std::to_string(a.id));
      for (std::size_t k = 0; k < m.points.size(); ++k) {
        const TrajectoryPoint& q = m.points[k];
        requireFinite(std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.theta) && std::isfinite(q.v) &&
                          std::isfinite(m.sigma_m[k]),
                      at, "predicted point of agent " + std::to_string(a.id));
        ++c.points;
      }
    }
}

EngineOptions engineOptions(const Options& o) {
  EngineOptions e;
  e.config_json = R"({"preset": "fitted", "particles": )" + std::to_string(o.particles) + "}";
  e.threads = 1;
  return e;
}

std::string mapFor(const std::filesystem::path& track_dir) {
  const std::string place = track_dir.filename().string();
  for (const char* kind : {"original", "lanelet2_written"}) {
    const std::string m = test::sharedData(std::string("interaction/maps/") + kind + "/" + place + ".osm");
    if (std::filesystem::exists(m)) return m;
  }
  throw std::runtime_error("soak: no map for the recordings in " + track_dir.string());
}

// Every shared recording, back to back, one Engine per file. Returns the RSS after each file.
std::vector<double> replayRecordings(const Options& o, Counts& c) {
  std::vector<std::filesystem::path> files;
  const auto root = test::sharedDataDir() / "interaction" / "tracks";
  for (const auto& dir : std::filesystem::directory_iterator(root))
    if (dir.is_directory())
      for (const auto& f : std::filesystem::directory_iterator(dir.path()))
        if (f.path().extension() == ".csv") files.push_back(f.path());
  std::sort(files.begin(), files.end());
  std::vector<double> rss;
  std::map<std::string, std::shared_ptr<const Map>> maps;  // every map loaded first: not part of the growth
  for (const auto& path : files) {
    auto& map = maps[mapFor(path.parent_path())];
    if (!map) map = std::make_shared<const Map>(loadMap(mapFor(path.parent_path())));
  }
  for (const auto& path : files) {
    const auto& map = maps.at(mapFor(path.parent_path()));
    TrackFile file = readTrackCsv(path.string());
    if (o.recording_s > 0.0) file = sliceTracks(file, o.recording_s);
    std::map<std::int64_t, std::vector<Measurement>> at;
    for (const Track& t : file.vehicles)
      for (const TrackPoint& p : t.points) at[p.timestamp_ms].push_back({t.id, p.x, p.y, p.psi_rad, p.speed(), t.length_m, t.width_m});
    Counts fc;
    {
      Engine e(map, engineOptions(o));
      const std::int64_t first = at.begin()->first;
      for (const auto& [t_ms, z] : at) {
        if ((t_ms - first) % 200 != 0) continue;
        step(e, static_cast<double>(t_ms) / 1000.0, z, (t_ms - first) % 1000 == 0, path.string(), fc);
      }
    }
    c.updates += fc.updates;
    c.predictions += fc.predictions;
    c.points += fc.points;
    const Memory m = memory();
    rss.push_back(m.rss_mb);
    std::printf("soak: %s: %zu updates, %zu predictions, RSS %.1f MB (peak %.1f MB)\n",
                std::filesystem::relative(path, test::sharedDataDir()).string().c_str(), fc.updates, fc.predictions, m.rss_mb,
                m.peak_mb);
    std::fflush(stdout);
  }
  return rss;
}

// The synthetic scene: a vehicle every 3 s, from the entry lanes in turn, on routes through the
// junction chosen in turn, each with its own desired speed; each leaves at the end of its route.
SimScene syntheticScene(const Map& map, double duration_s) {
  SimScene sc;
  sc.name = "soak";
  sc.map = "intersection4";
  sc.duration_s = duration_s;
  sc.seed = 11;
  const std::vector<LaneIndex> entries = map.entryLanes();
  if (entries.empty()) throw std::runtime_error("soak: the map has no entry lanes");
  const auto n = static_cast<std::size_t>(duration_s / 3.0);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    ScriptedVehicle v;
    v.id = static_cast<AgentId>(k + 1);
    LaneIndex l = entries[k % entries.size()];
    v.route.push_back(map.lane(l).id);
    for (std::size_t hop = 0; hop < 6 && !map.lane(l).successors.empty(); ++hop) {
      const auto& succ = map.lane(l).successors;
      l = succ[(k / entries.size() + hop) % succ.size()];
      v.route.push_back(map.lane(l).id);
    }
    v.start_time_s = 3.0 * static_cast<double>(k);
    v.initial_speed_mps = 7.0 + static_cast<double>(k % 5);
    v.driver.desired_speed_mps = v.initial_speed_mps;
    sc.vehicles.push_back(std::move(v));
  }
  return sc;
}

// Returns the RSS every 60 simulated seconds.
std::vector<double> replaySynthetic(const Options& o, Counts& c) {
  auto map = std::make_shared<const Map>(loadBuiltinMap("intersection4"));
  const SimResult sim = simulate(*map, syntheticScene(*map, o.synthetic_s));
  Engine e(map, engineOptions(o));
  std::vector<double> rss;
  const StateSigma noise{0.1, 0.1, 0.02, 0.1};
  std::size_t most = 0;
  for (std::int64_t t_ms = 0; t_ms <= static_cast<std::int64_t>(o.synthetic_s * 1000.0); t_ms += 200) {
    const double t = static_cast<double>(t_ms) / 1000.0;
    const std::vector<Measurement> z = measurementsAt(sim, t, noise);
    most = std::max(most, z.size());
    step(e, t, z, t_ms % 1000 == 0, "synthetic", c);
    if (t_ms % 60000 == 0) {
      const Memory m = memory();
      rss.push_back(m.rss_mb);
      if (t_ms % std::max<std::int64_t>(60000, static_cast<std::int64_t>(o.synthetic_s / 6.0 / 60.0) * 60000) == 0)
        std::printf("soak: synthetic t = %.0f s: %zu vehicles now, %zu tracked, RSS %.1f MB (peak %.1f MB)\n", t, z.size(),
                    e.intentions().size(), m.rss_mb, m.peak_mb);
      std::fflush(stdout);
    }
  }
  std::printf("soak: synthetic: %zu vehicles in %.0f s, at most %zu at once\n", sim.tracks.size(), o.synthetic_s, most);
  return rss;
}

// Flat: no sample after the reference is more than `relative` of it + slack above it.
void requireFlat(const std::vector<double>& rss, std::size_t reference, double relative, const Options& o, const char* what) {
  if (rss.size() <= reference) return;
  const double ref = rss[reference], limit = (1.0 + relative) * ref + o.slack_mb;
  const double last = rss.back(), top = *std::max_element(rss.begin() + static_cast<std::ptrdiff_t>(reference), rss.end());
  std::printf("soak: %s: RSS %.1f MB at the reference, %.1f MB at the end, at most %.1f MB (limit %.1f MB)\n", what, ref, last,
              top, limit);
  if (top > limit) throw std::runtime_error(std::string("soak: ") + what + ": RSS grew from " + std::to_string(ref) + " MB to " +
                                            std::to_string(top) + " MB");
}

double number(const char* flag, const char* text) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0' || !std::isfinite(v) || v < 0.0)
    throw std::runtime_error(std::string("soak: ") + flag + " needs a non-negative number, got '" + text + "'");
  return v;
}

}  // namespace
}  // namespace interplay

int main(int argc, char** argv) {
  using namespace interplay;
  try {
    Options o;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if ((a == "--recording-seconds" || a == "--synthetic-seconds" || a == "--particles") && i + 1 < argc) {
        const double v = number(argv[i], argv[i + 1]);
        ++i;
        if (a == "--recording-seconds") o.recording_s = v;
        else if (a == "--synthetic-seconds") o.synthetic_s = v;
        else o.particles = static_cast<std::size_t>(v);
      } else {
        std::fprintf(stderr,
                     "usage: interplay_soak [--recording-seconds S (per file; 0 = whole files, the default)] "
                     "[--synthetic-seconds S (default 3600)] [--particles N (default 300)]\n");
        return 2;
      }
    }
    const auto t0 = std::chrono::steady_clock::now();
    Counts c;
    if (test::haveSharedData()) {
      // Each file has its own Engine, and busier files need more: the RSS after any file must stay
      // within the slack of the largest after the files of the first half.
      const std::vector<double> rss = replayRecordings(o, c);
      const auto half = static_cast<std::ptrdiff_t>(rss.size() / 2);
      if (half > 0) {
        std::vector<double> checked{*std::max_element(rss.begin(), rss.begin() + half)};
        checked.insert(checked.end(), rss.begin() + half, rss.end());
        requireFlat(checked, 0, 0.1, o, "recordings (the largest of the first half is the reference)");
      }
    } else {
      std::printf("soak: shared data not found at %s: the recordings are skipped (set INTERPLAY_SHARED_DATA)\n",
                  test::sharedDataDir().string().c_str());
    }
    if (o.synthetic_s > 0.0) {
      const std::vector<double> rss = replaySynthetic(o, c);
      // One Engine all along, and the simulated hour is in memory from the start: slack only.
      requireFlat(rss, std::min<std::size_t>(rss.size() - 1, std::max<std::size_t>(1, rss.size() / 10)), 0.0, o, "synthetic");
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("soak: ok: %zu updates, %zu predictions, %zu predicted points, no NaN; %.0f s, peak RSS %.1f MB\n", c.updates,
                c.predictions, c.points, s, memory().peak_mb);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
}
