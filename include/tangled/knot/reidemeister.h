// Reidemeister moves on signed Gauss codes (open ropes and closed diagrams), a simplifier
// and a random scrambler. Every move keeps the code planar and, for closed diagrams, the
// knot type; for open ropes RI/RII keep the rope's ambient isotopy class (ends fixed).
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include "tangled/knot/gauss_code.h"

namespace tangled::knot {

// Crossings whose two visits are consecutive: a loop (an edge from a crossing to itself).
std::vector<int> FindReidemeisterI(const GaussCode& code);

// Pairs of crossings (x, y) joined by two edges that bound a face (a bigon) with one
// strand over at both: removable by RII (both kinds: strands in the same or opposite
// directions).
std::vector<std::pair<int, int>> FindReidemeisterII(const GaussCode& code);

// Triangles (faces bounded by three edges between three distinct crossings) with one
// strand over at both of its crossings: where RIII applies. Each is given by its three
// edges (edge k ends at visit k).
std::vector<std::array<int, 3>> FindReidemeisterIII(const GaussCode& code);

// Removes the given crossings (both visits each) and renumbers the rest in order, keeping
// their relative ids. For an RI crossing or an RII pair the result is the moved diagram.
GaussCode RemoveCrossings(const GaussCode& code, const std::vector<int>& crossings);

// The node deletion at an end of an open rope (docs/KNOTS.md): the visit of the end's first
// under-crossing, counted from end A (`at_a`) or end B; the deletion removes every crossing
// visited from the end up to it. With `past_laid_end`, the under-crossings whose over
// strand is the other end's leading run of over passages (that end's piece lying on top)
// are passed over, unless every under-crossing of the end is one of them. -1 when the end
// has no under-crossing.
int NodeDeletionVisit(const GaussCode& code, bool at_a, bool past_laid_end = false);
// The crossings (ids, ascending, each once) of the visits from end A (`at_a`) or end B up
// to and including `visit`: what the node deletion through that visit removes.
std::vector<int> NodeDeletionCrossings(const GaussCode& code, bool at_a, int visit);

// RIII on a triangle found by FindReidemeisterIII: each strand's two passages swap order.
GaussCode ApplyReidemeisterIII(const GaussCode& code, const std::array<int, 3>& triangle_edges);

// Adds an RI loop on `edge` (see embedding: edge k ends at visit k) with the given order
// of passages and sign. The new crossing gets the highest id.
GaussCode AddReidemeisterI(const GaussCode& code, int edge, bool over_first, int sign);

// Adds an RII: pushes a finger of the edge along dart `dart1` over (or under, if
// !first_over) the edge along `dart2`, through the face both darts bound. Precondition:
// the darts are on the same face and belong to different edges (see RandomMove).
GaussCode AddReidemeisterII(const GaussCode& code, int dart1, int dart2, bool first_over);

// One random Reidemeister move (RI/RII additions, RIII, RI/RII removals); `grow` biases
// toward additions. For scrambling diagrams in tests.
GaussCode RandomReidemeisterMove(const GaussCode& code, std::mt19937_64& rng, double grow);

// Scrambles: RI/RII additions until the diagram has at least `min_crossings` crossings,
// then `min_moves` mixing moves (mostly RIII, some RI/RII additions).
GaussCode Scramble(const GaussCode& code, int min_crossings, int min_moves, std::mt19937_64& rng);

struct SimplifyOptions {
  // Diagrams reachable by RIII moves that the simplifier may visit when no RI/RII
  // removal is available, before it stops.
  int max_r3_states = 3000;
  // Randomised rounds of (RII addition + RIII search) tried when the RIII search is stuck.
  int max_up_moves = 60;
  // Diagrams all RIII searches of one call may expand together; bounds the worst case
  // (about 20 µs per diagram of 15 crossings).
  long max_total_states = 20000;
  std::uint64_t seed = 1;
};

// Reduces crossings with RI and RII removals, RIII moves (breadth-first over the RIII
// class) to expose further removals, and seeded random detours through one RII addition.
// Never increases the crossing number of the result. Closed codes only.
GaussCode Simplify(const GaussCode& closed_code, const SimplifyOptions& options = {});

// The connected sum of two closed diagrams (joined at edge 0 of each).
GaussCode ConnectedSum(const GaussCode& a, const GaussCode& b);

}  // namespace tangled::knot
