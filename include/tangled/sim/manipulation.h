// Executing one manipulation of the paper (§VI) in the simulator: gripper 0 picks the rope
// at an arc length, lifts it, carries it along a path to the drop point, lowers it and
// releases it, while gripper 1 holds another rope point still. Moves that would stretch
// the rope between the two grippers (free-body ropes explode when pulled apart) or leave
// the workspace are refused before anything moves.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "tangled/core/geometry.h"

namespace tangled::sim {

struct PickPlaceAction {
  // Arc length from end A of the rope point gripper 0 picks (m).
  double pick_s_m = 0;
  // Where the picked point is put down on the table (m, table frame).
  Vec2 drop_xy_m = Vec2::Zero();
  // Optional waypoints of the carry path between pick and drop (m, table frame).
  std::vector<Vec2> via_xy_m;
  // Arc length of the rope point gripper 1 holds in place during the move; none = no hold.
  std::optional<double> hold_s_m;
  // Height the picked point is carried at, above where it was picked (m).
  double lift_height_m = 0.05;
  // How high gripper 1 lifts the held point before gripper 0 moves, and keeps it until
  // gripper 0 has put its point down (m); 0 = it holds the point in place on the table.
  // A lifted strand leaves room under it: an end can be carried through beneath it.
  double hold_lift_m = 0;
};

struct ExecutionOptions {
  // Carry speed of the picking gripper (m/s) and its lift/lower speed (m/s).
  double carry_speed_mps = 0.15;
  double lift_speed_mps = 0.08;
  // The grippers may be at most this fraction of the rope length between them apart
  // at any time of the move.
  double max_stretch = 0.92;
  // Closest the pick and hold points may be along the rope (m).
  double min_pick_hold_gap_m = 0.04;
  // Highest allowed lift (m).
  double max_lift_m = 0.25;
  // The path must keep this far inside the camera's view of the table (pixels).
  double workspace_margin_px = 15;
  // A grasp whose rope point lags its gripper by more than this has slipped (m).
  double slip_distance_m = 0.02;
  // The drop counts as reached when the picked point rests this close to it (m).
  double target_tolerance_m = 0.03;
  // Settling after the release (see SettleOptions in rope_physics.h).
  double settle_max_time_s = 1.5;

  void Validate() const;
};

enum class ActionStatus {
  kNotRun,    // nothing happened yet
  kRefused,   // refused before moving; see `reason`
  kExecuted,  // the move ran; see the flags
};
std::string ToString(ActionStatus status);

struct ActionOutcome {
  ActionStatus status = ActionStatus::kNotRun;
  std::string reason;          // why it was refused
  bool grasp_slipped = false;  // the rope slipped out of a gripper during the move
  bool target_reached = false; // the picked point rests within target_tolerance_m of the drop
  double drop_error_m = 0;     // distance of the picked point from the drop point at rest
  bool rope_in_view = true;    // every link is inside the camera's image at rest
  bool settled = false;        // the rope came to rest after the release
  double simulated_time_s = 0; // time the move and the settling took (s)
};

}  // namespace tangled::sim
