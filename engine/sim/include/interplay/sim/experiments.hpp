#pragma once
// The paper's experiments on simulated scenes: run a model over a scene's measurements, record the
// subject's route probabilities, route KL divergence and weighted prediction error, and aggregate
// over seeds (the machinery behind `interplay reproduce` and `interplay demo`).

#include "interplay/filter/config.hpp"
#include "interplay/sim/simulator.hpp"

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace interplay {

/// The models compared: "interactive", "map-based", "interactive-no-maneuvers", "lane-cv", "ctrv",
/// "cv".
std::vector<std::string> experimentModelNames();

/// Settings of one experiment run.
struct ExperimentOptions {
  FilterConfig filter;                       ///< for the scene models (interactions/maneuvers set per model)
  StateSigma sensor_noise{0.2, 0.2, 0.02, 0.2};  ///< noise added to the simulated measurements
  std::vector<int> horizons_s{1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  double prediction_period_s = 1.0;          ///< predictions every this many seconds
};

/// What one model did on one simulated scene, for its subject vehicle.
struct ExperimentRun {
  std::string model;
  std::vector<double> times_s;                              ///< every filter update
  std::map<std::string, std::vector<double>> route_probability;  ///< by turn label; NaN where undefined
  std::vector<double> route_kl;                             ///< eq. 6 against the true route; NaN where undefined
  std::vector<int> route_count;                             ///< the subject's route hypotheses (0: none)
  std::map<int, std::vector<double>> weighted_error_m;      ///< eq. 8 per horizon, one entry per prediction
  double ms_total = 0.0;                                    ///< run time of the model
};

/// The turn label of a route at a junction: "left", "right" or "straight" (heading change beyond
/// ±30° along the route's lanes after its first lane).
std::string turnLabel(const Map& map, const std::vector<LaneId>& route_lanes);

/// Runs one model over the scene's measurements (every filter step) and predicts every
/// prediction_period_s. Throws InputError for an unknown model name.
ExperimentRun runExperiment(const Map& map, const SimResult& sim, const std::string& model,
                            const ExperimentOptions& options);

/// Mean and standard deviation per entry over runs (NaN entries are skipped; NaN when none).
struct Aggregate {
  std::vector<double> mean, std;
};
Aggregate aggregate(const std::vector<std::vector<double>>& series);

}  // namespace interplay

namespace interplay {

/// One of the paper's qualitative results, checked on one seed.
struct CriterionResult {
  std::string scene;
  std::string name;    ///< what is claimed
  bool passed = false;
  std::string detail;  ///< the numbers behind the verdict
};

/// The criteria for scene1, scene1b and scene2 (other scenes: none), from the runs of one
/// seed keyed by model name (missing models: the criteria that need them are not checked).
std::vector<CriterionResult> paperCriteria(const Map& map, const SimResult& sim,
                                           const std::map<std::string, ExperimentRun>& runs);

}  // namespace interplay
