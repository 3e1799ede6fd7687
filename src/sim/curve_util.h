// Polyline helpers private to the sim module.
#pragma once

#include <vector>

#include "tangled/core/geometry.h"

namespace tangled::sim::internal {

double PolylineLength(const Polyline3& curve);

// Points along `curve` (from its first point) at equal 3D chord distance `chord_m`; the
// last point is the last one at full chord distance, so the result's length is within
// one chord of the curve's.
// If `where` is given it receives, for each output point, its position on `curve` as
// segment index + parameter in [0, 1].
Polyline3 ResampleByChord(const Polyline3& curve, double chord_m, std::vector<double>* where = nullptr);

// Closest distance in the table plane between segments a0-a1 and b0-b1, with the
// parameters (0..1) of the closest points.
double SegmentDistanceXY(const Vec3& a0, const Vec3& a1, const Vec3& b0, const Vec3& b1,
                         double* ta, double* tb);

}  // namespace tangled::sim::internal
