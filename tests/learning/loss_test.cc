#include "tangled/learning/loss.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

namespace tangled::learning {
namespace {

// Rounding of pow(); the paper's figures are given to 3-4 digits.
constexpr double kTolerance = 1e-9;

TEST(Loss, PaperWorkedExampleGivesItsStreaksAndLoss) {
  // §IV-B of the Tangled paper.
  const std::vector<int> y = {1, 3, 4, 5, 7, 6, 10, 9, 8};
  const std::vector<int> y_hat = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  const LossTerms terms = ComputeLoss(y, y_hat);
  EXPECT_EQ(terms.solution_size, 9);
  EXPECT_EQ(terms.differing_neighbours, 1);  // X = {1}
  EXPECT_EQ(terms.same_streaks, std::vector<int>({3}));  // V = {(3,4,5)}
  std::vector<int> opposite = terms.opposite_streaks;
  std::sort(opposite.begin(), opposite.end());
  EXPECT_EQ(opposite, std::vector<int>({2, 3}));  // W = {(10,9,8), (7,6)}
  const double d = std::pow(1 + std::pow(3, 1.5) + 0.5 * (std::pow(3, 1.5) + std::pow(2, 1.5)),
                            1 / 1.5);
  EXPECT_NEAR(terms.similarity, d, kTolerance);
  EXPECT_NEAR(terms.similarity, 4.706, 5e-4);
  EXPECT_NEAR(terms.loss, 0.4771, 5e-5);
}

TEST(Loss, PerfectOrderingHasZeroLoss) {
  const std::vector<int> y = {4, 2, 9, 0, 7};
  EXPECT_DOUBLE_EQ(Loss(y, y), 0.0);
}

TEST(Loss, ExtraSegmentsBeyondTheEndsAreNotPenalised) {
  EXPECT_DOUBLE_EQ(Loss({1, 2, 3}, {0, 1, 2, 3, 4}), 0.0);
}

TEST(Loss, ReversedOrderingIsDiscountedNotZero) {
  const std::vector<int> y = {0, 1, 2, 3, 4, 5, 6, 7};
  const std::vector<int> reversed(y.rbegin(), y.rend());
  // One opposite streak of length M: D = (½ M^1.5)^(1/1.5) = 2^(-2/3) M.
  EXPECT_NEAR(Loss(y, reversed), 1 - std::pow(2.0, -2.0 / 3.0), kTolerance);
}

TEST(Loss, NothingInCommonIsTotalLoss) {
  EXPECT_DOUBLE_EQ(Loss({1, 2, 3}, {4, 5, 6}), 1.0);
  EXPECT_DOUBLE_EQ(Loss({1, 2, 3}, {}), 1.0);
  EXPECT_DOUBLE_EQ(Loss({}, {}), 0.0);
}

TEST(Loss, DroppingASegmentFromTheMiddleCostsMoreThanFromTheEnd) {
  const std::vector<int> y = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  const double middle = Loss(y, {0, 1, 2, 3, 5, 6, 7, 8, 9});
  const double end = Loss(y, {0, 1, 2, 3, 4, 5, 6, 7, 8});
  EXPECT_GT(middle, end);
  EXPECT_GT(end, 0.0);
}

TEST(Loss, RandomOrderingsStayInUnitIntervalAndZeroOnlyWhenContained) {
  std::mt19937 rng(20261213);
  for (int trial = 0; trial < 2000; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 30);
    std::vector<int> y(n);
    std::iota(y.begin(), y.end(), 0);
    std::shuffle(y.begin(), y.end(), rng);
    std::vector<int> y_hat(y.begin(), y.begin() + static_cast<long>(rng() % (n + 1)));
    std::shuffle(y_hat.begin(), y_hat.end(), rng);
    const double loss = Loss(y, y_hat);
    ASSERT_GE(loss, 0.0);
    ASSERT_LE(loss, 1.0);
    if (loss == 0.0) {
      // Then y must be a same-direction run of ŷ: here ŷ ⊆ y, so ŷ == y.
      ASSERT_EQ(y_hat, y);
    }
  }
}

}  // namespace
}  // namespace tangled::learning
