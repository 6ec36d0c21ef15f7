#include "interplay/core/geometry.hpp"
#include "interplay/error.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include <cmath>
#include <numbers>

using namespace interplay;

namespace {

// Points on a circle of the given radius around c, from a0 to a1 (radians) in steps of da.
std::vector<Vec2> arc(const Vec2& c, double radius, double a0, double a1, double da) {
  std::vector<Vec2> pts;
  const int n = static_cast<int>(std::round(std::abs(a1 - a0) / da));
  for (int k = 0; k <= n; ++k) {
    const double a = a0 + (a1 - a0) * k / n;
    pts.push_back(c + radius * Vec2(std::cos(a), std::sin(a)));
  }
  return pts;
}

}  // namespace

TEST(Geometry, WrapAngleMapsIntoHalfOpenInterval) {
  EXPECT_NEAR(wrapAngle(3.0 * std::numbers::pi), std::numbers::pi, 1e-12);
  EXPECT_NEAR(wrapAngle(-std::numbers::pi), std::numbers::pi, 1e-12);
  EXPECT_NEAR(wrapAngle(0.5), 0.5, 1e-15);
  EXPECT_NEAR(wrapAngle(-7.0), -7.0 + 2.0 * std::numbers::pi, 1e-12);
}

TEST(Geometry, PolylineArcLengthsAccumulateSegmentLengths) {
  const Polyline p({{0, 0}, {3, 4}, {3, 10}});
  ASSERT_EQ(p.size(), 3u);
  EXPECT_DOUBLE_EQ(p.arcLengths()[1], 5.0);
  EXPECT_DOUBLE_EQ(p.length(), 11.0);
  EXPECT_TRUE(p.pointAt(8.0).isApprox(Vec2(3, 7)));
  EXPECT_NEAR(p.headingAt(8.0), std::numbers::pi / 2.0, 1e-12);
  EXPECT_TRUE(p.pointAt(-1.0).isApprox(Vec2(0, 0)));
  EXPECT_TRUE(p.pointAt(99.0).isApprox(Vec2(3, 10)));
}

TEST(Geometry, PolylineDropsDuplicatePointsAndRejectsDegenerateInput) {
  const Polyline p({{0, 0}, {0, 0}, {1, 0}, {1, 0}});
  EXPECT_EQ(p.size(), 2u);
  EXPECT_THROW(Polyline({{1, 1}, {1, 1}}), GeometryError);
  EXPECT_THROW(Polyline({{0, 0}}), GeometryError);
  EXPECT_THROW(Polyline({{0, 0}, {std::nan(""), 1.0}}), GeometryError);
}

TEST(Geometry, ProjectionGivesArcLengthAndSignedLateralOffset) {
  const Polyline p({{0, 0}, {10, 0}, {10, 10}});
  const auto left = p.project({4, 2});
  EXPECT_NEAR(left.s_m, 4.0, 1e-12);
  EXPECT_NEAR(left.lateral_m, 2.0, 1e-12);
  const auto right = p.project({12, 5});
  EXPECT_NEAR(right.s_m, 15.0, 1e-12);
  EXPECT_NEAR(right.lateral_m, -2.0, 1e-12);
  EXPECT_EQ(right.segment, 1u);
  const auto beyond = p.project({-3, 4});
  EXPECT_NEAR(beyond.s_m, 0.0, 1e-12);
  EXPECT_NEAR(beyond.distance_m, 5.0, 1e-12);
}

TEST(Geometry, CurvatureOfCircleArcIsInverseRadiusSignedByTurnDirection) {
  for (double radius : {5.0, 20.0, 150.0}) {
    const Polyline ccw(arc({1, 2}, radius, 0.0, std::numbers::pi, 2.0 * std::numbers::pi / 180.0));
    const Polyline cw(arc({1, 2}, radius, std::numbers::pi, 0.0, 2.0 * std::numbers::pi / 180.0));
    for (double f : {0.0, 0.3, 0.5, 0.99}) {
      EXPECT_NEAR(ccw.curvatureAt(f * ccw.length()), 1.0 / radius, 1e-9 / radius) << radius;
      EXPECT_NEAR(cw.curvatureAt(f * cw.length()), -1.0 / radius, 1e-9 / radius) << radius;
    }
    EXPECT_NEAR(ccw.length(), std::numbers::pi * radius, 2e-4 * radius);
    EXPECT_NEAR(ccw.totalTurning(), std::numbers::pi * (1.0 - 1.0 / 90.0), 1e-9);
  }
  const Polyline straight({{0, 0}, {1, 0}, {2, 0}});
  EXPECT_EQ(straight.curvatureAt(1.0), 0.0);
}

TEST(Geometry, SliceReverseAndResampleKeepTheShape) {
  const Polyline p({{0, 0}, {10, 0}, {10, 10}});
  const Polyline s = p.slice(5.0, 15.0);
  EXPECT_NEAR(s.length(), 10.0, 1e-12);
  EXPECT_TRUE(s.front().isApprox(Vec2(5, 0)));
  EXPECT_TRUE(s.back().isApprox(Vec2(10, 5)));
  const Polyline r = p.reversed();
  EXPECT_TRUE(r.front().isApprox(Vec2(10, 10)));
  EXPECT_NEAR(r.length(), 20.0, 1e-12);
  const auto pts = p.resample(5);
  ASSERT_EQ(pts.size(), 5u);
  EXPECT_TRUE(pts[2].isApprox(Vec2(10, 0)));
  EXPECT_TRUE(pts[3].isApprox(Vec2(10, 5)));
}

TEST(Geometry, SegmentIntersectionHandlesCrossingTouchingParallelAndDisjoint) {
  const auto t = segmentIntersection({0, 0}, {4, 0}, {1, -1}, {1, 1});
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(*t, 0.25, 1e-12);
  EXPECT_TRUE(segmentsIntersect({0, 0}, {1, 0}, {1, 0}, {2, 5}));        // shared end point
  EXPECT_TRUE(segmentsIntersect({0, 0}, {2, 0}, {1, 0}, {3, 0}));        // collinear overlap
  EXPECT_FALSE(segmentsIntersect({0, 0}, {1, 0}, {2, 0}, {3, 0}));       // collinear apart
  EXPECT_FALSE(segmentsIntersect({0, 0}, {1, 0}, {0, 1}, {1, 1}));       // parallel
  EXPECT_FALSE(segmentsIntersect({0, 0}, {1, 1}, {2, 0}, {1.6, 0.5}));   // lines cross outside
}

TEST(Geometry, PolygonPredicates) {
  const std::vector<Vec2> square{{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  EXPECT_NEAR(signedArea(square), 4.0, 1e-12);
  std::vector<Vec2> cw(square.rbegin(), square.rend());
  EXPECT_NEAR(signedArea(cw), -4.0, 1e-12);
  EXPECT_TRUE(pointInPolygon(square, {1, 1}));
  EXPECT_FALSE(pointInPolygon(square, {3, 1}));
  EXPECT_TRUE(segmentTouchesPolygon(square, {-1, 1}, {3, 1}));   // passes through
  EXPECT_TRUE(segmentTouchesPolygon(square, {0.5, 0.5}, {1, 1})); // inside
  EXPECT_FALSE(segmentTouchesPolygon(square, {-1, -1}, {-1, 3}));
  EXPECT_FALSE(polygonSelfIntersects(square));
  const std::vector<Vec2> bowtie{{0, 0}, {2, 2}, {2, 0}, {0, 2}};
  EXPECT_TRUE(polygonSelfIntersects(bowtie));
}

TEST(Geometry, FirstCrossingFindsArcLengthOfALineAcrossAPolyline) {
  const Polyline p({{0, 0}, {10, 0}, {10, 10}});
  EXPECT_NEAR(firstCrossing(p, {3, -1}, {3, 1}), 3.0, 1e-12);
  EXPECT_NEAR(firstCrossing(p, {9, 4}, {11, 4}), 14.0, 1e-12);
  EXPECT_LT(firstCrossing(p, {20, -1}, {20, 1}), 0.0);
}

TEST(Geometry, BoxesIntersectWithMargin) {
  Box2 a, b;
  a.extend({0, 0});
  a.extend({1, 1});
  b.extend({2, 0});
  b.extend({3, 1});
  EXPECT_FALSE(a.intersects(b));
  EXPECT_TRUE(a.intersects(b, 1.0));
  EXPECT_TRUE(a.contains({0.5, 0.5}));
  EXPECT_FALSE(a.contains({1.5, 0.5}));
}

namespace {

// Every pair of non-adjacent edges: the slow reference of polygonSelfIntersects' sweep.
// A random test polygon of n vertices. Kind 0: on a coarse integer grid (shared points, touching
// and collinear overlapping edges are common); 1: in general position; 2: a thin strip along
// `angle`, out along one side and back along the other, `spacing` apart along it and `half_width`
// to each side, the sides jittered by N(0, jitter) (none for 0).
std::vector<Vec2> randomPolygon(std::mt19937_64& rng, int kind, int n, double angle, double spacing, double half_width,
                                double jitter) {
  std::vector<Vec2> poly;
  for (int v = 0; v < n; ++v) {
    if (kind == 0) {
      std::uniform_int_distribution<int> g(0, 4);
      poly.emplace_back(g(rng), g(rng));
    } else if (kind == 1) {
      std::uniform_real_distribution<double> u(-10.0, 10.0);
      poly.emplace_back(u(rng), u(rng));
    } else {
      const double half = n / 2;
      const double along = v < half ? v : n - 1 - v, side = v < half ? -half_width : half_width;
      const double off = jitter > 0.0 ? std::normal_distribution<double>(0.0, jitter)(rng) : 0.0;
      const Vec2 dir(std::cos(angle), std::sin(angle)), nrm(-std::sin(angle), std::cos(angle));
      poly.push_back(along * spacing * dir + (side + off) * nrm);
    }
  }
  return poly;
}

bool selfIntersectsAllPairs(const std::vector<Vec2>& polygon) {
  const std::size_t n = polygon.size();
  if (n < 4) return false;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;
      if (segmentsIntersect(polygon[i], polygon[(i + 1) % n], polygon[j], polygon[(j + 1) % n])) return true;
    }
  return false;
}

}  // namespace

TEST(Geometry, PolygonSelfIntersectionSweepAgreesWithAllPairs) {
  // Random polygons of 4-40 vertices: on a coarse integer grid (so shared points, touching and
  // collinear overlapping edges are common), in general position, and long thin strips.
  std::mt19937_64 rng(20261217);
  std::size_t intersecting = 0, total = 0;
  for (int trial = 0; trial < 6000; ++trial) {
    const int kind = trial % 3;
    std::uniform_int_distribution<int> count(4, 40);
    const int n = count(rng);
    const std::vector<Vec2> poly = randomPolygon(rng, kind, n, 0.7 * trial, 2.0, 1.0, 0.3);
    const bool expected = selfIntersectsAllPairs(poly);
    ASSERT_EQ(polygonSelfIntersects(poly), expected) << "trial " << trial;
    intersecting += expected ? 1 : 0;
    ++total;
  }
  // Both answers occur often enough for the agreement to mean something.
  EXPECT_GT(intersecting, total / 10);
  EXPECT_LT(intersecting, total * 9 / 10);
}

TEST(Geometry, PolygonSelfIntersectionOfALongLaneOutlineIsFast) {
  // The outline of a 100 km lane resampled every 0.5 m (4e5 vertices): the all-pairs test needs
  // 8e10 segment tests (minutes), the sweep a few per edge. A crossing in the middle is found.
  constexpr int kSide = 200000;
  std::vector<Vec2> strip;
  for (int i = 0; i < kSide; ++i) strip.emplace_back(0.5 * i, -1.75 + 0.01 * std::sin(0.1 * i));
  for (int i = kSide - 1; i >= 0; --i) strip.emplace_back(0.5 * i, 1.75 + 0.01 * std::cos(0.1 * i));
  EXPECT_FALSE(polygonSelfIntersects(strip));
  strip[kSide / 2].y() = 2.5;  // the right bound crosses the left one there
  EXPECT_TRUE(polygonSelfIntersects(strip));
  // The edges of a non-finite vertex are left out (they cannot be sorted; segmentIntersection's
  // parallel branch would call them intersecting everything).
  const std::vector<Vec2> with_nan{{0, 0}, {2, 0}, {std::nan(""), 1.0}, {2, 2}, {0, 2}};
  EXPECT_FALSE(polygonSelfIntersects(with_nan));
}

TEST(Geometry, PolygonIndexAgreesWithSegmentTouchesPolygon) {
  // Random polygons (integer grid, general position, thin strips) and random segments, including
  // ends on vertices and on edges: the indexed query gives exactly the plain function's answer.
  std::mt19937_64 rng(17122026);
  std::size_t touching = 0, total = 0;
  for (int trial = 0; trial < 1500; ++trial) {
    const int kind = trial % 3;
    const int n = std::uniform_int_distribution<int>(3, 30)(rng);
    const std::vector<Vec2> poly = randomPolygon(rng, kind, n, 0.3 * trial, 0.5, 1.75, 0.0);
    const PolygonIndex index(poly);
    for (int q = 0; q < 40; ++q) {
      Vec2 a, b;
      if (q % 4 == 0) {  // an end on a vertex or on an edge's middle
        const auto i = static_cast<std::size_t>(std::uniform_int_distribution<int>(0, n - 1)(rng));
        a = q % 8 == 0 ? poly[i] : 0.5 * (poly[i] + poly[(i + 1) % poly.size()]);
      } else {
        std::uniform_real_distribution<double> u(-6.0, 12.0);
        a = Vec2(u(rng), u(rng));
      }
      std::uniform_real_distribution<double> d(-3.0, 3.0);
      b = a + Vec2(d(rng), d(rng));
      const bool expected = segmentTouchesPolygon(poly, a, b);
      ASSERT_EQ(index.touchesSegment(a, b), expected) << "trial " << trial << " query " << q;
      touching += expected ? 1 : 0;
      ++total;
    }
  }
  EXPECT_GT(touching, total / 10);
  EXPECT_LT(touching, total * 9 / 10);
}
