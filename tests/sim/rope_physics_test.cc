// The MuJoCo rope: it rests on the table, keeps its links joined, fails loudly (never a
// hang, never a NaN passed on) and is deterministic.
#include <gtest/gtest.h>

#include <cmath>

#include "tangled/core/error.h"
#include "tangled/sim/lay_on_table.h"
#include "tangled/sim/rope_physics.h"

namespace tangled::sim {
namespace {

// An S-shaped rope lying just above the table.
Polyline3 SCurve(const RopeParameters& rope, double link_m) {
  Polyline3 curve;
  for (int i = 0; i <= 200; ++i) {
    const double t = i / 200.0;
    curve.emplace_back(-0.3 + 0.6 * t, 0.08 * std::sin(2 * M_PI * t), 0.0);
  }
  LayOptions lay;
  lay.link_length_m = link_m;
  Polyline3 joints = LayOnTable(curve, rope, lay).joints_W;
  for (Vec3& p : joints) p.z() += 0.01;  // dropped from 1 cm
  return joints;
}

TEST(RopePhysics, EveryRopeTypeComesToRestOnTheTable) {
  for (RopeType t : AllRopeTypes()) {
    const RopeParameters& rope = GetRopeParameters(t);
    RopePhysics physics(rope, SCurve(rope, 0.02));
    const SettleSummary s = physics.Settle();
    EXPECT_TRUE(s.settled) << ToString(t);
    for (const Vec3& p : physics.JointPoints()) {
      // Resting on the table: the centre one radius up, to the contact softness (0.3 mm).
      EXPECT_NEAR(p.z(), 0.5 * rope.diameter_m, 3e-4) << ToString(t);
    }
    // Links stay joined: consecutive joint points one link apart (1 % tolerance).
    const Polyline3 j = physics.JointPoints();
    for (std::size_t i = 1; i < j.size(); ++i) {
      EXPECT_NEAR((j[i] - j[i - 1]).norm(), physics.link_length_m(), 0.01 * physics.link_length_m());
    }
  }
}

TEST(RopePhysics, SameInputSameTrajectoryBitForBit) {
  const RopeParameters& rope = GetRopeParameters(RopeType::kPoly);
  RopePhysics a(rope, SCurve(rope, 0.02)), b(rope, SCurve(rope, 0.02));
  a.Step(200);
  b.Step(200);
  EXPECT_EQ(a.JointPoints(), b.JointPoints());
}

TEST(RopePhysics, GripperCarriesTheRopePointItHolds) {
  const RopeParameters& rope = GetRopeParameters(RopeType::kNylon);
  RopePhysics physics(rope, SCurve(rope, 0.02));
  physics.Settle();
  const double s = 0.3;
  physics.Attach(0, s);
  EXPECT_LT(physics.GraspError(0), 1e-6);  // grasped where it is, no jump
  const Vec3 start = physics.GripperPosition(0);
  const Vec3 goal = start + Vec3(0.05, 0.05, 0.06);
  for (int k = 1; k <= 500; ++k) {
    physics.SetGripperPosition(0, start + (goal - start) * (k / 500.0));
    physics.Step(1);
  }
  physics.Step(100);
  // The weld follows within a few millimetres (soft constraint, time constant 8 ms).
  EXPECT_LT((physics.PointAt(s) - goal).norm(), 0.004);
  physics.Detach(0);
  EXPECT_FALSE(physics.attached(0));
}

TEST(RopePhysics, PullingTheGrippersApartIsASimulationErrorNotANaN) {
  // The failure DESIGN.md warns of: a free-body rope pulled longer than it is explodes.
  // It must surface as SimulationError, and the rope must refuse to step afterwards.
  const RopeParameters& rope = GetRopeParameters(RopeType::kNylon);
  RopePhysics physics(rope, SCurve(rope, 0.02));
  physics.Attach(0, 0.0);
  physics.Attach(1, physics.rope_length_m());
  const Vec3 a = physics.GripperPosition(0), b = physics.GripperPosition(1);
  bool failed = false;
  try {
    for (int k = 1; k <= 4000 && !failed; ++k) {
      physics.SetGripperPosition(0, a + Vec3(-0.0005 * k, 0, 0));
      physics.SetGripperPosition(1, b + Vec3(0.0005 * k, 0, 0));
      physics.Step(1);
    }
  } catch (const SimulationError&) {
    failed = true;
  }
  EXPECT_TRUE(failed);
  EXPECT_THROW(physics.Step(1), SimulationError);
}

// A saved state puts the rope back exactly, grasps and all: saved while a gripper holds it
// mid-carry, the carry resumed from the restored state is the carry resumed from the saved
// one, bit for bit; and a rope restored to a state from before a physics failure steps again.
TEST(RopePhysics, ARestoredStateResumesBitForBit) {
  const RopeParameters& rope = GetRopeParameters(RopeType::kPoly);
  RopePhysics physics(rope, SCurve(rope, 0.02));
  physics.Step(50);
  const auto at_rest = physics.SaveState();
  physics.Attach(0, 0.3);
  const Vec3 start = physics.GripperPosition(0);
  const auto carry = [&](int from, int to) {
    for (int k = from; k < to; ++k) {
      physics.SetGripperPosition(0, start + Vec3(0.0002 * k, 0, 0.0001 * k));
      physics.Step(1);
    }
  };
  carry(0, 100);
  const auto mid_carry = physics.SaveState();
  carry(100, 300);
  physics.Detach(0);
  physics.Step(50);
  const Polyline3 first = physics.JointPoints();
  physics.RestoreState(*mid_carry);
  EXPECT_TRUE(physics.attached(0));
  EXPECT_DOUBLE_EQ(physics.GraspedArcLength(0), 0.3);
  carry(100, 300);
  physics.Detach(0);
  physics.Step(50);
  EXPECT_EQ(physics.JointPoints(), first);

  // Pulled apart until it fails, then put back.
  physics.RestoreState(*at_rest);
  EXPECT_FALSE(physics.attached(0));
  const Polyline3 rest = physics.JointPoints();
  physics.Attach(0, 0.0);
  physics.Attach(1, physics.rope_length_m());
  const Vec3 a = physics.GripperPosition(0), b = physics.GripperPosition(1);
  EXPECT_THROW(
      for (int k = 1; k <= 4000; ++k) {
        physics.SetGripperPosition(0, a + Vec3(-0.0005 * k, 0, 0));
        physics.SetGripperPosition(1, b + Vec3(0.0005 * k, 0, 0));
        physics.Step(1);
      },
      SimulationError);
  physics.RestoreState(*at_rest);
  EXPECT_FALSE(physics.attached(0) || physics.attached(1));
  EXPECT_EQ(physics.JointPoints(), rest);
  EXPECT_NO_THROW(physics.Step(10));

  RopePhysics other(rope, SCurve(rope, 0.02));
  EXPECT_THROW(other.RestoreState(*at_rest), Error);
}

TEST(RopePhysics, RejectsBadInput) {
  const RopeParameters& rope = GetRopeParameters(RopeType::kNylon);
  EXPECT_THROW(RopePhysics(rope, {Vec3(0, 0, 0), Vec3(0.02, 0, 0)}), Error);
  Polyline3 unequal = {Vec3(0, 0, .003), Vec3(0.02, 0, .003), Vec3(0.04, 0, .003), Vec3(0.10, 0, .003)};
  EXPECT_THROW(RopePhysics(rope, unequal), Error);
  PhysicsOptions bad;
  bad.timestep_s = 0;
  EXPECT_THROW(RopePhysics(rope, SCurve(rope, 0.02), bad), Error);
}

}  // namespace
}  // namespace tangled::sim
