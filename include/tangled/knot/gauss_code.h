// Signed Gauss codes (open ropes and closed knot diagrams) and PD codes: the abstract
// diagrams every other part of the knot module works on. Conventions (docs/KNOTS.md):
//  - a crossing's sign is the right-hand rule: +1 when (over direction × under direction)
//    points up (out of the table), with the curve oriented A -> B;
//  - an open-rope Gauss code prints as "O1+ U2+ O3+ U1+ O2+ U3+": per visit from end A,
//    O/U, the crossing label (labels numbered by first visit, Eq. 4), the sign;
//  - a PD code follows KnotInfo/KnotTheory: X[a,b,c,d] lists the four edge labels
//    counter-clockwise starting from the incoming under-strand (so a -> c is the under
//    strand); edges are numbered 1..2n along the orientation.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace tangled::knot {

// One passage of the curve through a crossing.
struct Visit {
  int crossing = 0;   // crossing index, 0-based
  bool over = false;  // true if the curve is the over strand at this passage
  bool operator==(const Visit&) const = default;
};

// A signed Gauss code: the sequence of crossing passages along the curve. Each crossing
// appears exactly twice, once over and once under. For an open rope the sequence runs
// from end A to end B; for a closed diagram it is cyclic.
struct GaussCode {
  std::vector<Visit> visits;
  std::vector<int> signs;  // signs[c] in {+1, -1} for crossing c
  bool closed = false;

  int NumCrossings() const { return static_cast<int>(signs.size()); }
  bool operator==(const GaussCode&) const = default;
};

// A PD code: one entry X[a,b,c,d] per crossing (edge labels 1..2n).
struct PdCode {
  std::vector<std::array<int, 4>> crossings;
};

// Parses "O1+ U2- ..." (tokens separated by spaces or commas; labels any positive
// integers). `closed` says whether the code is of a closed diagram. Throws tangled::Error
// naming the problem: bad token, a label not appearing exactly twice, a label not over
// once and under once, inconsistent signs, or a code that is not planar.
GaussCode ParseGaussCode(const std::string& text, bool closed);

// Prints a Gauss code with labels renumbered by first visit (1-based). "" if no crossing.
std::string ToString(const GaussCode& code);

// Renumbers crossings by first visit (open: from end A; closed: from visit 0).
GaussCode Canonical(const GaussCode& code);

// The same open rope walked from end B (signs are unchanged by reversing the whole curve).
GaussCode Reversed(const GaussCode& code);

// Checks the structure (each crossing once over, once under, signs ±1) and planarity (the
// rotation system defined by the signs is a sphere: V - E + F = 2). Throws tangled::Error.
void ValidateGaussCode(const GaussCode& code);
bool IsPlanar(const GaussCode& code);  // structure assumed valid

// Parses "X[1,5,2,4] X[3,1,4,6] ..." or "[[1,5,2,4],[3,1,4,6],...]" (also KnotInfo's
// "[[1;5;2;4];...]"). "" or "[]" is the zero-crossing unknot. Throws tangled::Error for bad
// syntax, labels not appearing exactly twice, inconsistent orientation, more than one
// component, or a non-planar code.
PdCode ParsePdCode(const std::string& text);
std::string ToString(const PdCode& pd);  // "X[1,5,2,4] X[3,1,4,6] ..."

// Conversions between a closed Gauss code and a PD code (edge 1 enters visit 0).
GaussCode GaussFromPd(const PdCode& pd);  // throws tangled::Error as ParsePdCode
PdCode PdFromGauss(const GaussCode& closed_code);

// The mirror image: every crossing switched (over <-> under, sign negated).
GaussCode Mirror(const GaussCode& code);

// The O/U sequence changes along an open rope (the paper's untangled test counts these).
int OverUnderChanges(const GaussCode& open_code);

}  // namespace tangled::knot
