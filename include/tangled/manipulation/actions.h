// Untangling actions of the Tangled paper (§VI): Reidemeister I and II moves and node
// deletion at a rope end, each made concrete as a pick point (grasped and dragged), a
// drop point and a hold point (the other strand, held by the second gripper so it is
// not dragged along), scored by Γ = ωᵀχ over candidate drop points.
//
// Works on the rope as perceived (or as the simulator's ground truth): an ordered
// polyline from end A to end B in the table frame and its knot summary.
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

#include <array>
#include <string>
#include <vector>

#include "tangled/core/geometry.h"
#include "tangled/knot/rope.h"

namespace tangled::manipulation {

enum class MoveType { kReidemeisterI, kReidemeisterII, kNodeDeletion };
std::string ToString(MoveType type);  // "reidemeister_1", "reidemeister_2", "node_deletion"

// The features χ of one action. χ1–χ5 are the paper's; χ6 and χ7 go beyond it:
//  χ1 distance from the drop point to the nearest rope not manipulated (rope diameters)
//  χ2 1 / χ1
//  χ3 cos α, α between the drag (pick → drop) and the rope just after the pick point
//     (towards end B; towards end A for a node deletion at B)
//  χ4 χ3 / χ1
//  χ5 pieces of rope not manipulated that the straight drag line crosses
//  χ6 closest approach of the dragging gripper's path to the hold point (diameters,
//     capped at 20): the paper's failures were mostly arm collisions
//  χ7 1 if the move is a first step of a fewest-move untangling plan, else 0
//  χ8 stretch: distance from the drop to the hold point over the rope between pick and
//     hold (near 1 the move drags the held rope taut: a loop held closes on its strand)
//  χ9 how high the hold gripper lifts its strand during the move (decimetres; 0 = held
//     down on the table)
inline constexpr int kNumActionFeatures = 9;
using ActionFeatures = std::array<double, kNumActionFeatures>;

// ω, the weights of Γ = ωᵀχ.
struct ActionModel {
  ActionFeatures omega = {0.0, -2.0, 0.5, 0.0, -1.0, 0.02, 3.0, -1.0, 0.0};
  std::string description = "hand-set";
};

// ω from a model file's "actions" object ({"description": .., "weights": {"chi1": ..,
// ..., "chi9": ..}}, docs/EXPERIMENTS.md); the hand-set ω when the file has none.
// `model_file` is the whole model file (data/models/default.json's format); `name` is used
// in messages. Throws tangled::Error naming the file and the key for a malformed object,
// a missing, unknown or non-finite weight.
ActionModel ParseActionModel(const nlohmann::json& model_file, const std::string& name);
ActionModel ReadActionModel(const std::filesystem::path& model_file);
// The "actions" object of a model file for `model`.
nlohmann::json ActionModelJson(const ActionModel& model);

// One executed candidate, for learning ω: its features and whether it worked.
struct LabelledAction {
  ActionFeatures chi = {};
  bool good = false;
};

// ω learned with a ranking SVM (dlib's svm_rank_trainer, linear): within each group (the
// candidates of one scene) every good action should score above every bad one. Groups
// with only good or only bad actions carry no ranking and are skipped. Throws
// tangled::Error when no group has both, or for c <= 0.
ActionModel TrainActionModel(const std::vector<std::vector<LabelledAction>>& groups, double c,
                             const std::string& description);

// Share of the ranking pairs (good, bad) of `groups` that `model` orders right.
double PairwiseAccuracy(const ActionModel& model, const std::vector<std::vector<LabelledAction>>& groups);

struct Action {
  MoveType type = MoveType::kNodeDeletion;
  // Crossing labels (Eq. 4) the move is meant to remove.
  std::vector<int> removes;
  char end = 0;  // 'A' or 'B' for a node deletion, else 0
  double pick_s_m = 0;  // arc length from end A of the picked rope point
  double hold_s_m = 0;  // arc length from end A of the held rope point
  Vec3 pick_W = Vec3::Zero();
  Vec3 hold_W = Vec3::Zero();
  Vec2 drop_xy_m = Vec2::Zero();  // where the picked point is put down (table plane)
  double lift_height_m = 0.05;    // height the picked point is carried at, above where it lay
  double hold_lift_m = 0;         // how high the hold point is lifted during the move; 0 = held down
  // A node deletion done the other way round: the picked point is the over strand of the
  // end's first under-crossing (the loop the end passes through), carried past the end's
  // tip while the tip is held, instead of the end being drawn out under it.
  bool loop_over_end = false;
  // A node deletion done by the end itself: the over strand of the end's first
  // under-crossing (the loop it passes through) is lifted by the second gripper, and the
  // end's tip is carried low to that crossing, beneath the lifted strand and on past it
  // (via_xy_m), so that the end piece leaves the loop the way it came in. Only the free end
  // piece is dragged: neither the knot's strands (the loop carried over the end drags them)
  // nor the rope beyond the crossing (which a pull draws through the knot).
  bool thread_back = false;
  // A node deletion that goes on past crossings beneath the other end's piece lying on top
  // (CandidateOptions::node_deletion_past_laid_end): `removes` includes them.
  bool past_laid_end = false;
  // Order class of the candidate among the feasible ones (CandidateOptions::
  // loop_over_end_first, thread_back_first): 0 first, 1 the usual, 2 last.
  int rank_class = 1;
  // Rotation of the drop offset from the move's natural direction (radians; 0 for a
  // loop carried straight along the end piece's chord).
  double drop_rotation_rad = 0;
  // Waypoints of the carry between pick and drop (table plane; empty: straight): a loop
  // carried over the end follows the end piece to its tip; the end threaded back passes
  // through its crossing.
  std::vector<Vec2> via_xy_m;
  // The arc-length interval [begin, end] of the rope the move displaces.
  double moved_begin_s_m = 0, moved_end_s_m = 0;
  ActionFeatures chi = {};
  double score = 0;  // Γ
  bool feasible = true;
  std::string infeasible_reason;  // why not, when !feasible
};

struct CandidateOptions {
  // Rope diameter (m): the unit of χ1 and χ6 and of the margins below.
  double rope_diameter_m = 0.008;
  // Scales of the drop offset tried per move (multiples of the move's natural offset).
  std::vector<double> drop_scales = {0.8, 1.0, 1.3};
  // Shorter node-deletion pulls, tried only when no candidate at `drop_scales` is
  // feasible (the full pull of a long end piece leaves the workspace or stretches the
  // rope): part of the end piece is drawn out, and a later move draws the rest.
  std::vector<double> partial_pull_scales = {0.4, 0.6};
  // Rotations of the drop offset tried per move (radians).
  std::vector<double> drop_rotations_rad = {-0.45, 0.0, 0.45};
  // How far past a crossing along the rope the pick (node deletion) or hold point sits
  // (rope diameters), so that a gripper never closes on two strands.
  double crossing_clearance_diameters = 3.0;
  // A node deletion drags the pick point this many times the end piece's length (the
  // rope from the end to the crossing), plus `pull_margin_m`: a curved end piece first
  // straightens, then slides out.
  double pull_factor = 1.0;
  // Extra pull beyond the end piece's length for a node deletion (m).
  double pull_margin_m = 0.04;
  // Height the picked point is carried at (m).
  double lift_height_m = 0.05;
  // A move that passes a strand beneath another (the under strand of a bigon carried off
  // its over strand) lifts the held over strand this high (m) and carries the picked
  // point this low (m, above where it lay) under it.
  double under_pass_hold_lift_m = 0.07;
  double under_pass_height_m = 0.012;
  // A node deletion is also tried with the held strand lifted this high (m; 0 = never).
  double node_deletion_hold_lift_m = 0.06;
  // A node deletion at an end goes on past the under-crossings whose over strand is the
  // other end's piece lying on top (the passages from the other tip up to its first
  // under-crossing), to the end's first under-crossing beneath the rest of the rope: an end
  // piece laid across the knot by a move before (the end threaded back) lies over the other
  // end's piece, and sliding that end out from under it alone leaves the knot as it was.
  // The removed crossings are all of them; where every under-crossing of the end is
  // beneath that piece, the deletion stops at the first, as without it. The tip threaded
  // back past crossings skipped may follow its end piece (thread_back_follow_end, where the
  // straight way would cross the rope) though the end piece crosses rope before the
  // crossing. Off by default.
  bool node_deletion_past_laid_end = false;
  // Rotations of a node deletion's pull direction tried (radians): wider than for the
  // Reidemeister moves, since a pull along the rope often drags through the knot's loops
  // and a pull to the side that keeps clear of the rope (χ5) slides the end out as well.
  std::vector<double> node_deletion_rotations_rad = {-1.1, -0.55, 0.0, 0.55, 1.1};
  // Node deletions are also offered the other way round (Action::loop_over_end): the end's
  // tip is held and the loop it passes through (the over strand of its first
  // under-crossing, `crossing_clearance_diameters` to either side) is lifted
  // `loop_over_end_lift_m` and carried along the end piece's chord to
  // `loop_over_end_margin_m` past the tip. The picked point then comes closer to the held
  // one as it goes, so the rope between them is never stretched, however long the end
  // piece (a pull on the end piece has to travel its whole length away from the loop).
  bool loop_over_end = true;
  // Node deletions are also offered as the end threaded back (Action::thread_back): the
  // over strand of the end's first under-crossing, `crossing_clearance_diameters` to either
  // side, lifted by each of `thread_back_hold_lifts_m`; the tip (`loop_over_end_hold_diameters`
  // from the end) carried at `thread_back_height_diameters` (at least under_pass_height_m)
  // to the crossing (straight, or along its end piece: thread_back_follow_end) and through
  // it along the end piece's direction there, then
  // on for each of `thread_back_scales` times the end piece's length, rotated by each of
  // `thread_back_rotations_rad` (MoveFamily "thread_back_E"). Only the free end piece is
  // dragged. With `thread_back_first` the feasible ones come before every other feasible
  // candidate (rank_class 0, ahead of the loops carried over an end there), the end with
  // the shorter end piece first, then best Γ. On by default: in one-move trials on dev seed
  // 905 it took the knot off a two-knot rope at end A 52 times in 56 (the best earlier
  // family 8 in 35) and untied the overhand at its short end 21 times in 29; over perceived
  // episodes dev seed 907 went 26 -> 35 of 50 and fresh seed 9750 29 -> 36 (configurations
  // 7-10 0 -> 14 of 40 over the two; docs/EXPERIMENTS.md, "The end threaded back"). At scale
  // 1 the tip is carried 4.5 d farther than the end piece reaches, as measured.
  bool thread_back = true;
  bool thread_back_first = true;
  std::vector<double> thread_back_hold_lifts_m = {0.07, 0.12};
  double thread_back_height_diameters = 1.3;
  std::vector<double> thread_back_scales = {0.6, 1.0};
  std::vector<double> thread_back_rotations_rad = {-0.6, 0.0, 0.6};
  // χ5 of the end threaded back counts the pieces of rope it would be laid across: those
  // (not moved) that the carry from its last waypoint (3 d past the crossing) to the drop
  // crosses, where the end piece comes to lie, instead of the straight pick → drop line
  // (which counts the lifted over strand and whatever lies between the tip and the
  // crossing). The rope just past the crossing starts along the same direction and is
  // counted too, so a strand the end is laid beside can add one. (The first thread-backs
  // on configurations 7-10 of three fresh seeds left 8-14 true crossings where there had
  // been 5-7.) Off: on dev seed 909 +2 / -1 episodes; with the sized carry, fresh seed 9753
  // +2 / -3 (docs/EXPERIMENTS.md, "What the end threaded back leaves").
  bool thread_back_chi5_laid = false;
  // The end threaded back carried only as far as its end piece reaches: past the last
  // waypoint by the end piece less the rope already behind the pick and the carry's start
  // (loop_over_end_hold_diameters + crossing_clearance_diameters), at least the clearance
  // (so an end piece shorter than 7.5 d still overreaches), times each scale: at scale 1
  // the rope at the crossing stays where it is. Off: the whole end piece's length past the
  // last waypoint, as the move was first measured, which at scale 1 draws 4.5 d of the rope
  // beyond the crossing back through it (and the tip stops short of the drop). On by
  // default: dev seed 909 29 -> 34 of 50 (+6 / -1), fresh seed 9754 28 -> 31 (+5 / -2),
  // the rule written before the runs; with thread_back_chi5_laid as well, fresh seed 9753
  // 34 -> 33 (+2 / -3) (docs/EXPERIMENTS.md, "What the end threaded back leaves").
  bool thread_back_sized_carry = true;
  // The tip threaded back carried along its own end piece to the crossing (waypoints every
  // loop_over_end_via_spacing_m on the rope as planned, then to the carry's start and through
  // the crossing as before) where the straight way from the pick to the carry's start would
  // cross the rope and the end piece crosses nothing before its first under-crossing;
  // elsewhere straight, as before. Straight, the carry and the end piece it drags close a loop
  // around what lies between them: where the end piece curls around the knot (end B of the
  // square, whose first crossing from that end is under), the dragged rope catches the knot
  // and in one-move trials on dev seed 912 the move left the knot as it was 8 times in 8
  // (docs/EXPERIMENTS.md, "The tip carried along its own end piece"). The drop, the holds
  // and χ are the same either way (χ5 still scores the straight pick-drop line). On by
  // default, the rule written before the runs: dev seed 913 34 -> 37 of 50 (+3 / -0), fresh
  // seed 9760 33 -> 37 (+4 / -0), all of the gains squares.
  bool thread_back_follow_end = true;
  double loop_over_end_margin_m = 0.05;
  double loop_over_end_via_spacing_m = 0.03;
  // true: carry the loop along the end piece (waypoints); false: straight along the end
  // piece's chord (better on dev seed 777's overhands: 5 of 5 against 1 of 2 for the
  // loose overhand, the loop dragged along a curved end piece tightens the knot).
  bool loop_over_end_follow_end = false;
  // A further family on ropes of two or more knots (a '#' in the knot type) and on the
  // knots of `loop_along_end_piece_knots`: at each end, the loop carried over the held tip
  // along the end piece's own path (the waypoints of loop_over_end_follow_end: from the
  // under-crossing along the end piece every loop_over_end_via_spacing_m to the tip, then
  // loop_over_end_margin_m (and twice it) out of the tip), offered before every other
  // feasible candidate (rank_class 0; MoveFamily "loop_along_E"). With
  // loop_over_end_follow_end on as well, every loop-over-end site already follows the end
  // piece: this option then adds nothing (and MoveFamily names those carries loop_along_E).
  // On those ropes the end
  // pieces are hooked or doubled back (U-shaped): the loop carried along the chord sweeps
  // across the knot's own strands and drags its crossings to the tip instead of sliding off
  // (films of dev seed 831, docs/EXPERIMENTS.md). Off: filmed, the loop's legs drag the
  // end piece's bend along instead of sliding over it; one-move trials on configurations
  // 8-10 (dev seeds 831 / 837) took a factor off 2 of 32 / 1 of 34 times, against 1 of 9 /
  // 3 of 14 for the loop carried straight over end A, and truth-planned episodes of
  // configurations 7-10 untangled 2 / 2 of 20 against 4 / 1 of 20 without it, taking a
  // factor off in 3 % of the moves against 16 % / 12 %.
  bool loop_along_end_piece = false;
  std::vector<std::string> loop_along_end_piece_knots = {};
  // ... and, on any rope, at an end whose end piece curls back: its length (tip to the
  // under-crossing, along the rope) at least this many times its chord (0: never). The
  // trefoil left after a factor came off a two-knot rope has such an end piece (the rope
  // that threaded the other knot, a long loop whose tip lies by the knot: the chord carry
  // moves the loop a few centimetres: dev seed 831's, 0.77 m long, its chord 3 cm); the
  // configurations' long end pieces double back too, but to at most 3.6 times their chord.
  double loop_along_end_piece_min_curl = 0.0;
  // Feasible loop-over-end candidates whose end piece (tip to the under-crossing) is at
  // least `loop_over_end_first_ratio` times the loop (the rope between that crossing's
  // passages) are offered before every other feasible candidate; the other
  // loop-over-end candidates after every other feasible one (best Γ first within each
  // group). A pull drags the pick the end piece's length away from the loop held, which
  // only fits when the loop is longer; the loop carried over the end always fits. 0.85:
  // the long end piece of an overhand with a twist loop (configuration 2) is 0.94-0.99 of
  // its loop on some dev scenes (carried straight over it, the loop untied 4 of 4 of them
  // in one move, the pulls offered first instead 0 of 4); the short end pieces of
  // configurations 1 and 3 are at most 0.75 of theirs (dev seeds 705-771).
  bool loop_over_end_first = true;
  double loop_over_end_first_ratio = 0.85;
  // Within the first class, the loops carried straight along the chord (rotation 0) come
  // before the rotated ones (then best Γ first). Truth-planned one-move trials on dev
  // seeds 705 and 711 (loose overhands, every loop-over-end candidate executed on a fresh
  // copy of the scene): carried straight over the long end piece the loop untied the knot
  // in one move 10 times in 15, rotated by ±0.3 rad 0 times in 31 (docs/EXPERIMENTS.md).
  bool loop_over_end_straight_first = true;
  // Rotations of the loop's carry tried (radians, about the picked point).
  std::vector<double> loop_over_end_rotations_rad = {-0.3, 0.0, 0.3};
  // ... and only on ropes whose knot type (knot::RopeKnotSummary::knot) is one of these:
  // truth-planned on dev seed 777, the loop carried first untied 14 of 15 overhands
  // (10 of 15 without it) but 6 of 10 figure-eights.
  std::vector<std::string> loop_over_end_first_knots = {"3_1"};
  // ... and also, on a rope of two or more knots (a connected sum, "3_1#4_1"), at an end
  // whose node deletion removes one of these factors (mirror images alike: "3_1" covers
  // "3_1*"): the knot type of the diagram with the deletion's crossings removed is the
  // rope's with that factor gone (each end threads the knot nearest it). Empty (the
  // default): never. Truth-planned on dev seed 777 with {"3_1"}, ratio 0 and the
  // cinquefoil below, configurations 7-10 of nylon and hose untied 0 of 8 against 1 of 8
  // without: the loop carried over the end of a two-knot rope adds crossings instead
  // (docs/EXPERIMENTS.md).
  std::vector<std::string> loop_over_end_first_factors = {};
  // The end-piece-to-loop ratio asked of those ends (the knots of a two-knot rope share
  // its length: on dev seed 777 their end pieces are 0.6-0.8 of the loop at end A).
  double loop_over_end_first_factor_ratio = 0.0;
  // ... and at most this ratio (0: no upper bound). On configurations 8-10 (dev seeds 789,
  // 795, one-move trials) the loop carried straight over the long end piece (end B, 0.9-1.9
  // of its loop) took a factor off 0 times in 57, over the short one (end A, 0.6-0.8) 7
  // times in 59 (docs/EXPERIMENTS.md). But over whole truth-planned episodes, with
  // factors {"3_1", "4_1"} and 0.8, dev seeds 813 / 825 untangled 2 / 0 of 15 against 1 / 3
  // of 15 without, taking a factor off in 7 % / 3 % of the moves against 19 % / 17 %: off.
  double loop_over_end_first_factor_max_ratio = 0.0;
  // Knots on which the loop carried over the end comes first at either end whatever the
  // ratio (the cinquefoil's end pieces are 0.55-0.9 of its loop). Empty (the default):
  // none; {"5_1"} untied neither dev cinquefoil it was tried on.
  std::vector<std::string> loop_over_end_first_any_ratio_knots = {};
  // On a rope whose knot type is the unknot (the closed loop acts on one when it doubts a
  // seen unknot, EpisodeOptions::robust_untangled), the node deletions (pulls and loops
  // carried over an end) come after the Reidemeister moves (rank_class 2): a move that
  // drags an end or carries a loop over it can tie the knot again, as the moves after
  // an untying first move did on held-out seed 9701 (docs/EXPERIMENTS.md). Off by default:
  // perceiving on dev seed 759 (configurations 1-3) it untangled 10 of 15 against 12 of 15.
  bool reidemeister_first_on_unknot = false;
  double loop_over_end_lift_m = 0.05;
  // Where the tip is held: this many rope diameters from the end.
  double loop_over_end_hold_diameters = 1.5;
  // Feasibility: the drop must lie in this table rectangle (m, table frame).
  Vec2 workspace_min_m = Vec2(-0.45, -0.35);
  Vec2 workspace_max_m = Vec2(0.45, 0.35);
  // Feasibility: the straight distance from the drop to the hold point may be at most
  // this fraction of the rope length between pick and hold (the rope would be stretched
  // and the simulated rope explodes).
  double max_stretch = 0.9;
  // Budget of the plan search behind χ7 (diagrams expanded per candidate move).
  int plan_max_states = 20000;
};

// Throws tangled::Error naming the field when an option is out of range.
void Validate(const CandidateOptions& options);

// The action as JSON: type, removes, end (node deletions), pick_m / hold_m (x, y, z) and
// drop_m (x, y) in the rope's frame, pick_s_m / hold_s_m, lift_m, hold_lift_m, score,
// chi, feasible (+ infeasible_reason), loop_over_end, thread_back, via_m (when the carry has
// waypoints), family (MoveFamily) and description (Describe).
nlohmann::json ActionJson(const Action& action);
// The inverse of ActionJson for the fields it writes (rank_class and the moved interval are
// not written and keep their defaults; description is ignored). Throws tangled::Error naming
// `where` and the field that is missing or malformed.
Action ActionFromJson(const nlohmann::json& json, const std::string& where);

// The family of an action, for trials and reports: "reidemeister_1", "reidemeister_2",
// and for a node deletion at end E: "pull_E" (the end drawn out), "loop_straight_E" /
// "loop_rotated_E" (the loop carried over the held end along the chord, or rotated),
// "loop_along_E" (carried along the end piece itself: waypoints), "thread_back_E" (the end
// threaded back beneath its lifted loop).
std::string MoveFamily(const Action& action);
// The names MoveFamily gives: reidemeister_1, reidemeister_2, and pull_, loop_straight_,
// loop_rotated_, loop_along_, thread_back_ with A or B.
const std::vector<std::string>& MoveFamilyNames();

// "node_deletion at end B (crossings 3)", "reidemeister_2 (crossings 2 3), held strand
// lifted 7 cm".
std::string Describe(const Action& action);

// Every candidate action for the rope: each RI loop, each RII bigon (moving either
// strand) and a node deletion at each end that has an under-crossing, each with its
// candidate drops and holds, featurised, scored with `model`, feasibility checked, sorted
// best first (feasible ones before infeasible ones, the feasible ones by rank_class, then
// Γ; in class 0 the ends threaded back first, the shorter end piece first, then the loops
// carried straight). Empty when the rope has no crossing.
// Throws tangled::Error for a rope of fewer than 2 points or invalid options.
std::vector<Action> CandidateActions(const Polyline3& rope_W, const knot::RopeKnotSummary& summary,
                                     const ActionModel& model = {},
                                     const CandidateOptions& options = {});

}  // namespace tangled::manipulation
