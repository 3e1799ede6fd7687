// Structural SVM training of the ordering score: the loss-augmented search of the particle
// filter, and weights learned from w = 0 that recover the true orderings of ropes with
// outliers the hand-made way (no simulator: fast and exact).
#include "tangled/learning/training.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>

#include "../inference/hand_segments.h"
#include "tangled/core/error.h"

namespace tangled::learning {
namespace {

// A straight rope of `count` pieces and `outliers` stray pieces off it; y = the pieces in order.
LabelledScene LineScene(int count, int outliers) {
  LabelledScene scene;
  scene.path = "line" + std::to_string(count) + "+" + std::to_string(outliers);
  scene.perception.segments = inference::testing::Line(count, outliers);
  scene.truth.ordering = inference::testing::Identity(count);
  // Piece i covers arc lengths [0.01 i, 0.01 i + 0.008]; its median is the middle.
  for (int i = 0; i < count; ++i) scene.truth.arclength_m.push_back(0.01 * i + 0.004);
  scene.rope_diameter_m = 0.008;
  return scene;
}

inference::Ordering Reversed(const inference::Ordering& o) {
  inference::Ordering r(o.rbegin(), o.rend());
  for (auto& s : r) s.reversed = !s.reversed;
  return r;
}

// The strand-jump loss ignores what does not change the intersection graph (short pieces
// side by side walked in another order), and counts what does: a jump over a stretch of
// rope, a piece that is not rope, an end away from the rope's end.
TEST(StrandJumpLoss, CountsJumpsBetweenStrandsAndMisplacedEndsOnly) {
  const LabelledScene scene = LineScene(12, 2);  // segments 12 and 13 are not rope
  const StrandJumpLoss loss(scene, 3.0);         // 3 d = 24 mm
  const inference::Ordering& y = scene.truth.ordering;
  EXPECT_EQ(loss(y), 0.0);
  EXPECT_EQ(loss(Reversed(y)), 0.0);  // the rope walked from its other end

  inference::Ordering swapped = y;  // two neighbouring pieces walked in the other order
  std::swap(swapped[5], swapped[6]);
  EXPECT_EQ(loss(swapped), 0.0);
  EXPECT_GT(OrderingLoss(scene.truth.Ids(), swapped), 0.1);  // which Eq. 2 counts

  const double unit = 1.0 / 13;  // |y| + 1 = 13 links and ends
  inference::Ordering skip = y;  // leaves out pieces 4-7 (40 mm): one bad link
  skip.erase(skip.begin() + 4, skip.begin() + 8);
  EXPECT_NEAR(loss(skip), unit, 1e-12);
  inference::Ordering stray = y;  // a stray piece in the middle: the links to and from it
  stray.insert(stray.begin() + 6, inference::OrderedSegment{12, false});
  EXPECT_NEAR(loss(stray), 2 * unit, 1e-12);
  inference::Ordering late = y;  // starts 30 mm along the rope: one end off
  late.erase(late.begin(), late.begin() + 3);
  EXPECT_NEAR(loss(late), unit, 1e-12);
  inference::Ordering flipped = y;  // one piece walked backwards: 8 mm detours, within 3 d
  flipped[4].reversed = true;
  EXPECT_EQ(loss(flipped), 0.0);
  EXPECT_NEAR(StrandJumpLoss(scene, 0.5)(flipped), 2 * unit, 1e-12);  // beyond 0.5 d they count
  EXPECT_EQ(loss({}), 1.0);
  EXPECT_THROW(StrandJumpLoss(scene, 0.0), Error);
}

TEST(LossAugmentedSearch, AScoreBonusOfTheLossDrivesTheFilterAwayFromTheTruth) {
  const LabelledScene scene = LineScene(12, 2);
  const std::vector<int> y = scene.truth.Ids();
  const inference::Scorer scorer(scene.perception.segments, inference::DefaultModel());
  int far = 0;
  for (std::uint32_t seed = 1; seed <= 10; ++seed) {
    inference::ParticleFilterOptions plain;
    plain.seed = seed;
    const auto p = inference::RunParticleFilter(scorer, scene.perception.segments, plain);
    EXPECT_LT(OrderingLoss(y, p.best), 0.05) << "seed " << seed;
    inference::ParticleFilterOptions augmented = plain;
    augmented.score_bonus = [&y](const inference::Ordering& o) { return 100 * OrderingLoss(y, o); };
    const auto a = inference::RunParticleFilter(scorer, scene.perception.segments, augmented);
    // The reported score is Psi plus the bonus of the ordering returned.
    EXPECT_NEAR(a.best_score, scorer.Score(a.best) + 100 * OrderingLoss(y, a.best), 1e-9);
    far += OrderingLoss(y, a.best) > 0.3;
  }
  EXPECT_GE(far, 9);
}

// How many of four held-out line scenes `model` orders exactly.
int ExactHeldOut(const inference::Model& model) {
  int exact = 0;
  for (const auto& [count, outliers] : {std::pair{9, 2}, std::pair{11, 3}, std::pair{13, 1}, std::pair{16, 2}}) {
    const LabelledScene test = LineScene(count, outliers);
    const inference::Scorer scorer(test.perception.segments, model);
    const auto best = inference::RunParticleFilter(scorer, test.perception.segments);
    exact += OrderingLoss(test.truth.Ids(), best.best) < 1e-9;
  }
  return exact;
}

void ExpectWeightsRecoverHeldOutOrderings(bool oracle_adds_inference, TrainingLoss loss = TrainingLoss::kEq2,
                                          std::optional<inference::Model> prior = std::nullopt, double c = 10) {
  std::vector<LabelledScene> training = {LineScene(10, 2), LineScene(14, 3), LineScene(8, 1), LineScene(12, 4)};
  std::vector<const LabelledScene*> pointers;
  for (const auto& s : training) pointers.push_back(&s);
  TrainOptions options;
  options.svm.c = c;
  options.oracle_adds_inference = oracle_adds_inference;
  options.loss = loss;
  options.prior = prior;
  const TrainResult r = TrainModel(pointers, options);
  if (!prior) {
    EXPECT_GT(r.model.w[0], 0.0);                 // including rope pieces pays ...
    EXPECT_LT(r.model.w[1] + r.model.w[2], 0.0);  // ... long links cost
  }
  EXPECT_EQ(ExactHeldOut(r.model), 4);
}

TEST(TrainModel, WeightsLearnedFromZeroRecoverHeldOutOrderings) { ExpectWeightsRecoverHeldOutOrderings(false); }

// The oracle that also offers inference's own answer under w trains as well.
TEST(TrainModel, WeightsLearnedWithInferenceInTheOracleRecoverHeldOutOrderings) {
  ExpectWeightsRecoverHeldOutOrderings(true);
}

TEST(TrainModel, WeightsLearnedWithTheStrandJumpLossRecoverHeldOutOrderings) {
  ExpectWeightsRecoverHeldOutOrderings(false, TrainingLoss::kStrandJumps);
}

// From a prior that gets the orderings wrong (it pays for long links), training with a
// large C still moves the weights to ones that get them right.
TEST(TrainModel, WeightsLearnedFromABadPriorRecoverHeldOutOrderings) {
  inference::Model bad;
  bad.w[1] = 1.0;
  bad.w[2] = 1.0;
  ASSERT_EQ(ExactHeldOut(bad), 0);
  ExpectWeightsRecoverHeldOutOrderings(false, TrainingLoss::kStrandJumps, bad, 1000);
}

// With a prior and a small C the weights stay near the prior.
TEST(TrainModel, APriorHoldsTheWeightsNearItWhenCIsSmall) {
  const LabelledScene scene = LineScene(10, 2);
  TrainOptions options;
  options.svm.c = 1e-4;
  options.prior = inference::DefaultModel();
  const TrainResult r = TrainModel({&scene}, options);
  for (int k = 0; k < inference::kNumFeatures; ++k)
    EXPECT_NEAR(r.model.w[k], options.prior->w[k], 0.01) << "w" << k + 1;
  EXPECT_NO_THROW(ParseTrainingLoss("jumps"));
  EXPECT_THROW(ParseTrainingLoss("hinge"), Error);
}

// A weight scale s_k makes moving w_k s_k² times cheaper: from the bad prior with a C too
// small for the unscaled weights to leave it, scaling the two link weights (phi2, phi3) lets
// them alone fix the orderings, and the other weights stay nearer the prior than without.
TEST(TrainModel, AWeightScaleLetsThatWeightMoveAndHoldsTheOthers) {
  inference::Model bad;
  bad.w[1] = 1.0;
  bad.w[2] = 1.0;
  std::vector<LabelledScene> training = {LineScene(10, 2), LineScene(14, 3), LineScene(8, 1), LineScene(12, 4)};
  std::vector<const LabelledScene*> pointers;
  for (const auto& s : training) pointers.push_back(&s);
  TrainOptions options;
  options.svm.c = 0.1;
  options.loss = TrainingLoss::kStrandJumps;
  options.prior = bad;
  const TrainResult plain = TrainModel(pointers, options);
  options.weight_scale[1] = options.weight_scale[2] = 10;
  const TrainResult scaled = TrainModel(pointers, options);
  auto moved_others = [&bad](const inference::Model& m) {
    double sq = 0;
    for (int k = 0; k < inference::kNumFeatures; ++k)
      if (k != 1 && k != 2) sq += (m.w[k] - bad.w[k]) * (m.w[k] - bad.w[k]);
    return std::sqrt(sq);
  };
  std::printf("plain: %d exact, others moved %.3f, w2 %.3f; scaled: %d exact, others moved %.3f, w2 %.3f\n",
              ExactHeldOut(plain.model), moved_others(plain.model), plain.model.w[1], ExactHeldOut(scaled.model),
              moved_others(scaled.model), scaled.model.w[1]);
  EXPECT_EQ(ExactHeldOut(plain.model), 0);  // C = 0.1 holds the unscaled weights at the bad prior
  EXPECT_EQ(ExactHeldOut(scaled.model), 4);
  EXPECT_LT(moved_others(scaled.model), moved_others(plain.model));
  EXPECT_LT(scaled.model.w[1], plain.model.w[1]);
  TrainOptions bad_scale;
  bad_scale.weight_scale[9] = 0;
  EXPECT_THROW(TrainModel({&training[0]}, bad_scale), Error);
}

TEST(TrainModel, RefusesNoLabelledSceneAndBadOptions) {
  LabelledScene empty;
  EXPECT_THROW(TrainModel({&empty}, {}), Error);
  TrainOptions bad;
  bad.svm.c = -1;
  const LabelledScene scene = LineScene(5, 0);
  EXPECT_THROW(TrainModel({&scene}, bad), Error);
  TrainOptions bad_inference;
  bad_inference.inference_filter.particles = 0;
  EXPECT_THROW(TrainModel({&scene}, bad_inference), Error);
  TrainOptions bad_tolerance;
  bad_tolerance.jump_tolerance_diameters = 0;
  EXPECT_THROW(TrainModel({&scene}, bad_tolerance), Error);
}

}  // namespace
}  // namespace tangled::learning
