// Scenes: the settled rope keeps its configuration's knot type with its ends on the table
// in view (over a sample of rope x knot cells), a user's curve keeps its own knot type,
// and the same spec gives the same bytes.
#include <gtest/gtest.h>

#include <cmath>

#include "sim_test_util.h"
#include "tangled/knot/rope.h"
#include "tangled/sim/scene.h"

namespace tangled::sim {
namespace {

// 20 cells: every configuration with two rope types (rotating through all five), at
// seeds unrelated to those the dataset uses. Under AddressSanitizer one rope each for
// five configurations (still all three difficulties).
TEST(Scene, SettledRopeKeepsTheIntendedKnotWithEndsInViewOverASample) {
  int checked = 0, good = 0;
  for (const auto& config : KnotConfigurations()) {
    if (testing::kUnderAsan && config.id % 2 == 0) continue;
    for (int j = 0; j < (testing::kUnderAsan ? 1 : 2); ++j) {
      const RopeType rope = AllRopeTypes()[(config.id + 2 * j) % 5];
      SceneSpec spec;
      spec.rope = rope;
      spec.configuration = config.id;
      spec.seed = CellSeed(2024, rope, config.id, j);
      const Scene scene(spec);
      const SceneTruth truth = scene.Truth();
      const bool ok = truth.knot.knot == config.knot && truth.ends_in_view && truth.ends_on_table;
      EXPECT_TRUE(ok) << config.slug << " " << ToString(rope) << ": knot " << truth.knot.knot
                      << " (intended " << config.knot << "), ends in view " << truth.ends_in_view
                      << ", on table " << truth.ends_on_table;
      EXPECT_FALSE(truth.knot.untangled_paper) << config.slug;
      ++checked;
      good += ok;
    }
  }
  EXPECT_EQ(good, checked);
}

// A trefoil the user drew as a parametric curve (torus knot T(2,3) opened at its outer
// edge, with straight tails), heights from the parametrisation.
Polyline3 ParametricTrefoil() {
  Polyline3 curve;
  const double scale = 0.06;
  auto at = [&](double t) {
    return Vec3(scale * (std::sin(t) + 2 * std::sin(2 * t)),
                scale * (std::cos(t) - 2 * std::cos(2 * t)), 0.02 * -std::sin(3 * t));
  };
  // t = pi is on the outer edge (radius 3 scale, the most distant point); open it there
  // and run both tails straight outward (down).
  const double t0 = M_PI + 0.08, t1 = 3 * M_PI - 0.08;
  curve.push_back(at(t0) + Vec3(0.04, -0.15, 0));
  for (int i = 0; i <= 400; ++i) curve.push_back(at(t0 + (t1 - t0) * i / 400.0));
  curve.push_back(at(t1) + Vec3(-0.04, -0.15, 0));
  return curve;
}

TEST(Scene, CurveSceneKeepsItsCurvesKnotType) {
  const Polyline3 curve = ParametricTrefoil();
  const std::string curve_knot = knot::AnalyzeRope(curve).knot;
  ASSERT_TRUE(curve_knot == "3_1" || curve_knot == "3_1*") << curve_knot;
  for (RopeType rope : {RopeType::kNylon, RopeType::kHose}) {
    SceneSpec spec;
    spec.rope = rope;
    spec.configuration = 0;
    spec.curve_W = curve;
    spec.seed = 3;
    const Scene scene(spec);
    EXPECT_EQ(scene.intended_knot(), curve_knot);
    EXPECT_EQ(scene.Truth().knot.knot, curve_knot) << ToString(rope);
  }
}

TEST(Scene, RejectsCurvesTheCameraCannotSee) {
  SceneSpec spec;
  spec.configuration = 0;
  spec.curve_W = {Vec3(-1, 0, 0), Vec3(1, 0, 0)};
  EXPECT_THROW(Scene{spec}, Error);
  spec.configuration = 11;
  EXPECT_THROW(Scene{spec}, Error);
}

TEST(Scene, SameSpecSameBytes) {
  SceneSpec spec;
  spec.rope = RopeType::kPower;
  spec.configuration = 4;
  spec.seed = 77;
  const Scene a(spec), b(spec);
  const RenderedFrame fa = a.Render(), fb = b.Render();
  EXPECT_EQ(fa.depth.depth, fb.depth.depth);
  EXPECT_EQ(fa.rgb.rgb, fb.rgb.rgb);
  EXPECT_EQ(a.TruthJson(a.Truth(), fa).dump(), b.TruthJson(b.Truth(), fb).dump());
  SceneSpec other = spec;
  other.seed = 78;
  EXPECT_NE(Scene(other).Truth().centerline_W, a.Truth().centerline_W);
}

TEST(Scene, TruthJsonHasTheContractFields) {
  SceneSpec spec;
  spec.rope = RopeType::kManila;
  spec.configuration = 8;
  spec.seed = 5;
  const Scene scene(spec);
  const RenderedFrame frame = scene.Render();
  const SceneTruth truth = scene.Truth();
  const nlohmann::json j = scene.TruthJson(truth, frame);
  for (const char* key : {"knot", "crossings", "gauss_code", "centerline_m", "rope", "rope_diameter_m",
                          "configuration", "configuration_name", "difficulty", "seed", "X_WC",
                          "rope_pixels", "untangled", "optimal_moves"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["knot"], "3_1#3_1");
  EXPECT_EQ(j["configuration"], 8);
  EXPECT_EQ(j["difficulty"], "hard");
  EXPECT_EQ(j["X_WC"].size(), 16u);
  EXPECT_EQ(j["crossings"].size(), truth.knot.crossings.size());
  EXPECT_EQ(j["rope_pixels"].size(), frame.rope_pixels.size());
  EXPECT_GT(frame.rope_pixels.size(), 500u);
  // The SVG numbers every crossing.
  const std::string svg = scene.TopViewSvg(truth);
  for (const auto& c : truth.knot.crossings) {
    EXPECT_NE(svg.find(std::string(">").append(std::to_string(c.label)).append("</text>")), std::string::npos);
  }
}

}  // namespace
}  // namespace tangled::sim
