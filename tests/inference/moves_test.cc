// The moves m1-m8 of §IV-A (and our m9) on small hand-made segment sets: each repairs the kind of
// mistake it is designed for.
#include <gtest/gtest.h>

#include <random>

#include "inference/hand_segments.h"
#include "tangled/core/error.h"
#include "tangled/inference/particle_filter.h"

namespace tangled::inference {
namespace {

using testing::Forward;
using testing::Identity;
using testing::Line;
using testing::SameRope;

Candidate Apply(const Scorer& scorer, Move move, const Ordering& o, int tries, std::uint32_t seed) {
  ParticleFilterOptions options;
  options.tries_per_move = tries;
  std::mt19937 rng(seed);
  Candidate c;
  EXPECT_TRUE(ApplyMove(scorer, move, o, scorer.Sums(o), options, rng, &c));
  return c;
}

TEST(Moves, M1RemovesTheOutlier) {
  const auto set = Line(10, 1);  // segment 10 is 15 cm off the line
  const Scorer scorer(set, DefaultModel());
  Ordering with_outlier = Identity(10);
  with_outlier.push_back({10, false});
  const Candidate c = Apply(scorer, Move::kRemoveWorst, with_outlier, 1, 1);
  EXPECT_TRUE(SameRope(c.ordering, Identity(10)));
  EXPECT_GT(c.score, scorer.Score(with_outlier));
}

TEST(Moves, M1OnASingleSegmentDoesNotApply) {
  const auto set = Line(3);
  const Scorer scorer(set, DefaultModel());
  ParticleFilterOptions options;
  std::mt19937 rng(1);
  Candidate c;
  EXPECT_FALSE(ApplyMove(scorer, Move::kRemoveWorst, Forward({1}), scorer.Sums(Forward({1})), options, rng, &c));
}

TEST(Moves, M2InsertsTheMissingSegmentInPlaceAndDirection) {
  const auto set = Line(10);
  const Scorer scorer(set, DefaultModel());
  const Ordering missing = Forward({0, 1, 2, 3, 5, 6, 7, 8, 9});
  // Only segment 4 is excluded, so any try picks it.
  const Candidate c = Apply(scorer, Move::kAddExcluded, missing, 1, 3);
  EXPECT_TRUE(SameRope(c.ordering, Identity(10)));
}

TEST(Moves, M2WithNothingExcludedDoesNotApply) {
  const auto set = Line(5);
  const Scorer scorer(set, DefaultModel());
  ParticleFilterOptions options;
  std::mt19937 rng(1);
  Candidate c;
  EXPECT_FALSE(ApplyMove(scorer, Move::kAddExcluded, Identity(5), scorer.Sums(Identity(5)), options, rng, &c));
}

TEST(Moves, M3ReplacesTheOutlierByTheMissingSegment) {
  const auto set = Line(10, 1);
  const Scorer scorer(set, DefaultModel());
  const Ordering wrong = Forward({0, 1, 2, 3, 10, 5, 6, 7, 8, 9});  // outlier where 4 belongs
  // After removing the outlier, 4 and the outlier are excluded: enough tries pick 4.
  const Candidate c = Apply(scorer, Move::kReplace, wrong, 20, 5);
  EXPECT_TRUE(SameRope(c.ordering, Identity(10)));
}

TEST(Moves, M4RotatesTheRopeEndsToTheLargestGap) {
  const auto set = Line(10);
  const Scorer scorer(set, DefaultModel());
  const Candidate c = Apply(scorer, Move::kRotate, Forward({6, 7, 8, 9, 0, 1, 2, 3, 4, 5}), 1, 1);
  EXPECT_TRUE(SameRope(c.ordering, Identity(10)));
}

TEST(Moves, M5RelocatesAMisplacedBlock) {
  const auto set = Line(10);
  const Scorer scorer(set, DefaultModel());
  // 400 random blocks: the two blocks that fix it ([6,7] or [3,4,5]) are each drawn with
  // probability ~1.5 % per try, so every seed finds one (failure odds ~1e-5 per seed).
  for (std::uint32_t seed = 1; seed <= 10; ++seed) {
    const Candidate c = Apply(scorer, Move::kRelocateBlock, Forward({0, 1, 2, 6, 7, 3, 4, 5, 8, 9}), 400, seed);
    EXPECT_TRUE(SameRope(c.ordering, Identity(10))) << seed;
  }
}

TEST(Moves, M6SwapsTwoBlocks) {
  const auto set = Line(10);
  const Scorer scorer(set, DefaultModel());
  // Blocks [5,6] and [2,3,4] swapped; the fixing draw has probability ~0.2 % per sample,
  // 8000 samples per call.
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    const Candidate c = Apply(scorer, Move::kSwapBlocks, Forward({0, 1, 5, 6, 2, 3, 4, 7, 8, 9}), 2000, seed);
    EXPECT_TRUE(SameRope(c.ordering, Identity(10))) << seed;
  }
}

TEST(Moves, M7ReversesAReversedBlock) {
  const auto set = Line(10);
  const Scorer scorer(set, DefaultModel());
  Ordering wrong = Forward({0, 1, 2, 6, 5, 4, 3, 7, 8, 9});
  for (int k = 3; k <= 6; ++k) wrong[k].reversed = true;
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    // The start of the block is drawn among 10 positions, 100 times.
    const Candidate c = Apply(scorer, Move::kReverseBlock, wrong, 100, seed);
    EXPECT_TRUE(SameRope(c.ordering, Identity(10))) << seed;
  }
}

TEST(Moves, M8ReinsertsTheTailWhereItBelongs) {
  const auto set = Line(10);
  const Scorer scorer(set, DefaultModel());
  // The tail after segment 4 is scrambled; any cut at or before it repairs all of it,
  // which is 5 of the 9 possible cuts.
  const Ordering wrong = Forward({0, 1, 2, 3, 4, 7, 5, 9, 6, 8});
  int repaired = 0;
  for (std::uint32_t seed = 1; seed <= 40; ++seed) {
    const Candidate c = Apply(scorer, Move::kRelocateTail, wrong, 1, seed);
    repaired += SameRope(c.ordering, Identity(10));
    EXPECT_EQ(c.ordering.size(), wrong.size());
  }
  // Expected 22 of 40 (5/9); binomial 1st percentile ~14.
  EXPECT_GE(repaired, 14);
}

// m9 on a false end the polish stops at: the rope goes on from the end of a line of 30
// segments (0..29) in a curl of 6 (30..35; 2 mm beyond, turned 90 degrees, 40 more per
// segment). The ordering walks the curl between 28 and 29 and stops at 29, the curl's
// first segment 2 mm beyond its end. The truth scores higher, but no step of the polish
// without m9 (reversals, double bridges, chain insertions) raises the score; m9 brings
// the curl behind 29 in one step (here the stretch the curl heads is the curl itself),
// as a move and as the polish's step (d) (ParticleFilterOptions::polish_extend_ends).
TEST(Moves, M9RepairsAFalseEndThePolishStopsAt) {
  const auto set = testing::LineWithCurl(30, 6, 90, 40, 0.002);
  const Scorer scorer(set, DefaultModel());
  Ordering wrong = Identity(29);
  for (int j = 30; j < 36; ++j) wrong.push_back({j, false});
  wrong.push_back({29, false});
  const Ordering truth = Identity(36);
  ASSERT_GT(scorer.Score(truth), scorer.Score(wrong));
  ParticleFilterOptions without;
  without.polish_extend_ends = false;
  int steps = -1;
  EXPECT_EQ(PolishOrdering(scorer, wrong, without, &steps).ordering, wrong);
  EXPECT_EQ(steps, 0);
  ParticleFilterOptions with;
  with.polish_extend_ends = true;
  for (const Ordering& start : {wrong, testing::Reversed(wrong)}) {  // the last end, the first end
    const Candidate c = Apply(scorer, Move::kExtendEnds, start, 1, 1);
    EXPECT_TRUE(SameRope(c.ordering, truth));
    EXPECT_NEAR(c.score, scorer.Score(truth), 1e-9);
    const Candidate polished = PolishOrdering(scorer, start, with, &steps);
    EXPECT_TRUE(SameRope(polished.ordering, truth));
    EXPECT_EQ(steps, 1);
  }
}

// m9 brings the stretch that continues the rope whichever way the ordering walks it: here
// the line 15..19 sits between 9 and 10 (5 cm links), walked forward (15's entry is the
// free end 2 mm beyond the ordering's end at 14) or backward (15's exit is).
TEST(Moves, M9BringsTheStretchForwardOrBackward) {
  const auto set = Line(20);
  const Scorer scorer(set, DefaultModel());
  const Ordering forward = Forward({0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 15, 16, 17, 18, 19, 10, 11, 12, 13, 14});
  Ordering backward = Forward({0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 19, 18, 17, 16, 15, 10, 11, 12, 13, 14});
  for (int k = 10; k < 15; ++k) backward[k].reversed = true;
  for (const Ordering& wrong : {forward, backward, testing::Reversed(forward), testing::Reversed(backward)}) {
    const Candidate c = Apply(scorer, Move::kExtendEnds, wrong, 1, 1);
    EXPECT_TRUE(SameRope(c.ordering, Identity(20)));
    EXPECT_NEAR(c.score, scorer.Score(c.ordering), 1e-9);
  }
}

// m9 with the rest of the rope left out: the excluded segments beyond the end come back as
// the chain the nearest one heads, in order; on the truth it finds nothing better.
TEST(Moves, M9ExtendsAnEndWithTheExcludedChainBeyondIt) {
  const auto set = Line(12, 2);  // segments 12, 13 are off the line
  const Scorer scorer(set, DefaultModel());
  const Candidate c = Apply(scorer, Move::kExtendEnds, Forward({0, 1, 2, 3, 4, 5, 6}), 1, 1);
  EXPECT_TRUE(SameRope(c.ordering, Identity(12)));
  EXPECT_NEAR(c.score, scorer.Score(c.ordering), 1e-9);
  Candidate none;
  std::mt19937 rng(1);
  const Ordering truth = Identity(12);
  if (ApplyMove(scorer, Move::kExtendEnds, truth, scorer.Sums(truth), {}, rng, &none)) {
    EXPECT_LT(none.score, scorer.Score(truth));
  }
}

// The filter runs m9 only when asked (ParticleFilterOptions::extend_ends): off, no time is
// spent in it and no candidate of it wins.
TEST(ParticleFilter, RunsM9OnlyWhenAsked) {
  const auto set = Line(25, 2);
  const Scorer scorer(set, DefaultModel());
  ParticleFilterOptions options;
  const auto off = RunParticleFilter(scorer, set, options);
  EXPECT_EQ(off.summary.best_move_counts[8], 0);
  EXPECT_EQ(off.summary.move_ms[8], 0.0);
  options.extend_ends = true;
  const auto on = RunParticleFilter(scorer, set, options);
  EXPECT_TRUE(SameRope(on.best, Identity(25)));
}

TEST(ParticleFilter, RecoversShuffledLinesFromScratch) {
  int exact = 0;
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    const auto set = Line(25, 2);
    const Scorer scorer(set, DefaultModel());
    ParticleFilterOptions options;
    options.seed = seed;
    const auto r = RunParticleFilter(scorer, set, options);
    exact += SameRope(r.best, Identity(25));
    EXPECT_NE(r.summary.stop_reason, StopReason::kNotRun);
    EXPECT_GE(r.summary.final_score, r.summary.initial_score);
  }
  EXPECT_GE(exact, 19);
}

// The double bridge of the polish: the blocks [2, 3] and [7, 8] swapped (both links at
// two places wrong, as after a bounce off two crossings) come back in one step, which
// random block swaps (m6) find only by luck.
TEST(Polish, SwapsTwoBlocksBackInOneStep) {
  const auto set = Line(10);
  const Scorer scorer(set, DefaultModel());
  int steps = 0;
  const Candidate c = PolishOrdering(scorer, Forward({0, 1, 7, 8, 4, 5, 6, 2, 3, 9}), {}, &steps);
  EXPECT_TRUE(SameRope(c.ordering, Identity(10)));
  EXPECT_EQ(steps, 1);
  EXPECT_DOUBLE_EQ(c.score, scorer.Score(Identity(10)));
}

// A stretch left out (segments 4-8) comes back as a whole, in place and direction.
TEST(Polish, PutsALeftOutStretchBack) {
  const auto set = Line(14, 2);
  const Scorer scorer(set, DefaultModel());
  const Candidate c = PolishOrdering(scorer, Forward({0, 1, 2, 3, 9, 10, 11, 12, 13}), {});
  EXPECT_TRUE(SameRope(c.ordering, Identity(14)));
}

TEST(Polish, ReversesAReversedBlock) {
  const auto set = Line(10);
  const Scorer scorer(set, DefaultModel());
  Ordering o = Forward({0, 1, 2, 6, 5, 4, 3, 7, 8, 9});
  for (int k = 3; k <= 6; ++k) o[k].reversed = true;
  EXPECT_TRUE(SameRope(PolishOrdering(scorer, o, {}).ordering, Identity(10)));
}

// Over random orderings: the result never scores lower than the start, its sums are those
// of the ordering, and the truth stays where it is.
TEST(Polish, NeverLowersTheScoreAndKeepsTheTruth) {
  const auto set = Line(14, 2);
  const Scorer scorer(set, DefaultModel());
  std::mt19937 rng(5);
  for (int t = 0; t < 200; ++t) {
    std::vector<int> ids(16);
    for (int i = 0; i < 16; ++i) ids[i] = i;
    std::shuffle(ids.begin(), ids.end(), rng);
    Ordering o;
    for (int k = 0; k < 2 + static_cast<int>(rng() % 15); ++k) o.push_back({ids[k], static_cast<bool>(rng() & 1u)});
    const Candidate c = PolishOrdering(scorer, o, {});
    EXPECT_GE(c.score, scorer.Score(o)) << t;
    EXPECT_NEAR(c.score, scorer.Score(c.ordering), 1e-9) << t;
  }
  int steps = -1;
  EXPECT_EQ(PolishOrdering(scorer, Identity(14), {}, &steps).ordering, Identity(14));
  EXPECT_EQ(steps, 0);
  ParticleFilterOptions bad;
  bad.junction_radius_diameters = 0;
  EXPECT_THROW(PolishOrdering(scorer, Identity(14), bad), Error);
}

TEST(ParticleFilter, StopsOnEachBudgetAndSaysWhy) {
  const auto set = Line(30, 3);
  const Scorer scorer(set, DefaultModel());
  ParticleFilterOptions options;
  options.max_iterations = 2;
  options.patience = 100;
  auto r = RunParticleFilter(scorer, set, options);
  EXPECT_EQ(r.summary.stop_reason, StopReason::kMaxIterations);
  EXPECT_EQ(r.summary.iterations, 2);
  options.max_iterations = 1000000;
  options.max_time_ms = 20;
  r = RunParticleFilter(scorer, set, options);
  EXPECT_EQ(r.summary.stop_reason, StopReason::kTimeBudget);
  options.max_time_ms = 0;
  options.patience = 3;
  r = RunParticleFilter(scorer, set, options);
  EXPECT_EQ(r.summary.stop_reason, StopReason::kConverged);
  EXPECT_NE(r.summary.Describe().find("converged"), std::string::npos);
  perception::SegmentSet empty;
  empty.rope_diameter_m = 0.006;
  const Scorer empty_scorer(empty, DefaultModel());
  EXPECT_EQ(RunParticleFilter(empty_scorer, empty).summary.stop_reason, StopReason::kNothingToOrder);
}

TEST(ParticleFilter, SameSeedSameOrdering) {
  const auto set = Line(20, 2);
  const Scorer scorer(set, DefaultModel());
  ParticleFilterOptions options;
  options.seed = 9;
  EXPECT_EQ(RunParticleFilter(scorer, set, options).best, RunParticleFilter(scorer, set, options).best);
}

}  // namespace
}  // namespace tangled::inference
