#include "tangled/learning/loss.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "tangled/core/error.h"

namespace tangled::learning {
namespace {

constexpr double kNormExponent = 1.5;  // the L-1.5 norm of Eq. (2)
constexpr double kOppositeDiscount = 0.5;

// Position of every id in a sequence; checks ids are valid and unique.
std::unordered_map<int, int> Positions(const std::vector<int>& sequence) {
  std::unordered_map<int, int> position;
  position.reserve(sequence.size() * 2);
  for (int i = 0; i < static_cast<int>(sequence.size()); ++i) {
    TANGLED_CHECK(sequence[i] >= 0, "vertex ids in an ordering must be non-negative");
    const bool inserted = position.emplace(sequence[i], i).second;
    TANGLED_CHECK(inserted, "a vertex appears twice in an ordering");
  }
  return position;
}

}  // namespace

LossTerms ComputeLoss(const std::vector<int>& solution, const std::vector<int>& inferred) {
  LossTerms terms;
  terms.solution_size = static_cast<int>(solution.size());
  const auto in_inferred = Positions(inferred);
  Positions(solution);  // validates the solution too
  if (solution.empty()) {
    terms.loss = inferred.empty() ? 0.0 : 1.0;
    return terms;
  }

  // step[i] describes the pair (y_i, y_{i+1}): +1 if it is consecutive in ŷ in the same
  // direction, -1 if consecutive but reversed, 0 otherwise.
  const int m = terms.solution_size;
  std::vector<int> step(static_cast<std::size_t>(std::max(m - 1, 0)), 0);
  for (int i = 0; i + 1 < m; ++i) {
    const auto a = in_inferred.find(solution[i]);
    const auto b = in_inferred.find(solution[i + 1]);
    if (a == in_inferred.end() || b == in_inferred.end()) continue;
    const int delta = b->second - a->second;
    if (delta == 1 || delta == -1) step[i] = delta;
  }

  // Maximal runs of equal non-zero steps are the streaks; a run of k steps covers k + 1
  // vertices. Vertices of y present in ŷ and in no streak share no neighbour: X.
  std::vector<bool> in_streak(static_cast<std::size_t>(m), false);
  for (int i = 0; i + 1 < m;) {
    if (step[i] == 0) {
      ++i;
      continue;
    }
    int j = i;
    while (j + 1 < m - 1 && step[j + 1] == step[i]) ++j;
    const int length = j - i + 2;
    (step[i] > 0 ? terms.same_streaks : terms.opposite_streaks).push_back(length);
    for (int k = i; k <= j + 1; ++k) in_streak[k] = true;
    i = j + 1;
  }
  for (int i = 0; i < m; ++i) {
    if (!in_streak[i] && in_inferred.count(solution[i])) ++terms.differing_neighbours;
  }

  double sum = terms.differing_neighbours;
  for (int length : terms.same_streaks) sum += std::pow(length, kNormExponent);
  for (int length : terms.opposite_streaks) sum += kOppositeDiscount * std::pow(length, kNormExponent);
  terms.similarity = std::pow(sum, 1.0 / kNormExponent);
  terms.loss = std::clamp((m - terms.similarity) / m, 0.0, 1.0);
  return terms;
}

double Loss(const std::vector<int>& solution, const std::vector<int>& inferred) {
  return ComputeLoss(solution, inferred).loss;
}

}  // namespace tangled::learning
