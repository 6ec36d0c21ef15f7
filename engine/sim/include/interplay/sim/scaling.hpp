#pragma once
// Scaling studies: how the cost of a filter step and of a prediction grows with the number of
// agents K, particles N and threads, against the time step Delta T (0.2 s) on the machine at hand.
// Used by `interplay scale` and the benchmarks.

#include "interplay/filter/scene_filter.hpp"
#include "interplay/map/map.hpp"

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace interplay {

/// K vehicles on a map, each driving a fixed route at constant speed (they do not react to each
/// other: the scene is for measuring cost, not accuracy). Vehicles start on the approach lanes of
/// the junctions (lanes with several successors), nearest to the map's centre first, up to four
/// per lane spaced 20 m apart, so that small K still meet at one junction.
class ScaleScene {
 public:
  /// Throws InputError when the map has no room for K vehicles.
  ScaleScene(std::shared_ptr<const Map> map, std::size_t agents);
  /// Measurements of every vehicle at time t_s (>= 0).
  std::vector<Measurement> measurements(double t_s) const;
  std::size_t agents() const { return vehicles_.size(); }

 private:
  struct Vehicle {
    Route route;
    double s0 = 0.0, v = 0.0;
  };
  std::shared_ptr<const Map> map_;
  std::vector<Vehicle> vehicles_;
};

/// Options of a scaling study.
struct ScaleOptions {
  std::vector<std::size_t> agents{1, 2, 4, 8, 16, 32, 64};
  std::vector<std::size_t> particles{100, 1000, 10000, 100000};
  std::vector<unsigned> threads{1, 2};
  std::size_t steps = 10;           ///< S filter steps timed (after the initialising update)
  std::string map = "grid";         ///< built-in map name
  std::string preset = "paper";     ///< filter preset
  double horizon_s = 10.0;          ///< prediction horizon T
  std::size_t predictions = 3;      ///< predictions timed after the S steps (median and p90 over them)
  std::size_t max_combinations = 32;///< prediction pruning: the M most probable combinations
  double min_probability = 0.0;     ///< prediction pruning: combinations below this are dropped
  /// A configuration whose step (filter + prediction) is estimated above this is skipped and
  /// reported as such; 0 disables skipping. The estimate scales the same K's filter at the largest
  /// smaller N linearly in N (plus its prediction), else the same N at the largest smaller K
  /// linearly in K.
  double cap_ms = 4000.0;
  std::uint64_t seed = 1;
};

/// One configuration (K, N, threads) of a study.
struct ScaleResult {
  std::size_t agents = 0, particles = 0;
  unsigned threads = 1;
  bool skipped = false;
  std::string skip_reason;
  double filter_ms_median = 0.0, filter_ms_p90 = 0.0;
  /// Medians of the filter's own phases (FilterDiagnostics): hypotheses (routes, tables, maneuvers),
  /// propagate, weight, resample; `other` is the rest of the update (intentions and P(R, M)).
  double ms_hypotheses = 0.0, ms_propagate = 0.0, ms_weight = 0.0, ms_resample = 0.0, ms_other = 0.0;
  double predict_ms_median = 0.0, predict_ms_p90 = 0.0;
  double updates_per_s = 0.0;        ///< agent-particle updates per second of the filter step (K N / median)
  double ess_median = 0.0;           ///< effective sample size before resampling
  std::size_t combinations_total = 0;///< (R, M) combinations present in the particles
  std::size_t combinations_rolled = 0;///< of which rolled out (after pruning)
  double pruned_probability = 0.0;
  double related_mean = 0.0;         ///< mean related agents per route hypothesis (c in O(N K c))
  double speedup_filter = 0.0;       ///< filter median at 1 thread / at this count (0: not measured)
  double speedup_total = 0.0;        ///< the same for filter + prediction
  bool fits_budget = false;          ///< filter median + prediction median <= Delta T
  double wall_s = 0.0;
};

/// A whole study.
struct ScaleReport {
  ScaleOptions options;
  double dt_s = 0.2;
  unsigned hardware_threads = 0;
  double wall_s = 0.0;
  std::vector<ScaleResult> results;  ///< in order K, N, threads
};

/// Called before each configuration: index, total, and the configuration.
using ScaleProgress = std::function<void(std::size_t done, std::size_t total, const ScaleResult& next)>;

/// Runs one configuration (never skipped).
ScaleResult runScaleConfig(const ScaleOptions& options, std::size_t agents, std::size_t particles, unsigned threads);

/// Runs the study. Throws InputError for empty lists, zeros, or an unknown map or preset.
ScaleReport runScaleStudy(const ScaleOptions& options, const ScaleProgress& progress = {});

// A study spread over processes (`interplay scale` under mpirun, docs/cluster.md): every process
// runs whole configurations (runScaleConfig) and one puts the results together in the study's order.

/// One configuration of a study.
struct ScaleConfig {
  std::size_t agents = 0, particles = 0;
  unsigned threads = 1;
};
/// The configurations in the study's order (K, then N, then threads, each ascending). Throws
/// InputError as runScaleStudy does.
std::vector<ScaleConfig> scaleConfigurations(const ScaleOptions& options);
/// The study of `results` (one per configuration, in that order) with the speed-ups added, as
/// runScaleStudy reports it. Throws InputError when options.cap_ms > 0 (the cap skips by the timings
/// in order, which a spread study does not have) or when the results do not match the configurations.
ScaleReport assembleScaleReport(const ScaleOptions& options, std::vector<ScaleResult> results, double wall_s);
/// A result as bytes (CBOR, every double exact) and back; parseScaleResult throws InputError naming `what`.
std::string scaleResultBytes(const ScaleResult& result);
ScaleResult parseScaleResult(std::string_view bytes, const std::string& what);

/// JSON (one object: options, machine, results) and CSV (one header line, one line per result).
std::string toJson(const ScaleReport& report);
std::string toCsv(const ScaleReport& report);
/// A Markdown table of the results (for the README).
std::string toMarkdown(const ScaleReport& report);

}  // namespace interplay
