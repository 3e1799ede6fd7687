// Structural SVM training of the ordering score: the loss-augmented search of the particle
// filter, and weights learned from w = 0 that recover the true orderings of ropes with
// outliers the hand-made way (no simulator: fast and exact).
#include "tangled/learning/training.h"

#include <gtest/gtest.h>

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
  for (int i = 0; i < count; ++i) scene.truth.arclength_m.push_back(0.01 * i);
  return scene;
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

void ExpectWeightsRecoverHeldOutOrderings(bool oracle_adds_inference) {
  std::vector<LabelledScene> training = {LineScene(10, 2), LineScene(14, 3), LineScene(8, 1), LineScene(12, 4)};
  std::vector<const LabelledScene*> pointers;
  for (const auto& s : training) pointers.push_back(&s);
  TrainOptions options;
  options.svm.c = 10;
  options.oracle_adds_inference = oracle_adds_inference;
  const TrainResult r = TrainModel(pointers, options);
  EXPECT_GT(r.model.w[0], 0.0);  // including rope pieces pays ...
  EXPECT_LT(r.model.w[1] + r.model.w[2], 0.0);  // ... long links cost
  int exact = 0;
  for (const auto& [count, outliers] : {std::pair{9, 2}, std::pair{11, 3}, std::pair{13, 1}, std::pair{16, 2}}) {
    const LabelledScene test = LineScene(count, outliers);
    const inference::Scorer scorer(test.perception.segments, r.model);
    const auto best = inference::RunParticleFilter(scorer, test.perception.segments);
    exact += OrderingLoss(test.truth.Ids(), best.best) < 1e-9;
  }
  EXPECT_EQ(exact, 4);
}

TEST(TrainModel, WeightsLearnedFromZeroRecoverHeldOutOrderings) { ExpectWeightsRecoverHeldOutOrderings(false); }

// The oracle that also offers inference's own answer under w trains as well.
TEST(TrainModel, WeightsLearnedWithInferenceInTheOracleRecoverHeldOutOrderings) {
  ExpectWeightsRecoverHeldOutOrderings(true);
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
}

}  // namespace
}  // namespace tangled::learning
