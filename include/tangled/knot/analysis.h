// What the knot module concludes about a diagram: invariants, knot type, the untangled
// tests of the paper (§V) and the optimal untangling plan (§VI, Table III's "optimal
// #steps"). See docs/KNOTS.md.
#pragma once

#include <string>
#include <vector>

#include "tangled/knot/gauss_code.h"
#include "tangled/knot/laurent.h"

namespace tangled::knot {

// Yes / no / undecided: the answer of a test that never guesses.
enum class Verdict { kYes, kNo, kUndecided };
std::string ToString(Verdict v);  // "yes", "no", "undecided"

// What is known about one closed diagram.
struct ClosedAnalysis {
  int crossings = 0;             // crossings of the given diagram
  int simplified_crossings = 0;  // after the Reidemeister simplifier
  GaussCode simplified;          // the simplified diagram
  Laurent jones;                 // V(t), V(unknot) = 1
  Laurent alexander;             // Δ(t), lowest power 0, Δ(1) = +1
  // Identification against the KnotInfo table (knot_table.h): "unknot", "3_1", "3_1*",
  // "3_1#4_1", "a|b" for an unresolved tie, "unknown".
  std::string knot;
  // Is the diagram the unknot? yes = simplified to 0 crossings; no = Jones or Alexander
  // differs from 1; undecided otherwise.
  Verdict is_unknot = Verdict::kUndecided;
};

// Simplifies, computes both invariants and identifies. Precondition: a valid closed code.
ClosedAnalysis AnalyzeClosedDiagram(const GaussCode& closed_code);

// Budget of the optimal-plan search.
struct PlanOptions {
  // Distinct diagrams the breadth-first search may expand before giving up (tens of µs
  // each for ropes of ~15 crossings).
  int max_states = 50000;
};

// The optimal untangling plan: fewest moves of the paper's three kinds (RI, RII, node
// deletion at an end) from an open rope to the paper's untangled state (at most one O/U
// change along the rope). Moves are defined on the Gauss code in docs/KNOTS.md.
struct UntanglePlan {
  int moves = -1;                  // -1 = not found within the budget
  std::vector<std::string> steps;  // e.g. "RI(2)", "RII(1,3)", "delete@A(1)", "delete@B(4)"
  bool budget_exhausted = false;
  int states_expanded = 0;
};
UntanglePlan OptimalUntanglingPlan(const GaussCode& open_code, const PlanOptions& options = {});

// The two combinatorial closures of an open-rope Gauss code (no geometry): the end arc
// from B back to A drawn over every strand, or under every strand, along a shortest path
// through the faces. For a rope whose ends lie on the outer face (as a rope spread on a
// table usually does) these are the closures "A lifted" and "B lifted" of rope.h.
GaussCode OverClosure(const GaussCode& open_code);
GaussCode UnderClosure(const GaussCode& open_code);

struct OpenRopeAnalysis {
  ClosedAnalysis closure_a;      // the closure lifting end A (knot type reported for the rope)
  ClosedAnalysis closure_b;      // the closure lifting end B
  bool untangled_paper = false;  // at most one O/U change along the rope
  // Rigorous: yes if a closure simplifies to 0 crossings; no if both closures have Jones
  // or Alexander ≠ 1; undecided otherwise.
  Verdict untangled_rigorous = Verdict::kUndecided;
  UntanglePlan plan;
};

// Analyses an open rope given its Gauss code and its two closures (from geometry,
// rope.h, or OverClosure/UnderClosure).
OpenRopeAnalysis AnalyzeOpenRope(const GaussCode& open_code, const GaussCode& closure_a,
                                 const GaussCode& closure_b, const PlanOptions& options = {});
// Same with the combinatorial closures: closure_a = OverClosure, closure_b = UnderClosure.
OpenRopeAnalysis AnalyzeOpenRope(const GaussCode& open_code, const PlanOptions& options = {});

}  // namespace tangled::knot
