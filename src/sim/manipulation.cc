#include "tangled/sim/manipulation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tangled/core/error.h"
#include "tangled/sim/scene.h"

namespace tangled::sim {
namespace {
std::string Fmt(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.3g", v);
  return buffer;
}
}  // namespace

void ExecutionOptions::Validate() const {
  auto fail = [](const std::string& field, double v, const std::string& need) {
    throw Error("ExecutionOptions::" + field + " = " + std::to_string(v) + "; must be " + need);
  };
  if (!(carry_speed_mps > 0 && carry_speed_mps <= 1)) fail("carry_speed_mps", carry_speed_mps, "in (0, 1]");
  if (!(lift_speed_mps > 0 && lift_speed_mps <= 1)) fail("lift_speed_mps", lift_speed_mps, "in (0, 1]");
  if (!(max_stretch > 0 && max_stretch <= 1)) fail("max_stretch", max_stretch, "in (0, 1]");
  if (!(min_pick_hold_gap_m >= 0)) fail("min_pick_hold_gap_m", min_pick_hold_gap_m, ">= 0");
  if (!(max_lift_m > 0)) fail("max_lift_m", max_lift_m, "> 0");
  if (!(workspace_margin_px >= 0)) fail("workspace_margin_px", workspace_margin_px, ">= 0");
  if (!(slip_distance_m > 0)) fail("slip_distance_m", slip_distance_m, "> 0");
  if (!(target_tolerance_m > 0)) fail("target_tolerance_m", target_tolerance_m, "> 0");
  if (!(settle_max_time_s > 0)) fail("settle_max_time_s", settle_max_time_s, "> 0");
}

std::string ToString(ActionStatus status) {
  switch (status) {
    case ActionStatus::kNotRun: return "not_run";
    case ActionStatus::kRefused: return "refused";
    case ActionStatus::kExecuted: return "executed";
  }
  return "unknown";
}

ActionOutcome Scene::Execute(const PickPlaceAction& action, const MoveObserver& observer,
                             double observe_every_s) {
  const ExecutionOptions& opt = options_.execution;
  opt.Validate();
  ActionOutcome out;
  auto refuse = [&](const std::string& reason) {
    out.status = ActionStatus::kRefused;
    out.reason = reason;
    return out;
  };
  RopePhysics& phys = *physics_;
  const double length = phys.rope_length_m();
  const double d = rope().diameter_m;
  if (!std::isfinite(action.pick_s_m) || action.pick_s_m < 0 || action.pick_s_m > length) {
    return refuse("pick point s = " + Fmt(action.pick_s_m) + " m is off the rope (length " +
                  Fmt(length) + " m)");
  }
  if (action.hold_s_m) {
    const double h = *action.hold_s_m;
    if (!std::isfinite(h) || h < 0 || h > length) {
      return refuse("hold point s = " + Fmt(h) + " m is off the rope (length " + Fmt(length) + " m)");
    }
    if (std::abs(h - action.pick_s_m) < opt.min_pick_hold_gap_m) {
      return refuse("pick and hold points are " + Fmt(std::abs(h - action.pick_s_m)) +
                    " m apart along the rope; at least " + Fmt(opt.min_pick_hold_gap_m) +
                    " m are needed");
    }
  }
  if (!(action.lift_height_m > 0 && action.lift_height_m <= opt.max_lift_m)) {
    return refuse("lift height " + Fmt(action.lift_height_m) + " m is outside (0, " +
                  Fmt(opt.max_lift_m) + "] m");
  }
  if (!action.drop_xy_m.allFinite()) return refuse("drop point is not finite");
  if (!(action.hold_lift_m >= 0 && action.hold_lift_m <= opt.max_lift_m)) {
    return refuse("hold lift " + Fmt(action.hold_lift_m) + " m is outside [0, " + Fmt(opt.max_lift_m) + "] m");
  }

  // The gripper's path: up, along the via points and to above the drop point, down.
  const Vec3 start = phys.PointAt(action.pick_s_m);
  const double lift_z = start.z() + action.lift_height_m;
  // Lowered to just above a strand that might lie at the drop point, then let go.
  const double drop_z = 0.5 * d + 1.2 * d;
  struct Leg {
    Vec3 to;
    double speed;
  };
  std::vector<Leg> legs;
  legs.push_back({Vec3(start.x(), start.y(), lift_z), opt.lift_speed_mps});
  for (const Vec2& v : action.via_xy_m) {
    if (!v.allFinite()) return refuse("a via point is not finite");
    legs.push_back({Vec3(v.x(), v.y(), lift_z), opt.carry_speed_mps});
  }
  legs.push_back({Vec3(action.drop_xy_m.x(), action.drop_xy_m.y(), lift_z), opt.carry_speed_mps});
  legs.push_back({Vec3(action.drop_xy_m.x(), action.drop_xy_m.y(), drop_z), opt.lift_speed_mps});

  // Workspace: every point of the path above a table point the camera sees.
  const auto& K = camera_.intrinsics;
  auto in_workspace = [&](const Vec3& p) {
    Vec2 px;
    const double m = opt.workspace_margin_px;
    return ProjectToPixel(camera_, Vec3(p.x(), p.y(), 0), &px) && px.x() >= m && px.y() >= m &&
           px.x() <= K.width - 1 - m && px.y() <= K.height - 1 - m;
  };
  const Vec3 hold_rest = action.hold_s_m ? phys.PointAt(*action.hold_s_m) : Vec3::Zero();
  const Vec3 hold_point = hold_rest + Vec3(0, 0, action.hold_s_m ? action.hold_lift_m : 0.0);
  const double allowed = action.hold_s_m
                             ? opt.max_stretch * std::abs(*action.hold_s_m - action.pick_s_m)
                             : 1e300;
  Vec3 from = start;
  for (const Leg& leg : legs) {
    const double len = (leg.to - from).norm();
    const int samples = std::max(1, static_cast<int>(std::ceil(len / 0.005)));
    for (int k = 0; k <= samples; ++k) {
      const Vec3 p = from + (leg.to - from) * (static_cast<double>(k) / samples);
      if (!in_workspace(p)) {
        return refuse("the path leaves the workspace (the camera's view of the table) at (" +
                      Fmt(p.x()) + ", " + Fmt(p.y()) + ") m");
      }
      const double apart = (p - hold_point).norm();
      if (apart > allowed) {
        return refuse("the move would stretch the rope between the grippers: they would be " +
                      Fmt(apart) + " m apart with " +
                      Fmt(std::abs(*action.hold_s_m - action.pick_s_m)) +
                      " m of rope between them (at most " + Fmt(opt.max_stretch * 100) +
                      " % allowed)");
      }
    }
    from = leg.to;
  }

  // Execute.
  out.status = ActionStatus::kExecuted;
  const double t0 = phys.time_s();
  const double dt = options_.physics.timestep_s;
  double next_observation_s = 0;
  auto observe = [&] {
    if (!observer || phys.time_s() - t0 < next_observation_s) return;
    observer(phys.time_s() - t0);
    next_observation_s += std::max(observe_every_s, dt);
  };
  if (action.hold_s_m) phys.Attach(1, *action.hold_s_m);
  phys.Attach(0, action.pick_s_m);
  // Moves `gripper` in a straight line to `to` at `speed`, stepping the physics; false
  // once a grasp has slipped.
  auto move = [&](int gripper, const Vec3& to, double speed) {
    const Vec3 begin = phys.GripperPosition(gripper);
    const int steps = std::max(1, static_cast<int>(std::ceil((to - begin).norm() / (speed * dt))));
    for (int k = 1; k <= steps; ++k) {
      phys.SetGripperPosition(gripper, begin + (to - begin) * (static_cast<double>(k) / steps));
      phys.Step(1);
      observe();
      if (phys.GraspError(0) > opt.slip_distance_m ||
          (action.hold_s_m && phys.GraspError(1) > opt.slip_distance_m)) {
        // The rope pulled out of a gripper: it is no longer held.
        out.grasp_slipped = true;
        return false;
      }
    }
    return true;
  };
  const bool lift_hold = action.hold_s_m && action.hold_lift_m > 0;
  bool held = !lift_hold || move(1, hold_point, opt.lift_speed_mps);
  for (const Leg& leg : legs) {
    if (!held) break;
    held = move(0, leg.to, leg.speed);
  }
  phys.Detach(0);
  if (held && lift_hold) move(1, phys.GripperPosition(1) - Vec3(0, 0, action.hold_lift_m), opt.lift_speed_mps);
  phys.Detach(1);
  SettleOptions settle = options_.settle;
  settle.max_time_s = opt.settle_max_time_s;
  out.settled = phys.Settle(settle).settled;
  out.simulated_time_s = phys.time_s() - t0;
  if (observer) observer(out.simulated_time_s);
  const Vec3 rest = phys.PointAt(action.pick_s_m);
  out.drop_error_m = (rest.head<2>() - action.drop_xy_m).norm();
  out.target_reached = !out.grasp_slipped && out.drop_error_m <= opt.target_tolerance_m;
  out.rope_in_view = RopeInView(0);
  ++actions_;
  return out;
}

}  // namespace tangled::sim
