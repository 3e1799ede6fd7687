// How loose the scenes lie (docs/SIMULATION.md, "How loose"): crossings well apart, at
// wide angles, strands that do not cross not side by side, over many seeds. Statistical:
// thresholds on quantiles over the sample, not on single scenes, at seeds that no tuning
// used. Also the metric itself on hand-made curves.
#include <gtest/gtest.h>

#include <cmath>

#include "sim_test_util.h"
#include "tangled/knot/rope.h"
#include "tangled/sim/layout_metrics.h"
#include "tangled/sim/scene.h"

namespace tangled::sim {
namespace {

struct Sample {
  std::vector<double> spacing_d, angle_deg, gap_d, length_m;
  void Add(const Polyline3& rope_W, double d) {
    const auto crossings = knot::AnalyzeRope(rope_W).crossings;
    const LayoutMetrics m = MeasureLayout(rope_W, crossings, d);
    for (double v : m.nearest_crossing_d) {
      if (std::isfinite(v)) spacing_d.push_back(v);
    }
    angle_deg.insert(angle_deg.end(), m.crossing_angle_deg.begin(), m.crossing_angle_deg.end());
    gap_d.push_back(m.closest_gap_d);
    double length = 0;
    for (std::size_t i = 1; i < rope_W.size(); ++i) length += (rope_W[i] - rope_W[i - 1]).norm();
    length_m.push_back(length);
  }
  std::string Describe() const {
    char buffer[400];
    std::snprintf(buffer, sizeof(buffer),
                  "crossing spacing (d) min %.2f p5 %.2f median %.2f; angle (deg) min %.1f p5 %.1f "
                  "median %.1f; gap (d) min %.2f p5 %.2f median %.2f; length (m) max %.2f",
                  Quantile(spacing_d, 0), Quantile(spacing_d, 0.05), Quantile(spacing_d, 0.5),
                  Quantile(angle_deg, 0), Quantile(angle_deg, 0.05), Quantile(angle_deg, 0.5),
                  Quantile(gap_d, 0), Quantile(gap_d, 0.05), Quantile(gap_d, 0.5), Quantile(length_m, 1));
    return buffer;
  }
};

TEST(LayoutMetrics, MeasuresAPerpendicularCrossingAndAParallelStrand) {
  const double d = 0.01;
  // A hairpin whose legs run 5 d apart (gap 4 d), then a strand across both legs at 90 deg.
  Polyline3 rope;
  for (int i = 0; i <= 40; ++i) rope.emplace_back(-0.2 + 0.01 * i, 0.0, 0.0);
  for (int i = 1; i < 20; ++i) {
    const double a = M_PI * i / 20 - M_PI / 2;
    rope.emplace_back(0.2 + 0.025 * std::cos(a), 0.025 + 0.025 * std::sin(a), 0.0);
  }
  for (int i = 0; i <= 40; ++i) rope.emplace_back(0.2 - 0.01 * i, 0.05, 0.0);
  const auto no_crossings = knot::AnalyzeRope(rope).crossings;
  ASSERT_TRUE(no_crossings.empty());
  const LayoutMetrics open = MeasureLayout(rope, no_crossings, d);
  // The legs' gap is 4 d; points on the bend 6 d apart along the rope are a little
  // closer (chord 5 d sin(1.2) = 4.66 d, gap 3.66 d): a tight bend counts as side by side.
  EXPECT_GT(open.closest_gap_d, 3.6);
  EXPECT_LE(open.closest_gap_d, 4.0 + 1e-9);
  EXPECT_TRUE(open.nearest_crossing_d.empty());

  // A rope along x that turns up and comes back down across itself at right angles.
  Polyline3 cross_rope = {Vec3(-0.1, 0, 0)};
  for (int i = 1; i <= 20; ++i) cross_rope.emplace_back(-0.1 + 0.01 * i, 0, 0);  // to (0.1, 0)
  for (int i = 1; i <= 10; ++i) {
    const double a = M_PI * i / 10 - M_PI / 2;
    cross_rope.emplace_back(0.1 + 0.05 * std::cos(a), 0.05 + 0.05 * std::sin(a), 0);  // turn up
  }
  for (int i = 1; i <= 10; ++i) cross_rope.emplace_back(0.1 - 0.01 * i, 0.1, 0);      // to (0, 0.1)
  for (int i = 1; i <= 20; ++i) cross_rope.emplace_back(0.0, 0.1 - 0.01 * i, 0.01);   // down across
  const auto crossings = knot::AnalyzeRope(cross_rope).crossings;
  ASSERT_EQ(crossings.size(), 1u);
  const LayoutMetrics m = MeasureLayout(cross_rope, crossings, d);
  ASSERT_EQ(m.crossing_angle_deg.size(), 1u);
  EXPECT_NEAR(m.crossing_angle_deg[0], 90.0, 1.0);
  EXPECT_TRUE(std::isinf(m.nearest_crossing_d[0]));
  EXPECT_THROW(MeasureLayout(cross_rope, crossings, 0.0), Error);
}

// All ten diagrams, five ropes, six seeds each, as laid on the table (before settling).
TEST(Layout, LaidDiagramsAreLoose) {
  Sample sample;
  for (const auto& config : KnotConfigurations()) {
    for (RopeType rope : AllRopeTypes()) {
      const RopeParameters& p = GetRopeParameters(rope);
      for (int k = 0; k < (testing::kUnderAsan ? 2 : 6); ++k) {
        DiagramOptions diagram;
        diagram.rope_diameter_m = p.diameter_m;
        diagram.seed = CellSeed(31337, rope, config.id, k);
        const LaidRope laid = LayOnTable(ConfigurationCurve(config.id, diagram), p);
        sample.Add(laid.joints_W, p.diameter_m);
      }
    }
  }
  const std::string what = sample.Describe();
  EXPECT_GE(Quantile(sample.spacing_d, 0.0), 4.5) << what;
  EXPECT_GE(Quantile(sample.spacing_d, 0.05), 5.5) << what;
  EXPECT_GE(Quantile(sample.angle_deg, 0.0), 40.0) << what;
  EXPECT_GE(Quantile(sample.angle_deg, 0.05), 50.0) << what;
  EXPECT_GE(Quantile(sample.gap_d, 0.05), 1.0) << what;
  EXPECT_GE(Quantile(sample.gap_d, 0.5), 2.0) << what;
}

// Settled scenes: every configuration with two rope types (all five in turn), seeds that
// neither the dataset's default nor any tuning used. The physics may move strands, so the
// thresholds are on the 5th percentile and the median.
TEST(Layout, SettledScenesAreLoose) {
  Sample sample;
  for (const auto& config : KnotConfigurations()) {
    if (testing::kUnderAsan && config.id % 2 == 1) continue;
    for (int j = 0; j < (testing::kUnderAsan ? 1 : 2); ++j) {
      const RopeType rope = AllRopeTypes()[(config.id + 3 * j) % 5];
      SceneSpec spec;
      spec.rope = rope;
      spec.configuration = config.id;
      spec.seed = CellSeed(4242, rope, config.id, j);
      const Scene scene(spec);
      sample.Add(scene.Truth().centerline_W, scene.rope().diameter_m);
    }
  }
  const std::string what = sample.Describe();
  EXPECT_GE(Quantile(sample.spacing_d, 0.05), 5.0) << what;
  EXPECT_GE(Quantile(sample.spacing_d, 0.5), 6.0) << what;
  EXPECT_GE(Quantile(sample.angle_deg, 0.05), 45.0) << what;
  EXPECT_GE(Quantile(sample.gap_d, 0.5), 2.0) << what;
  EXPECT_GE(Quantile(sample.gap_d, 0.1), 1.0) << what;
}

}  // namespace
}  // namespace tangled::sim
