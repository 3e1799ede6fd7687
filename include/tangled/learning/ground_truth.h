// Ground-truth orderings y of §IV-B for simulator scenes: which segments of a perception
// result are rope and in which order and direction the rope runs through them, from the
// simulator's per-pixel arc lengths (truth.json "rope_pixels").
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <unordered_map>
#include <vector>

#include "tangled/inference/score.h"
#include "tangled/perception/perception.h"

namespace tangled::learning {

// Arc length from end A (meters) of the rope seen at each pixel index (v * width + u).
using PixelArcLengths = std::unordered_map<int, double>;

// Reads truth.json's "rope_pixels" ([[pixel_index, arclength_m], ...]). Throws
// tangled::Error naming `name` when the key is missing or an entry is malformed
// (negative index, non-finite or negative arc length).
PixelArcLengths ParseRopePixels(const nlohmann::json& truth, const std::string& name);

struct GroundTruthOptions {
  // A segment is rope when at least this share of its points are rope pixels; the rest
  // (table noise, shadows, speckle) are left out of y.
  double min_rope_fraction = 0.5;
  // A segment's direction comes from its points whose arc length lies within this many
  // segment lengths (at least one rope diameter) of the segment's median arc length; the
  // others are pixels of another strand (at a crossing) and would decide the direction.
  double arclength_window_lengths = 1.0;
};

// Throws tangled::Error naming the field and value when an option is out of range.
void Validate(const GroundTruthOptions& options);

struct GroundTruthOrdering {
  // y: the rope segments sorted by arc length, each directed so that a -> b (or b -> a
  // when reversed) runs with increasing arc length.
  inference::Ordering ordering;
  std::vector<double> arclength_m;  // median arc length of each ordered segment's points
  std::vector<int> not_rope;        // segments left out (mostly not rope pixels)
  // Segment ids of y in order, the vertex sequence Eq. (2) compares.
  std::vector<int> Ids() const;
};

// The true ordering of `perception`'s segments. rope_cloud_index must index the
// organised cloud whose pixels `pixels` describes (the simulator's cloud.pcd). A segment's
// direction is the sign of the covariance between its points' positions along a -> b and
// their arc lengths, over the points of its own stretch of rope (within
// arclength_window_lengths of its median arc length). Throws tangled::Error for invalid
// options.
GroundTruthOrdering TrueOrdering(const perception::PerceptionResult& perception, const PixelArcLengths& pixels,
                                 const GroundTruthOptions& options = {});

}  // namespace tangled::learning
