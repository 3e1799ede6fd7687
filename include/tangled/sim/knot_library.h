// The ten knot configurations of the Tangled paper (easy 1-3, medium 4-7, hard 8-10),
// each built from a planar diagram with explicit over/under and seeded variation of
// shape, size, pose and slack.
//
// Every prime piece is a 2-bridge knot drawn as a 4-plat (Conway's normal form C(a1, a2):
// a1 twists of the middle strand pair, then a2 opposite twists of the top pair, capped at
// both ends), opened at its top-left cap, which lies on the outer face, so both rope ends
// lie outside every loop. Connected sums chain pieces left to right; "+ R1" adds a twist
// loop to the tail of end A, "+ R2" lays the tail of end B over the bottom strand and back.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "tangled/core/geometry.h"

namespace tangled::sim {

struct KnotConfiguration {
  int id = 0;                  // 1..10, as in the paper
  std::string name;            // "loose overhand", ...
  std::string slug;            // "loose-overhand", accepted by FindConfiguration
  std::string knot;            // intended knot type in the knot module's names: "3_1", ...
  std::string difficulty;      // easy | medium | hard
  int crossings = 0;           // crossings of the diagram as laid out
};

const std::vector<KnotConfiguration>& KnotConfigurations();
// By number ("1".."10") or slug or name; throws tangled::Error for anything else.
const KnotConfiguration& FindConfiguration(std::string_view id_or_name);

struct DiagramOptions {
  // Rope diameter (m): strand spacing grows with it so strands do not touch.
  double rope_diameter_m = 0.006;
  // Seeded variation of shape, size, pose and slack; seed 0 is a valid seed.
  std::uint64_t seed = 1;
  // The diagram (with its ends) is scaled and posed to lie in this centred rectangle of
  // the table (m); a diagram that cannot fit is shrunk.
  double max_extent_x_m = 0.85;
  double max_extent_y_m = 0.62;
};

// The 3D "intent" curve of configuration `id` (1..10), end A to end B, meters, table
// frame, roughly centred on the origin: xy is the diagram, z is +1 cm on over-passes
// and -1 cm on under-passes at each crossing (0 elsewhere), which LayOnTable turns into
// physical heights. Throws tangled::Error for an unknown id or invalid options.
Polyline3 ConfigurationCurve(int id, const DiagramOptions& options);

}  // namespace tangled::sim
