// Arc-length queries on polylines (rope centrelines, inferred ropes), shared by the
// modules that relate points to positions along a rope.
#pragma once

#include <vector>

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

// In the table plane, the arc length of the point nearest to p of each stretch of `line`
// that passes within `radius` of p (a stretch: consecutive segments that each pass within
// it; a line that leaves the circle between two vertices and comes back on the next
// segment is one stretch), in order along the line; empty when none does. Where the rope
// crosses itself near p each strand is one stretch, whichever is nearer.
std::vector<double> ArcLengthsWithin(const Polyline3& line, const Vec2& p, double radius);

}  // namespace tangled
