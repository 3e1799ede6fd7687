// Over-segmentation of the rope points into short straight pieces (paper §III, Fig. 3):
// region growing on a kd-tree in the table frame that never steps between points whose
// heights differ by more than a fraction of the rope diameter, so that a piece never
// straddles the over and the under strand at a crossing; pieces too wide or too long
// for one strand are split again along their principal axes.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "tangled/core/geometry.h"

namespace tangled::perception {

// One short line piece of rope: a vertex of the paper's graph G = (V, E).
struct Segment {
  Vec3 a_W = Vec3::Zero();          // one end (table frame, meters), z = height_m
  Vec3 b_W = Vec3::Zero();          // the other end
  Vec3 center_W = Vec3::Zero();     // centroid of the points, z = height_m
  Vec3 direction_W = Vec3::UnitX(); // unit vector from a_W to b_W (in the table plane)
  double length_m = 0;              // |b_W - a_W|
  double height_m = 0;              // top-surface height above the table (90th percentile)
  double height_a_m = 0;            // top-surface height near end a (meters)
  double height_b_m = 0;            // top-surface height near end b (meters)
  std::vector<int> point_indices;   // indices into the rope points it was made from
};

struct SegmentationOptions {
  // Rope diameter (meters); 0 estimates it from the heights of the rope points (the
  // median visible height of a tube lying on a table is ~0.93 of its diameter).
  double rope_diameter_m = 0;
  // Target segment length as a multiple of the rope diameter, bounded below by
  // min_segment_length_m.
  double segment_length_diameters = 2.5;
  double min_segment_length_m = 0.012;
  // Neighbouring points whose heights differ by more than this multiple of the
  // diameter are not joined (the over strand at a crossing stands >= 0.5 d above the
  // visible under strand; 0.3 let the draping over strand leak into the under strand).
  double max_height_step_diameters = 0.2;
  // Spread (sigma, meters) of the points' heights from sensor noise; the height step
  // allowed between neighbours is at least 3.5 sigma (2.5 sigma of a difference). 0 = none.
  double height_noise_m = 0;
  // Points lower by more than shadow_drop_diameters (times d) than the highest point
  // within shadow_radius_diameters (times d) lie beside a higher strand: the under strand
  // next to a crossing or the low flank of the over strand. They are left out of the
  // segments (0 = keep them), so that no segment joins the two strands of a crossing.
  // Every shadowed point lengthens the under strand's hidden gap, which the ordering must
  // jump: 0.75 d / 0.6 d left gaps of 2.5-3 d, which the filter preferred to avoid by
  // bouncing off the crossing; 0.3 d / 0.5 d keep segments pure (99 %) with gaps of ~2 d
  // (dev seeds 100-101: Int. Graph 74 -> 86 %, docs/PERCEPTION.md).
  double shadow_drop_diameters = 0.5;
  double shadow_radius_diameters = 0.3;
  // Connected groups of points spanning less than this many diameters (bounding-box
  // diagonal in the table plane) are depth speckle, not rope, and are left out.
  double min_component_extent_diameters = 1.5;
  // A segment wider than this multiple of the diameter holds two strands side by side
  // and is split across its axis.
  double max_width_diameters = 1.5;
  // Segments with fewer points are dropped (noise, specks).
  int min_points = 4;
  // Where the rope lies on other rope (a segment's seed point higher than
  // pile_height_diameters times d: a strand on top of another), segments are grown to
  // pile_segment_length_diameters instead of segment_length_diameters: the tight knots the
  // moves leave have crossings 1-2 d apart, which segments of 2.5 d cut across, so that
  // even the true ordering's polyline misses crossings there (docs/PERCEPTION.md, "After
  // the moves"). 0 = the same length everywhere.
  double pile_segment_length_diameters = 1.2;
  double pile_height_diameters = 1.5;
};

// Throws tangled::Error naming the field and value when an option is out of range.
void Validate(const SegmentationOptions& options);

struct SegmentSet {
  std::vector<Segment> segments;
  double rope_diameter_m = 0;     // as given or estimated
  double segment_length_m = 0;    // the target length used
  double point_spacing_m = 0;     // median distance between neighbouring points
  int dropped_points = 0;         // points in segments below min_points or shadowed
  // Lower quartile of the non-zero height differences between neighbouring points: the
  // depth quantisation step where the sensor quantises, else a fraction of the noise.
  double height_quantum_m = 0;
};

// Splits `points_W` (table frame, meters; z = height above the table) into segments.
// Deterministic. Returns no segments for fewer than min_points points. Throws
// tangled::Error for invalid options.
SegmentSet SegmentRope(const std::vector<Vec3>& points_W, const SegmentationOptions& options = {});

}  // namespace tangled::perception
