#include "interplay/predict/trajectory.hpp"

#include <algorithm>
#include <cmath>

namespace interplay {

std::optional<TimeBracket> bracketAt(std::span<const TrajectoryPoint> trajectory, double t_s) {
  if (trajectory.empty() || !std::isfinite(t_s)) return std::nullopt;
  const double first = trajectory.front().t_s;
  const double last = trajectory.back().t_s;
  if (t_s < first - kTrajectoryTimeTolerance_s || t_s > last + kTrajectoryTimeTolerance_s) return std::nullopt;
  const std::size_t n = trajectory.size();
  if (t_s <= first) return TimeBracket{0, 0, 0.0};
  if (t_s >= last) return TimeBracket{n - 1, n - 1, 0.0};
  // first < t < last, so the first sample later than t exists and is not the first one; hence
  // t_i <= t < t_j and the span is positive even with duplicated time stamps.
  const auto later = std::upper_bound(trajectory.begin(), trajectory.end(), t_s,
                                      [](double t, const TrajectoryPoint& p) { return t < p.t_s; });
  const auto j = static_cast<std::size_t>(later - trajectory.begin());
  const std::size_t i = j - 1;
  const double span = trajectory[j].t_s - trajectory[i].t_s;
  return TimeBracket{i, j, (t_s - trajectory[i].t_s) / span};
}

Vec2 positionOf(std::span<const TrajectoryPoint> trajectory, const TimeBracket& b) {
  const TrajectoryPoint& p = trajectory[b.i];
  const TrajectoryPoint& q = trajectory[b.j];
  return Vec2((1.0 - b.f) * p.x + b.f * q.x, (1.0 - b.f) * p.y + b.f * q.y);
}

std::optional<Vec2> positionAt(std::span<const TrajectoryPoint> trajectory, double t_s) {
  const auto b = bracketAt(trajectory, t_s);
  if (!b) return std::nullopt;
  return positionOf(trajectory, *b);
}

}  // namespace interplay
