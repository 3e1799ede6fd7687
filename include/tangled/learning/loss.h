// The loss of the Tangled paper, Eq. (2): how far an inferred ordering of rope segments
// is from the ground-truth ordering. 0 for a perfect ordering, up to 1.
#pragma once

#include <vector>

namespace tangled::learning {

// The parts of Eq. (2) for one pair of orderings, for tests and reports.
struct LossTerms {
  int solution_size = 0;              // M(y): vertices in the solution
  int differing_neighbours = 0;       // |X(y, ŷ)|
  std::vector<int> same_streaks;      // |V_i|: runs matching in the same direction
  std::vector<int> opposite_streaks;  // |W_i|: runs matching in the opposite direction
  double similarity = 0.0;            // D(y, ŷ)
  double loss = 0.0;                  // Δ(y, ŷ) = (M - D) / M, clamped to [0, 1]
};

// Eq. (2) of the Tangled paper. `solution` (y) and `inferred` (ŷ) are sequences of
// vertex (segment) ids along the rope; ids are non-negative and appear at most once in
// each. X holds the vertices present in both whose neighbours in y and in ŷ have
// nothing in common; a streak is a maximal run of at least two consecutive vertices of y
// that are also consecutive in ŷ, all in the same direction (V) or all reversed (W).
//   D = (|X| + Σ|V_i|^1.5 + ½ Σ|W_i|^1.5)^(1/1.5),   Δ = (M − D) / M.
// Streak sizes add up to at most M and t^1.5 is convex, so D <= M and Δ lies in [0, 1];
// Δ = 0 iff y appears in ŷ as one run in the same direction (extra vertices in ŷ
// beyond y's ends are not penalised, as in the paper). An empty solution has loss 0
// against an empty inference and 1 otherwise. Aborts (TANGLED_CHECK) on negative or
// repeated ids.
LossTerms ComputeLoss(const std::vector<int>& solution, const std::vector<int>& inferred);

// Δ(y, ŷ) alone.
double Loss(const std::vector<int>& solution, const std::vector<int>& inferred);

}  // namespace tangled::learning
