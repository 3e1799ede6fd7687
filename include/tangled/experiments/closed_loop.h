// The closed loop of the Tangled paper (§VII-B) with the simulator in place of the PR2:
// render the scene -> infer the rope (perception + particle filter) -> choose an
// untangling action -> execute it in the simulator -> repeat, until the perceived rope is
// untangled or the move limit is reached. Every step is also judged against the
// simulator's ground truth, which the loop itself never looks at; the judgements make
// up the paper's Table III (table3.h).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tangled/core/geometry.h"
#include "tangled/inference/infer.h"
#include "tangled/learning/evaluation.h"
#include "tangled/manipulation/actions.h"
#include "tangled/sim/scene.h"

namespace tangled::experiments {

// The part of the table `cloud` sees, in a table frame W (X_WC maps cloud coordinates,
// times `scale`, to W): the bounding rectangle of its points on the table plane (|z| <=
// 1 cm), shrunk by `margin_m` on every side. False (lo, hi not to be used) when fewer than 100
// points lie on the table or the rectangle left is 5 cm or less across.
bool TableWorkspace(const io::PointCloud& cloud, const Eigen::Isometry3d& X_WC, double scale, double margin_m,
                    Vec2* lo, Vec2* hi);

// True when the rope `seen` is untangled (rigorous test) and stays so with any single
// crossing's over/under switched (EpisodeOptions::robust_untangled).
bool UntangledDespiteOneSwitch(const knot::RopeKnotSummary& seen);

// True when `seen` is not untangled (rigorous test: no or undecided) and the diagram left
// by removing the crossings `move` removes (its `removes` labels) is: the move was planned
// to untie the knot seen (EpisodeOptions::trust_after_untying_move). False for a move
// without crossings or with labels `seen` does not have.
bool MoveUntiesSeenKnot(const knot::RopeKnotSummary& seen, const manipulation::Action& move);

// EpisodeOptions::other_end_from_first_frame: among `candidates` after `made` (the index of
// the move made), the first feasible end threaded back at the other end than made's whose
// crossings, together with made's, leave the diagram of `seen` untangled (rigorous test)
// while made's alone do not; their crossings apart, and each move's moved piece and hold
// outside the other's moved piece. Nothing when made is not a thread-back or none is.
std::optional<manipulation::Action> OtherEndMove(const std::vector<manipulation::Action>& candidates,
                                                 std::size_t made, const knot::RopeKnotSummary& seen);

// Whether the rope the move `a` grasps still lies where `a` was planned: `a` planned on
// `rope_then` in a frame that X_then maps to the table, `rope` seen now in a frame that
// X_now maps to it. With hold_by_direction false (EpisodeOptions' default), the pick and
// the hold must each lie within `max_m` (in the table plane) of the stretch of `rope`
// nearest it, at the same distances along it from the move's end (a.end) within 4 max_m
// (`rope` may now be seen from the other end: its end nearer the pick is the move's).
// With hold_by_direction true, the pick must lie within max_m of some stretch of `rope`
// at its distance from the move's end within 4 max_m, and the hold within max_m of some stretch that
// runs within kGraspDirectionTolerance_rad of the way `rope_then` ran at the hold (either
// sense), whatever its distance along the rope: after a first move the rope seen through
// the knot is often ordered wrong, and its distances with it, and where strands cross the
// nearest stretch may be the other strand. False for a move at no end or a rope of fewer
// than two points.
bool GraspsStillOnRope(const manipulation::Action& a, const Eigen::Isometry3d& X_then, const Polyline3& rope_then,
                       const Polyline3& rope, const Eigen::Isometry3d& X_now, double max_m, bool hold_by_direction);

// GraspsStillOnRope: how far the rope at the hold may have turned (30 degrees).
inline constexpr double kGraspDirectionTolerance_rad = 0.5235987755982988;

struct EpisodeOptions;

// Whether the other end's move is kept from the first frame under `options`: the option on,
// the thread-back offered (the move kept is one), and neither follow_twin nor rehearsal,
// whose moves are planned on twins, nor oracle perception, which plans on the truth of
// each frame.
bool KeepsOtherEndMove(const EpisodeOptions& options);

struct EpisodeOptions {
  // Moves executed at most (the paper's experiment allowed 5).
  int max_moves = 5;
  // Candidates offered to the simulator, best first, when it refuses one before moving
  // (over-stretch, out of the workspace): a robot's motion planner refuses the same way.
  // Refusals cost nothing (checked before anything moves), and the best candidates are
  // often variants of one move that share the reason (6 attempts ended 8 of 50 episodes
  // of seed 9301 with "no feasible action" while feasible moves were left; 40 ended a
  // hose cinquefoil of seed 9611 with all 40 refused as leaving the camera's view).
  // 0 (the default): every feasible candidate, until one is executed.
  int max_attempts_per_move = 0;
  // A perceived "untangled" is confirmed on a second frame (new sensor noise, new
  // search seed) before the loop stops: one missed crossing must not end an episode.
  bool confirm_untangled = true;
  // A perceived "untangled" is not believed when at least `pile_min_points` rope points
  // lie higher than `pile_height_diameters` rope diameters above the table: strands piled
  // three high are a knot pulled tight, whose crossings a depth camera cannot resolve
  // (on dev seed 777, 45 of 67 such verdicts after a move were wrong). The loop then goes
  // on acting on the crossings it does see, and stops with "tight knot" when it sees
  // none. No point of the 200 settled scenes of dev seeds 100 and 101 lies above 2.5 d.
  // pile_min_points = 0 turns the check off.
  double pile_height_diameters = 2.5;
  int pile_min_points = 15;
  // A perceived "untangled" with crossings is believed only if it survives any one wrong
  // over/under judgement: with every single crossing switched, the rope is still
  // untangled (AnalyzeOpenRope's rigorous test). Up to two crossings always pass (no knot
  // has fewer than three); a seen unknot of three or more that one switch makes a knot
  // is acted on like a seen tangle, and the loop stops as untangled only when no move
  // of it can be executed. On by default: held-out seed 9511 untangled 30 -> 38 % with it,
  // wrong "untangled" stops 17 -> 4 of 50 (docs/RESULTS.md); false restores the plain
  // rule (the CLI's --trust-untangled).
  bool robust_untangled = true;
  // ... except on the frames right after a move planned to untie the knot seen before it
  // (MoveUntiesSeenKnot): the rope is then expected untangled, and a seen untangled rope is
  // believed (still confirmed on a second frame and refused when piled). The loop carried
  // straight over the end unties most overhands in one move, and the tangle it leaves
  // (6-10 crossings, untangled on the truth) was doubted and acted on until it was knotted
  // again; a two-knot rope, whose one move leaves a knot, keeps the doubt (held-out seed
  // 9701, docs/RESULTS.md). false: the doubt everywhere (the CLI's --always-doubt).
  bool trust_after_untying_move = true;
  // An ablation: decide on the simulator's truth instead of the perception (whether the
  // rope is untangled, and the candidate moves, planned on the true rope), so that the
  // moves are measured without perception's errors. Every frame is still perceived and
  // judged for Table III's perception columns.
  bool oracle_perception = false;
  // Frames re-taken after a perception failure (no table, no rope) before giving up.
  int perception_retries = 1;
  // Rehearsal: before a move, up to this many feasible candidates, best first, are tried on
  // a twin of the rope: a scene built from the rope the loop decides on (the perceived
  // polyline with its over/under judgements; the true rope under oracle_perception), of the
  // episode's rope type, laid and settled, a fresh twin for each candidate (Rehearse).
  // The move executed first is the one whose twin ended best: untangled, then fewest knots
  // left (prime factors, the fewer of the two closures'), fewest optimal moves left, fewest
  // crossings, then the candidates' order. The rehearsal stops at the first candidate whose
  // twin came out untangled, with fewer knots, or with as many and fewer optimal moves.
  // 0: off (the candidates' order alone). The twin moves by the same physics as the
  // simulated world, so in simulation it foresees a move better than a robot's model of a
  // real rope would: only the perception's errors and the re-laid rope set them apart.
  int rehearse_candidates = 0;
  // At most this many of those candidates per move family (manipulation::MoveFamily) and
  // crossings removed: the best candidates are often variants of one move.
  int rehearse_per_family = 2;
  // Foresight: the first move is also executed on a twin of the rope seen on the frame it
  // was planned on (the first frame unless that was retaken: a settled layout, which
  // perception most often gets right, Table II), as a rehearsal of that one move, when that
  // rope was seen knotted. If the twin came out untangled, the loop stops after the
  // move as untangled ("foreseen untangled"; the frame after it is still perceived and
  // recorded) instead of believing or doubting what it sees then (check_foreseen_stop, off,
  // goes on when it is seen knotted), unless the real grasp slipped: perception after a move is biased both ways (dev seed 871, configurations 1-3: of the frames after a
  // move, 24 of 30 whose true rope was knotted were seen untangled, 7 of 66 untangled
  // ones knotted), and a second frame repeats its errors. On configurations 1-6 of that
  // seed the twin of the first move came out untangled 45 times, and the true rope was
  // then untangled 44 times; it kept a knot 14 times, of which the true rope kept it only
  // 8, so a kept knot is not acted on (doubting the rope seen untangled then lost 2 and
  // gained 1). Where no twin is made (a note), the loop goes on as without.
  // About 3 s per episode on nylon, 10 s on hose. On by default: on fresh seeds 9744 and
  // 9745 (100 episodes) 51 -> 56 untangled (+7/-2 episode by episode), configurations 1-6
  // 49 -> 54 of 60, wrong "untangled" stops 3 -> 5, moves 329 -> 270 (docs/RESULTS.md);
  // false: the CLI's --no-foresee. The twin moves by the simulator's own physics: a
  // robot's model of a real rope would foresee less well.
  bool foresee = true;
  // A foreseen stop checked on the frame after the move: when the twin came out untangled
  // but that frame is seen knotted (perceived, and the rigorous test says no), the loop does
  // not stop there but goes on from that frame as from any other (without the other end's
  // kept move). Over seven runs of 50 (dev 911, 913; fresh 9757-9761) the frame after a
  // foreseen stop was seen knotted after 42 of 221 right stops and 15 of 22 wrong ones.
  // Needs foresee, and not follow_twin, whose twin then decides. Off by default: on dev seed 914 it lost 4 episodes and gained none (38 -> 34
  // of 50): the moves made on ropes that were untangled but seen knotted tied them again,
  // and the two wrong stops it turned into moves were not untangled either
  // (docs/EXPERIMENTS.md).
  bool check_foreseen_stop = false;
  // A foreseen stop checked on frames that show the same knot as before the move: when the
  // twin came out untangled but the frame after the move is seen knotted with the knot label
  // the frame the move was made from was seen with, the scene is perceived again this many
  // times less one (new frames: fresh camera noise and search seeds), and if every one of
  // those frames is seen knotted with that label too, the loop goes on from the frame after
  // the move as check_foreseen_stop does. The aim is the stops where the real move did
  // nothing the twin's did: over five fresh runs of 50 and dev seed 917, 7 of the 13 wrong
  // foreseen stops seen knotted were seen with the knot seen before the move, and 8 of the
  // 44 right ones. With N = 3 those 15 episodes went +2 / -0 (4 wrong stops overruled, no
  // right one); on fresh seeds 9765-9767 it could change 4 episodes, all right stops, and
  // overruled none: the same 150 episodes (docs/EXPERIMENTS.md). Needs
  // foresee, not with follow_twin or check_foreseen_stop. In 0..8; 0: off (the default).
  int foreseen_stop_same_knot_frames = 0;
  // The first move's foresight also chooses it: up to this many feasible candidates, best
  // first and one per move family and crossings, are tried on twins of the rope
  // (Rehearse's ranking and early stop), the one whose twin ended best is made, and its
  // twin is the foresight. 1: the first feasible candidate alone. (With rehearse_candidates
  // larger, the rehearsal decides.) On an overhand with a twist loop the loop carried over
  // one end unties the twin and over the other keeps the knot.
  int foresee_candidates = 1;
  // Following the twin: when the first move's twin (foresight) kept a knot, that twin, as
  // the move left it, becomes the loop's model of the rope. Each later move is planned on
  // the model's rope (its simulated truth, as oracle_perception plans on the scene's),
  // mapped into the table frame the first frame was perceived in, executed on the scene,
  // then on the model; the loop stops after a move that left the model untangled
  // ("foreseen untangled"). The frames are still perceived and judged, but not decided
  // on: after a move they are wrong more often than a twin of the frame before (dev seed
  // 871, above). The model is dropped, and the loop goes back to its frames, when it
  // cannot make a move the scene made (a refusal, a physics failure) or the scene's grasp
  // slipped. Needs foresee. A robot's model of a real rope would follow it less well than
  // this twin, which moves by the simulated world's own physics.
  bool follow_twin = false;
  // The second move planned on the first move's twin: when the first move's twin (foresight)
  // kept a knot, the other end's kept move is not offered (none kept, or its grasps no
  // longer on the rope seen), and the frame after the first move is not seen untangled (or
  // not perceived: it is not retried), that twin, as the first move left it, is the rope the
  // second move is planned on, for that move alone, as follow_twin plans every later one:
  // the move is made on the scene, then on the twin, and a twin that comes out untangled
  // ends the episode after it ("foreseen untangled", check_foreseen_stop included); the loop
  // then reads its frames again. After the cinquefoil's first move the frame is most often
  // seen wrong and the twin is most often right (docs/EXPERIMENTS.md, "The second move
  // planned on the first move's twin"). Needs foresee, not with follow_twin; with
  // rehearse_candidates or foresee_candidates above 1 the first move's twin is made for the
  // move made, as with follow_twin. Off by default.
  bool second_move_on_twin = false;
  // The second move tried on copies of the first move's twin: where second_move_on_twin
  // would plan the second move on that twin (once per episode), up to this many feasible
  // candidates planned on it (best first, second_move_trials_per_family per move family and
  // crossings) are each made
  // on the twin as the first move left it (its simulated state put back before each: every
  // copy is exact, unlike a twin laid again). The first that leaves the twin untangled, on
  // its copy and on second_move_trial_checks varied copies, is the second move, alone: made
  // on the scene and then on the twin, and the episode ends after it ("foreseen untangled",
  // check_foreseen_stop included; refused by the scene, the frames are read again). When
  // none does, the second move is planned on the frame as without the option. The step's
  // rehearsal records the trials. On dev seed 917, planned on that twin by its order, the
  // second move untied the twin 3 times in 24 (none of 9 cinquefoils). Needs foresee, not
  // with follow_twin, second_move_on_twin or rehearse_candidates. In 0..50; 0: off (the
  // default).
  int second_move_trials = 0;
  // ... and a candidate that untied a copy is taken only if it also unties this many more
  // copies with its grasps and drop varied (the k-th shifts pick and hold ceil(k / 2) rope
  // diameters along the rope, forward for odd k, and the drop as far aside: with 2, one
  // diameter either way). A move that unties the twin only as made exactly is not a move
  // that unties the rope, which lies a little otherwise than its twin. In 0..8.
  int second_move_trial_checks = 2;
  // ... and at most this many of them of one move family and crossings (the candidates of
  // a family differ in their drops and holds); 1: one each.
  int second_move_trials_per_family = 1;
  // The other knot's move planned on the first frame: when the first move threads one end
  // back, and the knot seen on the first frame is untied by that move together with the
  // end threaded back at the other end but not by it alone (OtherEndMove: their crossings
  // and the rope they move apart), that other move is kept and made as the second move, as
  // planned on the first frame, if the rope it grasps still lies there: its pick and hold
  // within other_end_max_shift_diameters of the rope seen now, at the same distances along
  // it from the move's end (GraspsStillOnRope; with other_end_hold_by_direction, off, the
  // hold on rope running as it ran then, whatever its distance along). On by default (dev seed 911 34 -> 36 of 50,
  // fresh seed 9757 32 -> 36; docs/EXPERIMENTS.md). Not used where KeepsOtherEndMove says
  // no (with follow_twin, even when its twin is dropped), nor after a first move whose
  // grasp slipped; a first move whose drop missed
  // keeps it, as foresight's stop does. The first frame is a settled layout, which
  // perception most often gets right (Table II); the frames after a move much less often
  // (37 % of the loop's frames of fresh seed 9741), and on a rope of two knots the move at
  // one end leaves the other knot where it lay. With foresight, the first move's twin is
  // kept as that move left it and the kept move is made on it too; a twin that comes out
  // untangled ends the episode after the move ("foreseen untangled", as the first move's
  // does, check_foreseen_stop included; with foresee_candidates > 1 only when the candidate chosen on twins was refused and a later
  // one made, whose twin is kept). Whether the crossings it takes off are still seen is
  // not asked, only where its grasps lie; a refused kept move counts as one of
  // max_attempts_per_move.
  // The frames are still perceived: the loop stops when the one after the first move is
  // seen untangled, and goes on from the frames when the kept move leaves a knot.
  bool other_end_from_first_frame = true;
  double other_end_max_shift_diameters = 1.5;
  // GraspsStillOnRope's hold_by_direction for the kept move: its hold accepted on rope that
  // runs as it ran there on the first frame, not asked its distance along the rope (off by
  // default: dev seed 916 38 -> 40 of 50, +2 / -0, fresh seed 9762 37 -> 37, +0 / -0;
  // docs/EXPERIMENTS.md, "The kept move's hold read by the rope's direction").
  bool other_end_hold_by_direction = false;
  // When the other end's move was kept from the first frame but its grasps no longer lie on
  // the rope seen after the first move, the second move is planned on that frame with the
  // thread-backs at the other end (the end nearer the kept move's pick) ranked before every
  // other feasible candidate, in their own order (StepRecord::other_end_first). Without it,
  // the end threaded back first, now lying across the knot, often comes first again (its
  // end piece is shorter) and its deletion takes off the crossings it was just laid across,
  // not the knot's. Needs other_end_from_first_frame (KeepsOtherEndMove); off by default.
  bool other_end_on_frame = false;
  inference::InferOptions infer;
  // Inference weights for the frames perceived after a move (a rope pushed into a pile,
  // unlike the settled first frame), in place of the episode's model there; none: the
  // episode's model on every frame. The first frame is always read with the episode's model.
  std::optional<inference::Model> after_move_model;
  // The rope diameter and the workspace are set per step from the perception.
  manipulation::CandidateOptions candidates;
  sim::SceneOptions scene;
  // A perceived crossing or end matches a true one within this many rope diameters.
  double match_tolerance_diameters = 3.0;
  // Keep every step's images, overlays and truth figure (the HTML report needs them).
  bool keep_figures = false;
  // When set, every frame the loop perceives is also written as a scene of a `tangled
  // dataset` folder (cloud.pcd, depth.png, rgb.png, camera.json, truth.json, scene.svg)
  // into frames_dir / frames_prefix / step<k>; FramesIndexJson lists them, so that
  // `tangled eval` measures perception on ropes as the moves left them.
  std::filesystem::path frames_dir;
  std::string frames_prefix = "episode";

  // Throws tangled::Error naming the field when an option is out of range.
  void Validate() const;
};

// What a rehearsal did (EpisodeOptions::rehearse_candidates).
struct Rehearsal {
  int rehearsed = 0;   // candidates executed on a twin
  int choice = -1;     // index into the candidates of the one to execute first (0: the order kept); -1: none executed
  std::string note;    // why none was: the twin could not be built or judged, or refused every one
  // What the chosen one left on its twin (when choice >= 0): crossings, optimal moves (-1:
  // beyond the planner's budget) and whether it was untangled (rigorous test).
  int predicted_crossings = -1, predicted_optimal_moves = -1;
  bool predicted_untangled = false;
  std::string predicted_knot;  // labelled as StepRecord::true_knot is
};

// What a report needs to show one step (kept when EpisodeOptions::keep_figures).
struct StepFigures {
  io::RgbImage rgb;
  io::DepthImage depth;
  std::string inferred_svg;  // inference::OverlaySvg of the step's inference
  std::string truth_svg;     // sim::Scene::TopViewSvg of the truth before the move
  // The chosen action in the image (pixels of the depth image), when there is one.
  std::optional<Vec2> pick_px, drop_px, hold_px;
  // The carry's waypoints between pick and drop (pixels), when it has any.
  std::vector<Vec2> via_px;
  // The image box the rope covers (pixels, inclusive), for cropping the views.
  Eigen::Vector2i rope_min_px = Eigen::Vector2i::Zero(), rope_max_px = Eigen::Vector2i::Zero();
  // The executed move as it happened: the true rope and the grippers (simulator's table
  // frame) every `kMoveFrameInterval_s` of simulated time and at rest.
  struct MoveFrame {
    double time_s = 0;
    Polyline3 rope_W;
    Vec3 pick_W = Vec3::Zero(), hold_W = Vec3::Zero();
  };
  static constexpr double kMoveFrameInterval_s = 0.5;
  std::vector<MoveFrame> move;
  double rope_diameter_m = 0.008;  // the simulated rope's, for drawing it
};

// One perception of the scene and what the loop did with it.
struct StepRecord {
  int index = 0;  // 0-based, in the order of the episode
  int frame = 0;  // the rendered frame number
  int move = 0;   // moves executed before this perception

  // Perception, and its judgement against the truth at that moment.
  std::string perception_status;  // perception::ToString: "ok", "no rope", ...
  int perceived_crossings = 0;
  std::string perceived_gauss_code, perceived_knot;
  knot::Verdict perceived_untangled = knot::Verdict::kUndecided;  // rigorous test
  int true_crossings = 0;
  std::string true_gauss_code, true_knot;
  knot::Verdict true_untangled = knot::Verdict::kUndecided;
  learning::GraphMatch match;  // nodes right / total, intersection graph right
  double infer_ms = 0;
  // The step's scene folder, relative to EpisodeOptions::frames_dir (empty: not written).
  std::string frame_folder;
  // Rope points above EpisodeOptions::pile_height_diameters (strands piled three high).
  int piled_points = 0;

  // What the loop decided: "move", "confirm untangled", "untangled", "foreseen untangled", "move limit",
  // "no feasible action", "tight knot", "perception failed", "retry perception", "no move on the twin".
  std::string decision;
  int candidates = 0;  // candidate actions generated (feasible or not)
  std::optional<manipulation::Action> action;  // the action executed (perceived frame W; the twin's table frame when planned_on_twin)
  int attempts = 0;    // candidates the simulator was offered for this move
  int refusals = 0;    // of them, refused by the simulator before moving ...
  std::string first_refusal;  // ... and why the first one was
  // The rehearsal before the move (EpisodeOptions::rehearse_candidates; nothing rehearsed
  // when off): its choice indexes the step's candidates, and what the chosen one left on
  // its twin can be set against true_crossings_after and the truth of the next step. With
  // second_move_trials, the trials of the second move on copies of the first move's twin:
  // choice indexes the candidates planned on that twin (-1: none untied it, note says why).
  Rehearsal rehearsal;
  // The first move on a twin of the rope it was planned on (EpisodeOptions::foresee;
  // nothing rehearsed when off or on later moves), or a later move on the twin followed
  // (planned_on_twin): choice 0 when the twin moved, its predicted_* what it left.
  Rehearsal foresight;
  // The move was planned on the twin the loop follows (EpisodeOptions::follow_twin), and
  // `foresight` says what it left there.
  bool planned_on_twin = false;
  // The move is the other end's, planned on the first frame and kept since
  // (EpisodeOptions::other_end_from_first_frame): its crossings (action->removes) are
  // labels of the first frame's diagram, not this step's `perceived`, and it is judged
  // against the first frame's.
  bool planned_on_first_frame = false;
  // The move was planned on this frame with the other end's thread-backs first
  // (EpisodeOptions::other_end_on_frame): the kept move's grasps had moved.
  bool other_end_first = false;
  // The move before this frame came out untangled on its twin, but this frame was seen
  // knotted, so the loop went on (EpisodeOptions::check_foreseen_stop).
  bool foreseen_stop_overruled = false;
  // The knot labels of the frames perceived again at a foreseen stop
  // (EpisodeOptions::foreseen_stop_same_knot_frames), "" for one not perceived.
  std::vector<std::string> foreseen_rereads;
  // The action in the simulator: its table frame T, arc lengths along the true rope.
  Vec3 pick_T = Vec3::Zero(), hold_T = Vec3::Zero();
  Vec2 drop_T = Vec2::Zero();
  double true_pick_s_m = 0, true_hold_s_m = 0;
  // Judged on the truth before the move: the same move applies to the true diagram and
  // the pick point lies on the rope it has to move (Table III "Move inference").
  bool move_correct = false;
  std::string move_judgement;  // "correct" or why not
  sim::ActionOutcome outcome;
  // Executed, no slip, drop reached (Table III "Move execution").
  bool execution_ok = false;
  int true_crossings_after = 0;

  std::shared_ptr<const StepFigures> figures;  // when keep_figures
};

struct EpisodeResult {
  std::string rope;                   // sim::ToString(RopeType)
  int configuration = 0;              // 1..10, 0 for a user's curve
  std::string configuration_name, difficulty;
  std::uint64_t seed = 0;
  // Knot types read "3_1", or "3_1 (A) / unknot (B)" when the closures lifting either
  // end differ (then the rope is untangled by the rigorous test).
  std::string initial_knot, initial_gauss_code;
  int initial_crossings = 0;
  int optimal_moves = -1;             // knot planner on the initial true diagram
  std::vector<StepRecord> steps;
  int moves = 0;                      // moves executed
  bool untangled = false;             // truth at the end: rigorous test says yes
  bool untangled_paper = false;       // truth at the end: the paper's test
  bool perceived_untangled = false;   // the loop stopped because it saw an untangled rope
  std::string final_knot, final_gauss_code;
  std::string stop_reason;            // "untangled", "move limit", "no feasible action", "tight knot", ...
  double wall_s = 0;
  // The weights that read the frames after a move (EpisodeOptions::after_move_model), as
  // "w = (w1, ..., w11)"; empty when the episode's model read every frame.
  std::string after_move_weights;
};

// Called after every step (progress lines, live reports).
using StepCallback = std::function<void(const EpisodeResult& so_far, const StepRecord& step)>;

// Runs one episode on a fresh scene built from `spec`. Perception failures, refused moves
// and physics failures end in the result (stop_reason), never in an exception; throws
// tangled::Error only for an invalid spec or options.
EpisodeResult RunEpisode(const sim::SceneSpec& spec, const inference::Model& model,
                         const manipulation::ActionModel& actions, const EpisodeOptions& options = {},
                         const StepCallback& on_step = {});

// The simulator's pick-and-place for `action` as planned, in the rope's own arc lengths
// and frame: pick and hold arc lengths, drop, carry height and hold lift. (The loop maps
// the pick, hold and drop of a perceived action onto the true rope afterwards.)
sim::PickPlaceAction SimAction(const manipulation::Action& action);

// A twin of a rope (a configuration-0 scene built from it) and where it lies: a point p of
// the rope's frame W lies at X_twin_W * p in the twin's table frame. `truth` is the scene's
// as the last move left it (kept so that it is computed once per move).
struct TwinScene {
  std::unique_ptr<sim::Scene> scene;
  Eigen::Isometry3d X_twin_W = Eigen::Isometry3d::Identity();
  sim::SceneTruth truth;
};

// Rehearses `candidates` (best first, planned on `rope_W`, both in one frame W) on twins of
// `rope_W` made of `rope` (sim::SceneSpec configuration 0, seeded with `seed`), seen by
// `camera_W` (the camera's pose in W: the twin refuses the moves that would leave its
// view): see EpisodeOptions::rehearse_candidates. Twin failures (a curve the table cannot
// hold, a physics failure) end up in the note or leave the candidate unchosen, never in an
// exception. Ropes of more crossings than inference::kMaxAnalysedCrossings get no twin (their
// analysis alone could take minutes). With `keep`, the twin of the chosen candidate, as
// that move left it, is moved into *keep when it was the last one tried (always with one
// candidate); *keep is left empty otherwise.
Rehearsal Rehearse(const std::vector<manipulation::Action>& candidates, const Polyline3& rope_W, sim::RopeType rope,
                   const sim::CameraSetup& camera_W, std::uint64_t seed, const EpisodeOptions& options,
                   TwinScene* keep = nullptr);

// Rope points of `perceived` higher above the table than `height_diameters` times the
// perceived rope diameter.
int PiledPoints(const perception::PerceptionResult& perceived, double height_diameters);

// The candidate actions for one inference, best first: the rope diameter is the
// perceived one and the workspace is the part of the table the cloud sees (its table
// points in the table frame, less `margin_m`). Empty when the rope has no crossing or the
// inference failed.
std::vector<manipulation::Action> PlanActions(const inference::InferResult& inference, const io::PointCloud& cloud,
                                              const manipulation::ActionModel& model,
                                              manipulation::CandidateOptions options, double margin_m = 0.03);

// Whether `action`, chosen on the perceived rope, is a correct move on the true one: its
// crossings match true crossings (within `tolerance_m`, after X_TW), the same move is
// available on the true diagram (the loop for RI, the bigon for RII, the end's first
// under-crossing and what precedes it for a node deletion), and the pick point lies on
// the stretch of true rope that move displaces. Returns "correct" or the reason.
std::string JudgeMove(const manipulation::Action& action, const knot::RopeKnotSummary& perceived,
                      const Eigen::Isometry3d& X_TW, const sim::SceneTruth& truth, double tolerance_m);

// The index.json of the frames the episodes wrote (EpisodeOptions::frames_dir), in the
// format of `tangled dataset`'s: one scene per written step, with its rope, configuration,
// episode seed, step and the moves executed before it.
nlohmann::json FramesIndexJson(const std::vector<EpisodeResult>& episodes);

// One episode as JSON (docs/EXPERIMENTS.md): untangled, moves, optimal_moves, steps, ...
nlohmann::json EpisodeJson(const EpisodeResult& episode);
// The inverse of EpisodeJson for the fields it writes (the steps' figures and their points
// in the simulator's frame are not written and stay empty), so that saved episodes can be
// tabulated again or an interrupted experiment resumed. Throws tangled::Error naming
// `where` and the field that is missing or malformed.
EpisodeResult EpisodeFromJson(const nlohmann::json& json, const std::string& where);

}  // namespace tangled::experiments
