// How loose a settled rope lies, in the terms perception cares about: how far apart its
// crossings are, at what angle its strands cross, and how close two pieces of rope that
// do not cross come to each other (side-by-side strands hide the under strand).
#pragma once

#include <limits>
#include <vector>

#include "tangled/core/geometry.h"
#include "tangled/knot/rope.h"

namespace tangled::sim {

struct LayoutMetricsOptions {
  // Pieces of rope closer than this along the rope (diameters) are the same piece, not
  // a neighbour: a U-turn whose legs are closer than this bend's arc is caught, because
  // its legs beyond the bend are farther apart along the rope than this.
  double same_piece_arc_diameters = 6.0;
  // The two strands of a crossing are not side by side within this arc length of it
  // (diameters): at 40 deg they are 3.4 d apart there.
  double crossing_arc_diameters = 5.0;
  // Resampling step of the centreline (diameters).
  double step_diameters = 0.25;
};

struct LayoutMetrics {
  // Per crossing (in the order of `crossings`): distance in the table plane to the nearest
  // other crossing (diameters; +inf with a single crossing) ...
  std::vector<double> nearest_crossing_d;
  // ... and the angle between the two strands' tangents there (deg, in [0, 90]).
  std::vector<double> crossing_angle_deg;
  // Smallest surface-to-surface gap in the table plane (centre distance minus one
  // diameter, in diameters) between two pieces of rope that are not each other's
  // neighbours along the rope and not the two strands near one of their crossings;
  // +inf if there is no such pair.
  double closest_gap_d = std::numeric_limits<double>::infinity();
  // Where: the arc lengths from end A of the two closest points (m; 0 if none).
  double closest_gap_s_m[2] = {0, 0};
  // Smallest of nearest_crossing_d / crossing_angle_deg (+inf without crossings).
  double min_crossing_spacing_d() const;
  double min_crossing_angle_deg() const;
};

// Measures the layout of a rope centreline `rope_W` (end A to end B, table frame) with its
// crossings (knot::AnalyzeRope of the same centreline) for a rope of `diameter_m`.
// Throws tangled::Error if diameter_m <= 0, the centreline has fewer than 2 points or the
// options are out of range.
LayoutMetrics MeasureLayout(const Polyline3& rope_W, const std::vector<knot::RopeCrossing>& crossings,
                            double diameter_m, const LayoutMetricsOptions& options = {});

// The q-quantile (0 <= q <= 1, nearest rank below) of `values`; NaN when empty.
double Quantile(std::vector<double> values, double q);

}  // namespace tangled::sim
