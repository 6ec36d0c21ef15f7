#pragma once
// Planar geometry in the map frame (metres, radians counter-clockwise from +x).

#include <Eigen/Core>

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

namespace interplay {

using Vec2 = Eigen::Vector2d;

/// Angle wrapped to (-pi, pi].
double wrapAngle(double angle_rad);

/// z-component of the 2-D cross product a x b.
inline double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

/// Axis-aligned bounding box.
struct Box2 {
  Vec2 min{Vec2::Constant(1e300)};
  Vec2 max{Vec2::Constant(-1e300)};
  void extend(const Vec2& p) { min = min.cwiseMin(p); max = max.cwiseMax(p); }
  void extend(const Box2& b) { min = min.cwiseMin(b.min); max = max.cwiseMax(b.max); }
  bool empty() const { return min.x() > max.x(); }
  /// True when the boxes, each grown by margin_m, overlap.
  bool intersects(const Box2& o, double margin_m = 0.0) const;
  bool contains(const Vec2& p, double margin_m = 0.0) const;
};

/// Result of projecting a point onto a polyline.
struct PolylineProjection {
  double s_m = 0.0;         ///< arc length of the closest point
  double lateral_m = 0.0;   ///< signed offset, positive to the left of the direction of travel
  double distance_m = 0.0;  ///< |lateral| except beyond the ends, where it is the distance to the end
  Vec2 point{0.0, 0.0};     ///< closest point on the polyline
  std::size_t segment = 0;  ///< index of the segment holding the closest point
};

/// An arc-length parametrised polyline with heading and signed curvature (positive = turning left).
/// Consecutive duplicate points are dropped on construction.
class Polyline {
 public:
  Polyline() = default;
  /// Throws GeometryError when fewer than two distinct points remain.
  explicit Polyline(std::vector<Vec2> points);

  const std::vector<Vec2>& points() const { return points_; }
  /// Cumulative arc length at every vertex; front() is 0, back() is length().
  const std::vector<double>& arcLengths() const { return s_; }
  /// Signed curvature at every vertex (1/m), from the circle through the vertex and its neighbours.
  const std::vector<double>& vertexCurvatures() const { return kappa_; }
  std::size_t size() const { return points_.size(); }
  bool empty() const { return points_.empty(); }
  double length() const { return s_.empty() ? 0.0 : s_.back(); }
  const Vec2& front() const { return points_.front(); }
  const Vec2& back() const { return points_.back(); }
  const Box2& bounds() const { return box_; }

  /// Index i of the segment [i, i+1] containing arc length s (clamped to the polyline).
  std::size_t segmentAt(double s_m) const;
  /// Point at arc length s, clamped to [0, length].
  Vec2 pointAt(double s_m) const;
  /// Heading of the segment containing s (rad).
  double headingAt(double s_m) const;
  /// Signed curvature at s, linearly interpolated between vertex curvatures (1/m).
  double curvatureAt(double s_m) const;
  /// Closest point on the polyline.
  PolylineProjection project(const Vec2& p) const;

  Polyline reversed() const;
  /// The part between arc lengths s0 < s1 (clamped).
  Polyline slice(double s0_m, double s1_m) const;
  /// Points at n equally spaced arc lengths from 0 to length (n >= 2).
  std::vector<Vec2> resample(std::size_t n) const;
  /// Sum of the absolute heading changes at interior vertices (rad); a measure of turning.
  double totalTurning() const;

 private:
  std::vector<Vec2> points_;
  std::vector<double> s_;
  std::vector<double> kappa_;
  Box2 box_;
};

/// Appends b to a, dropping b's first point when it coincides with a's last (within 1 mm).
std::vector<Vec2> concatenate(std::span<const Vec2> a, std::span<const Vec2> b);

/// Signed area of a closed polygon (positive when counter-clockwise).
double signedArea(std::span<const Vec2> polygon);
/// True when p lies inside the closed polygon (even-odd rule; boundary points count as either).
bool pointInPolygon(std::span<const Vec2> polygon, const Vec2& p);
/// True when the closed segments [a0, a1] and [b0, b1] share a point.
bool segmentsIntersect(const Vec2& a0, const Vec2& a1, const Vec2& b0, const Vec2& b1);
/// Parameter t in [0, 1] along [a0, a1] of its intersection with [b0, b1], if any (parallel
/// overlapping segments give the smallest such t).
std::optional<double> segmentIntersection(const Vec2& a0, const Vec2& a1, const Vec2& b0,
                                          const Vec2& b1);
/// True when the segment [a, b] has a point inside the closed polygon or crosses its boundary.
bool segmentTouchesPolygon(std::span<const Vec2> polygon, const Vec2& a, const Vec2& b);
/// The edges of a closed polygon sorted along its longer extent, for repeated segment queries on
/// long thin polygons (lane outlines): touchesSegment gives exactly segmentTouchesPolygon's answer
/// in O((1 + k) log n), k the edges whose extent along that axis overlaps the query's (an interval
/// query on a max tree), where the plain function is O(n) per call (quadratic over a lane pair's
/// cross-sections).
class PolygonIndex {
 public:
  explicit PolygonIndex(std::span<const Vec2> polygon);
  /// segmentTouchesPolygon(polygon, a, b), for finite a, b.
  bool touchesSegment(const Vec2& a, const Vec2& b) const;

 private:
  struct Edge {
    double lo, hi;  // extent along the axis
    std::size_t i;  // from vertex i to i + 1 (mod n)
  };
  // Whether p is inside, by a ray along the shorter axis (only edges spanning p on the longer axis
  // can cross it). Equals pointInPolygon except for points on the boundary itself.
  bool containsOffBoundary(const Vec2& p) const;
  template <class F>
  bool anyEdgeOverlapping(double lo, double hi, F&& f) const;
  std::vector<Vec2> pts_;
  std::vector<Edge> edges_;    // sorted by lo
  std::vector<double> max_hi_;  // a max tree over edges_' hi: node k covers a power-of-two range
  std::size_t leaves_ = 0;
  int axis_ = 0;
  double pad_ = 0.0;
};
/// True when two non-adjacent edges of the closed polygon intersect (edges with a non-finite vertex
/// are left out). O(n log n) for lane outlines (a sweep along the longer extent).
bool polygonSelfIntersects(std::span<const Vec2> polygon);
/// Arc length along the polyline of its first crossing with the segment [a, b]; negative if none.
double firstCrossing(const Polyline& line, const Vec2& a, const Vec2& b);

}  // namespace interplay
