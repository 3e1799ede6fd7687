// The knot module's entry point for ropes: from the 3D centreline of an open rope to its
// crossings, intersection graph (paper §V, Eq. 4), Gauss code, knot type, untangled tests
// and the optimal untangling plan. See docs/KNOTS.md for every convention used here.
#pragma once

#include <string>
#include <vector>

#include "tangled/core/geometry.h"
#include "tangled/knot/analysis.h"  // Verdict
#include "tangled/knot/gauss_code.h"

namespace tangled::knot {

struct RopeCrossing {
  int label = 0;                       // L of the paper's Eq. (4): order of first visit from end A
                                       // (the ends are not crossings; crossing labels are 1..n)
  Vec2 p_xy_m = Vec2::Zero();          // where the projections cross, table plane (m)
  double s_over_m = 0;                 // arc length from end A of the over strand at the crossing
  double s_under_m = 0;                // arc length from end A of the under strand
  double z_over_m = 0, z_under_m = 0;  // heights of the two strands there
  int sign = 0;                        // +1 / -1, right-hand rule with the rope oriented A -> B
};

// One vertex of the intersection graph 𝒢 (paper §V): an end or a crossing.
struct GraphVertex {
  int label = 0;  // 0 = end A, 1..n = crossings by first visit from A (Eq. 4), n+1 = end B
  bool is_end = false;
  Vec2 p_xy_m = Vec2::Zero();  // position on the table plane (m)
};

// One edge of 𝒢: the rope piece between consecutive vertices v1 -> v2 (walking A -> B).
struct GraphEdge {
  int v1 = 0, v2 = 0;  // vertex labels as above
  // C(e) = (X(v2, v1), X(v1, v2)) of the paper: +1 if the edge is over at that end
  // (or that end is a rope end), -1 if under. c.first is the v1 end, c.second the v2 end.
  int c_first = 0, c_second = 0;
};

struct IntersectionGraph {
  std::vector<GraphVertex> vertices;  // sorted by label: A, 1..n, B
  std::vector<GraphEdge> edges;       // 2n + 1 edges in rope order from A to B
};

struct RopeKnotSummary {
  std::vector<RopeCrossing> crossings;  // sorted by label
  std::string gauss_code;               // printed Gauss code of the open rope, A to B
  std::string knot;                     // "unknot", "3_1", "3_1*", "3_1#4_1", "unknown", ...
  bool untangled_paper = false;         // the paper's test (at most one O/U change)
  Verdict untangled_rigorous = Verdict::kUndecided;
  int optimal_moves = -1;  // fewest RI/RII/node-deletion moves; -1 = not found
  // --- beyond the contract ---
  std::vector<std::string> optimal_plan;  // the moves, e.g. "RII(2,3)", "delete@A(1)"
  std::string knot_from_b;                // knot type of the closure lifting end B instead
  IntersectionGraph graph;                // 𝒢 with labels and C(e)
};

// Crossings of the rope's projection onto the table plane (z = 0, z up), over/under by
// height, Gauss code, knot type of the closures, untangled tests, optimal move count.
// `rope_W` is an open polyline from end A to end B in meters. The knot type is that of
// the closure lifting end A (docs/KNOTS.md, "Closures"). Throws tangled::Error for fewer
// than 2 points or non-finite coordinates (or coordinates beyond ±1e6 m).
RopeKnotSummary AnalyzeRope(const Polyline3& rope_W);

// The crossings of the rope's projection alone, sorted by label (Eq. 4). Robust to nearly
// parallel strands and to crossings on a vertex (exact predicates after a deterministic
// sub-micrometre perturbation). Same preconditions and errors as AnalyzeRope.
std::vector<RopeCrossing> FindRopeCrossings(const Polyline3& rope_W);

// The open-rope Gauss code of a polyline (crossings as FindRopeCrossings).
GaussCode RopeGaussCode(const Polyline3& rope_W);

// The open-rope Gauss code of a summary's crossings with crossing id = label - 1, so that
// ids in moves (FindReidemeisterI/II, RemoveCrossings) and the summary's labels agree.
// Passages are ordered by arc length. Requires labels 1..n (TANGLED_CHECK).
GaussCode LabelledGaussCode(const RopeKnotSummary& summary);

// The intersection graph 𝒢 of the paper from the rope's crossings.
IntersectionGraph BuildIntersectionGraph(const Polyline3& rope_W,
                                         const std::vector<RopeCrossing>& crossings);

// The closed diagram of the closure "end `lifted` (A or B) drawn over every strand out to
// far away, then back under every strand to the other end", computed geometrically.
GaussCode RopeClosure(const Polyline3& rope_W, char lifted_end);

// Same comparison the evaluation uses: equal Gauss codes up to reversing the rope
// (walking from B instead of A, which relabels crossings). Throws tangled::Error if
// either is not a valid open-rope Gauss code.
bool SameGaussCodeUpToReversal(const std::string& a, const std::string& b);

}  // namespace tangled::knot
