// Geometry types shared by every module. SI units throughout; the table (world) frame
// W has the table plane at z = 0 and z up.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace tangled {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

// An open polyline, e.g. a rope centreline from end A to end B (meters, frame W).
using Polyline3 = std::vector<Vec3>;

}  // namespace tangled
