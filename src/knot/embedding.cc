#include "embedding.h"

#include <string>

#include "tangled/core/error.h"

namespace tangled::knot::internal {

std::string StructureProblem(const GaussCode& code) {
  const int n = code.NumCrossings();
  if (static_cast<int>(code.visits.size()) != 2 * n) {
    return "has " + std::to_string(code.visits.size()) + " visits for " + std::to_string(n) +
           " crossings (need exactly two per crossing)";
  }
  std::vector<int> overs(n, 0), unders(n, 0);
  for (const Visit& v : code.visits) {
    if (v.crossing < 0 || v.crossing >= n) return "refers to a crossing out of range";
    (v.over ? overs : unders)[v.crossing]++;
  }
  for (int c = 0; c < n; ++c) {
    if (overs[c] != 1 || unders[c] != 1) {
      return "crossing " + std::to_string(c + 1) +
             " is not visited exactly once over and once under";
    }
    if (code.signs[c] != 1 && code.signs[c] != -1) {
      return "crossing " + std::to_string(c + 1) + " has a sign other than +1/-1";
    }
  }
  return "";
}

Embedding BuildEmbedding(const GaussCode& code) {
  const int n = code.NumCrossings();
  const int m = static_cast<int>(code.visits.size());
  TANGLED_CHECK(!code.closed || n >= 1, "closed embedding needs a crossing");
  Embedding emb;
  emb.num_edges = NumEdges(code);
  const int num_darts = 2 * emb.num_edges;
  // Vertex ids: crossings 0..n-1; for open codes end A = n, end B = n+1 (one slot each).
  // half[v*4 + slot] = dart leaving v through that slot.
  std::vector<int> leaving(4 * (n + 2), -1);
  // arrive[d] = (vertex*4 + slot) where dart d arrives.
  std::vector<int> arrive(num_darts, -1);
  emb.slot_of_in.assign(m, -1);
  emb.slot_of_out.assign(m, -1);
  for (int k = 0; k < m; ++k) {
    const Visit& v = code.visits[k];
    int in_slot, out_slot;
    if (!v.over) {
      in_slot = 0;
      out_slot = 2;
    } else if (code.signs[v.crossing] > 0) {
      in_slot = 3;
      out_slot = 1;
    } else {
      in_slot = 1;
      out_slot = 3;
    }
    emb.slot_of_in[k] = in_slot;
    emb.slot_of_out[k] = out_slot;
    const int in_edge = k;
    const int out_edge = code.closed ? (k + 1) % m : k + 1;
    const int base = 4 * v.crossing;
    // Forward dart of the in-edge arrives here; backward dart of the in-edge leaves here.
    arrive[2 * in_edge] = base + in_slot;
    leaving[base + in_slot] = 2 * in_edge + 1;
    // Forward dart of the out-edge leaves here; its backward dart arrives here.
    leaving[base + out_slot] = 2 * out_edge;
    arrive[2 * out_edge + 1] = base + out_slot;
  }
  if (!code.closed) {
    const int a = 4 * n, b = 4 * (n + 1);
    leaving[a] = 0;          // forward along edge 0
    arrive[1] = a;           // backward along edge 0 arrives at A
    leaving[b] = 2 * m + 1;  // backward along edge m
    arrive[2 * m] = b;
  }
  emb.next.assign(num_darts, -1);
  for (int d = 0; d < num_darts; ++d) {
    const int at = arrive[d];
    TANGLED_CHECK(at >= 0, "dart without arrival");
    const int vertex = at / 4, slot = at % 4;
    if (vertex >= n) {
      emb.next[d] = leaving[at];  // an end: turn back
    } else {
      emb.next[d] = leaving[4 * vertex + (slot + 3) % 4];  // clockwise neighbour
    }
    TANGLED_CHECK(emb.next[d] >= 0, "dart without successor");
  }
  emb.face_of.assign(num_darts, -1);
  for (int d = 0; d < num_darts; ++d) {
    if (emb.face_of[d] >= 0) continue;
    std::vector<int> darts;
    int e = d;
    while (emb.face_of[e] < 0) {
      emb.face_of[e] = emb.num_faces;
      darts.push_back(e);
      e = emb.next[e];
    }
    emb.face_darts.push_back(std::move(darts));
    ++emb.num_faces;
  }
  return emb;
}

bool EulerIsSphere(const GaussCode& code, const Embedding& embedding) {
  const int n = code.NumCrossings();
  const int vertices = code.closed ? n : n + 2;
  return vertices - embedding.num_edges + embedding.num_faces == 2;
}

}  // namespace tangled::knot::internal
