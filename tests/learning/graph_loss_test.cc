// The training loss that is the intersection graph itself (GraphLoss, Δ_graph): its counting
// on a hand-made rope with one crossing, and weights trained with it from a bad prior that
// get the graphs of held-out scenes right. No simulator: the scenes are built by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "../inference/hand_segments.h"
#include "tangled/core/error.h"
#include "tangled/knot/rope.h"
#include "tangled/learning/evaluation.h"
#include "tangled/learning/training.h"

namespace tangled::learning {
namespace {

using inference::Ordering;
using inference::testing::Identity;
using inference::testing::Reversed;

// A rope along the polyline `corners` (table plane, meters) cut into 1 cm pieces (8 mm
// piece, 2 mm gap), height `height_m(s)` at arc length s, plus `outliers` stray pieces far
// off it. The truth (centreline, crossings, Gauss code) is the simulator's analysis of the
// same path; the camera and table frames are the identity; no rope points, so crossings are
// judged from the ordering's heights (as inference does when the depth shows too little).
template <typename Height>
LabelledScene PathScene(const std::vector<Vec2>& corners, Height height_m, int outliers = 0) {
  std::vector<double> arc(1, 0.0);
  for (std::size_t i = 1; i < corners.size(); ++i) arc.push_back(arc.back() + (corners[i] - corners[i - 1]).norm());
  auto at = [&](double s) {
    std::size_t k = 1;
    while (k + 1 < corners.size() && arc[k] < s) ++k;
    const double t = (s - arc[k - 1]) / (arc[k] - arc[k - 1]);
    const Vec2 p = corners[k - 1] + t * (corners[k] - corners[k - 1]);
    return Vec3(p.x(), p.y(), height_m(s));
  };
  LabelledScene scene;
  scene.path = "path";
  scene.rope_diameter_m = 0.006;
  auto& set = scene.perception.segments;
  set.rope_diameter_m = 0.006;
  set.segment_length_m = 0.008;
  auto add = [&set](const Vec3& a, const Vec3& b) { set.segments.push_back(inference::testing::SegmentBetween(a, b)); };
  const int pieces = static_cast<int>(std::floor(arc.back() / 0.01 + 1e-9));
  for (int i = 0; i < pieces; ++i) {
    add(at(0.01 * i), at(0.01 * i + 0.008));
    scene.truth.ordering.push_back({i, false});
    scene.truth.arclength_m.push_back(0.01 * i + 0.004);
  }
  for (int k = 0; k < outliers; ++k) add(Vec3(0.02 * k, 0.15, 0.006), Vec3(0.02 * k + 0.005, 0.153, 0.006));
  for (double s = 0; s < 0.01 * (pieces - 1) + 0.008; s += 0.002) scene.centerline_T.push_back(at(s));
  scene.centerline_T.push_back(at(0.01 * (pieces - 1) + 0.008));
  const knot::RopeKnotSummary truth = knot::AnalyzeRope(scene.centerline_T);
  scene.crossings = truth.crossings;
  scene.gauss_code = truth.gauss_code;
  return scene;
}

// Along x, up, back left and down across the first stretch at (5 cm, 0), over it:
// 30 pieces, one crossing (pieces 5 and 25).
LabelledScene LoopScene() {
  return PathScene({{0, 0}, {0.10, 0}, {0.10, 0.05}, {0.05, 0.05}, {0.05, -0.05}},
                   [](double s) { return std::abs(s - 0.25) < 0.02 ? 0.012 : 0.006; });
}

TEST(GraphLoss, TheTrueOrderingHasTheTrueGraphAndCostsNothing) {
  const LabelledScene scene = LoopScene();
  ASSERT_EQ(scene.crossings.size(), 1u);
  const GraphLoss loss(scene, {}, 3.0);
  EXPECT_EQ(loss.TruthError(), 0.0);  // the rope y walks, judged as inference judges it, is the truth's
  EXPECT_EQ(loss(scene.truth.ordering), 0.0);
  const GraphMatch m = GraphOfOrdering(scene, scene.truth.ordering, {}, 3.0);
  EXPECT_TRUE(m.int_graph);
  EXPECT_EQ(m.nodes_right, 3);  // both ends and the crossing, over strand right
  EXPECT_EQ(m.nodes_total, 3);
}

// Orderings that walk the rope differently but give the same intersection graph cost
// nothing (Eq. 2 counts them); an ordering whose graph differs costs.
TEST(GraphLoss, CountsAWrongGraphAndNotAnOrderingWalkedDifferently) {
  const LabelledScene scene = LoopScene();
  const GraphLoss loss(scene, {}, 3.0);
  const Ordering& y = scene.truth.ordering;
  EXPECT_EQ(loss(Reversed(y)), 0.0);  // from the other end
  Ordering flipped = y;               // a piece walked backwards
  flipped[12].reversed = true;
  EXPECT_EQ(loss(flipped), 0.0);
  EXPECT_GT(OrderingLoss(scene.truth.Ids(), flipped), 0.0);
  Ordering skipped = y;  // a short piece left out, even the over strand's at the crossing
  skipped.erase(skipped.begin() + 25);
  skipped.erase(skipped.begin() + 12);
  EXPECT_EQ(loss(skipped), 0.0);
  EXPECT_GT(OrderingLoss(scene.truth.Ids(), skipped), 0.1);

  // Without the last leg the crossing is gone and an end is 10 cm off: graph wrong (½) and
  // 1 node of 3 right (½ · 2/3).
  const Ordering short_rope(y.begin(), y.begin() + 20);
  EXPECT_NEAR(loss(short_rope), 0.5 + 0.5 * 2.0 / 3.0, 1e-12);
  // The last leg walked under instead of over: the heights at the crossing come from the
  // pieces' heights, so lowering the over strand's pieces flips it. Same ordering, other
  // scene: its graph is wrong at the crossing's over strand (1 node of 3 wrong).
  LabelledScene flat = LoopScene();
  for (int i = 22; i <= 28; ++i) {
    auto& seg = flat.perception.segments.segments[i];
    seg.center_W.z() = seg.a_W.z() = seg.b_W.z() = 0.001;
    seg.height_m = seg.height_a_m = seg.height_b_m = 0.001;
  }
  EXPECT_GT(GraphLoss(flat, {}, 3.0).GraphError(y), 0.5);
  EXPECT_EQ(loss({}), 1.0);
  for (const Ordering& o : {Reversed(y), flipped, skipped, short_rope}) {
    EXPECT_GE(loss(o), 0.0);
    EXPECT_LE(loss(o), 1.0);
  }
  EXPECT_THROW(GraphLoss(scene, {}, 0.0), Error);
}

// A straight rope of `count` pieces and `outliers` stray pieces off it.
LabelledScene LineScene(int count, int outliers) {
  return PathScene({{0, 0}, {0.01 * count, 0}}, [](double) { return 0.006; }, outliers);
}

// How many of four held-out line scenes `model`'s inference gets the graph of right.
int GraphsRightHeldOut(const inference::Model& model) {
  int right = 0;
  for (const auto& [count, outliers] : {std::pair{9, 1}, std::pair{11, 2}, std::pair{13, 1}, std::pair{16, 1}}) {
    const LabelledScene test = LineScene(count, outliers);
    const inference::Scorer scorer(test.perception.segments, model);
    const auto best = inference::RunParticleFilter(scorer, test.perception.segments);
    right += GraphLoss(test, {}, 3.0).GraphError(best.best) == 0.0;
  }
  return right;
}

// From weights that pay for long links (their inference wanders to the stray pieces and
// back, ending away from the rope's ends), training on the graph's own error reaches
// weights whose inference gets every held-out graph right.
TEST(TrainModel, WeightsTrainedOnTheGraphLossGetHeldOutGraphsRight) {
  inference::Model bad;
  bad.w[1] = 1.0;
  bad.w[2] = 1.0;
  ASSERT_LT(GraphsRightHeldOut(bad), 4);
  std::vector<LabelledScene> training = {LineScene(10, 1), LineScene(12, 2), LoopScene()};
  std::vector<const LabelledScene*> pointers;
  for (const auto& s : training) pointers.push_back(&s);
  TrainOptions options;
  options.svm.c = 1000;
  options.loss = TrainingLoss::kGraph;
  options.prior = bad;
  // Short searches keep the test light (it runs under sanitizers too).
  options.inference_filter.max_iterations = 40;
  options.inference_filter.patience = 6;
  options.graph_finalists = 4;
  const TrainResult r = TrainModel(pointers, options);
  EXPECT_EQ(GraphsRightHeldOut(r.model), 4) << r.svm.summary;
}

TEST(TrainModel, RefusesBadGraphLossOptions) {
  const LabelledScene scene = LineScene(5, 0);
  TrainOptions options;
  options.loss = TrainingLoss::kGraph;
  options.graph_finalists = 0;
  EXPECT_THROW(TrainModel({&scene}, options), Error);
  options.graph_finalists = 4;
  options.graph_surrogate = TrainingLoss::kGraph;
  EXPECT_THROW(TrainModel({&scene}, options), Error);
  options.graph_surrogate = TrainingLoss::kEq2;
  options.match_tolerance_diameters = -1;
  EXPECT_THROW(TrainModel({&scene}, options), Error);
  EXPECT_EQ(ParseTrainingLoss("graph"), TrainingLoss::kGraph);
  EXPECT_EQ(TrainingLossName(TrainingLoss::kGraph), "graph");
}

}  // namespace
}  // namespace tangled::learning
