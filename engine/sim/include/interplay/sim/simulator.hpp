#pragma once
// A traffic simulator for synthetic scenes with known answers. Its drivers are deliberately NOT the
// engine's action model (that would make evaluations circular): each driver has its own simple
// car following (Gipps-style safe speed), curve speed, stop/yield behaviour and gap acceptance,
// with its own parameters and a little randomness per driver.

#include "interplay/filter/scene_filter.hpp"
#include "interplay/map/map.hpp"
#include "interplay/predict/prediction.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace interplay {

/// One simulated driver's character.
struct DriverParams {
  double desired_speed_mps = 12.0;
  double max_accel_mps2 = 1.8;
  double comfort_decel_mps2 = 2.5;     ///< positive number
  double lat_accel_max_mps2 = 2.5;
  double min_gap_m = 2.5;
  double reaction_time_s = 0.8;
  double critical_gap_s = 5.0;         ///< accepts crossing/merging ahead of a priority vehicle this far away in time
};

/// A scripted vehicle: its route (lane ids), where and when it starts, and its driver.
struct ScriptedVehicle {
  AgentId id = 0;
  std::vector<LaneId> route;
  double start_s_m = 0.0;              ///< arc length on the route at start
  double start_time_s = 0.0;
  double initial_speed_mps = 10.0;
  DriverParams driver;
  double length_m = 4.5, width_m = 1.8;
};

/// A whole scene.
struct SimScene {
  std::string name;
  std::string map = "intersection4";   ///< built-in map name
  std::vector<ScriptedVehicle> vehicles;
  double duration_s = 30.0;
  double dt_s = 0.1;                   ///< simulation and recording step (INTERACTION: 10 Hz)
  std::uint64_t seed = 1;              ///< driver randomness and measurement noise
  double driver_variation = 0.1;       ///< relative random variation of each driver's parameters
  /// V0's role in the paper's experiments (the vehicle whose intentions are plotted).
  AgentId subject = 0;
  std::string description;
};

/// The ground truth of one vehicle.
struct SimTrack {
  AgentId id = 0;
  std::vector<LaneId> route;                ///< the lanes it drives
  std::vector<TrajectoryPoint> points;      ///< every dt while it is in the scene
  std::vector<PassingOrder> passing_orders; ///< for every vehicle it shares a conflict area with
  double length_m = 4.5, width_m = 1.8;
};

/// The result of a simulation.
struct SimResult {
  SimScene scene;
  std::vector<SimTrack> tracks;
};

/// Runs the scene. Throws InputError for a route that is not a lane sequence of the map or a start
/// beyond the route.
SimResult simulate(const Map& map, const SimScene& scene);

/// Measurements of all vehicles present at time t (within dt/2 of a recorded point), with Gaussian
/// noise of the given standard deviations keyed by (seed, time, id) so that they are reproducible.
std::vector<Measurement> measurementsAt(const SimResult& result, double t_s, const StateSigma& noise);

/// Writes the tracks in the INTERACTION vehicle-track CSV layout
/// (track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width).
void writeInteractionCsv(const SimResult& result, const std::string& path);

/// Writes the sidecar JSON: per track its true route (lane ids) and passing orders.
void writeSidecarJson(const SimResult& result, const std::string& path);

}  // namespace interplay
