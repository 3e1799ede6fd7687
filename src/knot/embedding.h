// The planar embedding (rotation system) that a signed Gauss code defines, and its faces.
// Private to the knot module.
//
// Edges: edge k ends at visit k; for an open rope edge 0 starts at end A and edge 2n ends
// at end B, for a closed diagram edge k starts at visit k-1 (mod 2n). So visit k has
// in-edge k and out-edge k+1 (mod 2n when closed).
// Slots at a crossing, counter-clockwise: 0 = incoming under, 2 = outgoing under; for a
// positive crossing 3 = incoming over, 1 = outgoing over; negative: 1 in, 3 out. This is
// the PD convention X[a,b,c,d] = slots 0,1,2,3.
// Darts: dart 2e runs along edge e forward (with the orientation), 2e+1 backward; every
// dart has its face on its left.
#pragma once

#include <array>
#include <vector>

#include "tangled/knot/gauss_code.h"

namespace tangled::knot::internal {

struct Embedding {
  int num_edges = 0;
  std::vector<int> next;     // dart -> next dart around the face on its left
  std::vector<int> face_of;  // dart -> face id
  int num_faces = 0;
  std::vector<std::vector<int>> face_darts;  // each face's darts in boundary order
  // Where each visit's slots are: slot_of_in[k], slot_of_out[k] at crossing visits[k].
  std::vector<int> slot_of_in, slot_of_out;

  int LeftFace(int edge) const { return face_of[2 * edge]; }
  int RightFace(int edge) const { return face_of[2 * edge + 1]; }
};

inline int NumEdges(const GaussCode& code) {
  const int m = static_cast<int>(code.visits.size());
  return code.closed ? m : m + 1;
}

// Builds the rotation system and traces the faces. Precondition: the structure is valid
// (each crossing visited once over and once under) and, for a closed code, n >= 1.
Embedding BuildEmbedding(const GaussCode& code);

// V - E + F == 2.
bool EulerIsSphere(const GaussCode& code, const Embedding& embedding);

// Structural check only (no planarity); returns an empty string or the problem.
std::string StructureProblem(const GaussCode& code);

}  // namespace tangled::knot::internal
