#include "interplay/eval/interacting.hpp"

#include "interplay/core/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace interplay {

namespace {

double pointSegmentDistance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Segment i of a polyline (a single point is a zero-length segment).
std::pair<Vec2, Vec2> segment(std::span<const TrajectoryPoint> pts, std::size_t i) {
  const std::size_t j = std::min(i + 1, pts.size() - 1);
  return {Vec2(pts[i].x, pts[i].y), Vec2(pts[j].x, pts[j].y)};
}

}  // namespace

double pathDistance(std::span<const TrajectoryPoint> a, std::span<const TrajectoryPoint> b) {
  double best = std::numeric_limits<double>::infinity();
  if (a.empty() || b.empty()) return best;
  const std::size_t na = std::max<std::size_t>(1, a.size() - 1), nb = std::max<std::size_t>(1, b.size() - 1);
  for (std::size_t i = 0; i < na; ++i) {
    const auto [a0, a1] = segment(a, i);
    for (std::size_t j = 0; j < nb; ++j) {
      const auto [b0, b1] = segment(b, j);
      // Two segments: the distance is attained at an endpoint unless they intersect.
      const Vec2 r = a1 - a0, s = b1 - b0;
      const double denom = r.x() * s.y() - r.y() * s.x();
      if (std::abs(denom) > 1e-12) {
        const Vec2 d = b0 - a0;
        const double t = (d.x() * s.y() - d.y() * s.x()) / denom, u = (d.x() * r.y() - d.y() * r.x()) / denom;
        if (t >= 0.0 && t <= 1.0 && u >= 0.0 && u <= 1.0) return 0.0;
      }
      best = std::min({best, pointSegmentDistance(a0, b0, b1), pointSegmentDistance(a1, b0, b1),
                       pointSegmentDistance(b0, a0, a1), pointSegmentDistance(b1, a0, a1)});
    }
  }
  return best;
}

}  // namespace interplay
