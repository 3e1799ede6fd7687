// Rope types, knot configurations, curve CSV parsing, laying and option validation.
#include <gtest/gtest.h>

#include <set>

#include "tangled/core/error.h"
#include "tangled/knot/rope.h"
#include "tangled/sim/knot_library.h"
#include "tangled/sim/lay_on_table.h"
#include "tangled/sim/rope_type.h"
#include "tangled/sim/scene.h"

namespace tangled::sim {
namespace {

TEST(RopeType, FiveTypesRoundTripThroughTheirNames) {
  ASSERT_EQ(AllRopeTypes().size(), 5u);
  for (RopeType t : AllRopeTypes()) EXPECT_EQ(ParseRopeType(ToString(t)), t);
  EXPECT_THROW(ParseRopeType("silk"), Error);
}

TEST(RopeType, DesignTableOrdersDiameterStiffnessAndDarkness) {
  const auto& nylon = GetRopeParameters(RopeType::kNylon);
  const auto& hose = GetRopeParameters(RopeType::kHose);
  const auto& manila = GetRopeParameters(RopeType::kManila);
  const auto& poly = GetRopeParameters(RopeType::kPoly);
  const auto& power = GetRopeParameters(RopeType::kPower);
  EXPECT_DOUBLE_EQ(nylon.diameter_m, 0.006);
  EXPECT_DOUBLE_EQ(hose.diameter_m, 0.014);
  EXPECT_DOUBLE_EQ(manila.diameter_m, 0.010);
  EXPECT_DOUBLE_EQ(poly.diameter_m, 0.008);
  EXPECT_DOUBLE_EQ(power.diameter_m, 0.008);
  EXPECT_GT(hose.bending_stiffness_Nm2, manila.bending_stiffness_Nm2);
  EXPECT_GT(manila.bending_stiffness_Nm2, nylon.bending_stiffness_Nm2);
  EXPECT_LT(poly.friction, nylon.friction);                // poly is slippery
  EXPECT_GT(power.surface_dropout, nylon.surface_dropout);  // black absorbs the IR
  EXPECT_GT(manila.depth_noise_factor, nylon.depth_noise_factor);  // rough
}

TEST(KnotLibrary, TenConfigurationsByNumberOrName) {
  ASSERT_EQ(KnotConfigurations().size(), 10u);
  std::set<std::string> difficulties;
  for (const auto& c : KnotConfigurations()) {
    EXPECT_EQ(FindConfiguration(std::to_string(c.id)).id, c.id);
    EXPECT_EQ(FindConfiguration(c.slug).id, c.id);
    difficulties.insert(c.difficulty);
  }
  EXPECT_EQ(difficulties, (std::set<std::string>{"easy", "medium", "hard"}));
  EXPECT_EQ(FindConfiguration("figure-eight").knot, "4_1");
  EXPECT_THROW(FindConfiguration("11"), Error);
  EXPECT_THROW(FindConfiguration("bowline"), Error);
  EXPECT_THROW(ConfigurationCurve(0, {}), Error);
}

// The diagrams themselves (before any physics) have the intended knot type, crossing
// count and both ends outside every loop, over many seeds and every rope diameter.
TEST(KnotLibrary, DiagramsAreTheIntendedKnotsOverManySeeds) {
  int checked = 0, with_conflicts = 0;
  for (const auto& c : KnotConfigurations()) {
    for (std::uint64_t seed = 100; seed < 112; ++seed) {
      for (RopeType t : AllRopeTypes()) {
        DiagramOptions o;
        o.rope_diameter_m = GetRopeParameters(t).diameter_m;
        o.seed = seed;
        const LaidRope laid = LayOnTable(ConfigurationCurve(c.id, o), GetRopeParameters(t));
        with_conflicts += laid.stack_conflicts > 0;
        const auto summary = knot::AnalyzeRope(laid.joints_W);
        EXPECT_EQ(summary.knot, c.knot) << c.slug << " " << ToString(t) << " seed " << seed;
        // Lifting end B instead of A gives the same knot: both ends are outside every loop.
        EXPECT_EQ(summary.knot_from_b, c.knot) << c.slug << " " << ToString(t) << " seed " << seed;
        EXPECT_EQ(static_cast<int>(summary.crossings.size()), c.crossings) << c.slug << " seed " << seed;
        EXPECT_FALSE(summary.untangled_paper);
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 10 * 12 * 5);
  // Stacking left unfinished (strands may start slightly interpenetrating, which the
  // contact solver resolves while settling) stays rare.
  EXPECT_LE(with_conflicts, checked / 50) << with_conflicts << " of " << checked;
}

TEST(KnotLibrary, SameSeedSameCurveOtherSeedOtherCurve) {
  DiagramOptions a;
  a.seed = 7;
  DiagramOptions b = a;
  b.seed = 8;
  EXPECT_EQ(ConfigurationCurve(4, a), ConfigurationCurve(4, a));
  EXPECT_NE(ConfigurationCurve(4, a), ConfigurationCurve(4, b));
}

TEST(LayOnTable, KeepsTheHigherStrandOnTopWithoutOverlap) {
  // Two strands crossing at right angles: the second (z = +1 cm in the input) is over.
  Polyline3 curve;
  for (int i = 0; i <= 40; ++i) curve.emplace_back(-0.2 + 0.01 * i, 0.0, 0.0);
  for (int i = 0; i <= 20; ++i) curve.emplace_back(0.2 - 0.01 * i, 0.01 * i, 0.0);
  for (int i = 0; i <= 40; ++i) curve.emplace_back(0.0, 0.2 - 0.01 * i, i == 20 ? 0.01 : 0.0);
  const RopeParameters& rope = GetRopeParameters(RopeType::kManila);
  const LaidRope laid = LayOnTable(curve, rope);
  const auto crossings = knot::FindRopeCrossings(laid.joints_W);
  ASSERT_EQ(crossings.size(), 1u);
  EXPECT_GT(crossings[0].s_over_m, crossings[0].s_under_m);
  // Stacked one diameter apart (to the 2 % the layer tolerates), resting at one radius.
  EXPECT_GE(crossings[0].z_over_m - crossings[0].z_under_m, 0.98 * rope.diameter_m);
  EXPECT_NEAR(laid.joints_W.front().z(), 0.5 * rope.diameter_m, 1e-9);
  // Equal links.
  for (std::size_t i = 1; i < laid.joints_W.size(); ++i) {
    EXPECT_NEAR((laid.joints_W[i] - laid.joints_W[i - 1]).norm(), laid.link_length_m, 1e-6);
  }
}

TEST(LayOnTable, RejectsBadCurvesAndOptions) {
  const RopeParameters& rope = GetRopeParameters(RopeType::kNylon);
  EXPECT_THROW(LayOnTable({Vec3(0, 0, 0)}, rope), Error);
  EXPECT_THROW(LayOnTable({Vec3(0, 0, 0), Vec3(0.01, 0, 0)}, rope), Error);  // too short
  EXPECT_THROW(LayOnTable({Vec3(0, 0, 0), Vec3(NAN, 0, 0)}, rope), Error);
  LayOptions bad;
  bad.max_slope = 2;
  EXPECT_THROW(LayOnTable({Vec3(0, 0, 0), Vec3(1, 0, 0)}, rope, bad), Error);
}

TEST(CellSeed, DistinctPerCellAndStable) {
  std::set<std::uint64_t> seeds;
  for (RopeType t : AllRopeTypes()) {
    for (int c = 1; c <= 10; ++c) {
      for (int k = 0; k < 4; ++k) seeds.insert(CellSeed(1, t, c, k));
    }
  }
  EXPECT_EQ(seeds.size(), 200u);
  EXPECT_EQ(CellSeed(5, RopeType::kPoly, 3, 2), CellSeed(5, RopeType::kPoly, 3, 2));
  EXPECT_NE(CellSeed(5, RopeType::kPoly, 3, 2), CellSeed(6, RopeType::kPoly, 3, 2));
}

}  // namespace
}  // namespace tangled::sim
