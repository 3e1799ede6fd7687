// Pick-and-place in the simulator: refusals with reasons, a strand dragged over another
// ends on top, and random moves across rope types never blow the physics up.
//
// TANGLED_SIM_ACTIONS=N in the environment sets the number of random moves of
// RandomMovesNeverBreakThePhysics (default 6, 2 under AddressSanitizer); the figure in
// docs/SIMULATION.md is from N = 200.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <random>

#include "sim_test_util.h"
#include "tangled/knot/rope.h"
#include "tangled/sim/scene.h"

namespace tangled::sim {
namespace {

// A U: strand 1 along y = -6 cm from x = -0.25 to 0.2, a turn, strand 2 back along +6 cm.
Polyline3 UCurve() {
  Polyline3 c;
  for (int i = 0; i <= 45; ++i) c.emplace_back(-0.25 + 0.01 * i, -0.06, 0);
  for (int i = 1; i < 20; ++i) {
    const double a = -M_PI / 2 + M_PI * i / 20.0;
    c.emplace_back(0.2 + 0.06 * std::cos(a), 0.06 * std::sin(a), 0);
  }
  for (int i = 0; i <= 45; ++i) c.emplace_back(0.2 - 0.01 * i, 0.06, 0);
  return c;
}

Scene UScene(RopeType rope) {
  SceneSpec spec;
  spec.rope = rope;
  spec.configuration = 0;
  spec.curve_W = UCurve();
  spec.seed = 9;
  return Scene(spec);
}

TEST(Manipulation, RefusesMovesThatWouldStretchTheRopeBetweenTheGrippers) {
  Scene scene = UScene(RopeType::kNylon);
  PickPlaceAction a;
  a.hold_s_m = 0.30;
  a.pick_s_m = 0.45;  // 15 cm of rope between the grippers ...
  const Vec3 hold = scene.physics().PointAt(0.30);
  a.drop_xy_m = hold.head<2>() + Vec2(0.0, 0.25);  // ... but 25 cm apart at the drop
  const ActionOutcome out = scene.Execute(a);
  EXPECT_EQ(out.status, ActionStatus::kRefused);
  EXPECT_NE(out.reason.find("stretch"), std::string::npos) << out.reason;
}

TEST(Manipulation, RefusesMovesOutsideTheWorkspaceAndOffTheRope) {
  Scene scene = UScene(RopeType::kPoly);
  PickPlaceAction a;
  a.pick_s_m = 0.1;
  a.drop_xy_m = Vec2(3.0, 0.0);
  ActionOutcome out = scene.Execute(a);
  EXPECT_EQ(out.status, ActionStatus::kRefused);
  EXPECT_NE(out.reason.find("workspace"), std::string::npos) << out.reason;
  a.pick_s_m = 5.0;
  a.drop_xy_m = Vec2(0, 0);
  out = scene.Execute(a);
  EXPECT_EQ(out.status, ActionStatus::kRefused);
  EXPECT_NE(out.reason.find("off the rope"), std::string::npos) << out.reason;
  a.pick_s_m = 0.2;
  a.hold_s_m = 0.21;
  out = scene.Execute(a);
  EXPECT_EQ(out.status, ActionStatus::kRefused);
}

// Drag end B (on strand 2, y = +6 cm) across strand 1 (y = -6 cm): the dragged strand
// must end over strand 1, for every rope type.
TEST(Manipulation, StrandDraggedOverAnotherEndsOnTop) {
  for (RopeType rope : AllRopeTypes()) {
    Scene scene = UScene(rope);
    const double length = scene.physics().rope_length_m();
    PickPlaceAction a;
    a.pick_s_m = length - 0.03;
    const Vec3 pick = scene.physics().PointAt(a.pick_s_m);
    a.drop_xy_m = Vec2(pick.x() + 0.04, -0.13);
    const ActionOutcome out = scene.Execute(a);
    ASSERT_EQ(out.status, ActionStatus::kExecuted) << out.reason;
    EXPECT_FALSE(out.grasp_slipped) << ToString(rope);
    EXPECT_TRUE(out.target_reached) << ToString(rope) << " missed by " << out.drop_error_m;
    EXPECT_TRUE(out.rope_in_view);
    const auto crossings = knot::FindRopeCrossings(scene.Truth().centerline_W);
    ASSERT_GE(crossings.size(), 1u) << ToString(rope);
    for (const auto& c : crossings) {
      EXPECT_GT(c.s_over_m, 0.6) << ToString(rope);    // strand 2, dragged ...
      EXPECT_LT(c.s_under_m, 0.46) << ToString(rope);  // ... over strand 1
    }
  }
}

// A move tried from a restored state does exactly what it did from the saved one (the
// second move is tried on copies of a twin this way), and restoring undoes a move, the
// frame's noise (seeded by the moves made) included.
TEST(Manipulation, AMoveFromARestoredStateIsTheSameMove) {
  Scene scene = UScene(RopeType::kManila);
  const double length = scene.physics().rope_length_m();
  PickPlaceAction a;
  a.pick_s_m = length - 0.03;
  a.hold_s_m = 0.25;  // on strand 1, which the end is dragged across
  const Vec3 pick = scene.physics().PointAt(a.pick_s_m);
  a.drop_xy_m = Vec2(pick.x() + 0.04, -0.13);
  const Scene::State before = scene.SaveState();
  const RenderedFrame unmoved = scene.Render(0);
  const Polyline3 rest = scene.Truth().centerline_W;
  const ActionOutcome out = scene.Execute(a);
  ASSERT_EQ(out.status, ActionStatus::kExecuted) << out.reason;
  const Polyline3 first = scene.Truth().centerline_W;
  scene.RestoreState(before);
  EXPECT_EQ(scene.Truth().centerline_W, rest);
  EXPECT_EQ(scene.Render(0).depth.depth, unmoved.depth.depth);
  ASSERT_EQ(scene.Execute(a).status, ActionStatus::kExecuted);
  EXPECT_EQ(scene.Truth().centerline_W, first);  // bit for bit
  EXPECT_NE(first, rest);
  Scene other = UScene(RopeType::kManila);
  EXPECT_THROW(other.RestoreState(before), Error);
}

// The same end carried low across strand 1 while the other gripper lifts strand 1 where
// the end passes: the end must come to rest beneath it, and the lifted strand back on the
// table. The observer sees the whole move in order, the lift included.
TEST(Manipulation, EndCarriedBeneathALiftedStrandEndsUnderIt) {
  // The limpest and the stiffest rope (each takes seconds to simulate).
  for (RopeType rope : {RopeType::kNylon, RopeType::kHose}) {
    Scene scene = UScene(rope);
    const double length = scene.physics().rope_length_m();
    PickPlaceAction a;
    a.pick_s_m = length - 0.03;
    a.hold_s_m = 0.07;
    a.hold_lift_m = 0.07;
    a.lift_height_m = 0.012;
    const Vec3 hold = scene.physics().PointAt(*a.hold_s_m);
    a.drop_xy_m = Vec2(hold.x(), -0.13);
    std::vector<double> times;
    double highest_hold_z = 0;
    const ActionOutcome out = scene.Execute(
        a,
        [&](double t) {
          times.push_back(t);
          highest_hold_z = std::max(highest_hold_z, scene.physics().PointAt(*a.hold_s_m).z());
        },
        0.05);
    ASSERT_EQ(out.status, ActionStatus::kExecuted) << out.reason;
    EXPECT_FALSE(out.grasp_slipped) << ToString(rope);
    ASSERT_GE(times.size(), 10u);
    EXPECT_TRUE(std::is_sorted(times.begin(), times.end()));
    EXPECT_DOUBLE_EQ(times.back(), out.simulated_time_s);
    EXPECT_GT(highest_hold_z, hold.z() + 0.8 * a.hold_lift_m) << ToString(rope);
    EXPECT_LT(scene.physics().PointAt(*a.hold_s_m).z(), 2 * scene.rope().diameter_m) << ToString(rope);
    const auto crossings = knot::FindRopeCrossings(scene.Truth().centerline_W);
    ASSERT_GE(crossings.size(), 1u) << ToString(rope);
    for (const auto& c : crossings) {
      EXPECT_GT(c.s_under_m, 0.6) << ToString(rope);  // strand 2, carried ...
      EXPECT_LT(c.s_over_m, 0.46) << ToString(rope);  // ... beneath strand 1
    }
  }
}

TEST(Manipulation, RefusesAHoldLiftBeyondTheLimit) {
  Scene scene = UScene(RopeType::kNylon);
  PickPlaceAction a;
  a.pick_s_m = 0.5;
  a.hold_s_m = 0.2;
  a.hold_lift_m = 1.0;
  a.drop_xy_m = scene.physics().PointAt(0.5).head<2>();
  const ActionOutcome out = scene.Execute(a);
  EXPECT_EQ(out.status, ActionStatus::kRefused);
  EXPECT_NE(out.reason.find("hold lift"), std::string::npos) << out.reason;
}

int RandomMoveCount() {
  if (const char* n = std::getenv("TANGLED_SIM_ACTIONS")) return std::max(1, std::atoi(n));
  return testing::kUnderAsan ? 2 : 6;
}

TEST(Manipulation, RandomMovesNeverBreakThePhysics) {
  const int moves = RandomMoveCount();
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::map<std::string, int> counts;
  int done = 0, scene_index = 0;
  while (done < moves) {
    const RopeType rope = AllRopeTypes()[scene_index % 5];
    SceneSpec spec;
    spec.rope = rope;
    spec.configuration = 1 + (scene_index * 3) % 10;
    spec.seed = 500 + scene_index;
    ++scene_index;
    Scene scene(spec);
    // Five moves per scene, so moves act on ropes already disturbed by earlier ones.
    for (int m = 0; m < 5 && done < moves; ++m, ++done) {
      const double length = scene.physics().rope_length_m();
      PickPlaceAction a;
      a.pick_s_m = length * (0.03 + 0.94 * u01(rng));
      if (u01(rng) < 0.7) {
        double h;
        do {
          h = length * (0.03 + 0.94 * u01(rng));
        } while (std::abs(h - a.pick_s_m) < 0.08);
        a.hold_s_m = h;
      }
      const Vec3 p = scene.physics().PointAt(a.pick_s_m);
      const double r = 0.03 + 0.17 * u01(rng), angle = 2 * M_PI * u01(rng);
      a.drop_xy_m = p.head<2>() + r * Vec2(std::cos(angle), std::sin(angle));
      a.lift_height_m = 0.03 + 0.05 * u01(rng);
      ActionOutcome out;
      ASSERT_NO_THROW(out = scene.Execute(a)) << ToString(rope) << " move " << done;
      ++counts[ToString(out.status)];
      if (out.status == ActionStatus::kExecuted) {
        counts["slipped"] += out.grasp_slipped;
        counts["target_reached"] += out.target_reached;
        counts["rope_left_view"] += !out.rope_in_view;
        // The rope is still a rope: links joined, nothing far above the table.
        const Polyline3 j = scene.Truth().centerline_W;
        for (std::size_t i = 1; i < j.size(); ++i) {
          ASSERT_NEAR((j[i] - j[i - 1]).norm(), scene.physics().link_length_m(),
                      0.03 * scene.physics().link_length_m());
        }
        for (const Vec3& q : j) ASSERT_LT(q.z(), 0.1);
      }
    }
  }
  std::string summary;
  for (const auto& [k, v] : counts) summary += " " + k + "=" + std::to_string(v);
  std::printf("random moves: %d over %d scenes:%s\n", moves, scene_index, summary.c_str());
  EXPECT_GT(counts["executed"], moves / 3);
}

}  // namespace
}  // namespace tangled::sim
