#include "tangled/experiments/closed_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>

#include "tangled/core/error.h"
#include "tangled/core/json.h"
#include "tangled/core/polyline.h"
#include "tangled/inference/overlay_svg.h"
#include "tangled/knot/analysis.h"
#include "tangled/knot/knot_table.h"
#include "tangled/knot/reidemeister.h"
#include "tangled/knot/rope.h"
#include "tangled/perception/perception.h"
#include "tangled/sim/rope_physics.h"

namespace tangled::experiments {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// The nearest true crossing (index into truth's crossings) to a perceived one, or -1.
int MatchCrossing(const knot::RopeCrossing& perceived, const Eigen::Isometry3d& X_TW,
                  const knot::RopeKnotSummary& truth, double tolerance_m) {
  const Vec2 p = (X_TW * Vec3(perceived.p_xy_m.x(), perceived.p_xy_m.y(), 0)).head<2>();
  int best = -1;
  double best_d = tolerance_m;
  for (std::size_t k = 0; k < truth.crossings.size(); ++k) {
    const double dist = (p - truth.crossings[k].p_xy_m).norm();
    if (dist < best_d) {
      best_d = dist;
      best = static_cast<int>(k);
    }
  }
  return best;
}

// What a node deletion at `end` does to `code` (knot::NodeDeletionVisit; past_laid_end as
// CandidateOptions::node_deletion_past_laid_end): the crossing ids (label - 1) of the
// passages from the end up to and including that under-crossing, and that crossing.
struct NodeDeletion {
  std::set<int> removed;  // empty if the end has no under-crossing
  int under = -1;
};
NodeDeletion NodeDeletionAt(const knot::GaussCode& code, char end, bool past_laid_end) {
  const int k = knot::NodeDeletionVisit(code, end == 'A', past_laid_end);
  if (k < 0) return {};
  const std::vector<int> removed = knot::NodeDeletionCrossings(code, end == 'A', k);
  return {std::set<int>(removed.begin(), removed.end()), code.visits[k].crossing};
}

bool Inside(double s, double a, double b) { return s > std::min(a, b) && s < std::max(a, b); }

// The candidates planned on the true rope (EpisodeOptions::oracle_perception), in the
// simulator's table frame, within the part of the table the camera sees.
std::vector<manipulation::Action> PlanOnTruth(const sim::SceneTruth& truth, const sim::RenderedFrame& frame,
                                              double diameter_m, const manipulation::ActionModel& model,
                                              manipulation::CandidateOptions options, double margin_m = 0.03) {
  if (truth.knot.crossings.empty()) return {};
  options.rope_diameter_m = diameter_m;
  Vec2 lo, hi;
  if (TableWorkspace(frame.cloud, Eigen::Isometry3d(frame.camera.X_WC), 1.0, margin_m, &lo, &hi)) {
    options.workspace_min_m = lo;
    options.workspace_max_m = hi;
  }
  return manipulation::CandidateActions(truth.centerline_W, truth.knot, model, options);
}

// The knot type as the closures lifting either end see it: "3_1", or "3_1 (A) / unknot
// (B)" when they differ (the rope is then untangled: pulled out by end B it comes free).
std::string KnotLabel(const knot::RopeKnotSummary& s) {
  if (s.knot_from_b.empty() || s.knot_from_b == s.knot) return s.knot;
  return s.knot + " (A) / " + s.knot_from_b + " (B)";
}

std::string FieldError(const std::string& field, double value, const std::string& rule) {
  std::ostringstream m;
  m << "EpisodeOptions::" << field << " = " << value << "; must be " << rule;
  return m.str();
}

}  // namespace

void EpisodeOptions::Validate() const {
  if (max_moves < 0 || max_moves > 100) throw Error(FieldError("max_moves", max_moves, "in 0..100"));
  if (max_attempts_per_move < 0) {
    throw Error(FieldError("max_attempts_per_move", max_attempts_per_move, ">= 0 (0: every feasible candidate)"));
  }
  if (perception_retries < 0) throw Error(FieldError("perception_retries", perception_retries, ">= 0"));
  if (rehearse_candidates < 0 || rehearse_candidates > 100)
    throw Error(FieldError("rehearse_candidates", rehearse_candidates, "in 0..100 (0: off)"));
  if (rehearse_per_family < 1) throw Error(FieldError("rehearse_per_family", rehearse_per_family, ">= 1"));
  if (!(pile_height_diameters > 2) || !std::isfinite(pile_height_diameters))
    throw Error(FieldError("pile_height_diameters", pile_height_diameters, "> 2 (two strands crossing reach 2)"));
  if (pile_min_points < 0) throw Error(FieldError("pile_min_points", pile_min_points, ">= 0"));
  if (foresee_candidates < 1 || foresee_candidates > 20)
    throw Error(FieldError("foresee_candidates", foresee_candidates, "in 1..20"));
  if (follow_twin && !foresee)
    throw Error("EpisodeOptions::follow_twin needs foresee: the twin followed is the first move's (drop --no-foresee)");
  if (check_foreseen_stop && (!foresee || follow_twin))
    throw Error(std::string("EpisodeOptions::check_foreseen_stop needs foresee without follow_twin: ") +
                (foresee ? "the twin followed decides the stop (drop --follow-twin)" : "nothing is foreseen (drop --no-foresee)"));
  if (foreseen_stop_same_knot_frames < 0 || foreseen_stop_same_knot_frames > 8)
    throw Error(FieldError("foreseen_stop_same_knot_frames", foreseen_stop_same_knot_frames, "in 0..8 (0: off)"));
  if (foreseen_stop_same_knot_frames > 0 && (!foresee || follow_twin || check_foreseen_stop))
    throw Error(std::string("EpisodeOptions::foreseen_stop_same_knot_frames needs foresee without follow_twin or "
                            "check_foreseen_stop: ") +
                (!foresee      ? "nothing is foreseen (drop --no-foresee)"
                 : follow_twin ? "the twin followed decides the stop (drop --follow-twin)"
                               : "check_foreseen_stop goes on whatever knot is seen (drop --check-foreseen-stop)"));
  if (other_end_on_frame && !KeepsOtherEndMove(*this) && !oracle_perception)
    throw Error(std::string("EpisodeOptions::other_end_on_frame needs the other end's move kept from the first frame: ") +
                (!other_end_from_first_frame ? "it is off (drop --no-other-end-from-first-frame)"
                 : follow_twin               ? "not kept with follow_twin (drop --follow-twin)"
                 : rehearse_candidates > 0   ? "not kept with a rehearsal (drop --rehearse)"
                                             : "there are no thread-backs (drop --no-thread-back)"));
  if (second_move_on_twin && (!foresee || follow_twin))
    throw Error(std::string("EpisodeOptions::second_move_on_twin needs foresee without follow_twin: ") +
                (foresee ? "follow_twin plans every later move on the twin (drop --follow-twin)"
                         : "the twin is the first move's foresight (drop --no-foresee)"));
  if (second_move_trials < 0 || second_move_trials > 50)
    throw Error(FieldError("second_move_trials", second_move_trials, "in 0..50 (0: off)"));
  if (second_move_trials_per_family < 1)
    throw Error(FieldError("second_move_trials_per_family", second_move_trials_per_family, ">= 1"));
  if (second_move_trial_checks < 0 || second_move_trial_checks > 8)
    throw Error(FieldError("second_move_trial_checks", second_move_trial_checks, "in 0..8"));
  if (second_move_trials > 0 && (!foresee || follow_twin || second_move_on_twin || rehearse_candidates > 0))
    throw Error(std::string("EpisodeOptions::second_move_trials needs foresee without follow_twin, "
                            "second_move_on_twin or rehearse_candidates: ") +
                (!foresee             ? "the twin is the first move's foresight (drop --no-foresee)"
                 : follow_twin        ? "every later move is planned on the twin (drop --follow-twin)"
                 : second_move_on_twin ? "the second move is planned on the twin already (drop --second-move-on-twin)"
                                       : "a rehearsal chooses each move on twins of its own (drop --rehearse)"));
  if (!frames_dir.empty() && (frames_prefix.empty() || std::filesystem::path(frames_prefix).is_absolute()))
    throw Error("EpisodeOptions::frames_prefix = '" + frames_prefix + "'; must be a relative folder name");
  if (!(match_tolerance_diameters > 0) || !std::isfinite(match_tolerance_diameters))
    throw Error(FieldError("match_tolerance_diameters", match_tolerance_diameters, "> 0"));
  if (!(other_end_max_shift_diameters > 0) || !std::isfinite(other_end_max_shift_diameters))
    throw Error(FieldError("other_end_max_shift_diameters", other_end_max_shift_diameters, "> 0"));
  inference::Validate(infer.filter);
  inference::Validate(infer.crossings);
  manipulation::Validate(candidates);
  scene.execution.Validate();
  scene.camera.Validate();
}

sim::PickPlaceAction SimAction(const manipulation::Action& a) {
  sim::PickPlaceAction move;
  move.pick_s_m = a.pick_s_m;
  move.hold_s_m = a.hold_s_m;
  move.drop_xy_m = a.drop_xy_m;
  move.lift_height_m = a.lift_height_m;
  move.hold_lift_m = a.hold_lift_m;
  move.via_xy_m = a.via_xy_m;
  return move;
}

bool TableWorkspace(const io::PointCloud& cloud, const Eigen::Isometry3d& X_WC, double scale, double margin_m,
                    Vec2* lo, Vec2* hi) {
  Vec2 l(1e9, 1e9), h(-1e9, -1e9);
  int count = 0;
  for (const Eigen::Vector3f& p : cloud.xyz) {
    if (!p.allFinite()) continue;
    const Vec3 q = X_WC * (scale * p.cast<double>());
    if (std::abs(q.z()) > 0.01) continue;
    l = l.cwiseMin(q.head<2>());
    h = h.cwiseMax(q.head<2>());
    ++count;
  }
  if (count < 100) return false;
  *lo = l.array() + margin_m;
  *hi = h.array() - margin_m;
  return ((*hi - *lo).array() > 0.05).all();
}

namespace {

// The rigorous test's verdict on an open rope's code is yes (the verdict only, not the
// optimal plan).
bool RigorouslyUntangled(const knot::GaussCode& code) {
  knot::PlanOptions no_plan;
  no_plan.max_states = 1;
  return knot::AnalyzeOpenRope(code, no_plan).untangled_rigorous == knot::Verdict::kYes;
}

}  // namespace

bool UntangledDespiteOneSwitch(const knot::RopeKnotSummary& seen) {
  if (seen.untangled_rigorous != knot::Verdict::kYes) return false;
  const knot::GaussCode code = knot::LabelledGaussCode(seen);
  if (code.NumCrossings() < 3) return true;  // no knot has fewer than three crossings
  for (int c = 0; c < code.NumCrossings(); ++c) {
    knot::GaussCode switched = code;
    for (knot::Visit& v : switched.visits)
      if (v.crossing == c) v.over = !v.over;
    switched.signs[c] = -switched.signs[c];
    if (!RigorouslyUntangled(switched)) return false;
  }
  return true;
}

namespace {

// Whether `code` without the crossings labelled `labels` (1-based, distinct) is untangled
// (rigorous test); false when a label is not one of its crossings.
bool UntangledWithout(const knot::GaussCode& code, const std::vector<int>& labels) {
  std::vector<int> ids;
  for (int label : labels) {
    if (label < 1 || label > code.NumCrossings()) return false;
    ids.push_back(label - 1);
  }
  return RigorouslyUntangled(knot::RemoveCrossings(code, ids));
}

}  // namespace

bool MoveUntiesSeenKnot(const knot::RopeKnotSummary& seen, const manipulation::Action& move) {
  if (seen.untangled_rigorous == knot::Verdict::kYes || move.removes.empty()) return false;
  return UntangledWithout(knot::LabelledGaussCode(seen), move.removes);
}

bool KeepsOtherEndMove(const EpisodeOptions& options) {
  return options.other_end_from_first_frame && options.candidates.thread_back && !options.follow_twin &&
         options.rehearse_candidates == 0 && !options.oracle_perception;
}

std::optional<manipulation::Action> OtherEndMove(const std::vector<manipulation::Action>& candidates,
                                                 std::size_t made, const knot::RopeKnotSummary& seen) {
  if (made >= candidates.size()) return std::nullopt;
  const manipulation::Action& m = candidates[made];
  // (On a rope seen untangled and doubted there is nothing the two would untie.)
  if (seen.untangled_rigorous == knot::Verdict::kYes || !m.thread_back || m.removes.empty() ||
      MoveUntiesSeenKnot(seen, m))
    return std::nullopt;
  const knot::GaussCode code = knot::LabelledGaussCode(seen);
  const auto inside = [](double s, const manipulation::Action& a) {
    return s >= a.moved_begin_s_m && s <= a.moved_end_s_m;
  };
  for (std::size_t i = made + 1; i < candidates.size(); ++i) {
    const manipulation::Action& o = candidates[i];
    if (!o.feasible) break;  // the feasible ones come first
    if (!o.thread_back || o.end == m.end || o.removes.empty()) continue;
    const bool apart = o.moved_begin_s_m >= m.moved_end_s_m || o.moved_end_s_m <= m.moved_begin_s_m;
    if (!apart || inside(o.hold_s_m, m) || inside(m.hold_s_m, o)) continue;
    std::vector<int> both = m.removes;
    bool shared = false;
    for (int label : o.removes) {
      shared |= std::find(both.begin(), both.end(), label) != both.end();
      both.push_back(label);
    }
    // (A label of neither diagram, the first move's included, leaves nothing untangled.)
    if (!shared && UntangledWithout(code, both)) return o;
  }
  return std::nullopt;
}

bool GraspsStillOnRope(const manipulation::Action& a, const Eigen::Isometry3d& X_then, const Polyline3& rope_then,
                       const Polyline3& rope, const Eigen::Isometry3d& X_now, double max_m, bool hold_by_direction) {
  if (rope.size() < 2 || rope_then.size() < 2 || (a.end != 'A' && a.end != 'B')) return false;
  const auto in_table = [](const Polyline3& line, const Eigen::Isometry3d& X) {
    Polyline3 out;
    out.reserve(line.size());
    for (const Vec3& p : line) out.push_back(X * p);
    return out;
  };
  const Polyline3 rope_T = in_table(rope, X_now);
  const double length = PolylineLength(rope_T), length_then = PolylineLength(rope_then);
  if (!hold_by_direction) {
    // As first measured: each point read on the stretch nearest it, at its distance from
    // the move's end then (the rope now may be seen from the other end: its end nearer the
    // pick is the move's).
    const auto from_end_then = [&](double s) { return a.end == 'A' ? s : length_then - s; };
    bool from_start = true;
    for (int k = 0; k < 2; ++k) {
      const Vec3 q_T = X_then * (k == 0 ? a.pick_W : a.hold_W);
      const double s = NearestArcLength(rope_T, Vec2(q_T.head<2>()));
      if ((PointAtArcLength(rope_T, s) - q_T).head<2>().norm() > max_m) return false;
      if (k == 0) from_start = s <= length - s;
      const double from_end_now = from_start ? s : length - s;
      if (std::abs(from_end_now - from_end_then(k == 0 ? a.pick_s_m : a.hold_s_m)) > 4 * max_m) return false;
    }
    return true;
  }
  // The pick, by the tip: within reach of a stretch of the rope at its distance from
  // the move's end then (the rope now may be seen from the other end: its end nearer the
  // pick is the move's).
  const Vec3 pick_T = X_then * a.pick_W;
  const double pick_then = a.end == 'A' ? a.pick_s_m : length_then - a.pick_s_m;
  bool pick_found = false;
  for (double s : ArcLengthsWithin(rope_T, Vec2(pick_T.head<2>()), max_m))
    pick_found |= std::abs(std::min(s, length - s) - pick_then) <= 4 * max_m;
  if (!pick_found) return false;
  // The hold, inside the knot, on a stretch within reach that runs as the rope ran there
  // then. (Not by its distance along the rope: after the first move the rope seen through
  // the knot is often ordered wrong, and the distances along it with it.)
  // The way a rope runs at arc length s, in the table plane (either sense).
  const auto direction = [](const Polyline3& line, double s) -> Vec2 {
    const double h = 0.01;
    const Vec2 v = (PointAtArcLength(line, s + h) - PointAtArcLength(line, s - h)).head<2>();
    return v.norm() > 0 ? Vec2(v.normalized()) : Vec2::Zero();
  };
  const Vec3 hold_T = X_then * a.hold_W;
  const Vec2 then_dir = direction(in_table(rope_then, X_then), std::clamp(a.hold_s_m, 0.0, length_then));
  const double min_cos = std::cos(kGraspDirectionTolerance_rad);
  for (double s : ArcLengthsWithin(rope_T, Vec2(hold_T.head<2>()), max_m))
    if (std::abs(direction(rope_T, s).dot(then_dir)) >= min_cos) return true;
  return false;
}

namespace {

// `a`, planned in a frame P, as the simulator's move on a rope lying as `centerline_T` in
// the frame T = X_TP · P: the pick and hold points mapped to the nearest points of that
// rope (at most `rope_length_m`, its length along the links: the joint polyline can be a
// fraction of a millimetre longer, and a twin's re-laid rope is shorter than the curve it
// was laid from), the drop and via points through X_TP.
sim::PickPlaceAction MapAction(const manipulation::Action& a, const Eigen::Isometry3d& X_TP,
                               const Polyline3& centerline_T, double rope_length_m) {
  sim::PickPlaceAction move = SimAction(a);
  move.pick_s_m = std::min(NearestArcLength(centerline_T, Vec3(X_TP * a.pick_W)), rope_length_m);
  move.hold_s_m = std::min(NearestArcLength(centerline_T, Vec3(X_TP * a.hold_W)), rope_length_m);
  move.drop_xy_m = (X_TP * Vec3(a.drop_xy_m.x(), a.drop_xy_m.y(), 0)).head<2>();
  for (Vec2& v : move.via_xy_m) v = (X_TP * Vec3(v.x(), v.y(), 0)).head<2>();
  return move;
}

}  // namespace

namespace {

// A candidate's move family and the crossings it takes off: rehearsals and trials try one
// (or a few) of each.
std::string FamilyKey(const manipulation::Action& a) {
  std::ostringstream family;
  family << manipulation::MoveFamily(a);
  for (int label : a.removes) family << ' ' << label;
  return family.str();
}

}  // namespace

Rehearsal Rehearse(const std::vector<manipulation::Action>& candidates, const Polyline3& rope_W, sim::RopeType rope,
                   const sim::CameraSetup& camera_W, std::uint64_t seed, const EpisodeOptions& options,
                   TwinScene* keep) {
  Rehearsal out;
  if (keep) *keep = {};
  if (options.rehearse_candidates <= 0) return out;
  if (rope_W.size() >= 2 &&
      knot::FindRopeCrossings(rope_W).size() > static_cast<std::size_t>(inference::kMaxAnalysedCrossings)) {
    out.note = "no twin: more than " + std::to_string(inference::kMaxAnalysedCrossings) + " crossings";
    return out;
  }
  sim::SceneSpec spec;
  spec.rope = rope;
  spec.configuration = 0;
  spec.curve_W = rope_W;
  spec.seed = seed;
  // The camera is put where the loop's is, so the curve need not fit the view a scene's
  // own camera would be placed for (a rope the moves spread out can be wider).
  sim::SceneOptions scene = options.scene;
  scene.diagram_extent_x_m = std::max(scene.diagram_extent_x_m, 10.0);
  scene.diagram_extent_y_m = std::max(scene.diagram_extent_y_m, 10.0);
  std::unique_ptr<sim::Scene> twin;
  Eigen::Isometry3d X_twin = Eigen::Isometry3d::Identity();  // rope_W's frame -> the twin's
  auto build = [&] {
    twin = std::make_unique<sim::Scene>(spec, scene);
    X_twin.translation().head<2>() = twin->curve_shift_m();
    sim::CameraSetup camera = camera_W;
    camera.X_WC = X_twin.matrix() * camera_W.X_WC;
    twin->SetCamera(camera);
  };
  int refused = 0, failed = 0;
  std::string first_refusal, first_failure;
  try {
    build();
    // Knots left, as the closures lifting either end see them (an unidentified one counts
    // as many): a move that takes one knot of two off leaves more crossings as often as not.
    auto knots_left = [](const knot::RopeKnotSummary& k) {
      int fewest = 1000;
      for (const std::string* name : {&k.knot, &k.knot_from_b}) {
        const int n = knot::PrimeFactorCount(*name);
        if (n >= 0) fewest = std::min(fewest, n);
      }
      return fewest;
    };
    const knot::RopeKnotSummary before = twin->Truth().knot;
    const int optimal_before = before.optimal_moves, knots_before = knots_left(before);
    // Smaller is better: untangled first, then fewest knots left, fewest optimal moves
    // left, fewest crossings.
    using Key = std::tuple<int, int, int, int, std::size_t>;
    std::optional<Key> best;
    std::map<std::string, int> per_family;
    bool fresh = true;  // the twin has not moved since it was built
    int last_executed = -1;  // the candidate the twin's state is the outcome of
    sim::SceneTruth last_truth;  // ... and its truth
    for (std::size_t i = 0; i < candidates.size() && out.rehearsed < options.rehearse_candidates; ++i) {
      const manipulation::Action& a = candidates[i];
      if (!a.feasible) break;
      const std::string family = FamilyKey(a);
      if (per_family[family] >= options.rehearse_per_family) continue;
      if (!fresh) {
        build();
        last_executed = -1;
      }
      const sim::PickPlaceAction move =
          MapAction(a, X_twin, twin->physics().JointPoints(), twin->physics().rope_length_m());
      sim::ActionOutcome outcome;
      try {
        outcome = twin->Execute(move);
      } catch (const sim::SimulationError& e) {
        if (failed++ == 0) first_failure = e.what();
        fresh = false;
        last_executed = -1;  // the twin is unusable: rebuilt for the next; this candidate is never chosen
        ++per_family[family];
        ++out.rehearsed;
        continue;
      }
      if (outcome.status != sim::ActionStatus::kExecuted) {  // refused: nothing moved
        if (refused++ == 0) first_refusal = outcome.reason;
        continue;
      }
      fresh = false;
      last_executed = static_cast<int>(i);
      ++per_family[family];
      ++out.rehearsed;
      last_truth = twin->Truth();
      const knot::RopeKnotSummary& after = last_truth.knot;
      const bool untangled = after.untangled_rigorous == knot::Verdict::kYes;
      const int optimal = after.optimal_moves >= 0 ? after.optimal_moves : 1000;
      const int knots = knots_left(after);
      const Key key{untangled ? 0 : 1, knots, optimal, static_cast<int>(after.crossings.size()), i};
      if (!best || key < *best) {
        best = key;
        out.choice = static_cast<int>(i);
        out.predicted_crossings = static_cast<int>(after.crossings.size());
        out.predicted_optimal_moves = after.optimal_moves;
        out.predicted_untangled = untangled;
        out.predicted_knot = KnotLabel(after);
      }
      if (untangled || knots < knots_before ||
          (knots == knots_before && optimal_before >= 0 && after.optimal_moves >= 0 &&
           after.optimal_moves < optimal_before))
        break;
    }
    if (keep && out.choice >= 0 && out.choice == last_executed) {
      keep->scene = std::move(twin);
      keep->X_twin_W = X_twin;
      keep->truth = std::move(last_truth);
    }
  } catch (const Error& e) {  // SimulationError included: the twin could not be built or judged
    out.note = std::string(twin ? "twin failed: " : "twin not built: ") + e.what();
    return out;
  }
  if (out.rehearsed == 0 && refused > 0)
    out.note = "the twin refused all " + std::to_string(refused) + " tried (first: " + first_refusal + ")";
  else if (out.choice < 0 && failed > 0)
    out.note = "the twin failed in all " + std::to_string(failed) + " moves tried (first: " + first_failure + ")";
  return out;
}

int PiledPoints(const perception::PerceptionResult& perceived, double height_diameters) {
  const double above_m = height_diameters * perceived.segments.rope_diameter_m;
  int count = 0;
  for (const Vec3& p : perceived.rope_points_W) count += p.z() > above_m;
  return count;
}

std::vector<manipulation::Action> PlanActions(const inference::InferResult& inference, const io::PointCloud& cloud,
                                              const manipulation::ActionModel& model,
                                              manipulation::CandidateOptions options, double margin_m) {
  if (!inference.ok() || inference.rope_W.size() < 2 || inference.knot.crossings.empty()) return {};
  options.rope_diameter_m = inference.perception.segments.rope_diameter_m;
  Vec2 lo, hi;
  // The table frame is fitted to the cloud in meters (millimetre clouds are scaled).
  const double scale = inference.perception.input_in_millimetres ? 0.001 : 1.0;
  if (TableWorkspace(cloud, inference.perception.table.X_WC, scale, margin_m, &lo, &hi)) {
    options.workspace_min_m = lo;
    options.workspace_max_m = hi;
  }
  return manipulation::CandidateActions(inference.rope_W, inference.knot, model, options);
}

std::string JudgeMove(const manipulation::Action& action, const knot::RopeKnotSummary& perceived,
                      const Eigen::Isometry3d& X_TW, const sim::SceneTruth& truth, double tolerance_m) {
  const knot::RopeKnotSummary& t = truth.knot;
  if (t.crossings.empty()) return "the true rope has no crossing";
  std::set<int> true_ids;
  for (int label : action.removes) {
    const auto it = std::find_if(perceived.crossings.begin(), perceived.crossings.end(),
                                 [label](const knot::RopeCrossing& c) { return c.label == label; });
    if (it == perceived.crossings.end()) return "the action names a crossing the rope does not have";
    const int k = MatchCrossing(*it, X_TW, t, tolerance_m);
    if (k < 0) return "crossing " + std::to_string(label) + " is not a true crossing";
    true_ids.insert(t.crossings[k].label - 1);
  }
  if (true_ids.size() != action.removes.size()) return "two perceived crossings are the same true crossing";
  const knot::GaussCode code = knot::LabelledGaussCode(t);
  const double pick_s = NearestArcLength(truth.centerline_W, Vec3(X_TW * action.pick_W));
  const auto& cx = [&](int id) -> const knot::RopeCrossing& { return t.crossings[id]; };
  switch (action.type) {
    case manipulation::MoveType::kReidemeisterI: {
      const int x = *true_ids.begin();
      const auto loops = knot::FindReidemeisterI(code);
      if (std::find(loops.begin(), loops.end(), x) == loops.end()) return "no true loop at that crossing";
      if (!Inside(pick_s, cx(x).s_over_m, cx(x).s_under_m)) return "the pick point is not on the loop";
      return "correct";
    }
    case manipulation::MoveType::kReidemeisterII: {
      if (true_ids.size() != 2) return "a Reidemeister II move needs two crossings";
      const int x = *true_ids.begin(), y = *true_ids.rbegin();
      bool found = false;
      for (auto [a, b] : knot::FindReidemeisterII(code)) found |= (std::min(a, b) == x && std::max(a, b) == y);
      if (!found) return "the two true crossings are not a bigon";
      const bool on_over = Inside(pick_s, cx(x).s_over_m, cx(y).s_over_m);
      const bool on_under = Inside(pick_s, cx(x).s_under_m, cx(y).s_under_m);
      if (!on_over && !on_under) return "the pick point is not on either strand of the bigon";
      return "correct";
    }
    case manipulation::MoveType::kNodeDeletion: {
      // Which true end the perceived end is: the perceived rope may run from B to A.
      // Either true end may be the perceived one (the rope may be perceived from B), and
      // both may remove the same crossings (a curl): the move is right if it is right for
      // one of them.
      std::string why = "no true end is pulled out through those crossings";
      for (char end : {'A', 'B'}) {
        const NodeDeletion deletion = NodeDeletionAt(code, end, action.past_laid_end);
        if (deletion.removed != true_ids) continue;
        if (action.thread_back) {
          // The picked point must lie on the end piece, between the tip and the crossing.
          const double s_under = cx(deletion.under).s_under_m;
          if (end == 'A' ? pick_s < s_under : pick_s > s_under) return "correct";
          why = "the pick point is not on the end piece";
          continue;
        }
        if (action.loop_over_end) {
          // The pick point must lie on the loop the end passes through: the over strand
          // of that crossing, within a few diameters of it.
          if (std::abs(pick_s - cx(deletion.under).s_over_m) <= 2 * tolerance_m) return "correct";
          why = "the pick point is not on the over strand of the end's under-crossing";
          continue;
        }
        // The pick point must lie beyond the under-crossing, on the rope that is pulled.
        const double s_under = cx(deletion.under).s_under_m;
        if (end == 'A' ? pick_s > s_under : pick_s < s_under) return "correct";
        why = "the pick point is on the end's side of the under-crossing";
      }
      return why;
    }
  }
  return "unknown move";
}

namespace {

// `a`, planned on the rope of the twin the loop follows (in the twin's frame), or in a
// frame P that X_twin_P maps to the twin's, made on that twin too, after the scene made
// it: what it left there (choice 0), or a note.
Rehearsal MoveTwin(TwinScene& twin, const manipulation::Action& a,
                   const Eigen::Isometry3d& X_twin_P = Eigen::Isometry3d::Identity()) {
  Rehearsal out;
  sim::Scene& model = *twin.scene;
  const sim::PickPlaceAction move =
      MapAction(a, X_twin_P, model.physics().JointPoints(), model.physics().rope_length_m());
  out.rehearsed = 1;
  try {
    const sim::ActionOutcome outcome = model.Execute(move);
    if (outcome.status != sim::ActionStatus::kExecuted) {
      out.note = "the twin refused the move the scene made: " + outcome.reason;
      return out;
    }
    twin.truth = model.Truth();
    const knot::RopeKnotSummary& after = twin.truth.knot;
    out.choice = 0;
    out.predicted_crossings = static_cast<int>(after.crossings.size());
    out.predicted_optimal_moves = after.optimal_moves;
    out.predicted_untangled = after.untangled_rigorous == knot::Verdict::kYes;
    out.predicted_knot = KnotLabel(after);
  } catch (const Error& e) {  // SimulationError included
    out.note = std::string("twin failed: ") + e.what();
  }
  return out;
}

// EpisodeOptions::second_move_trials: up to `trials` feasible candidates, best first and
// at most `per_family` per move family and crossings, planned on `twin`'s rope (in its frame), each made on
// the twin as it lies now, its state put back after each. `choice` is the first that left
// it untangled (-1: none did); the twin is left as it was.
Rehearsal TryOnCopies(TwinScene& twin, const std::vector<manipulation::Action>& candidates, int trials, int checks,
                      int per_family) {
  Rehearsal out;
  sim::Scene& model = *twin.scene;
  const sim::Scene::State before = model.SaveState();
  const double d = model.rope().diameter_m, length = model.physics().rope_length_m();
  // A copy the move left in more crossings than this is taken for knotted unanalysed: the
  // knot analysis of a pile of 20-odd crossings takes minutes, and the moves that untie
  // the twin leave few (5 and 9 in the first runs).
  constexpr std::size_t kMaxJudgedCrossings = 20;
  int crowded = 0;
  // The copy's truth as the move left it; none when it lies in too many crossings to judge.
  const auto judged_truth = [&] {
    if (knot::FindRopeCrossings(model.physics().JointPoints()).size() > kMaxJudgedCrossings) {
      ++crowded;
      return std::optional<sim::SceneTruth>();
    }
    return std::optional<sim::SceneTruth>(model.Truth());
  };
  // Whether `move`, varied as a robot's grasp and drop vary, still leaves a copy untangled in
  // each of `checks` copies: the k-th check shifts pick and hold ceil(k / 2) diameters along
  // the rope (forward for odd k, back for even), and the drop as far aside, a quarter turn
  // further each check (checks 1 and 2: one diameter, forward and +x, back and +y).
  const auto holds_up = [&](const sim::PickPlaceAction& move) {
    for (int k = 1; k <= checks; ++k) {
      sim::PickPlaceAction varied = move;
      const double shift = (k % 2 == 1 ? 1 : -1) * d * ((k + 1) / 2);
      const double angle = (k - 1) * M_PI / 2;
      varied.pick_s_m = std::clamp(move.pick_s_m + shift, 0.0, length);
      if (move.hold_s_m) varied.hold_s_m = std::clamp(*move.hold_s_m + shift, 0.0, length);
      varied.drop_xy_m += std::abs(shift) * Vec2(std::cos(angle), std::sin(angle));
      bool untangled = false;
      try {
        if (model.Execute(varied).status == sim::ActionStatus::kExecuted) {
          const std::optional<sim::SceneTruth> after = judged_truth();
          untangled = after && after->knot.untangled_rigorous == knot::Verdict::kYes;
        }
      } catch (const Error&) {  // SimulationError included: not shown to hold up
      }
      model.RestoreState(before);
      if (!untangled) return false;
    }
    return true;
  };
  int fragile = 0;
  std::map<std::string, int> tried;  // per move family and crossings
  int refused = 0, failed = 0;
  for (std::size_t i = 0; i < candidates.size() && out.rehearsed < trials; ++i) {
    const manipulation::Action& a = candidates[i];
    if (!a.feasible) break;
    const std::string family = FamilyKey(a);
    if (tried[family] >= per_family) continue;
    const sim::PickPlaceAction move =
        MapAction(a, Eigen::Isometry3d::Identity(), model.physics().JointPoints(), model.physics().rope_length_m());
    try {
      const sim::ActionOutcome outcome = model.Execute(move);
      if (outcome.status != sim::ActionStatus::kExecuted) {
        ++refused;  // nothing moved: not counted against its family
        continue;
      }
      ++tried[family];
      ++out.rehearsed;
      const std::optional<sim::SceneTruth> judged = judged_truth();
      model.RestoreState(before);
      if (judged && judged->knot.untangled_rigorous == knot::Verdict::kYes) {
        const sim::SceneTruth& after = *judged;
        if (!holds_up(move)) {
          ++fragile;
          continue;
        }
        out.choice = static_cast<int>(i);
        out.predicted_crossings = static_cast<int>(after.knot.crossings.size());
        out.predicted_optimal_moves = after.knot.optimal_moves;
        out.predicted_untangled = true;
        out.predicted_knot = KnotLabel(after.knot);
        return out;
      }
    } catch (const Error&) {  // SimulationError included: this copy failed; the next starts from the saved state
      ++failed;
      ++tried[family];
      ++out.rehearsed;
      model.RestoreState(before);
    }
  }
  std::ostringstream note;
  if (candidates.empty()) note << "no copy tried: no candidate on the first move's twin";
  else note << "no copy of the first move's twin came out untangled (" << out.rehearsed << " tried";
  if (fragile > 0) note << "; " << fragile << " did, but not when varied";
  if (refused > 0) note << ", " << refused << " refused";
  if (failed > 0) note << ", " << failed << " failed";
  if (crowded > 0) note << ", " << crowded << " left in more than " << kMaxJudgedCrossings << " crossings";
  if (!candidates.empty()) note << ")";
  out.note = note.str();
  return out;
}

}  // namespace

EpisodeResult RunEpisode(const sim::SceneSpec& spec, const inference::Model& model,
                         const manipulation::ActionModel& actions, const EpisodeOptions& options,
                         const StepCallback& on_step) {
  options.Validate();
  const auto start = Clock::now();
  sim::Scene scene(spec, options.scene);  // throws Error for an invalid spec
  EpisodeResult result;
  result.rope = sim::ToString(spec.rope);
  result.configuration = spec.configuration;
  result.seed = spec.seed;
  if (options.after_move_model) {
    std::ostringstream w;
    w << "w = (";
    for (int k = 0; k < inference::kNumFeatures; ++k) {
      const double v = options.after_move_model->w[k];
      w << (k ? ", " : "") << (v == 0 ? 0.0 : v);  // no "-0"
    }
    result.after_move_weights = w.str() + ")";
  }
  if (spec.configuration >= 1) {
    const sim::KnotConfiguration& c = sim::KnotConfigurations()[spec.configuration - 1];
    result.configuration_name = c.name;
    result.difficulty = c.difficulty;
  } else {
    result.configuration_name = "curve";
    result.difficulty = "curve";
  }
  // The truth of the scene as it lies now: computed again only after a move changed it
  // (each computation analyses the knot and searches the fewest-move plan).
  sim::SceneTruth current = scene.Truth();
  result.initial_knot = KnotLabel(current.knot);
  result.initial_gauss_code = current.knot.gauss_code;
  result.initial_crossings = static_cast<int>(current.knot.crossings.size());
  result.optimal_moves = current.knot.optimal_moves;
  const double d_true = scene.rope().diameter_m;
  const double tolerance_m = options.match_tolerance_diameters * d_true;

  sim::FrameRenderer renderer;
  sim::RenderedFrame rendered;
  int frame = 0, failures = 0;
  bool confirming = false;
  // The last executed move was planned to untie the knot seen before it.
  bool expect_untangled = false;
  // The last move came out untangled on its twin (EpisodeOptions::foresee: the first
  // move's; the kept move's and second_move_on_twin's: the second's; follow_twin: any move's).
  bool foreseen_untangled = false;
  // The twin the loop follows (EpisodeOptions::follow_twin; second_move_on_twin: for the
  // second move), and where its table frame lies in the scene's (the frame the first move
  // was planned in, then the twin's shift).
  TwinScene followed;
  Eigen::Isometry3d X_T_twin = Eigen::Isometry3d::Identity();
  // The other end's move kept from the first frame (EpisodeOptions::other_end_from_first_frame),
  // with the frame it was planned in and the knot it was planned on.
  struct KeptMove {
    manipulation::Action action;
    Eigen::Isometry3d X_plan;
    knot::RopeKnotSummary seen;
    Polyline3 rope;  // the rope it was planned on, in X_plan's frame
  };
  std::optional<KeptMove> kept;
  // The first move's twin as that move left it, kept with the move: the kept move is
  // foreseen on it, or (second_move_on_twin) the second move planned on it, X_T_twin then
  // holding where its table frame lies.
  TwinScene kept_twin;
  // The second move alone is planned on that twin (second_move_on_twin, second_move_trials).
  const bool one_move_on_twin = options.second_move_on_twin || options.second_move_trials > 0;
  bool second_tried = false;  // second_move_trials: tried (once per episode; never set without them)
  // The knot label the frame the last move was made from was seen with ("" when not
  // perceived, or seen untangled): foreseen_stop_same_knot_frames.
  std::string knot_before_move;
  auto finish = [&](const std::string& reason) { result.stop_reason = reason; };
  // Inference on a frame just rendered, which takes the next frame number: new search and
  // RANSAC seeds per frame, so that a confirmation (or a frame read again) is independent.
  const auto perceive = [&](const sim::RenderedFrame& f) {
    inference::InferOptions infer = options.infer;
    infer.filter.seed = static_cast<std::uint32_t>(spec.seed * 7919u + 31u * frame + 1u);
    infer.perception.table.seed = infer.filter.seed;
    ++frame;
    const bool after_move = result.moves > 0 && options.after_move_model.has_value();
    return inference::InferRope(f.cloud, after_move ? *options.after_move_model : model, infer);
  };
  try {
    while (true) {
      StepRecord step;
      step.index = static_cast<int>(result.steps.size());
      step.frame = frame;
      step.move = result.moves;
      scene.Render(frame, &renderer, &rendered);  // buffers reused frame to frame
      const sim::SceneTruth truth = current;
      if (!options.frames_dir.empty()) {
        step.frame_folder =
            (std::filesystem::path(options.frames_prefix) / ("step" + std::to_string(step.index))).generic_string();
        scene.WriteFolder(options.frames_dir / step.frame_folder, rendered, truth);
      }
      const inference::InferResult r = perceive(rendered);
      step.infer_ms = r.total_ms;
      step.perception_status = perception::ToString(r.perception.status);
      step.true_crossings = static_cast<int>(truth.knot.crossings.size());
      step.true_gauss_code = truth.knot.gauss_code;
      step.true_knot = KnotLabel(truth.knot);
      step.true_untangled = truth.knot.untangled_rigorous;
      const Eigen::Isometry3d X_TC(rendered.camera.X_WC);
      const Eigen::Isometry3d X_TW = X_TC * r.perception.table.X_WC.inverse();
      step.match = learning::MatchGraph(r.ok() ? r.rope_W : Polyline3{}, r.knot, X_TW, truth.centerline_W,
                                        truth.knot.crossings, truth.knot.gauss_code, d_true, tolerance_m);
      if (r.ok()) {
        step.perceived_crossings = static_cast<int>(r.knot.crossings.size());
        step.perceived_gauss_code = r.knot.gauss_code;
        step.perceived_knot = KnotLabel(r.knot);
        step.perceived_untangled = r.knot.untangled_rigorous;
      }
      std::shared_ptr<StepFigures> figures;
      if (options.keep_figures) {
        figures = std::make_shared<StepFigures>();
        figures->rgb = rendered.rgb;
        figures->depth = rendered.depth;
        figures->inferred_svg = inference::OverlaySvg(r);
        figures->truth_svg = scene.TopViewSvg(truth);
        figures->rope_diameter_m = scene.rope().diameter_m;
        Eigen::Vector2i lo(rendered.depth.width, rendered.depth.height), hi(-1, -1);
        for (const auto& [pixel, s] : rendered.rope_pixels) {
          const Eigen::Vector2i uv(pixel % rendered.depth.width, pixel / rendered.depth.width);
          lo = lo.cwiseMin(uv);
          hi = hi.cwiseMax(uv);
        }
        if (hi.x() < 0) lo = Eigen::Vector2i::Zero(), hi = Eigen::Vector2i(rendered.depth.width - 1, rendered.depth.height - 1);
        figures->rope_min_px = lo;
        figures->rope_max_px = hi;
      }
      auto push = [&](std::string decision) {
        step.decision = std::move(decision);
        step.figures = figures;
        result.steps.push_back(step);
        if (on_step) on_step(result, result.steps.back());
      };

      if (foreseen_untangled) {
        // Whatever is seen now, unless the check is on and this frame is seen knotted, or
        // (foreseen_stop_same_knot_frames) this frame and the ones perceived again are all
        // seen with the knot seen before the move.
        const bool seen_knotted = r.ok() && r.knot.untangled_rigorous == knot::Verdict::kNo;
        step.foreseen_stop_overruled = options.check_foreseen_stop && seen_knotted;
        if (options.foreseen_stop_same_knot_frames > 0 && seen_knotted && !knot_before_move.empty() &&
            step.perceived_knot == knot_before_move) {  // (never "unknown": knot_before_move names a knot)
          bool same = true;
          sim::RenderedFrame again;  // `rendered` stays the frame the loop goes on from
          for (int k = 1; k < options.foreseen_stop_same_knot_frames; ++k) {
            scene.Render(frame, &renderer, &again);
            const inference::InferResult q = perceive(again);
            const bool knotted = q.ok() && q.knot.untangled_rigorous == knot::Verdict::kNo;
            step.foreseen_rereads.push_back(q.ok() ? KnotLabel(q.knot) : std::string());
            same = same && knotted && step.foreseen_rereads.back() == knot_before_move;
          }
          step.foreseen_stop_overruled = same;
        }
        foreseen_untangled = false;
        // (The other end's move kept from the first frame was to untie the knot with the move
        // whose twin came out untangled alone: not made after it.)
        kept.reset();
        if (!step.foreseen_stop_overruled) {
          result.perceived_untangled = true;
          push("foreseen untangled");
          finish("foreseen untangled");
          break;
        }
      }
      const int piled_points = r.ok() ? PiledPoints(r.perception, options.pile_height_diameters) : 0;
      const bool piled = options.pile_min_points > 0 && piled_points >= options.pile_min_points;
      // The rope the frame gives the loop (the truth's under oracle_perception), and the frame
      // it lies in.
      const bool perceived = options.oracle_perception || (r.ok() && r.rope_W.size() >= 2);
      const Polyline3& rope_planned = options.oracle_perception ? truth.centerline_W : r.rope_W;
      const Eigen::Isometry3d X_frame = options.oracle_perception ? Eigen::Isometry3d::Identity() : X_TW;
      // A knot seen untangled on a frame, or on the truth or a twin (from_frame false): doubted
      // when seen untangled but one switched crossing from a knot (act on the crossings first);
      // taken for untangled when not doubted, nor piled up on a frame.
      const auto doubted = [&](const knot::RopeKnotSummary& k, bool from_frame) {
        return options.robust_untangled && from_frame && k.untangled_rigorous == knot::Verdict::kYes && !piled &&
               !expect_untangled && !UntangledDespiteOneSwitch(k);
      };
      const auto taken_untangled = [&](const knot::RopeKnotSummary& k, bool from_frame) {
        return k.untangled_rigorous == knot::Verdict::kYes && (!from_frame || !piled) && !doubted(k, from_frame);
      };
      // The other end's move kept from the first frame is made first if the rope it grasps
      // lies where it did then.
      const bool kept_on_rope =
          kept && result.moves == 1 && !followed.scene && perceived &&
          GraspsStillOnRope(kept->action, kept->X_plan, kept->rope, rope_planned, X_frame,
                            options.other_end_max_shift_diameters *
                                (options.oracle_perception ? d_true : r.perception.segments.rope_diameter_m),
                            options.other_end_hold_by_direction);
      // The second move planned on the first move's twin, unless the frame is taken for
      // untangled (a frame not perceived is not, and is not retried: the twin is planned on).
      // Followed for that move alone: second_move_on_twin is never with follow_twin.
      // With second_move_trials, only when a candidate planned on it unties a copy of it.
      // (Tried once: a frame retried would try the same candidates on the same twin again.)
      Rehearsal trials;
      std::vector<manipulation::Action> twin_candidates;
      if (one_move_on_twin && result.moves == 1 && kept_twin.scene && !followed.scene && !kept_on_rope &&
          !(perceived && taken_untangled(r.knot, true)) && !second_tried &&
          result.moves < options.max_moves) {
        if (options.second_move_trials > 0) {
          second_tried = true;
          try {
            twin_candidates = PlanOnTruth(kept_twin.truth, kept_twin.scene->Render(0), kept_twin.scene->rope().diameter_m,
                                          actions, options.candidates);
            trials = TryOnCopies(kept_twin, twin_candidates, options.second_move_trials, options.second_move_trial_checks,
                                 options.second_move_trials_per_family);
          } catch (const Error& e) {  // SimulationError included: the twin is of no more use; the frame decides
            trials = {};
            trials.note = std::string("the trials on the first move's twin failed: ") + e.what();
            kept_twin = {};
          }
          step.rehearsal = trials;
        }
        if (options.second_move_trials == 0 || trials.choice >= 0) {
          followed = std::move(kept_twin);
          kept_twin = {};
        }
      }
      // The twin followed, as it lies now (knotted: the loop stops after a move that
      // untangled it); a copy, since the twin may be dropped during the step.
      const bool on_twin = followed.scene != nullptr;
      const sim::SceneTruth twin_truth = on_twin ? followed.truth : sim::SceneTruth{};
      if (!on_twin && !perceived) {
        if (++failures > options.perception_retries) {
          push("perception failed");
          finish("perception failed: " + step.perception_status);
          break;
        }
        push("retry perception");
        continue;
      }
      failures = 0;
      step.piled_points = piled_points;
      // The rope and its knot the loop decides on: the perceived ones, the truth, or the
      // twin it follows.
      const knot::RopeKnotSummary& seen = on_twin ? twin_truth.knot : options.oracle_perception ? truth.knot : r.knot;
      const Eigen::Isometry3d X_plan = on_twin ? X_T_twin : X_frame;
      const bool seen_unknot = seen.untangled_rigorous == knot::Verdict::kYes;
      const bool from_frame = !options.oracle_perception && !on_twin;
      const bool doubtful = doubted(seen, from_frame);
      const bool seen_untangled = taken_untangled(seen, from_frame);
      if (seen_untangled) {
        if (options.confirm_untangled && !confirming && !options.oracle_perception) {
          confirming = true;
          push("confirm untangled");
          continue;
        }
        result.perceived_untangled = true;
        push("untangled");
        finish("untangled");
        break;
      }
      confirming = false;
      if (result.moves >= options.max_moves) {
        push("move limit");
        finish("move limit");
        break;
      }
      std::vector<manipulation::Action> candidates;
      if (on_twin && trials.choice >= 0) {
        // The candidate that untied the copies, alone: the others tried did not, and if the
        // scene refuses it the frames are read again ("no move on the twin").
        candidates = {twin_candidates[trials.choice]};
      } else if (on_twin) {  // the workspace: the part of the twin's table its camera (the loop's) sees
        try {
          candidates = PlanOnTruth(twin_truth, followed.scene->Render(0), followed.scene->rope().diameter_m, actions,
                                   options.candidates);
        } catch (const Error&) {  // no candidates: the twin is dropped below
        }
      }
      else if (options.oracle_perception)
        candidates = PlanOnTruth(truth, rendered, d_true, actions, options.candidates);
      else
        candidates = PlanActions(r, rendered.cloud, actions, options.candidates);
      step.candidates = static_cast<int>(candidates.size());
      // For a twin (rehearsal, foresight) of rope_planned: the camera where the loop sees it:
      // its intrinsics, and its pose in the frame planned in.
      sim::CameraSetup camera_planned = rendered.camera;
      if (!options.oracle_perception) camera_planned.X_WC = r.perception.table.X_WC.matrix();
      // The first move on a rope seen knotted, chosen on twins (EpisodeOptions::foresee_candidates).
      const bool choose_first = options.foresee && options.foresee_candidates > options.rehearse_candidates &&
                                options.foresee_candidates > 1 && !options.oracle_perception && !on_twin &&
                                result.moves == 0 && !seen_unknot;
      if ((options.rehearse_candidates > 0 || choose_first) && !on_twin && !candidates.empty() &&
          candidates.front().feasible) {
        std::optional<EpisodeOptions> first;
        if (choose_first) {
          first = options;
          first->rehearse_candidates = options.foresee_candidates;
          first->rehearse_per_family = 1;
        }
        step.rehearsal = Rehearse(candidates, rope_planned, spec.rope, camera_planned,
                                  spec.seed * 104729u + static_cast<std::uint64_t>(frame), first ? *first : options);
        if (step.rehearsal.choice > 0) {
          const auto chosen = candidates.begin() + step.rehearsal.choice;
          std::rotate(candidates.begin(), chosen, chosen + 1);
        }
      }
      // The kept move's grasps have moved (EpisodeOptions::other_end_on_frame): the other
      // end's thread-backs planned on this frame first. That end is the one nearer the kept
      // move's pick (the rope may be seen from the other end now).
      if (options.other_end_on_frame && kept && result.moves == 1 && !kept_on_rope && !on_twin &&
          !options.oracle_perception && rope_planned.size() >= 2) {
        const Vec2 pick_T = (kept->X_plan * kept->action.pick_W).head<2>();
        const double to_front = ((X_frame * rope_planned.front()).head<2>() - pick_T).norm();
        const double to_back = ((X_frame * rope_planned.back()).head<2>() - pick_T).norm();
        const char other_end = to_front <= to_back ? 'A' : 'B';
        const auto feasible_end = std::find_if(candidates.begin(), candidates.end(),
                                               [](const manipulation::Action& a) { return !a.feasible; });
        const auto at_other_end = [&](const manipulation::Action& a) { return a.thread_back && a.end == other_end; };
        // (Recorded only when the order changes: one of them came after another candidate.)
        step.other_end_first = !std::is_partitioned(candidates.begin(), feasible_end, at_other_end);
        std::stable_partition(candidates.begin(), feasible_end, at_other_end);
      }
      // The second move: the other end's kept from the first frame, first, if the rope it
      // grasps lies where it did then.
      bool kept_first = false;
      const bool none_planned = candidates.empty();
      if (kept_on_rope && !on_twin) {
        candidates.insert(candidates.begin(), kept->action);
        step.candidates = static_cast<int>(candidates.size());
        kept_first = true;
      }
      std::vector<Vec2> via_T;  // the carry's waypoints of the move made, for the report
      for (std::size_t i = 0; i < candidates.size(); ++i) {
        const manipulation::Action& a = candidates[i];
        if (!a.feasible) break;
        if (options.max_attempts_per_move > 0 && step.attempts >= options.max_attempts_per_move) break;
        ++step.attempts;
        const bool from_first = kept_first && i == 0;
        const Eigen::Isometry3d& X_a = from_first ? kept->X_plan : X_plan;
        const sim::PickPlaceAction move = MapAction(a, X_a, truth.centerline_W, scene.physics().rope_length_m());
        step.pick_T = X_a * a.pick_W;
        step.hold_T = X_a * a.hold_W;
        step.drop_T = move.drop_xy_m;
        via_T = move.via_xy_m;
        step.true_pick_s_m = move.pick_s_m;
        step.true_hold_s_m = *move.hold_s_m;
        sim::Scene::MoveObserver record;
        if (figures) {
          figures->move.clear();
          record = [&](double t) {
            figures->move.push_back({t, scene.physics().JointPoints(), scene.physics().GripperPosition(0),
                                     scene.physics().GripperPosition(1)});
          };
        }
        step.outcome = scene.Execute(move, record, StepFigures::kMoveFrameInterval_s);
        if (step.outcome.status == sim::ActionStatus::kRefused) {
          if (step.refusals++ == 0) step.first_refusal = step.outcome.reason;
          continue;
        }
        step.action = a;
        // (Not a knot the table leaves unknown: two unknown knots are not the same knot.)
        knot_before_move = r.ok() && r.knot.untangled_rigorous == knot::Verdict::kNo &&
                                   step.perceived_knot.find("unknown") == std::string::npos
                               ? step.perceived_knot
                               : std::string();
        // The twin made the move and came out untangled, and the scene's grasp did not slip.
        const auto twin_says_untangled = [&] {
          return step.foresight.choice == 0 && step.foresight.predicted_untangled && !step.outcome.grasp_slipped;
        };
        step.planned_on_first_frame = from_first;
        // The kept move with the first untangles the knot seen on the first frame.
        expect_untangled = options.trust_after_untying_move && (from_first || MoveUntiesSeenKnot(seen, a));
        // (Not after a slipped grasp: the first move the other was planned to follow was not made.)
        if (KeepsOtherEndMove(options) && result.moves == 0 && !on_twin && !step.outcome.grasp_slipped) {
          if (std::optional<manipulation::Action> other = OtherEndMove(candidates, i, seen))
            kept = KeptMove{*other, X_plan, seen, rope_planned};
        }
        if (on_twin) {
          step.planned_on_twin = true;
          step.foresight = MoveTwin(followed, a);
          foreseen_untangled = twin_says_untangled();
          if (step.foresight.choice != 0 || step.outcome.grasp_slipped || one_move_on_twin)
            followed = {};  // the twin no longer lies as the rope does, or was followed for this move alone: back to the frames
        } else if (options.foresee && !options.oracle_perception && result.moves == 0 && !seen_unknot) {
          // Foresight of a first move made on a rope seen knotted (not on one seen untangled
          // and doubted: its twin would start untangled).
          // (A rehearsal's twin is of its last candidate, not necessarily this one: a twin
          // to follow, or to plan the second move on, is made for this move alone.)
          if (i == 0 && step.rehearsal.choice >= 0 && !options.follow_twin && !one_move_on_twin) {
            step.foresight = step.rehearsal;  // rehearsed already, on the same twin
            step.foresight.rehearsed = 1;
            step.foresight.choice = 0;
            step.foresight.note.clear();
          } else {
            EpisodeOptions one = options;
            one.rehearse_candidates = 1;
            step.foresight = Rehearse({a}, rope_planned, spec.rope, camera_planned,
                                      spec.seed * 130363u + static_cast<std::uint64_t>(frame), one,
                                      options.follow_twin                      ? &followed
                                      : kept || one_move_on_twin            ? &kept_twin
                                                                              : nullptr);
          }
          // A slipped grasp did not make the move the twin made; a missed drop (hose drops
          // miss by about 3 cm) did, near enough: the twin was right in 4 of 5 such stops on
          // fresh seeds 9744 and 9745.
          foreseen_untangled = twin_says_untangled();
          if (foreseen_untangled || step.outcome.grasp_slipped) followed = {};
          // A slipped grasp did not make the first move the kept one was planned to follow.
          if (foreseen_untangled || step.outcome.grasp_slipped || step.foresight.choice != 0)
            kept_twin = {};
          // rope_planned's frame is X_plan's: the twin's table frame maps into the scene's.
          if (const TwinScene& twin = followed.scene ? followed : kept_twin; twin.scene)
            X_T_twin = X_plan * twin.X_twin_W.inverse();
        }
        if (from_first && kept_twin.scene) {
          // Foreseen on the first move's twin, as that move left it: a twin that comes out
          // untangled ends the episode after this move, as the first move's foresight does.
          step.foresight = MoveTwin(kept_twin, a, kept_twin.X_twin_W);
          foreseen_untangled = twin_says_untangled();
        }
        if (result.moves >= 1) kept_twin = {};
        step.move_judgement = JudgeMove(a, from_first ? kept->seen : seen, X_a, truth, tolerance_m);
        step.move_correct = step.move_judgement == "correct";
        break;
      }
      if (!step.action) {
        if (on_twin) {
          // No move of the twin's rope the scene would make: read the frames again.
          followed = {};
          push("no move on the twin");
          continue;
        }
        if (doubtful) {
          // Nothing the loop could do to the crossings it doubted: the rope is as untangled
          // as it can tell.
          result.perceived_untangled = true;
          push("untangled");
          finish("untangled");
          break;
        }
        if (piled && !options.oracle_perception && r.knot.untangled_rigorous == knot::Verdict::kYes) {
          // Seen untangled, but piled up: neither claim success nor pretend to know better.
          push("tight knot");
          finish("tight knot");
          break;
        }
        push("no feasible action");
        finish(none_planned ? "no candidate action" : "no feasible action");
        break;
      }
      ++result.moves;
      step.execution_ok = step.outcome.status == sim::ActionStatus::kExecuted && !step.outcome.grasp_slipped &&
                          step.outcome.target_reached;
      current = scene.Truth();
      step.true_crossings_after = static_cast<int>(current.knot.crossings.size());
      if (figures) {
        // A point of the move (table frame) as a pixel of the image it was planned on
        // (nullopt: out of view).
        const auto pixel = [&](const Vec3& p_T) -> std::optional<Vec2> {
          Vec2 px;
          if (!sim::ProjectToPixel(rendered.camera, p_T, &px)) return std::nullopt;
          return px;
        };
        const auto on_table = [](const Vec2& p) { return Vec3(p.x(), p.y(), 0); };
        if (const auto px = pixel(step.pick_T)) figures->pick_px = *px;
        if (const auto px = pixel(on_table(step.drop_T))) figures->drop_px = *px;
        if (const auto px = pixel(step.hold_T)) figures->hold_px = *px;
        for (const Vec2& v : via_T)
          if (const auto px = pixel(on_table(v))) figures->via_px.push_back(*px);
      }
      push("move");
    }
  } catch (const sim::SimulationError& e) {
    finish(std::string("simulation failed: ") + e.what());
    current = scene.Truth();  // the move that failed may have moved the rope
  }
  const sim::SceneTruth& end = current;
  result.untangled = end.knot.untangled_rigorous == knot::Verdict::kYes;
  result.untangled_paper = end.knot.untangled_paper;
  result.final_knot = KnotLabel(end.knot);
  result.final_gauss_code = end.knot.gauss_code;
  result.wall_s = Seconds(start);
  return result;
}

nlohmann::json FramesIndexJson(const std::vector<EpisodeResult>& episodes) {
  nlohmann::json scenes = nlohmann::json::array();
  for (const EpisodeResult& e : episodes) {
    for (const StepRecord& s : e.steps) {
      if (s.frame_folder.empty()) continue;
      scenes.push_back({{"path", s.frame_folder},
                        {"rope", e.rope},
                        {"configuration", e.configuration},
                        {"configuration_name", e.configuration_name},
                        {"episode_seed", e.seed},
                        {"step", s.index},
                        {"moves_before", s.move},
                        {"crossings", s.true_crossings},
                        {"knot", s.true_knot}});
    }
  }
  return {{"source", "tangled experiment --frames"}, {"scenes", scenes}};
}

namespace {

// What a rehearsal's chosen candidate left on its twin.
nlohmann::json PredictedJson(const Rehearsal& r) {
  return {{"crossings", r.predicted_crossings},
          {"optimal_moves", r.predicted_optimal_moves},
          {"untangled", r.predicted_untangled},
          {"knot", r.predicted_knot}};
}

}  // namespace

nlohmann::json EpisodeJson(const EpisodeResult& e) {
  using nlohmann::json;
  json steps = json::array();
  for (const StepRecord& s : e.steps) {
    json j = {{"index", s.index},
              {"frame", s.frame},
              {"move", s.move},
              {"perception", s.perception_status},
              {"perceived", {{"crossings", s.perceived_crossings},
                             {"gauss_code", s.perceived_gauss_code},
                             {"knot", s.perceived_knot},
                             {"untangled", knot::ToString(s.perceived_untangled)}}},
              {"true", {{"crossings", s.true_crossings},
                        {"gauss_code", s.true_gauss_code},
                        {"knot", s.true_knot},
                        {"untangled", knot::ToString(s.true_untangled)}}},
              {"nodes_right", s.match.nodes_right},
              {"nodes_total", s.match.nodes_total},
              {"int_graph", s.match.int_graph},
              {"infer_ms", s.infer_ms},
              {"piled_points", s.piled_points},
              {"frame_folder", s.frame_folder},
              {"decision", s.decision},
              {"candidates", s.candidates},
              {"attempts", s.attempts},
              {"refusals", s.refusals}};
    if (s.refusals > 0) j["first_refusal"] = s.first_refusal;
    if (s.foreseen_stop_overruled) j["foreseen_stop_overruled"] = true;
    if (!s.foreseen_rereads.empty()) j["foreseen_rereads"] = s.foreseen_rereads;
    const Rehearsal& rehearsal = s.rehearsal;
    if (rehearsal.rehearsed > 0 || !rehearsal.note.empty()) {
      j["rehearsed"] = rehearsal.rehearsed;
      j["rehearsal_choice"] = rehearsal.choice;
      if (!rehearsal.note.empty()) j["rehearsal_note"] = rehearsal.note;
      if (rehearsal.choice >= 0) j["rehearsal_predicted"] = PredictedJson(rehearsal);
    }
    const Rehearsal& foresight = s.foresight;
    if (foresight.rehearsed > 0 || !foresight.note.empty()) {
      json f = {{"rehearsed", foresight.rehearsed}, {"choice", foresight.choice}};
      if (!foresight.note.empty()) f["note"] = foresight.note;
      if (s.planned_on_twin) f["planned_on_twin"] = true;
      if (foresight.choice >= 0) f["predicted"] = PredictedJson(foresight);
      j["foresight"] = f;
    }
    if (s.action) {
      const manipulation::Action& a = *s.action;
      j["action"] = manipulation::ActionJson(a);
      j["move_correct"] = s.move_correct;
      j["move_judgement"] = s.move_judgement;
      j["executed_ok"] = s.execution_ok;
      if (s.planned_on_first_frame) j["planned_on_first_frame"] = true;
      if (s.other_end_first) j["other_end_first"] = true;
      j["outcome"] = {{"status", sim::ToString(s.outcome.status)},
                      {"grasp_slipped", s.outcome.grasp_slipped},
                      {"target_reached", s.outcome.target_reached},
                      {"drop_error_m", s.outcome.drop_error_m},
                      {"rope_in_view", s.outcome.rope_in_view},
                      {"settled", s.outcome.settled}};
      j["true_crossings_after"] = s.true_crossings_after;
    }
    steps.push_back(j);
  }
  json j = {{"rope", e.rope},
            {"configuration", e.configuration},
            {"configuration_name", e.configuration_name},
            {"difficulty", e.difficulty},
            {"seed", e.seed},
            {"initial", {{"knot", e.initial_knot}, {"gauss_code", e.initial_gauss_code},
                         {"crossings", e.initial_crossings}}},
            {"optimal_moves", e.optimal_moves},
            {"moves", e.moves},
            {"untangled", e.untangled},
            {"untangled_paper", e.untangled_paper},
            {"perceived_untangled", e.perceived_untangled},
            {"final", {{"knot", e.final_knot}, {"gauss_code", e.final_gauss_code}}},
            {"stop_reason", e.stop_reason},
            {"wall_s", e.wall_s},
            {"steps", steps}};
  if (!e.after_move_weights.empty()) j["after_move_weights"] = e.after_move_weights;  // (none by default)
  return j;
}

namespace {

// A verdict as knot::ToString writes it.
knot::Verdict VerdictField(const JsonReader& r, const char* key) {
  return r.Enum(key, {knot::Verdict::kYes, knot::Verdict::kNo, knot::Verdict::kUndecided});
}

// What a rehearsal's chosen candidate left on its twin (PredictedJson).
void PredictedFromJson(const JsonReader& predicted, Rehearsal* r) {
  r->predicted_crossings = predicted.As<int>("crossings");
  r->predicted_optimal_moves = predicted.As<int>("optimal_moves");
  r->predicted_untangled = predicted.As<bool>("untangled");
  r->predicted_knot = predicted.Or<std::string>("knot", "");
}

// What Table III and the loop's record need is required; bookkeeping fields added over
// time (piled points, refusals, frame folders, times) default when an older file lacks them.
StepRecord StepFromJson(const JsonReader& r) {
  StepRecord s;
  s.index = r.As<int>("index");
  s.frame = r.As<int>("frame");
  s.move = r.As<int>("move");
  s.perception_status = r.As<std::string>("perception");
  const JsonReader perceived = r.Object("perceived"), truth = r.Object("true");
  s.perceived_crossings = perceived.As<int>("crossings");
  s.perceived_gauss_code = perceived.As<std::string>("gauss_code");
  s.perceived_knot = perceived.As<std::string>("knot");
  s.perceived_untangled = VerdictField(perceived, "untangled");
  s.true_crossings = truth.As<int>("crossings");
  s.true_gauss_code = truth.As<std::string>("gauss_code");
  s.true_knot = truth.As<std::string>("knot");
  s.true_untangled = VerdictField(truth, "untangled");
  s.match.nodes_right = r.As<int>("nodes_right");
  s.match.nodes_total = r.As<int>("nodes_total");
  s.match.int_graph = r.As<bool>("int_graph");
  s.infer_ms = r.Or<double>("infer_ms", 0);
  s.piled_points = r.Or<int>("piled_points", 0);
  s.frame_folder = r.Or<std::string>("frame_folder", "");
  s.decision = r.As<std::string>("decision");
  s.candidates = r.Or<int>("candidates", 0);
  s.attempts = r.Or<int>("attempts", 0);
  s.refusals = r.Or<int>("refusals", 0);
  if (r.Has("first_refusal")) s.first_refusal = r.As<std::string>("first_refusal");
  s.foreseen_stop_overruled = r.Or<bool>("foreseen_stop_overruled", false);
  if (r.Has("foreseen_rereads")) {
    const nlohmann::json& rereads = r.Get("foreseen_rereads");
    if (!rereads.is_array()) throw Error(r.where() + ": \"foreseen_rereads\" is not an array");
    for (const nlohmann::json& label : rereads) {
      if (!label.is_string()) throw Error(r.where() + ": \"foreseen_rereads\" holds a value that is not a string");
      s.foreseen_rereads.push_back(label.get<std::string>());
    }
  }
  s.rehearsal.rehearsed = r.Or<int>("rehearsed", 0);
  s.rehearsal.choice = r.Or<int>("rehearsal_choice", -1);
  s.rehearsal.note = r.Or<std::string>("rehearsal_note", "");
  if (r.Has("rehearsal_predicted")) PredictedFromJson(r.Object("rehearsal_predicted"), &s.rehearsal);
  if (r.Has("foresight")) {
    const JsonReader f = r.Object("foresight");
    s.foresight.rehearsed = f.Or<int>("rehearsed", 0);
    s.foresight.choice = f.Or<int>("choice", -1);
    s.foresight.note = f.Or<std::string>("note", "");
    s.planned_on_twin = f.Or<bool>("planned_on_twin", false);
    if (f.Has("predicted")) PredictedFromJson(f.Object("predicted"), &s.foresight);
  }
  if (r.Has("action")) {
    s.action = manipulation::ActionFromJson(r.Get("action"), r.where() + ".action");
    s.move_correct = r.As<bool>("move_correct");
    s.move_judgement = r.As<std::string>("move_judgement");
    s.execution_ok = r.As<bool>("executed_ok");
    s.planned_on_first_frame = r.Or<bool>("planned_on_first_frame", false);
    s.other_end_first = r.Or<bool>("other_end_first", false);
    s.true_crossings_after = r.Or<int>("true_crossings_after", 0);
    const JsonReader outcome = r.Object("outcome");
    s.outcome.status =
        outcome.Enum("status", {sim::ActionStatus::kNotRun, sim::ActionStatus::kRefused, sim::ActionStatus::kExecuted});
    s.outcome.grasp_slipped = outcome.As<bool>("grasp_slipped");
    s.outcome.target_reached = outcome.As<bool>("target_reached");
    s.outcome.drop_error_m = outcome.As<double>("drop_error_m");
    s.outcome.rope_in_view = outcome.As<bool>("rope_in_view");
    s.outcome.settled = outcome.As<bool>("settled");
  }
  return s;
}

}  // namespace

EpisodeResult EpisodeFromJson(const nlohmann::json& json, const std::string& where) {
  const JsonReader r(json, where);
  EpisodeResult e;
  e.rope = r.As<std::string>("rope");
  e.configuration = r.As<int>("configuration");
  e.configuration_name = r.As<std::string>("configuration_name");
  e.difficulty = r.As<std::string>("difficulty");
  e.seed = r.As<std::uint64_t>("seed");
  const JsonReader initial = r.Object("initial"), final_state = r.Object("final");
  e.initial_knot = initial.As<std::string>("knot");
  e.initial_gauss_code = initial.As<std::string>("gauss_code");
  e.initial_crossings = initial.As<int>("crossings");
  e.optimal_moves = r.As<int>("optimal_moves");
  e.moves = r.As<int>("moves");
  e.untangled = r.As<bool>("untangled");
  e.untangled_paper = r.As<bool>("untangled_paper");
  e.perceived_untangled = r.As<bool>("perceived_untangled");
  e.final_knot = final_state.As<std::string>("knot");
  e.final_gauss_code = final_state.As<std::string>("gauss_code");
  e.stop_reason = r.As<std::string>("stop_reason");
  e.wall_s = r.Or<double>("wall_s", 0);
  e.after_move_weights = r.Or<std::string>("after_move_weights", "");
  const nlohmann::json& steps = r.Get("steps");
  if (!steps.is_array()) throw Error(where + ": \"steps\" is not a list");
  for (std::size_t i = 0; i < steps.size(); ++i)
    e.steps.push_back(StepFromJson(JsonReader(steps[i], where + ".steps[" + std::to_string(i) + "]")));
  return e;
}

}  // namespace tangled::experiments
