// Arc-length queries on polylines (rope centrelines, inferred ropes), shared by the
// modules that relate points to positions along a rope.
#pragma once

#include "tangled/core/geometry.h"

namespace tangled {

// Total length of the polyline (meters); 0 for fewer than 2 points.
double PolylineLength(const Polyline3& line);

// The point at arc length s from the first point, clamped to the ends. `line` must not
// be empty.
Vec3 PointAtArcLength(const Polyline3& line, double s);

// Arc length of the point of `line` nearest to p, in 3D, or in the table plane (x, y)
// for the Vec2 overload. 0 for a single-point line; `line` must not be empty.
double NearestArcLength(const Polyline3& line, const Vec3& p);
double NearestArcLength(const Polyline3& line, const Vec2& p);

}  // namespace tangled
