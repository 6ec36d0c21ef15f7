#pragma once
// The paper's scenes, scripted for the simulator: scene 1, 1b and 2 of the paper on the built-in
// 4-way intersection, and a T-junction and a roundabout scene.

#include "interplay/sim/simulator.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace interplay {

/// Names of the scripted paper scenes: "scene1", "scene1b", "scene2", "tjunction", "roundabout".
std::vector<std::string> paperSceneNames();

/// A scripted scene with a seed. Throws InputError for an unknown name.
SimScene paperScene(const std::string& name, std::uint64_t seed);

}  // namespace interplay
