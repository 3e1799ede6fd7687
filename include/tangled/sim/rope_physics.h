// The rope on the table as a MuJoCo 2.2.2 model: capsule links as free bodies joined by
// `connect` equality constraints (contacts between links i,i+1 and i,i+2 excluded), a
// table plane, and two mocap grippers that grasp the rope through `weld` equalities
// switched with eq_active. Bending stiffness and damping are torques between consecutive
// links that this class applies itself each step through xfrc_applied (free bodies have
// no joints to put springs on; see docs/SIMULATION.md for why not tendons).
//
// Any MuJoCo warning, error or a non-finite state is a SimulationError: the state after
// one is not trusted and every later call throws too.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "tangled/core/error.h"
#include "tangled/core/geometry.h"
#include "tangled/sim/rope_type.h"

namespace tangled::sim {

// A physics failure (MuJoCo warning or error, NaN, explosion). Derived from
// tangled::Error so the command line reports it as a one-line failure.
class SimulationError : public Error {
 public:
  using Error::Error;
};

struct PhysicsOptions {
  // Integration step (s). The contact and equality time constants are 2 steps.
  double timestep_s = 0.002;
  // Newton solver iterations per step.
  int solver_iterations = 30;
  // The bend spring between links is applied explicitly, so each link's rotational
  // inertia is raised to at least this multiple of k * dt^2 (k the link bend spring,
  // N m / rad) to keep it stable. Larger is more stable and more sluggish in bending.
  double bend_stability_margin = 24.0;
  // The explicit bend spring acts on the relative rotation predicted this many steps
  // ahead from the current relative angular velocity (a semi-implicit step, in [0, 2]).
  // With 0 and a margin of 12, stiff ropes resting across a crossing went into a growing
  // oscillation in about 1 settle in 10; 1 step (with the margin 24) removes almost all.
  double bend_lead_steps = 1.0;
  // Linear drag on every link (1/s): the fraction of its velocity lost per second, as
  // air and table dust would; it lets scenes come to rest.
  double linear_drag_per_s = 4.0;
  // Angular drag on every link (1/s).
  double angular_drag_per_s = 4.0;
  // A link faster than this (m/s) means the rope has exploded.
  double explosion_speed_mps = 5.0;

  // Throws tangled::Error naming the field when a value is out of range.
  void Validate() const;
};

// One link of the rope: a capsule from p0 to p1 (the joint points), radius r; s0_m is
// the arc length of p0 from end A.
struct Capsule {
  Vec3 p0_W = Vec3::Zero();
  Vec3 p1_W = Vec3::Zero();
  double radius_m = 0;
  double s0_m = 0;
  double length_m = 0;
};

struct SettleOptions {
  // Settling stops once every link is slower than this (m/s) ...
  double rest_speed_mps = 0.004;
  // ... but not before this much simulated time (s) ...
  double min_time_s = 0.3;
  // ... and at the latest after this much (s).
  double max_time_s = 2.5;
};

struct SettleSummary {
  bool settled = false;     // false: max_time_s reached with links still moving
  double time_s = 0;        // simulated time spent (s)
  double max_speed_mps = 0; // fastest link at the end (m/s)
};

class RopePhysics {
 public:
  // Builds the model from `joints_W`: the n + 1 joint points of n equal links, from end A
  // to end B (n >= 3), which must not make neighbouring capsules overlap elsewhere than
  // at their shared joint. Throws tangled::Error for fewer than 4 points, unequal link
  // lengths (more than 5 % apart) or non-finite points; SimulationError if MuJoCo
  // refuses the model.
  RopePhysics(const RopeParameters& rope, const Polyline3& joints_W,
              const PhysicsOptions& options = {});
  ~RopePhysics();
  RopePhysics(const RopePhysics&) = delete;
  RopePhysics& operator=(const RopePhysics&) = delete;

  int num_links() const { return num_links_; }
  double link_length_m() const { return link_length_m_; }
  double rope_length_m() const { return link_length_m_ * num_links_; }
  const RopeParameters& rope() const { return rope_; }
  double time_s() const;

  // Advances `steps` steps. Throws SimulationError on a warning, NaN or explosion.
  void Step(int steps = 1);
  // Steps until the rope is at rest (see SettleOptions).
  SettleSummary Settle(const SettleOptions& options = {});

  // The centreline: the n + 1 joint points from end A to end B (meters, frame W).
  Polyline3 JointPoints() const;
  std::vector<Capsule> Capsules() const;
  // The centreline point at arc length s from end A (clamped to the rope).
  Vec3 PointAt(double s_m) const;
  // Speed of the fastest link (m/s).
  double MaxLinkSpeed() const;

  // Grippers 0 and 1: mocap bodies welded to the link containing arc length s_m.
  // Attach places the gripper at the rope point and activates the weld.
  void Attach(int gripper, double s_m);
  void Detach(int gripper);
  bool attached(int gripper) const;
  // Moves the gripper's mocap body (the welded rope point follows through the weld).
  void SetGripperPosition(int gripper, const Vec3& p_W);
  Vec3 GripperPosition(int gripper) const;
  // Distance between the gripper and the rope point it holds (m); 0 when not attached.
  double GraspError(int gripper) const;
  // Arc length at which the gripper holds the rope.
  double GraspedArcLength(int gripper) const;

  // The whole simulated state (MuJoCo's data, the solver's warm start included, and the
  // grasps), so that RestoreState puts the rope back exactly: what it does from there is
  // bit for bit what it did from the saved state. Only for this object's own states.
  struct State;
  std::shared_ptr<const State> SaveState() const;
  // Throws tangled::Error for a state saved from another RopePhysics.
  void RestoreState(const State& state);

 private:
  struct Impl;
  void ApplyBendingAndDrag();
  Vec3 RelativeRotation(int i, const std::vector<Eigen::Matrix3d>& rot) const;
  void CheckState(const char* where);

  RopeParameters rope_;
  PhysicsOptions options_;
  int num_links_ = 0;
  double link_length_m_ = 0;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tangled::sim
