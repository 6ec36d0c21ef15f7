#include "interplay/core/geometry.hpp"

#include "interplay/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

namespace interplay {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

double wrapAngle(double angle_rad) {
  // std::remainder is slow and returns its argument unchanged inside (-pi, pi): the same bits.
  if (angle_rad > -std::numbers::pi && angle_rad < std::numbers::pi) return angle_rad;
  double a = std::remainder(angle_rad, 2.0 * std::numbers::pi);
  if (a <= -std::numbers::pi) a += 2.0 * std::numbers::pi;
  return a;
}

bool Box2::intersects(const Box2& o, double margin_m) const {
  return min.x() - margin_m <= o.max.x() && o.min.x() - margin_m <= max.x() &&
         min.y() - margin_m <= o.max.y() && o.min.y() - margin_m <= max.y();
}

bool Box2::contains(const Vec2& p, double margin_m) const {
  return p.x() >= min.x() - margin_m && p.x() <= max.x() + margin_m && p.y() >= min.y() - margin_m &&
         p.y() <= max.y() + margin_m;
}

namespace {

constexpr double kDuplicateTolerance_m = 1e-9;

// Menger curvature: 1 / radius of the circle through a, b, c, signed positive for a left turn.
double threePointCurvature(const Vec2& a, const Vec2& b, const Vec2& c) {
  const double ab = (b - a).norm(), bc = (c - b).norm(), ca = (a - c).norm();
  const double denom = ab * bc * ca;
  if (denom <= 0.0) return 0.0;
  return 2.0 * cross2(b - a, c - b) / denom;
}

}  // namespace

Polyline::Polyline(std::vector<Vec2> points) {
  points_.reserve(points.size());
  for (const Vec2& p : points) {
    if (!p.allFinite()) throw GeometryError("polyline point is not finite");
    if (points_.empty() || (p - points_.back()).norm() > kDuplicateTolerance_m) points_.push_back(p);
  }
  if (points_.size() < 2)
    throw GeometryError("polyline needs at least two distinct points, got " +
                        std::to_string(points_.size()));
  s_.resize(points_.size());
  s_[0] = 0.0;
  for (std::size_t i = 1; i < points_.size(); ++i) s_[i] = s_[i - 1] + (points_[i] - points_[i - 1]).norm();
  kappa_.assign(points_.size(), 0.0);
  for (std::size_t i = 1; i + 1 < points_.size(); ++i)
    kappa_[i] = threePointCurvature(points_[i - 1], points_[i], points_[i + 1]);
  if (points_.size() > 2) {
    kappa_.front() = kappa_[1];
    kappa_.back() = kappa_[points_.size() - 2];
  }
  for (const Vec2& p : points_) box_.extend(p);
}

std::size_t Polyline::segmentAt(double s_m) const {
  if (s_m <= 0.0) return 0;
  const auto it = std::upper_bound(s_.begin(), s_.end(), s_m);
  const auto i = static_cast<std::size_t>(it - s_.begin());
  return std::min(i == 0 ? 0 : i - 1, points_.size() - 2);
}

Vec2 Polyline::pointAt(double s_m) const {
  const double s = std::clamp(s_m, 0.0, length());
  const std::size_t i = segmentAt(s);
  const double len = s_[i + 1] - s_[i];
  const double t = len > 0.0 ? (s - s_[i]) / len : 0.0;
  return points_[i] + t * (points_[i + 1] - points_[i]);
}

double Polyline::headingAt(double s_m) const {
  const std::size_t i = segmentAt(std::clamp(s_m, 0.0, length()));
  const Vec2 d = points_[i + 1] - points_[i];
  return std::atan2(d.y(), d.x());
}

double Polyline::curvatureAt(double s_m) const {
  const double s = std::clamp(s_m, 0.0, length());
  const std::size_t i = segmentAt(s);
  const double len = s_[i + 1] - s_[i];
  const double t = len > 0.0 ? (s - s_[i]) / len : 0.0;
  return (1.0 - t) * kappa_[i] + t * kappa_[i + 1];
}

PolylineProjection Polyline::project(const Vec2& p) const {
  PolylineProjection best;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < points_.size(); ++i) {
    const Vec2 a = points_[i], d = points_[i + 1] - a;
    const double len2 = d.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
    const Vec2 q = a + t * d;
    const double d2 = (p - q).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best.segment = i;
      best.point = q;
      best.s_m = s_[i] + t * (s_[i + 1] - s_[i]);
    }
  }
  best.distance_m = std::sqrt(best_d2);
  const Vec2 d = points_[best.segment + 1] - points_[best.segment];
  const double side = cross2(d, p - points_[best.segment]);
  const double lateral_abs =
      std::abs(side) / std::max(d.norm(), std::numeric_limits<double>::min());
  best.lateral_m = side >= 0.0 ? lateral_abs : -lateral_abs;
  return best;
}

Polyline Polyline::reversed() const {
  std::vector<Vec2> r(points_.rbegin(), points_.rend());
  return Polyline(std::move(r));
}

Polyline Polyline::slice(double s0_m, double s1_m) const {
  const double s0 = std::clamp(std::min(s0_m, s1_m), 0.0, length());
  const double s1 = std::clamp(std::max(s0_m, s1_m), 0.0, length());
  std::vector<Vec2> out{pointAt(s0)};
  for (std::size_t i = 0; i < points_.size(); ++i)
    if (s_[i] > s0 && s_[i] < s1) out.push_back(points_[i]);
  out.push_back(pointAt(s1));
  if ((out.back() - out.front()).norm() <= kDuplicateTolerance_m) out.back() += Vec2(1e-6, 0.0);
  return Polyline(std::move(out));
}

std::vector<Vec2> Polyline::resample(std::size_t n) const {
  n = std::max<std::size_t>(n, 2);
  std::vector<Vec2> out;
  out.reserve(n);
  const double L = length();
  for (std::size_t k = 0; k < n; ++k)
    out.push_back(pointAt(L * static_cast<double>(k) / static_cast<double>(n - 1)));
  out.back() = points_.back();
  return out;
}

double Polyline::totalTurning() const {
  double sum = 0.0;
  for (std::size_t i = 1; i + 1 < points_.size(); ++i) {
    const Vec2 d0 = points_[i] - points_[i - 1], d1 = points_[i + 1] - points_[i];
    sum += std::abs(std::atan2(cross2(d0, d1), d0.dot(d1)));
  }
  return sum;
}

std::vector<Vec2> concatenate(std::span<const Vec2> a, std::span<const Vec2> b) {
  std::vector<Vec2> out(a.begin(), a.end());
  std::size_t start = 0;
  if (!out.empty() && !b.empty() && (b.front() - out.back()).norm() <= 1e-3) start = 1;
  out.insert(out.end(), b.begin() + static_cast<std::ptrdiff_t>(start), b.end());
  return out;
}

double signedArea(std::span<const Vec2> polygon) {
  double a = 0.0;
  for (std::size_t i = 0, n = polygon.size(); i < n; ++i) a += cross2(polygon[i], polygon[(i + 1) % n]);
  return 0.5 * a;
}

bool pointInPolygon(std::span<const Vec2> polygon, const Vec2& p) {
  bool inside = false;
  for (std::size_t i = 0, n = polygon.size(), j = n - 1; i < n; j = i++) {
    const Vec2& a = polygon[i];
    const Vec2& b = polygon[j];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x) inside = !inside;
    }
  }
  return inside;
}

std::optional<double> segmentIntersection(const Vec2& a0, const Vec2& a1, const Vec2& b0,
                                          const Vec2& b1) {
  const Vec2 r = a1 - a0, s = b1 - b0, q = b0 - a0;
  const double denom = cross2(r, s);
  const double scale = r.squaredNorm() * s.squaredNorm();
  if (denom * denom > 1e-24 * scale && scale > 0.0) {
    const double t = cross2(q, s) / denom;
    const double u = cross2(q, r) / denom;
    constexpr double eps = 1e-12;
    if (t >= -eps && t <= 1.0 + eps && u >= -eps && u <= 1.0 + eps) return std::clamp(t, 0.0, 1.0);
    return std::nullopt;
  }
  // Parallel: intersect only when collinear and overlapping.
  if (std::abs(cross2(q, r)) > 1e-12 * std::max(1.0, r.norm() * q.norm())) return std::nullopt;
  const double rr = r.squaredNorm();
  if (rr == 0.0) {
    if (s.squaredNorm() == 0.0) return (q.norm() <= 1e-12) ? std::optional<double>(0.0) : std::nullopt;
    const double u = -q.dot(s) / s.squaredNorm();
    return (u >= 0.0 && u <= 1.0 && (a0 - (b0 + u * s)).norm() <= 1e-9) ? std::optional<double>(0.0)
                                                                        : std::nullopt;
  }
  const double t0 = q.dot(r) / rr, t1 = (b1 - a0).dot(r) / rr;
  const double lo = std::max(0.0, std::min(t0, t1)), hi = std::min(1.0, std::max(t0, t1));
  if (lo <= hi) return lo;
  return std::nullopt;
}

bool segmentsIntersect(const Vec2& a0, const Vec2& a1, const Vec2& b0, const Vec2& b1) {
  return segmentIntersection(a0, a1, b0, b1).has_value();
}

bool segmentTouchesPolygon(std::span<const Vec2> polygon, const Vec2& a, const Vec2& b) {
  if (polygon.size() < 3) return false;
  if (pointInPolygon(polygon, a) || pointInPolygon(polygon, b)) return true;
  for (std::size_t i = 0, n = polygon.size(); i < n; ++i)
    if (segmentsIntersect(a, b, polygon[i], polygon[(i + 1) % n])) return true;
  return false;
}

PolygonIndex::PolygonIndex(std::span<const Vec2> polygon) : pts_(polygon.begin(), polygon.end()) {
  Box2 box;
  for (const Vec2& p : pts_)
    if (p.allFinite()) box.extend(p);
  const Vec2 extent = box.max - box.min;
  axis_ = extent.x() >= extent.y() ? 0 : 1;
  pad_ = 1e-8 * (1.0 + (pts_.empty() ? 0.0 : extent.cwiseAbs().maxCoeff()));
  const std::size_t n = pts_.size();
  if (n < 3) return;
  edges_.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double a = pts_[i][axis_], b = pts_[(i + 1) % n][axis_];
    // A non-finite edge is kept (with an infinite extent, so every query sees it): the plain
    // functions' answers involve it too.
    const bool finite = std::isfinite(a) && std::isfinite(b);
    edges_.push_back({finite ? std::min(a, b) : -kInf, finite ? std::max(a, b) : kInf, i});
  }
  std::sort(edges_.begin(), edges_.end(), [](const Edge& x, const Edge& y) { return x.lo < y.lo || (x.lo == y.lo && x.i < y.i); });
  leaves_ = 1;
  while (leaves_ < edges_.size()) leaves_ *= 2;
  max_hi_.assign(2 * leaves_, -kInf);
  for (std::size_t k = 0; k < edges_.size(); ++k) max_hi_[leaves_ + k] = edges_[k].hi;
  for (std::size_t k = leaves_ - 1; k >= 1; --k) max_hi_[k] = std::max(max_hi_[2 * k], max_hi_[2 * k + 1]);
}

template <class F>
bool PolygonIndex::anyEdgeOverlapping(double lo, double hi, F&& f) const {
  // Edges with [e.lo, e.hi] meeting [lo, hi]: the sorted prefix with e.lo <= hi, and within it the
  // subtrees whose largest e.hi reaches lo. Iterative descent from the root, left to right.
  const std::size_t end = static_cast<std::size_t>(
      std::upper_bound(edges_.begin(), edges_.end(), hi, [](double v, const Edge& e) { return v < e.lo; }) - edges_.begin());
  if (end == 0) return false;
  struct Node {
    std::size_t k, first, count;
  };
  Node stack[64];
  int top = 0;
  stack[top++] = {1, 0, leaves_};
  while (top > 0) {
    const Node nd = stack[--top];
    if (nd.first >= end || !(max_hi_[nd.k] >= lo)) continue;
    if (nd.count == 1) {
      if (f(edges_[nd.first].i)) return true;
      continue;
    }
    const std::size_t half = nd.count / 2;
    stack[top++] = {2 * nd.k + 1, nd.first + half, half};  // right after left
    stack[top++] = {2 * nd.k, nd.first, half};
  }
  return false;
}

bool PolygonIndex::containsOffBoundary(const Vec2& p) const {
  const std::size_t n = pts_.size();
  const int ax = axis_, other = 1 - axis_;
  bool inside = false;
  anyEdgeOverlapping(p[ax], p[ax], [&](std::size_t i) {
    const Vec2& a = pts_[i];
    const Vec2& b = pts_[(i + 1) % n];
    if ((a[ax] > p[ax]) != (b[ax] > p[ax])) {
      const double c = a[other] + (p[ax] - a[ax]) * (b[other] - a[other]) / (b[ax] - a[ax]);
      if (p[other] < c) inside = !inside;
    }
    return false;
  });
  return inside;
}

bool PolygonIndex::touchesSegment(const Vec2& a, const Vec2& b) const {
  const std::size_t n = pts_.size();
  if (n < 3) return false;
  // A segment with an end on the boundary meets a boundary edge, which the edge test below finds,
  // so the ray's boundary convention does not matter here.
  if (containsOffBoundary(a) || containsOffBoundary(b)) return true;
  const double lo = std::min(a[axis_], b[axis_]) - pad_, hi = std::max(a[axis_], b[axis_]) + pad_;
  return anyEdgeOverlapping(lo, hi, [&](std::size_t i) { return segmentsIntersect(a, b, pts_[i], pts_[(i + 1) % n]); });
}

bool polygonSelfIntersects(std::span<const Vec2> polygon) {
  // A sweep along the polygon's longer extent: edges sorted by where they start on that axis, each
  // tested only against the edges that start before it ends (and overlap it on the other axis).
  // A lane outline is long and thin, so that is a few neighbours per edge and O(n log n) in all,
  // where testing every pair took minutes for a lane resampled to 10^5 points (found by
  // fuzz_osm_map). The intervals are padded by far more than segmentIntersection's tolerances, so
  // every pair that could intersect is tested: for finite vertices the result equals the all-pairs
  // test (tests/core/test_geometry.cpp checks it).
  const std::size_t n = polygon.size();
  if (n < 4) return false;
  Box2 box;
  for (const Vec2& p : polygon) {
    // A non-finite vertex cannot be sorted: its edges are left out (they intersect nothing).
    if (p.allFinite()) box.extend(p);
  }
  const Vec2 extent = box.max - box.min;
  const int axis = extent.x() >= extent.y() ? 0 : 1, other = 1 - axis;
  const double pad = 1e-8 * (1.0 + extent.cwiseAbs().maxCoeff());
  struct Edge {
    double lo, hi, olo, ohi;
    std::size_t i;
  };
  std::vector<Edge> edges;
  edges.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& a = polygon[i];
    const Vec2& b = polygon[(i + 1) % n];
    if (!a.allFinite() || !b.allFinite()) continue;
    edges.push_back({std::min(a[axis], b[axis]) - pad, std::max(a[axis], b[axis]) + pad, std::min(a[other], b[other]) - pad,
                std::max(a[other], b[other]) + pad, i});
  }
  std::sort(edges.begin(), edges.end(), [](const Edge& a, const Edge& b) { return a.lo < b.lo || (a.lo == b.lo && a.i < b.i); });
  for (std::size_t k = 0; k < edges.size(); ++k) {
    const Edge& e = edges[k];
    for (std::size_t m = k + 1; m < edges.size() && edges[m].lo <= e.hi; ++m) {
      const Edge& f = edges[m];
      if (f.ohi < e.olo || f.olo > e.ohi) continue;
      const std::size_t i = std::min(e.i, f.i), j = std::max(e.i, f.i);
      if (j == i + 1 || (i == 0 && j == n - 1)) continue;  // adjacent edges share a vertex
      if (segmentsIntersect(polygon[i], polygon[(i + 1) % n], polygon[j], polygon[(j + 1) % n])) return true;
    }
  }
  return false;
}

double firstCrossing(const Polyline& line, const Vec2& a, const Vec2& b) {
  const auto& pts = line.points();
  const auto& s = line.arcLengths();
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    if (auto t = segmentIntersection(pts[i], pts[i + 1], a, b)) return s[i] + *t * (s[i + 1] - s[i]);
  }
  return -1.0;
}

}  // namespace interplay
