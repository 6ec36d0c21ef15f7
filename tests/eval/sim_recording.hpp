#pragma once
// A simulated scene written in the dataset's layout and read back, like a recording: what the
// eval suite replays (test_evaluation.cpp, test_view_data.cpp).

#include "interplay/eval/tracks.hpp"
#include "interplay/map/json_map.hpp"
#include "interplay/sim/paper_scenes.hpp"
#include "interplay/sim/simulator.hpp"

#include <unistd.h>

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace interplay::test {

struct SimFiles {
  TrackFile file;
  std::map<AgentId, std::vector<LaneId>> routes;
  std::shared_ptr<const Map> map;
};

inline SimFiles simulatedRecording(const std::string& scene, std::uint64_t seed) {
  SimFiles out;
  const SimScene sc = paperScene(scene, seed);
  out.map = std::make_shared<const Map>(loadBuiltinMap(sc.map));
  const SimResult sim = simulate(*out.map, sc);
  // One folder per process: ctest runs every test as a process of its own, two at a time, and two
  // tests that simulate the same scene must not write and remove each other's files.
  const auto dir = std::filesystem::temp_directory_path() /
                   ("interplay_eval_" + scene + "_" + std::to_string(seed) + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  writeInteractionCsv(sim, (dir / "vehicle_tracks_000.csv").string());
  writeSidecarJson(sim, (dir / "vehicle_tracks_000.json").string());
  out.file = readTrackCsv((dir / "vehicle_tracks_000.csv").string());
  out.routes = readSidecarRoutes((dir / "vehicle_tracks_000.json").string());
  std::filesystem::remove_all(dir);
  return out;
}

}  // namespace interplay::test
