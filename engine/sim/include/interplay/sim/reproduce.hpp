#pragma once
// `interplay reproduce`: every scripted scene, every model, N seeds; aggregated results as JSON
// (schema in docs/reproduce.md) and a Markdown summary like the paper's tables.

#include "interplay/sim/experiments.hpp"
#include "interplay/sim/paper_scenes.hpp"

#include <functional>
#include <string>
#include <vector>

namespace interplay {

/// What to run.
struct ReproduceOptions {
  std::vector<std::string> scenes = paperSceneNames();
  int seeds = 20;                 ///< seeds 1..N
  ExperimentOptions experiment;
  /// Called after every run with a line of text and the fraction done (for a progress bar).
  std::function<void(const std::string&, double)> progress;
};

/// The models run on a scene: interactive, map-based, CTRV, CV, and for scene1b also
/// interactive without maneuver distinction.
std::vector<std::string> modelsForScene(const std::string& scene);

/// What came out.
struct ReproduceResult {
  std::string json;                       ///< reproduce.json
  std::string summary_md;                 ///< summary.md
  std::vector<CriterionResult> criteria;  ///< every criterion on every seed
  double seconds = 0.0;                   ///< wall time of the whole run
};

/// Runs everything. Throws InputError for an unknown scene or seeds < 1.
ReproduceResult reproduce(const ReproduceOptions& options);

}  // namespace interplay
