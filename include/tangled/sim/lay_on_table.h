// Laying a 3D rope curve on the table: the curve is resampled into equal links, flattened
// onto the table, and then every strand that passes closer than a rope diameter to
// another one in the top view is lifted over it when it was the higher one in the input
// curve (the other strand stays below), with the lift spread along the rope so that it
// drapes. Only which strand is higher at a crossing matters, never the heights
// themselves. Settling under gravity (RopePhysics::Settle) does the rest.
#pragma once

#include "tangled/core/geometry.h"
#include "tangled/sim/rope_type.h"

namespace tangled::sim {

struct LayOptions {
  // Link length (m); 0 chooses it from the rope's diameter and the curve's length
  // (at least 1.5 diameters and 14 mm, at most `max_links` links).
  double link_length_m = 0;
  // Upper bound on the number of links when the length is chosen automatically.
  int max_links = 130;
  // Strands closer than this many diameters in the top view are stacked.
  double clearance_diameters = 1.1;
  // Vertical gap kept between stacked strands, in diameters (>= 1: no overlap).
  double stack_gap_diameters = 1.04;
  // Steepest slope of a lifted strand (rise per run).
  double max_slope = 0.9;

  void Validate() const;
};

struct LaidRope {
  Polyline3 joints_W;      // n + 1 joint points, equal links, end A to end B
  double link_length_m = 0;
  int stack_conflicts = 0; // stacking constraints still unmet (cyclic over/under); 0 is good
};

// Throws tangled::Error for fewer than 2 points, non-finite points, a curve shorter than
// 4 links, or invalid options.
LaidRope LayOnTable(const Polyline3& curve_W, const RopeParameters& rope,
                    const LayOptions& options = {});

}  // namespace tangled::sim
