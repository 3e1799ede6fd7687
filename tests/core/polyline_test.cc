#include "tangled/core/polyline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace tangled {
namespace {

// An L: 0.3 m along x, then 0.4 m up in z (its top view folds onto the x leg's end).
const Polyline3 kL = {Vec3(0, 0, 0), Vec3(0.3, 0, 0), Vec3(0.3, 0, 0.4)};

TEST(Polyline, LengthAndPointsAtArcLengthsClampToTheEnds) {
  EXPECT_DOUBLE_EQ(PolylineLength(kL), 0.7);
  EXPECT_DOUBLE_EQ(PolylineLength({Vec3(1, 2, 3)}), 0.0);
  EXPECT_TRUE(PointAtArcLength(kL, 0.15).isApprox(Vec3(0.15, 0, 0)));
  EXPECT_TRUE(PointAtArcLength(kL, 0.5).isApprox(Vec3(0.3, 0, 0.2)));
  EXPECT_TRUE(PointAtArcLength(kL, -1).isApprox(kL.front()));
  EXPECT_TRUE(PointAtArcLength(kL, 9).isApprox(kL.back()));
}

TEST(Polyline, NearestArcLengthIn3DAndInTheTablePlane) {
  EXPECT_NEAR(NearestArcLength(kL, Vec3(0.1, 0.05, 0)), 0.1, 1e-12);
  EXPECT_NEAR(NearestArcLength(kL, Vec3(0.35, 0, 0.3)), 0.6, 1e-12);
  // In the top view the vertical leg is a point: the nearest is first met at s = 0.3,
  // and arc lengths still count the 3D length walked.
  EXPECT_NEAR(NearestArcLength(kL, Vec2(0.5, 0)), 0.3, 1e-12);
  const Polyline3 line = {Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(1, 0, 1)};
  EXPECT_NEAR(NearestArcLength(line, Vec2(0.5, 0.1)), 1.5, 1e-12);
}

// A rope that comes back across itself: each strand near a point is one stretch, the
// nearer one and the farther one alike.
TEST(Polyline, ArcLengthsWithinGiveOneNearestPointPerStretch) {
  const Polyline3 loop = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 0.5, 0), Vec3(0.5, 0.5, 0),
                          Vec3(0.5, -0.5, 0.01)};
  const std::vector<double> at_crossing = ArcLengthsWithin(loop, Vec2(0.5, 0.01), 0.05);
  ASSERT_EQ(at_crossing.size(), 2u);
  EXPECT_NEAR(at_crossing[0], 0.5, 1e-12);
  EXPECT_NEAR(at_crossing[1], 2.0 + 0.49 * std::sqrt(1 + 1e-4), 1e-9);  // along the slope
  // Two segments within reach that meet are one stretch.
  const std::vector<double> at_corner = ArcLengthsWithin(loop, Vec2(1.01, -0.01), 0.05);
  ASSERT_EQ(at_corner.size(), 1u);
  EXPECT_NEAR(at_corner[0], 1.0, 1e-12);
  const std::vector<double> past_corner = ArcLengthsWithin(loop, Vec2(1.01, 0.02), 0.05);  // the second is nearer
  ASSERT_EQ(past_corner.size(), 1u);
  EXPECT_NEAR(past_corner[0], 1.02, 1e-12);
  EXPECT_TRUE(ArcLengthsWithin(loop, Vec2(2, 2), 0.05).empty());
  EXPECT_EQ(ArcLengthsWithin({Vec3(0, 0, 0)}, Vec2(0.01, 0), 0.05), std::vector<double>{0.0});
}

}  // namespace
}  // namespace tangled
