#pragma once
// Recorded tracks: the INTERACTION dataset's track CSV files (vehicles; pedestrian/bicycle files and
// rows are read, counted and set aside), and the sidecar JSON of a simulated scene with the true
// routes of its vehicles.
#include "interplay/filter/scene_filter.hpp"
#include "interplay/map/map.hpp"
#include "interplay/predict/prediction.hpp"

#include <cstddef>
#include <cstdint>
#include <istream>
#include <map>
#include <string>
#include <vector>

namespace interplay {

/// One recorded state of a track.
struct TrackPoint {
  std::int64_t frame_id = 0;
  std::int64_t timestamp_ms = 0;
  double x = 0.0, y = 0.0;    ///< centre of the box (m, map frame)
  double vx = 0.0, vy = 0.0;  ///< m/s
  double psi_rad = 0.0;       ///< heading, counter-clockwise from +x
  double t_s() const { return static_cast<double>(timestamp_ms) / 1000.0; }
  double speed() const;
};

/// One vehicle's track in a file (ids restart in every file).
struct Track {
  AgentId id = 0;
  std::string agent_type;  ///< "car", "truck", ...
  double length_m = 0.0, width_m = 0.0;
  std::vector<TrackPoint> points;  ///< sorted by frame
  std::size_t first_line = 0;      ///< line of the file where the track first appears
  double startS() const { return points.front().t_s(); }
  double endS() const { return points.back().t_s(); }
  /// The track as trajectory points (heading psi, speed |v|).
  std::vector<TrajectoryPoint> trajectory() const;
};

/// One track file, read.
struct TrackFile {
  std::string path;
  std::vector<Track> vehicles;          ///< ordered by id
  std::size_t vehicle_rows = 0;
  std::size_t pedestrian_tracks = 0;    ///< pedestrian/bicycle tracks, read and not used as agents
  std::size_t pedestrian_rows = 0;
  std::int64_t frame_period_ms = 100;   ///< 10 Hz
  std::int64_t first_frame = 0, last_frame = 0;  ///< over all rows (0 when there are none)
  std::size_t rows_out_of_order = 0;    ///< rows that came before an earlier frame of their track (sorted)
  std::size_t frame_gaps = 0;           ///< missing frames inside vehicle tracks
  std::size_t duplicate_rows = 0;       ///< exact copies of an earlier row (same track, frame, values), dropped
  std::size_t first_duplicate_line = 0; ///< line of the first one (0: none)
  std::vector<std::string> warnings;    ///< each names the file and, where it applies, the line
};

/// Reads an INTERACTION track CSV ("track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,
/// length,width"; columns found by name, extra columns ignored with a warning). A pedestrian file
/// ("track_id,...,vx,vy" without psi_rad/length/width, track ids like "P1") is read and counted.
/// Rows of agent_type "pedestrian/bicycle" (or "pedestrian", "bicycle") are counted, not used.
/// Rows need not be sorted (out-of-order rows are sorted and counted). Frame ids may start at 0 or
/// 1; timestamps must equal frame_id * period + a constant offset.
/// Throws InputError naming the file (and line and column) for: an empty file, a missing column,
/// a wrong field count, a non-numeric or non-finite field, a non-positive vehicle length or width,
/// the same (track, frame) twice with different values (an exact copy of a row is dropped, counted
/// in duplicate_rows and warned about), timestamps that do not match the frames, and a file with no rows.
/// A track's size is its first row's (later changes are warned about).
TrackFile readTrackCsv(const std::string& path);
/// The same from a stream; `name` stands for the file in messages.
TrackFile parseTrackCsv(std::istream& in, const std::string& name);

/// The first duration_s seconds of a file (from its first frame): later points are dropped, and
/// tracks left without points with them.
TrackFile sliceTracks(const TrackFile& file, double duration_s);

/// The points recorded between from_s and to_s (the recording's times, timestamp_ms / 1000, both
/// included; +-infinity: unbounded); tracks left without points are dropped, and first_frame and
/// last_frame are those of the points kept (0 when none are).
TrackFile windowTracks(const TrackFile& file, double from_s, double to_s);

/// True routes of simulated vehicles, by track id, from a sidecar JSON written by
/// writeSidecarJson (simulator.hpp): {"tracks": [{"track_id": 1, "route": [lane ids], ...}]}.
/// Throws InputError naming the file and the entry for a malformed file.
std::map<AgentId, std::vector<LaneId>> readSidecarRoutes(const std::string& path);

}  // namespace interplay
