#include "interplay/predict/trajectory.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <vector>

using namespace interplay;

namespace {

TrajectoryPoint pt(double t, double x, double y) { return TrajectoryPoint{t, x, y, 0.0, 0.0}; }

}  // namespace

TEST(Trajectory, PositionAtInterpolatesLinearlyWithToleranceAtBothEnds) {
  const std::vector<TrajectoryPoint> traj{pt(0.2, 1, 0), pt(0.4, 3, 2), pt(0.6, 3, 6)};
  EXPECT_TRUE(positionAt(traj, 0.3)->isApprox(Vec2(2, 1)));
  EXPECT_TRUE(positionAt(traj, 0.55)->isApprox(Vec2(3, 5)));
  EXPECT_TRUE(positionAt(traj, 0.4)->isApprox(Vec2(3, 2)));
  EXPECT_TRUE(positionAt(traj, 0.2 - 5e-7)->isApprox(Vec2(1, 0)));
  EXPECT_TRUE(positionAt(traj, 0.6 + 5e-7)->isApprox(Vec2(3, 6)));
  EXPECT_FALSE(positionAt(traj, 0.2 - 1e-5).has_value());
  EXPECT_FALSE(positionAt(traj, 0.6 + 1e-5).has_value());
  // A prediction has no t0 point: the time before its first point is not extrapolated.
  EXPECT_FALSE(positionAt(traj, 0.0).has_value());
  EXPECT_FALSE(positionAt(std::vector<TrajectoryPoint>{}, 0.0).has_value());
  const std::vector<TrajectoryPoint> single{pt(1.0, 4, 5)};
  EXPECT_TRUE(positionAt(single, 1.0)->isApprox(Vec2(4, 5)));
  EXPECT_FALSE(positionAt(single, 1.1).has_value());
  EXPECT_FALSE(positionAt(traj, std::numeric_limits<double>::quiet_NaN()).has_value());
}
