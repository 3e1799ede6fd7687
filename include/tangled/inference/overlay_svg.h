// The figure of `tangled infer --svg`: a top view (table frame, seen from above, x right,
// y up) of the cloud's rope points, the segments, the inferred ordering as a path coloured
// from end A (blue) to end B (red), and the crossings with their labels and O/U marks.
#pragma once

#include <string>

#include "tangled/inference/infer.h"

namespace tangled::inference {

struct OverlaySvgOptions {
  int width_px = 900;        // of the drawing; the height follows the rope's aspect ratio
  double margin_m = 0.03;    // around the rope points
  int max_points = 6000;     // rope points drawn at most (evenly subsampled)
};

// The SVG document (a string; write it with tangled::WriteFileAtomically). An inference
// that found no rope gives a figure saying so.
std::string OverlaySvg(const InferResult& result, const OverlaySvgOptions& options = {});

}  // namespace tangled::inference
