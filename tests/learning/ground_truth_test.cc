// Ground-truth orderings y: on hand-built segments (exact answers) and on simulated scenes
// (the true ordering walks the rope: consecutive segments meet end to end).
#include "tangled/learning/ground_truth.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <nlohmann/json.hpp>

#include "tangled/core/error.h"
#include "tangled/learning/training.h"
#include "tangled/perception/perception.h"
#include "tangled/sim/scene.h"

namespace tangled::learning {
namespace {

// A segment along x from x0 to x1 at y, made of `n` rope points whose cloud indices start
// at `first_index`.
void AddSegment(perception::PerceptionResult* p, double x0, double x1, double y, int n, int first_index) {
  perception::Segment s;
  s.a_W = Vec3(x0, y, 0.005);
  s.b_W = Vec3(x1, y, 0.005);
  s.direction_W = (s.b_W - s.a_W).normalized();
  s.center_W = 0.5 * (s.a_W + s.b_W);
  s.length_m = std::abs(x1 - x0);
  for (int k = 0; k < n; ++k) {
    s.point_indices.push_back(static_cast<int>(p->rope_points_W.size()));
    p->rope_points_W.push_back(s.a_W + (s.b_W - s.a_W) * (k + 0.5) / n);
    p->rope_cloud_index.push_back(first_index + k);
  }
  p->segments.segments.push_back(s);
}

TEST(GroundTruth, HandBuiltSegmentsAreSortedAndDirectedByArcLength) {
  perception::PerceptionResult p;
  p.segments.rope_diameter_m = 0.01;
  // Rope runs x = 0 -> 0.09 along y = 0; segment 0 is its middle piece laid backwards,
  // segment 1 its last piece, segment 2 table noise, segment 3 its first piece.
  AddSegment(&p, 0.06, 0.03, 0.0, 10, 100);
  AddSegment(&p, 0.06, 0.09, 0.0, 10, 200);
  AddSegment(&p, 0.20, 0.25, 0.1, 10, 300);
  AddSegment(&p, 0.00, 0.03, 0.0, 10, 400);
  PixelArcLengths pixels;
  for (int k = 0; k < 10; ++k) {
    pixels[100 + k] = 0.06 - 0.003 * (k + 0.5);
    pixels[200 + k] = 0.06 + 0.003 * (k + 0.5);
    pixels[400 + k] = 0.003 * (k + 0.5);
  }
  pixels[300] = 0.5;  // one stray rope pixel does not make the noise segment rope
  const GroundTruthOrdering y = TrueOrdering(p, pixels);
  const inference::Ordering expected = {{3, false}, {0, true}, {1, false}};
  EXPECT_EQ(y.ordering, expected);
  EXPECT_EQ(y.not_rope, std::vector<int>{2});
  EXPECT_EQ(y.Ids(), (std::vector<int>{3, 0, 1}));
  ASSERT_EQ(y.arclength_m.size(), 3u);
  EXPECT_LT(y.arclength_m[0], y.arclength_m[1]);
  EXPECT_LT(y.arclength_m[1], y.arclength_m[2]);
}

// A segment at a crossing holding a few pixels of the other strand (arc lengths far from
// its own) is still directed by its own stretch of rope.
TEST(GroundTruth, PixelsOfAnotherStrandDoNotDecideTheDirection) {
  perception::PerceptionResult p;
  p.segments.rope_diameter_m = 0.01;
  AddSegment(&p, 0.0, 0.03, 0.0, 12, 100);
  PixelArcLengths pixels;
  for (int k = 2; k < 12; ++k) pixels[100 + k] = 0.40 + 0.0025 * (k + 0.5);  // a -> b, rising
  pixels[100] = 1.30;  // two pixels of the strand crossing under, near end a
  pixels[101] = 1.31;
  const GroundTruthOrdering y = TrueOrdering(p, pixels);
  ASSERT_EQ(y.ordering.size(), 1u);
  EXPECT_FALSE(y.ordering[0].reversed);
  // And laid the other way, reversed.
  PixelArcLengths flipped;
  for (const auto& [index, s] : pixels) flipped[index] = s > 1 ? s : 0.80 - s;
  EXPECT_TRUE(TrueOrdering(p, flipped).ordering[0].reversed);
}

TEST(GroundTruth, RejectsMalformedRopePixels) {
  EXPECT_THROW(ParseRopePixels(nlohmann::json::object(), "t.json"), Error);
  EXPECT_THROW(ParseRopePixels({{"rope_pixels", {{1}}}}, "t.json"), Error);
  EXPECT_THROW(ParseRopePixels({{"rope_pixels", {{-1, 0.5}}}}, "t.json"), Error);
  EXPECT_THROW(ParseRopePixels({{"rope_pixels", {{3, -0.5}}}}, "t.json"), Error);
  const auto ok = ParseRopePixels({{"rope_pixels", {{3, 0.25}, {7, 0.5}}}}, "t.json");
  EXPECT_EQ(ok.size(), 2u);
  EXPECT_DOUBLE_EQ(ok.at(7), 0.5);
  GroundTruthOptions bad;
  bad.min_rope_fraction = 0;
  EXPECT_THROW(Validate(bad), Error);
  GroundTruthOptions bad_window;
  bad_window.arclength_window_lengths = 0;
  EXPECT_THROW(Validate(bad_window), Error);
}

TEST(OrderingLoss, IsZeroForTheTruthWalkedEitherWayAndPositiveOtherwise) {
  const std::vector<int> y = {4, 2, 7, 1, 0};
  inference::Ordering forward, backward, scrambled;
  for (int id : y) forward.push_back({id, false});
  for (auto it = y.rbegin(); it != y.rend(); ++it) backward.push_back({*it, true});
  for (int id : {4, 7, 2, 1, 0}) scrambled.push_back({id, false});
  EXPECT_DOUBLE_EQ(OrderingLoss(y, forward), 0.0);
  EXPECT_DOUBLE_EQ(OrderingLoss(y, backward), 0.0);
  EXPECT_GT(OrderingLoss(y, scrambled), 0.1);
}

// Simulated scenes: y must walk the rope. Where two consecutive segments of y are close in
// arc length (no hidden stretch between them), the exit of the first is the end nearer to
// the second, and y covers the rope from near end A to near end B.
TEST(GroundTruth, SimulatedScenesGiveOrderingsThatWalkTheRope) {
  int links = 0, forward_links = 0, scenes = 0;
  for (const auto& [rope, configuration] : {std::pair{sim::RopeType::kNylon, 1}, std::pair{sim::RopeType::kHose, 4},
                                            std::pair{sim::RopeType::kManila, 8}}) {
    sim::SceneSpec spec;
    spec.rope = rope;
    spec.configuration = configuration;
    spec.seed = 4242 + configuration;
    const sim::Scene scene(spec);
    const sim::RenderedFrame frame = scene.Render();
    const sim::SceneTruth truth = scene.Truth();
    const nlohmann::json truth_json = scene.TruthJson(truth, frame);
    const auto p = perception::Perceive(frame.cloud);
    ASSERT_EQ(p.status, perception::PerceptionStatus::kOk);
    const GroundTruthOrdering y = TrueOrdering(p, ParseRopePixels(truth_json, "truth"));
    ++scenes;
    const int n = static_cast<int>(y.ordering.size());
    ASSERT_GT(n, 10);
    // Nearly every segment is rope on a clean simulated table.
    EXPECT_LE(y.not_rope.size(), p.segments.segments.size() / 10);
    double length = 0;
    for (std::size_t k = 0; k + 1 < truth.centerline_W.size(); ++k)
      length += (truth.centerline_W[k + 1] - truth.centerline_W[k]).norm();
    // Ends are visible: y starts and ends within a few segment lengths of the rope's ends.
    const double slack_m = 4 * p.segments.segment_length_m;
    EXPECT_LT(y.arclength_m.front(), slack_m);
    EXPECT_GT(y.arclength_m.back(), length - slack_m);
    const double d = p.segments.rope_diameter_m;
    for (int k = 0; k + 1 < n; ++k) {
      if (y.arclength_m[k + 1] - y.arclength_m[k] > 2 * p.segments.segment_length_m) continue;
      const auto& s0 = p.segments.segments[y.ordering[k].segment];
      const auto& s1 = p.segments.segments[y.ordering[k + 1].segment];
      const Vec3 exit = y.ordering[k].reversed ? s0.a_W : s0.b_W;
      const Vec3 entry_of_first = y.ordering[k].reversed ? s0.b_W : s0.a_W;
      const Vec3 next_center = s1.center_W;
      if (s0.length_m < 2 * d) continue;  // too short for its direction to mean much
      ++links;
      forward_links += (exit - next_center).norm() < (entry_of_first - next_center).norm();
    }
  }
  EXPECT_EQ(scenes, 3);
  ASSERT_GT(links, 30);
  // Segments at a crossing may hold a few points of the other strand; allow 5 %.
  EXPECT_GE(forward_links, 0.95 * links) << forward_links << " of " << links;
}

// The nearest point of `line` (table plane) to `p` among those whose arc length is within
// `window_m` of `s0`; returns its arc length. The window keeps the other strand at a
// crossing out.
double NearestArcLengthNear(const Polyline3& line, const Vec2& p, double s0, double window_m) {
  double best_s = s0, best_d = std::numeric_limits<double>::infinity(), s = 0;
  for (std::size_t k = 0; k + 1 < line.size(); ++k) {
    const Vec2 a = line[k].head<2>(), b = line[k + 1].head<2>();
    const double len = (b - a).norm();
    const double u = len > 0 ? std::clamp((p - a).dot(b - a) / (len * len), 0.0, 1.0) : 0.0;
    const double s_here = s + u * len;
    const double dist = (a + u * (b - a) - p).norm();
    if (std::abs(s_here - s0) <= window_m && dist < best_d) {
      best_d = dist;
      best_s = s_here;
    }
    s += len;
  }
  return best_s;
}

// Every rope segment's direction in y, checked against the simulator's centreline (not its
// pixels): its end a maps to a smaller arc length than its end b exactly when y walks it
// a -> b. Over 20 seeded scenes (every rope, easy to hard; 10 under AddressSanitizer).
TEST(GroundTruth, SegmentDirectionsAgreeWithTheCentrelineOverManyScenes) {
  // Fewer scenes under AddressSanitizer (5x slower), still two per rope.
#ifdef __SANITIZE_ADDRESS__
  constexpr int kScenes = 10;
#else
  constexpr int kScenes = 20;
#endif
  int checked = 0, flipped = 0, scenes = 0;
  const sim::RopeType ropes[] = {sim::RopeType::kNylon, sim::RopeType::kHose, sim::RopeType::kManila,
                                 sim::RopeType::kPoly, sim::RopeType::kPower};
  for (int k = 0; k < kScenes; ++k) {
    sim::SceneSpec spec;
    spec.rope = ropes[k % 5];
    spec.configuration = 1 + (k * 3) % 10;
    spec.seed = 7100 + k;
    const sim::Scene scene(spec);
    const sim::RenderedFrame frame = scene.Render();
    const sim::SceneTruth truth = scene.Truth();
    const auto p = perception::Perceive(frame.cloud);
    if (p.status != perception::PerceptionStatus::kOk) continue;
    ++scenes;
    const GroundTruthOrdering y = TrueOrdering(p, ParseRopePixels(scene.TruthJson(truth, frame), "truth"));
    const Eigen::Isometry3d X_TC(scene.camera().X_WC);  // the simulator's table frame T
    const Eigen::Isometry3d X_TW = X_TC * p.table.X_WC.inverse();
    const double d = p.segments.rope_diameter_m;
    for (std::size_t i = 0; i < y.ordering.size(); ++i) {
      const auto& seg = p.segments.segments[y.ordering[i].segment];
      if (seg.length_m < 1.5 * d) continue;  // too short for a direction to mean much
      const double window_m = seg.length_m + 2 * d;
      const double s_a = NearestArcLengthNear(truth.centerline_W, (X_TW * seg.a_W).head<2>(), y.arclength_m[i], window_m);
      const double s_b = NearestArcLengthNear(truth.centerline_W, (X_TW * seg.b_W).head<2>(), y.arclength_m[i], window_m);
      if (std::abs(s_b - s_a) < 0.5 * seg.length_m) continue;  // the centreline does not tell either
      ++checked;
      const bool reversed_truth = s_a > s_b;
      if (reversed_truth != y.ordering[i].reversed) ++flipped;
    }
  }
  EXPECT_GE(scenes, kScenes - 2);
  ASSERT_GT(checked, 20 * scenes);
  // The plain covariance flipped 14 of 1734 checked segments here; the windowed one none.
  EXPECT_LE(flipped, checked / 1000) << flipped << " of " << checked << " segments flipped";
}

}  // namespace
}  // namespace tangled::learning
