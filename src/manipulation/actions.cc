#include "tangled/manipulation/actions.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <sstream>

#include <dlib/svm.h>

#include "tangled/core/error.h"
#include "tangled/core/json.h"
#include "tangled/knot/analysis.h"
#include "tangled/knot/knot_table.h"
#include "tangled/knot/reidemeister.h"
#include "rope_curve.h"

namespace tangled::manipulation {
namespace {

constexpr double kMinClearanceDiameters = 0.05;  // floor of χ1, so χ2 stays finite
constexpr double kMaxClearanceDiameters = 50.0;  // cap of χ1 (no other rope at all)
constexpr double kMaxArmGapDiameters = 20.0;     // cap of χ6
constexpr int kApexSamples = 48;                 // samples of a loop searched for its apex
constexpr double kLiftUnitM = 0.1;               // unit of χ9

Vec2 Rotate(const Vec2& v, double angle_rad) {
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

// A move before its drops are chosen: what it removes and where it grips.
struct MoveSite {
  MoveSite(MoveType t, std::vector<int> ids, char e = 0) : type(t), removes_ids(std::move(ids)), end(e) {}
  // The same node deletion made another way: its crossings, end and past_laid_end alone.
  MoveSite SameDeletion() const {
    MoveSite site{MoveType::kNodeDeletion, removes_ids, end};
    site.past_laid_end = past_laid_end;
    return site;
  }
  MoveType type;
  std::vector<int> removes_ids;  // crossing ids (label - 1)
  char end = 0;
  double pick_s = 0;
  struct Hold {
    double s = 0;       // arc length of the held point
    double lift_m = 0;  // how high the hold gripper lifts it (0: held down)
  };
  std::vector<Hold> holds;
  std::vector<double> rotations_rad;  // of the drop offset; empty: CandidateOptions::drop_rotations_rad
  std::vector<double> scales;         // of the drop offset; empty: the scales Build passes
  bool loop_over_end = false;         // Action::loop_over_end
  bool thread_back = false;           // Action::thread_back
  bool past_laid_end = false;         // went on past crossings beneath the other end's piece
  int rank_class = 1;                 // Action::rank_class
  std::vector<Vec2> via_xy;           // Action::via_xy_m
  Vec2 base_xy = Vec2::Zero();    // the drop is base + R(θ) · offset · scale
  Vec2 offset_xy = Vec2::Zero();
  Vec2 after_dir = Vec2::UnitX(); // "the rope after u" for χ3
  double moved_begin = 0, moved_end = 0;
  double carry_height_m = -1;  // carry height of the pick; < 0: CandidateOptions::lift_height_m
};

class CandidateBuilder {
 public:
  CandidateBuilder(const Polyline3& rope_W, const knot::RopeKnotSummary& summary,
                   const ActionModel& model, const CandidateOptions& options)
      : curve_(rope_W), summary_(summary), model_(model), options_(options),
        d_(options.rope_diameter_m), code_(knot::LabelledGaussCode(summary)) {
    clear_m_ = options.crossing_clearance_diameters * d_;
    knot::PlanOptions plan;
    plan.max_states = options.plan_max_states;
    plan_moves_ = knot::OptimalUntanglingPlan(code_, plan).moves;
  }

  std::vector<Action> Build() {
    std::vector<MoveSite> sites;
    AddReidemeisterI(&sites);
    AddReidemeisterII(&sites);
    AddNodeDeletion('A', &sites);
    AddNodeDeletion('B', &sites);
    std::vector<Action> actions;
    std::vector<double> on_plan(sites.size());
    for (std::size_t i = 0; i < sites.size(); ++i) on_plan[i] = OnOptimalPlan(sites[i].removes_ids) ? 1.0 : 0.0;
    auto add = [&](const MoveSite& site, double on_plan_site, const std::vector<double>& scales) {
      const std::vector<double>& rotations =
          site.rotations_rad.empty() ? options_.drop_rotations_rad : site.rotations_rad;
      const std::vector<double>& site_scales = site.scales.empty() ? scales : site.scales;
      for (const MoveSite::Hold& hold : site.holds)
        for (double scale : site_scales)
          for (double angle : rotations)
            actions.push_back(MakeAction(site, hold, site.base_xy + Rotate(site.offset_xy, angle) * scale,
                                         on_plan_site, angle));
    };
    for (std::size_t i = 0; i < sites.size(); ++i) add(sites[i], on_plan[i], options_.drop_scales);
    const bool any_feasible = std::any_of(actions.begin(), actions.end(), [](const Action& a) { return a.feasible; });
    if (!any_feasible)
      for (std::size_t i = 0; i < sites.size(); ++i)
        if (sites[i].type == MoveType::kNodeDeletion && !sites[i].loop_over_end && !sites[i].thread_back) {
          MoveSite partial = sites[i];
          partial.scales.clear();
          add(partial, on_plan[i], options_.partial_pull_scales);
        }
    if (options_.reidemeister_first_on_unknot && summary_.knot == "unknot")
      for (Action& a : actions)
        if (a.type == MoveType::kNodeDeletion) a.rank_class = 2;
    const bool straight_first = options_.loop_over_end_straight_first;
    std::stable_sort(actions.begin(), actions.end(), [straight_first](const Action& a, const Action& b) {
      if (a.feasible != b.feasible) return a.feasible;
      if (a.feasible && a.rank_class != b.rank_class) return a.rank_class < b.rank_class;
      if (a.feasible && a.rank_class == 0 && (a.thread_back || b.thread_back)) {
        if (a.thread_back != b.thread_back) return a.thread_back;
        // The shorter end piece first: its tip has less far to go.
        const double pa = a.moved_end_s_m - a.moved_begin_s_m, pb = b.moved_end_s_m - b.moved_begin_s_m;
        if (pa != pb) return pa < pb;
        return a.score > b.score;
      }
      if (a.feasible && straight_first && a.rank_class == 0) {
        const bool sa = a.loop_over_end && a.drop_rotation_rad == 0, sb = b.loop_over_end && b.drop_rotation_rad == 0;
        if (sa != sb) return sa;
      }
      return a.score > b.score;
    });
    return actions;
  }

 private:
  const knot::RopeCrossing& Crossing(int id) const { return summary_.crossings[id]; }

  bool OnOptimalPlan(const std::vector<int>& removes_ids) const {
    if (plan_moves_ <= 0) return false;
    knot::PlanOptions plan;
    plan.max_states = options_.plan_max_states;
    const int after = knot::OptimalUntanglingPlan(knot::RemoveCrossings(code_, removes_ids), plan).moves;
    return after >= 0 && after == plan_moves_ - 1;
  }

  // Whether arc length s lies within the crossing clearance of a passage of any crossing.
  bool NearCrossing(double s) const {
    for (const knot::RopeCrossing& c : summary_.crossings)
      if (std::abs(s - c.s_over_m) < clear_m_ || std::abs(s - c.s_under_m) < clear_m_) return true;
    return false;
  }

  // Keeps a hold point only if it lies on the rope.
  void AddHold(double s, MoveSite* site, double lift_m = 0) const {
    if (s >= 0 && s <= curve_.length()) site->holds.push_back({s, lift_m});
  }

  void AddReidemeisterI(std::vector<MoveSite>* sites) const {
    for (int id : knot::FindReidemeisterI(code_)) {
      const knot::RopeCrossing& c = Crossing(id);
      const double s1 = std::min(c.s_over_m, c.s_under_m), s2 = std::max(c.s_over_m, c.s_under_m);
      // The loop's apex, farthest from the crossing: dragged through the crossing to the
      // other side, the loop shrinks to nothing there (RI).
      double apex_s = 0.5 * (s1 + s2), apex_gap = -1;
      for (int k = 1; k < kApexSamples; ++k) {
        const double s = s1 + (s2 - s1) * k / kApexSamples;
        const double gap = (curve_.PointAt(s).head<2>() - c.p_xy_m).norm();
        if (gap > apex_gap) apex_gap = gap, apex_s = s;
      }
      MoveSite site{MoveType::kReidemeisterI, {id}};
      site.pick_s = apex_s;
      site.base_xy = c.p_xy_m;
      site.offset_xy = c.p_xy_m - curve_.PointAt(apex_s).head<2>();
      site.after_dir = curve_.TangentAt(apex_s);
      site.moved_begin = s1;
      site.moved_end = s2;
      AddHold(s1 - clear_m_, &site);
      AddHold(s2 + clear_m_, &site);
      // Held that close, the loop's apex can hardly be lifted: also hold farther out.
      for (double far : {s1 - clear_m_ - options_.lift_height_m, s2 + clear_m_ + options_.lift_height_m})
        if (!NearCrossing(far)) AddHold(far, &site);
      if (!site.holds.empty()) sites->push_back(site);
    }
  }

  void AddReidemeisterII(std::vector<MoveSite>* sites) const {
    auto cross = [](const Vec2& u, const Vec2& v) { return u.x() * v.y() - u.y() * v.x(); };
    for (auto [x, y] : knot::FindReidemeisterII(code_)) {
      const knot::RopeCrossing &cx = Crossing(x), &cy = Crossing(y);
      const double over_lo = std::min(cx.s_over_m, cy.s_over_m), over_hi = std::max(cx.s_over_m, cy.s_over_m);
      const double under_lo = std::min(cx.s_under_m, cy.s_under_m), under_hi = std::max(cx.s_under_m, cy.s_under_m);
      // Either strand of the bigon may be moved off the other. Its arc between the two
      // crossings lies on one side of the held strand and the rope just beyond the
      // crossings on the other: the arc's middle is carried to that other side, past the
      // held arc's middle, so the whole arc ends up beside the held strand instead of
      // across it. (Carrying it "across the held arc" instead fails on a bigon whose two
      // arcs bend the same way, the arcs nested like a crescent.)
      for (int moving_over = 1; moving_over >= 0; --moving_over) {
        const double lo = moving_over ? over_lo : under_lo, hi = moving_over ? over_hi : under_hi;
        const double other_lo = moving_over ? under_lo : over_lo, other_hi = moving_over ? under_hi : over_hi;
        const knot::RopeCrossing& first = (moving_over ? cx.s_over_m : cx.s_under_m) == lo ? cx : cy;
        const double other_at_first = moving_over ? first.s_under_m : first.s_over_m;
        const Vec2 held_tangent = curve_.TangentAt(other_at_first);
        const Vec2 beyond = curve_.PointAt(std::max(lo - clear_m_, 0.0)).head<2>() - first.p_xy_m;
        const double side_out = cross(held_tangent, beyond) >= 0 ? 1.0 : -1.0;
        MoveSite site{MoveType::kReidemeisterII, {x, y}};
        site.pick_s = 0.5 * (lo + hi);
        const double hold = 0.5 * (other_lo + other_hi);
        const Vec2 held_xy = curve_.PointAt(hold).head<2>();
        const Vec2 t = curve_.TangentAt(hold);
        const Vec2 normal = Vec2(-t.y(), t.x()) * side_out;
        const Vec2 pick_xy = curve_.PointAt(site.pick_s).head<2>();
        site.base_xy = held_xy;
        site.offset_xy = normal * ((pick_xy - held_xy).norm() + 4 * d_);
        site.after_dir = curve_.TangentAt(site.pick_s);
        site.moved_begin = lo;
        site.moved_end = hi;
        // The under strand can only leave from beneath: the held over strand is lifted and
        // the picked arc carried low, under it.
        site.carry_height_m = moving_over ? options_.lift_height_m : options_.under_pass_height_m;
        AddHold(hold, &site, moving_over ? 0.0 : options_.under_pass_hold_lift_m);
        sites->push_back(site);
      }
    }
  }

  void AddNodeDeletion(char end, std::vector<MoveSite>* sites) const {
    // (node_deletion_past_laid_end: on past the crossings beneath the other end's piece.)
    const int k = knot::NodeDeletionVisit(code_, end == 'A', options_.node_deletion_past_laid_end);
    if (k < 0) return;
    const bool skipped = k != knot::NodeDeletionVisit(code_, end == 'A');
    MoveSite site{MoveType::kNodeDeletion, knot::NodeDeletionCrossings(code_, end == 'A', k), end};
    site.past_laid_end = skipped;
    const double s_under = Crossing(code_.visits[k].crossing).s_under_m;  // (visit k passes under)
    const double length = curve_.length();
    // Pull on the side of the crossing away from the end, along the rope, farther than
    // the end piece is long, so that the end slides out under the held strand.
    const double sign = end == 'A' ? 1.0 : -1.0;
    site.pick_s = s_under + sign * clear_m_;
    if (site.pick_s < 0 || site.pick_s > length) return;
    const double end_piece = end == 'A' ? s_under : length - s_under;
    site.after_dir = curve_.TangentAt(site.pick_s) * sign;
    site.base_xy = curve_.PointAt(site.pick_s).head<2>();
    site.offset_xy = site.after_dir * (options_.pull_factor * end_piece + clear_m_ + options_.pull_margin_m);
    site.moved_begin = end == 'A' ? 0.0 : site.pick_s;
    site.moved_end = end == 'A' ? site.pick_s : length;
    const knot::RopeCrossing& c = Crossing(code_.visits[k].crossing);
    AddHold(c.s_over_m - clear_m_, &site);
    AddHold(c.s_over_m + clear_m_, &site);
    // The held strand may also be lifted off the end piece, so it slides out beneath it
    // without being pressed against the table (χ9 tells the two apart).
    if (options_.node_deletion_hold_lift_m > 0) {
      AddHold(c.s_over_m - clear_m_, &site, options_.node_deletion_hold_lift_m);
      AddHold(c.s_over_m + clear_m_, &site, options_.node_deletion_hold_lift_m);
    }
    site.rotations_rad = options_.node_deletion_rotations_rad;
    // Or hold the rope far enough along, away from the end, that the rope between the
    // grippers stays slack through the pull (stretch ≤ 0.45): a loop held close to its
    // crossing can be pulled shut on the strand that should slide out of it. (In the
    // action trials of seed 500, χ8 < 0.5 went with progress 38 times in 38, but those
    // were figure-eight scenes; on overhands (seed 510) slack holds failed as well.)
    const double far_s = site.pick_s + sign * site.offset_xy.norm() / 0.45;
    if (far_s > 0 && far_s < length && !NearCrossing(far_s)) AddHold(far_s, &site);
    if (site.holds.empty()) return;
    sites->push_back(site);
    // The same pull straight away from the knot (the crossings' centroid): dragging along
    // the rope's own direction can sweep through the knot's loops and tighten them.
    Vec2 centre = Vec2::Zero();
    for (const knot::RopeCrossing& x : summary_.crossings) centre += x.p_xy_m;
    centre /= static_cast<double>(summary_.crossings.size());
    const Vec2 away = site.base_xy - centre;
    if (away.norm() > d_ && away.normalized().dot(site.after_dir) < 0.95) {
      site.offset_xy = away.normalized() * site.offset_xy.norm();
      sites->push_back(site);
    }
    if (options_.loop_over_end) AddLoopOverEnd(site, c, sites);
    if (options_.thread_back) AddThreadBack(site, c, sites);
  }

  // The node deletion done by the end itself (Action::thread_back): the over strand of the
  // end's first under-crossing `under` lifted, the tip carried low to that crossing, beneath
  // the lifted strand and on past it along the end piece's direction there.
  void AddThreadBack(const MoveSite& deletion, const knot::RopeCrossing& under, std::vector<MoveSite>* sites) const {
    const char end = deletion.end;
    const double length = curve_.length();
    const double sign = end == 'A' ? 1.0 : -1.0;
    const double tip_s = end == 'A' ? 0.0 : length;
    const double end_piece = std::abs(under.s_under_m - tip_s);
    // The way the end piece runs through the crossing, from its tip into the knot.
    const Vec2 through = curve_.TangentAt(under.s_under_m) * sign;
    MoveSite site = deletion.SameDeletion();
    site.thread_back = true;
    site.pick_s = tip_s + sign * options_.loop_over_end_hold_diameters * d_;
    if (site.pick_s < 0 || site.pick_s > length || sign * (under.s_under_m - site.pick_s) < clear_m_) return;
    // Only the end piece, from the tip to the crossing, is dragged.
    site.moved_begin = end == 'A' ? 0.0 : under.s_under_m;
    site.moved_end = end == 'A' ? under.s_under_m : length;
    // The carry starts on the end piece's side of the crossing.
    const Vec2 start = under.p_xy_m - through * clear_m_;
    // (Past the other end's piece, the crossings on the way are the end's own over passages
    // and those beneath that piece: the tip follows its end piece.)
    if (options_.thread_back_follow_end && (site.past_laid_end || NoCrossingWithin(site.moved_begin, site.moved_end)) &&
        curve_.CrossingsOutside(curve_.PointAt(site.pick_s).head<2>(), start, site.moved_begin, site.moved_end) > 0) {
      // Straight there the carry would cross the rope, and with the end piece it drags close
      // a loop around what it crossed: along the end piece instead, as it lies.
      site.via_xy = PointsAlong(site.pick_s + sign * options_.loop_over_end_via_spacing_m,
                                under.s_under_m - sign * clear_m_, sign);
    }
    site.via_xy.push_back(start);
    site.via_xy.push_back(under.p_xy_m + through * clear_m_);
    site.base_xy = site.via_xy.back();
    // Unsized, at scale 1 the tip goes 4.5 d farther than the end piece reaches (1.5 d of
    // it is behind the pick, and the carry starts 3 d past the crossing): it also draws that
    // much of the rope beyond the crossing back through it. Measured so (docs/EXPERIMENTS.md).
    // Sized (thread_back_sized_carry), the carry past the crossing is what the end piece
    // has left beyond those 4.5 d, at least the clearance.
    const double behind = std::abs(site.pick_s - tip_s) + clear_m_;
    site.offset_xy = through * (options_.thread_back_sized_carry ? std::max(end_piece - behind, clear_m_) : end_piece);
    site.scales = options_.thread_back_scales;
    site.rotations_rad = options_.thread_back_rotations_rad;
    site.after_dir = through;
    site.carry_height_m = std::max(options_.under_pass_height_m, options_.thread_back_height_diameters * d_);
    site.rank_class = options_.thread_back_first ? 0 : 1;
    // (Not a strand of the end piece itself: a twist loop at the end is its own loop.)
    for (double lift : options_.thread_back_hold_lifts_m)
      for (double s : {under.s_over_m - clear_m_, under.s_over_m + clear_m_})
        if (s < site.moved_begin || s > site.moved_end) AddHold(s, &site, lift);
    if (!site.holds.empty()) sites->push_back(site);
  }

  // Whether no crossing has a passage (over or under) strictly inside the rope's arc
  // lengths (lo, hi): for an end piece up to its first under-crossing, that it crosses
  // nothing before it.
  bool NoCrossingWithin(double lo, double hi) const {
    for (const knot::RopeCrossing& c : summary_.crossings) {
      if ((c.s_over_m > lo && c.s_over_m < hi) || (c.s_under_m > lo && c.s_under_m < hi)) return false;
    }
    return true;
  }

  // Waypoints on the rope as planned, every loop_over_end_via_spacing_m from arc length
  // `from_s` on in direction `dir` (+1 toward end B, -1 toward end A) while more than half a
  // spacing short of `to_s`; none when `from_s` is not short of it.
  std::vector<Vec2> PointsAlong(double from_s, double to_s, double dir) const {
    const double spacing = options_.loop_over_end_via_spacing_m;
    std::vector<Vec2> points;
    for (double s = from_s; dir * (to_s - s) > 0.5 * spacing; s += dir * spacing)
      points.push_back(curve_.PointAt(s).head<2>());
    return points;
  }

  // The node deletion the other way round: the end's tip held, the over strand of its
  // first under-crossing `under` lifted and carried along the end piece's chord past the
  // tip, so that the end piece comes out from under it.
  void AddLoopOverEnd(const MoveSite& deletion, const knot::RopeCrossing& under, std::vector<MoveSite>* sites) const {
    const char end = deletion.end;
    const double length = curve_.length();
    const double sign = end == 'A' ? 1.0 : -1.0;
    const double tip_s = end == 'A' ? 0.0 : length;
    const double tip_hold_s = tip_s + sign * options_.loop_over_end_hold_diameters * d_;
    const Vec2 tip_xy = curve_.PointAt(tip_s).head<2>();
    // Out of the tip, away from the rope.
    const Vec2 out = -sign * curve_.TangentAt(tip_s);
    // The carry follows the end piece from its under-crossing to the tip: straight to the
    // tip, the loop would sweep over whatever lies between a curved end piece and its chord.
    std::vector<Vec2> via = PointsAlong(under.s_under_m - sign * clear_m_, tip_s, -sign);
    via.push_back(tip_xy);
    const auto& along_knots = options_.loop_along_end_piece_knots;
    const double curl = std::abs(under.s_under_m - tip_s) / std::max((tip_xy - under.p_xy_m).norm(), d_);
    const bool along = options_.loop_along_end_piece &&
                       (summary_.knot.find('#') != std::string::npos ||
                        std::find(along_knots.begin(), along_knots.end(), summary_.knot) != along_knots.end() ||
                        (options_.loop_along_end_piece_min_curl > 0 && curl >= options_.loop_along_end_piece_min_curl));
    for (double side : {-1.0, 1.0}) {
      if (along && !options_.loop_over_end_follow_end) {
        MoveSite site = deletion.SameDeletion();
        site.loop_over_end = true;
        site.pick_s = under.s_over_m + side * clear_m_;
        if (site.pick_s >= 0 && site.pick_s <= length) {
          site.via_xy = via;
          site.base_xy = tip_xy;
          site.offset_xy = out * options_.loop_over_end_margin_m;
          site.scales = {1.0, 2.0};
          site.rotations_rad = {0.0};
          site.after_dir = (via.front() - curve_.PointAt(site.pick_s).head<2>()).normalized();
          const double reach = std::abs(under.s_under_m - tip_s) + options_.loop_over_end_margin_m;
          site.moved_begin = std::max(0.0, site.pick_s - reach);
          site.moved_end = std::min(length, site.pick_s + reach);
          site.carry_height_m = options_.loop_over_end_lift_m;
          site.rank_class = 0;
          AddHold(tip_hold_s, &site);
          if (!site.holds.empty()) sites->push_back(site);
        }
      }

      MoveSite site = deletion.SameDeletion();
      site.loop_over_end = true;
      site.pick_s = under.s_over_m + side * clear_m_;
      if (site.pick_s < 0 || site.pick_s > length) continue;
      if (options_.loop_over_end_follow_end) {
        site.via_xy = via;
        site.base_xy = tip_xy;
        site.offset_xy = out * options_.loop_over_end_margin_m;
        site.scales = {1.0, 2.0};
        site.rotations_rad = {0.0};
      } else {
        const Vec2 chord = tip_xy - under.p_xy_m;
        if (chord.norm() < d_) continue;
        site.base_xy = curve_.PointAt(site.pick_s).head<2>();
        site.offset_xy = chord + chord.normalized() * options_.loop_over_end_margin_m;
        site.scales = {1.0, 1.3};
        site.rotations_rad = options_.loop_over_end_rotations_rad;
      }
      site.after_dir = (tip_xy - curve_.PointAt(site.pick_s).head<2>()).normalized();
      // The loop's rope near the pick is what moves.
      const double reach = std::abs(under.s_under_m - tip_s) + options_.loop_over_end_margin_m;
      site.moved_begin = std::max(0.0, site.pick_s - reach);
      site.moved_end = std::min(length, site.pick_s + reach);
      site.carry_height_m = options_.loop_over_end_lift_m;
      if (options_.loop_over_end_first) {
        const double end_piece = std::abs(under.s_under_m - tip_s);
        const double loop = std::abs(under.s_over_m - under.s_under_m);
        const auto& knots = options_.loop_over_end_first_knots;
        const bool knot_listed = std::find(knots.begin(), knots.end(), summary_.knot) != knots.end();
        const auto& any_ratio = options_.loop_over_end_first_any_ratio_knots;
        const bool first =
            (knot_listed && end_piece >= options_.loop_over_end_first_ratio * loop) ||
            std::find(any_ratio.begin(), any_ratio.end(), summary_.knot) != any_ratio.end() ||
            (end_piece >= options_.loop_over_end_first_factor_ratio * loop &&
             (options_.loop_over_end_first_factor_max_ratio <= 0 ||
              end_piece <= options_.loop_over_end_first_factor_max_ratio * loop) &&
             RemovesListedFactor(deletion.removes_ids));
        site.rank_class = first ? 0 : 2;
      }
      AddHold(tip_hold_s, &site);
      if (!site.holds.empty()) sites->push_back(site);
    }
  }

  // Whether deleting `removes_ids` takes one factor of CandidateOptions::
  // loop_over_end_first_factors off a rope of two or more knots (names compared without
  // the mirror's '*'); both knot types from the combinatorial closures of the diagrams.
  bool RemovesListedFactor(const std::vector<int>& removes_ids) const {
    const auto& listed = options_.loop_over_end_first_factors;
    if (listed.empty()) return false;
    knot::PlanOptions no_plan;
    no_plan.max_states = 1;  // the knot types only
    const std::vector<std::string> before = Factors(knot::AnalyzeOpenRope(code_, no_plan).closure_a.knot);
    if (before.size() < 2) return false;
    std::vector<std::string> after =
        Factors(knot::AnalyzeOpenRope(knot::RemoveCrossings(code_, removes_ids), no_plan).closure_a.knot);
    if (after.size() + 1 != before.size()) return false;
    std::vector<std::string> removed;
    std::set_difference(before.begin(), before.end(), after.begin(), after.end(), std::back_inserter(removed));
    return removed.size() == 1 && std::find(listed.begin(), listed.end(), removed[0]) != listed.end();
  }

  // The prime factors of a knot type; {} for the unknot or an unidentified knot.
  static std::vector<std::string> Factors(const std::string& knot_name) {
    return knot::PrimeFactors(knot_name).value_or(std::vector<std::string>{});
  }

  Action MakeAction(const MoveSite& site, const MoveSite::Hold& hold, const Vec2& drop_xy, double on_plan,
                    double rotation_rad) const {
    const double hold_s = hold.s;
    Action a;
    a.type = site.type;
    for (int id : site.removes_ids) a.removes.push_back(id + 1);
    a.end = site.end;
    a.pick_s_m = site.pick_s;
    a.hold_s_m = hold_s;
    a.pick_W = curve_.PointAt(site.pick_s);
    a.hold_W = curve_.PointAt(hold_s);
    a.drop_xy_m = drop_xy;
    a.lift_height_m = site.carry_height_m > 0 ? site.carry_height_m : options_.lift_height_m;
    a.hold_lift_m = hold.lift_m;
    a.loop_over_end = site.loop_over_end;
    a.thread_back = site.thread_back;
    a.past_laid_end = site.past_laid_end;
    a.rank_class = site.rank_class;
    a.drop_rotation_rad = rotation_rad;
    a.via_xy_m = site.via_xy;
    a.moved_begin_s_m = site.moved_begin;
    a.moved_end_s_m = site.moved_end;

    const Vec2 pick_xy = a.pick_W.head<2>(), hold_xy = a.hold_W.head<2>();
    const double clearance =
        std::clamp(curve_.DistanceOutside(drop_xy, site.moved_begin, site.moved_end) / d_,
                   kMinClearanceDiameters, kMaxClearanceDiameters);
    const Vec2 drag = drop_xy - pick_xy;
    const double cos_alpha = drag.norm() > 0 ? drag.normalized().dot(site.after_dir) : 0.0;
    a.chi[0] = clearance;
    a.chi[1] = 1.0 / clearance;
    a.chi[2] = cos_alpha;
    a.chi[3] = cos_alpha / clearance;
    const Vec2 drag_from = site.thread_back && options_.thread_back_chi5_laid ? site.via_xy.back() : pick_xy;
    a.chi[4] = curve_.CrossingsOutside(drag_from, drop_xy, site.moved_begin, site.moved_end);
    a.chi[5] = std::min(DistanceToSegment(hold_xy, pick_xy, drop_xy) / d_, kMaxArmGapDiameters);
    a.chi[6] = on_plan;
    const double rope_between_m = std::abs(site.pick_s - hold_s);
    a.chi[7] = rope_between_m > 0 ? (drop_xy - hold_xy).norm() / rope_between_m : 10.0;
    a.chi[8] = hold.lift_m / kLiftUnitM;
    a.score = 0;
    for (int i = 0; i < kNumActionFeatures; ++i) a.score += model_.omega[i] * a.chi[i];

    // Feasibility, judged before anything moves.
    // The grippers are farthest apart at an end of the carry, at its height: the picked
    // point lifted above where it lay or above the drop, the held one at its own lift.
    const Vec3 hold_3 = a.hold_W + Vec3(0, 0, a.hold_lift_m);
    const double apart = std::max((a.pick_W + Vec3(0, 0, a.lift_height_m) - hold_3).norm(),
                                  (Vec3(drop_xy.x(), drop_xy.y(), a.pick_W.z() + a.lift_height_m) - hold_3).norm());
    if ((drop_xy.array() < options_.workspace_min_m.array()).any() ||
        (drop_xy.array() > options_.workspace_max_m.array()).any()) {
      a.feasible = false;
      a.infeasible_reason = "drop point outside the workspace";
    } else if (apart > options_.max_stretch * rope_between_m) {
      a.feasible = false;
      a.infeasible_reason = "would stretch the rope between the grippers";
    } else if (rope_between_m < 2 * clear_m_) {
      a.feasible = false;
      a.infeasible_reason = "pick and hold points too close along the rope";
    }
    return a;
  }

  RopeCurve curve_;
  const knot::RopeKnotSummary& summary_;
  const ActionModel& model_;
  const CandidateOptions& options_;
  double d_;
  double clear_m_ = 0;
  knot::GaussCode code_;
  int plan_moves_ = -1;
};

}  // namespace

std::string ToString(MoveType type) {
  switch (type) {
    case MoveType::kReidemeisterI: return "reidemeister_1";
    case MoveType::kReidemeisterII: return "reidemeister_2";
    case MoveType::kNodeDeletion: return "node_deletion";
  }
  return "unknown";
}

std::string Describe(const Action& a) {
  std::ostringstream out;
  out << ToString(a.type);
  if (a.end) out << " at end " << a.end;
  out << " (crossings";
  for (int label : a.removes) out << ' ' << label;
  out << ")";
  if (a.past_laid_end) out << ", on past the other end's piece on top";
  if (a.loop_over_end) out << ", the loop carried over the held end";
  if (a.thread_back) out << ", the end threaded back beneath its lifted loop";
  if (a.thread_back && a.via_xy_m.size() > 2) out << " (carried along its end piece)";
  if (a.hold_lift_m > 0) out << ", held strand lifted " << std::lround(a.hold_lift_m * 100) << " cm";
  return out.str();
}

std::string MoveFamily(const Action& a) {
  if (a.type != MoveType::kNodeDeletion) return ToString(a.type);
  const std::string end(1, a.end ? a.end : '?');
  if (a.thread_back) return "thread_back_" + end;
  if (!a.loop_over_end) return "pull_" + end;
  if (!a.via_xy_m.empty()) return "loop_along_" + end;
  return (a.drop_rotation_rad == 0 ? "loop_straight_" : "loop_rotated_") + end;
}

const std::vector<std::string>& MoveFamilyNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = {ToString(MoveType::kReidemeisterI), ToString(MoveType::kReidemeisterII)};
    for (const char* family : {"pull_", "loop_straight_", "loop_rotated_", "loop_along_", "thread_back_"})
      for (const char* end : {"A", "B"}) n.push_back(std::string(family) + end);
    return n;
  }();
  return names;
}

nlohmann::json ActionJson(const Action& a) {
  nlohmann::json chi = nlohmann::json::array();
  for (double c : a.chi) chi.push_back(c);
  nlohmann::json j = {{"type", ToString(a.type)},
                      {"removes", a.removes},
                      {"pick_m", {a.pick_W.x(), a.pick_W.y(), a.pick_W.z()}},
                      {"drop_m", {a.drop_xy_m.x(), a.drop_xy_m.y()}},
                      {"hold_m", {a.hold_W.x(), a.hold_W.y(), a.hold_W.z()}},
                      {"pick_s_m", a.pick_s_m},
                      {"hold_s_m", a.hold_s_m},
                      {"lift_m", a.lift_height_m},
                      {"hold_lift_m", a.hold_lift_m},
                      {"score", a.score},
                      {"chi", chi},
                      {"feasible", a.feasible},
                      {"loop_over_end", a.loop_over_end},
                      {"thread_back", a.thread_back},
                      {"drop_rotation_rad", a.drop_rotation_rad},
                      {"family", MoveFamily(a)},
                      {"description", Describe(a)}};
  if (!a.via_xy_m.empty()) {
    nlohmann::json via = nlohmann::json::array();
    for (const Vec2& v : a.via_xy_m) via.push_back({v.x(), v.y()});
    j["via_m"] = via;
  }
  if (a.end) j["end"] = std::string(1, a.end);
  if (a.past_laid_end) j["past_laid_end"] = true;  // (written only when set)
  if (!a.feasible) j["infeasible_reason"] = a.infeasible_reason;
  return j;
}

void Validate(const CandidateOptions& o) {
  auto fail = [](const std::string& field, double value, const std::string& rule) {
    std::ostringstream text;
    text << "CandidateOptions::" << field << " = " << value << "; must be " << rule;
    throw Error(text.str());
  };
  if (!(o.rope_diameter_m > 0)) fail("rope_diameter_m", o.rope_diameter_m, "> 0");
  if (o.drop_scales.empty()) throw Error("CandidateOptions::drop_scales is empty; give at least one");
  for (double s : o.drop_scales)
    if (!(s > 0)) fail("drop_scales[]", s, "> 0");
  for (double s : o.partial_pull_scales)
    if (!(s > 0 && s < 1)) fail("partial_pull_scales[]", s, "in (0, 1)");
  if (!(o.node_deletion_hold_lift_m >= 0 && o.node_deletion_hold_lift_m <= 0.25))
    fail("node_deletion_hold_lift_m", o.node_deletion_hold_lift_m, "in [0, 0.25]");
  if (o.node_deletion_rotations_rad.empty())
    throw Error("CandidateOptions::node_deletion_rotations_rad is empty; give at least one");
  if (o.drop_rotations_rad.empty())
    throw Error("CandidateOptions::drop_rotations_rad is empty; give at least one");
  if (!(o.crossing_clearance_diameters > 0))
    fail("crossing_clearance_diameters", o.crossing_clearance_diameters, "> 0");
  if (!(o.pull_margin_m >= 0)) fail("pull_margin_m", o.pull_margin_m, ">= 0");
  if (!(o.pull_factor > 0 && o.pull_factor <= 5)) fail("pull_factor", o.pull_factor, "in (0, 5]");
  if (!(o.lift_height_m > 0 && o.lift_height_m <= 0.5)) fail("lift_height_m", o.lift_height_m, "in (0, 0.5]");
  if (!(o.under_pass_hold_lift_m > 0 && o.under_pass_hold_lift_m <= 0.25))
    fail("under_pass_hold_lift_m", o.under_pass_hold_lift_m, "in (0, 0.25]");
  if (!(o.under_pass_height_m > 0 && o.under_pass_height_m < o.under_pass_hold_lift_m))
    fail("under_pass_height_m", o.under_pass_height_m, "in (0, under_pass_hold_lift_m)");
  if (!(o.max_stretch > 0 && o.max_stretch <= 1)) fail("max_stretch", o.max_stretch, "in (0, 1]");
  if ((o.workspace_min_m.array() >= o.workspace_max_m.array()).any())
    throw Error("CandidateOptions::workspace_min_m must be below workspace_max_m");
  if (!(o.loop_over_end_margin_m >= 0 && o.loop_over_end_margin_m <= 0.3))
    fail("loop_over_end_margin_m", o.loop_over_end_margin_m, "in [0, 0.3]");
  if (!(o.loop_over_end_first_ratio >= 0)) fail("loop_over_end_first_ratio", o.loop_over_end_first_ratio, ">= 0");
  if (!(o.loop_over_end_first_factor_max_ratio >= 0))
    fail("loop_over_end_first_factor_max_ratio", o.loop_over_end_first_factor_max_ratio, ">= 0");
  if (!(o.loop_along_end_piece_min_curl >= 0))
    fail("loop_along_end_piece_min_curl", o.loop_along_end_piece_min_curl, ">= 0");
  if (!(o.loop_over_end_via_spacing_m >= 0.005 && o.loop_over_end_via_spacing_m <= 0.5))
    fail("loop_over_end_via_spacing_m", o.loop_over_end_via_spacing_m, "in [0.005, 0.5]");
  if (o.loop_over_end_rotations_rad.empty())
    throw Error("CandidateOptions::loop_over_end_rotations_rad is empty; give at least one");
  for (double r : o.loop_over_end_rotations_rad)
    if (!(std::abs(r) <= 1.6)) fail("loop_over_end_rotations_rad[]", r, "in [-1.6, 1.6]");
  if (!(o.loop_over_end_lift_m > 0 && o.loop_over_end_lift_m <= 0.25))
    fail("loop_over_end_lift_m", o.loop_over_end_lift_m, "in (0, 0.25]");
  if (!(o.loop_over_end_hold_diameters >= 0 && o.loop_over_end_hold_diameters <= 20))
    fail("loop_over_end_hold_diameters", o.loop_over_end_hold_diameters, "in [0, 20]");
  for (double lift : o.thread_back_hold_lifts_m)
    if (!(lift > 0 && lift <= 0.25)) fail("thread_back_hold_lifts_m[]", lift, "in (0, 0.25]");
  if (o.thread_back && o.thread_back_hold_lifts_m.empty())
    throw Error("CandidateOptions::thread_back_hold_lifts_m is empty; give at least one");
  if (!(o.thread_back_height_diameters > 0 && o.thread_back_height_diameters <= 10))
    fail("thread_back_height_diameters", o.thread_back_height_diameters, "in (0, 10]");
  // The tip passes beneath the lifted strand.
  const double tip_height = std::max(o.under_pass_height_m, o.thread_back_height_diameters * o.rope_diameter_m);
  for (double lift : o.thread_back_hold_lifts_m)
    if (o.thread_back && !(tip_height < lift))
      fail("thread_back_hold_lifts_m[]", lift, "above the tip's carry height " + std::to_string(tip_height) + " m");
  for (double s : o.thread_back_scales)
    if (!(s > 0 && s <= 3)) fail("thread_back_scales[]", s, "in (0, 3]");
  if (o.thread_back && o.thread_back_scales.empty())
    throw Error("CandidateOptions::thread_back_scales is empty; give at least one");
  for (double r : o.thread_back_rotations_rad)
    if (!(std::abs(r) <= 1.6)) fail("thread_back_rotations_rad[]", r, "in [-1.6, 1.6]");
  if (o.thread_back && o.thread_back_rotations_rad.empty())
    throw Error("CandidateOptions::thread_back_rotations_rad is empty; give at least one");
  if (o.plan_max_states < 1) fail("plan_max_states", o.plan_max_states, ">= 1");
}

ActionModel ParseActionModel(const nlohmann::json& file, const std::string& name) {
  ActionModel model;
  if (!file.is_object() || !file.contains("actions")) return model;
  const nlohmann::json& a = file["actions"];
  if (!a.is_object()) throw Error(name + ": \"actions\" must be an object");
  for (const auto& [key, value] : a.items())
    if (key != "description" && key != "weights") throw Error(name + ": unknown key \"actions." + key + "\"");
  if (!a.contains("weights") || !a["weights"].is_object())
    throw Error(name + ": \"actions.weights\" must be an object of chi1..chi" + std::to_string(kNumActionFeatures));
  const nlohmann::json& w = a["weights"];
  for (const auto& [key, value] : w.items()) {
    bool known = false;
    for (int i = 0; i < kNumActionFeatures; ++i) known |= key == "chi" + std::to_string(i + 1);
    if (!known)
      throw Error(name + ": unknown weight \"actions.weights." + key + "\" (expected chi1..chi" +
                  std::to_string(kNumActionFeatures) + ")");
  }
  for (int i = 0; i < kNumActionFeatures; ++i) {
    const std::string key = "chi" + std::to_string(i + 1);
    if (!w.contains(key) || !w[key].is_number() || !std::isfinite(w[key].get<double>()))
      throw Error(name + ": \"actions.weights." + key + "\" must be a finite number");
    model.omega[i] = w[key].get<double>();
  }
  model.description = a.value("description", std::string("from ") + name);
  return model;
}

ActionModel ReadActionModel(const std::filesystem::path& model_file) {
  return ParseActionModel(ReadJsonFile(model_file), model_file.string());
}

nlohmann::json ActionModelJson(const ActionModel& model) {
  nlohmann::json w = nlohmann::json::object();
  for (int i = 0; i < kNumActionFeatures; ++i) w["chi" + std::to_string(i + 1)] = model.omega[i];
  return {{"description", model.description}, {"weights", w}};
}

ActionModel TrainActionModel(const std::vector<std::vector<LabelledAction>>& groups, double c,
                             const std::string& description) {
  if (!(c > 0) || !std::isfinite(c)) throw Error("action model C = " + std::to_string(c) + "; must be > 0");
  using Sample = dlib::matrix<double, 0, 1>;
  auto sample = [](const ActionFeatures& chi) {
    Sample x(kNumActionFeatures);
    for (int i = 0; i < kNumActionFeatures; ++i) x(i) = chi[i];
    return x;
  };
  std::vector<dlib::ranking_pair<Sample>> pairs;
  for (const auto& group : groups) {
    dlib::ranking_pair<Sample> p;
    for (const LabelledAction& a : group) (a.good ? p.relevant : p.nonrelevant).push_back(sample(a.chi));
    if (!p.relevant.empty() && !p.nonrelevant.empty()) pairs.push_back(std::move(p));
  }
  if (pairs.empty()) throw Error("no scene has both a good and a bad action: nothing to rank");
  dlib::svm_rank_trainer<dlib::linear_kernel<Sample>> trainer;
  trainer.set_c(c);
  const auto df = trainer.train(pairs);
  ActionModel model;
  for (int i = 0; i < kNumActionFeatures; ++i) model.omega[i] = df.basis_vectors(0)(i);
  model.description = description;
  return model;
}

double PairwiseAccuracy(const ActionModel& model, const std::vector<std::vector<LabelledAction>>& groups) {
  auto score = [&](const ActionFeatures& chi) {
    double s = 0;
    for (int i = 0; i < kNumActionFeatures; ++i) s += model.omega[i] * chi[i];
    return s;
  };
  long right = 0, total = 0;
  for (const auto& group : groups)
    for (const LabelledAction& g : group)
      if (g.good)
        for (const LabelledAction& b : group)
          if (!b.good) {
            ++total;
            right += score(g.chi) > score(b.chi);
          }
  return total > 0 ? static_cast<double>(right) / total : 0.0;
}

std::vector<Action> CandidateActions(const Polyline3& rope_W, const knot::RopeKnotSummary& summary,
                                     const ActionModel& model, const CandidateOptions& options) {
  Validate(options);
  if (rope_W.size() < 2) throw Error("rope polyline has fewer than 2 points");
  if (summary.crossings.empty()) return {};
  return CandidateBuilder(rope_W, summary, model, options).Build();
}

namespace {

// `v` as `size` finite numbers; throws tangled::Error naming `where` and `key` otherwise.
Eigen::VectorXd Numbers(const nlohmann::json& v, int size, const std::string& where, const std::string& key) {
  Eigen::VectorXd out(size);
  bool ok = v.is_array() && static_cast<int>(v.size()) == size;
  for (int i = 0; ok && i < size; ++i) {
    ok = v[i].is_number() && std::isfinite(v[i].get<double>());
    if (ok) out[i] = v[i].get<double>();
  }
  if (!ok) throw Error(where + ": \"" + key + "\" is not " + std::to_string(size) + " finite numbers");
  return out;
}

}  // namespace

Action ActionFromJson(const nlohmann::json& j, const std::string& where) {
  const JsonReader r(j, where);
  Action a;
  a.type = r.Enum("type", {MoveType::kReidemeisterI, MoveType::kReidemeisterII, MoveType::kNodeDeletion});
  const nlohmann::json& removes = r.Get("removes");
  if (!removes.is_array()) throw Error(where + ": \"removes\" is not a list of crossing labels");
  for (const auto& label : removes) {
    if (!label.is_number_integer()) throw Error(where + ": \"removes\" is not a list of crossing labels");
    a.removes.push_back(label.get<int>());
  }
  a.pick_W = Numbers(r.Get("pick_m"), 3, where, "pick_m");
  a.hold_W = Numbers(r.Get("hold_m"), 3, where, "hold_m");
  a.drop_xy_m = Numbers(r.Get("drop_m"), 2, where, "drop_m");
  a.pick_s_m = r.As<double>("pick_s_m");
  a.hold_s_m = r.As<double>("hold_s_m");
  a.lift_height_m = r.As<double>("lift_m");
  a.hold_lift_m = r.As<double>("hold_lift_m");
  a.score = r.As<double>("score");
  const Eigen::VectorXd chi = Numbers(r.Get("chi"), kNumActionFeatures, where, "chi");
  for (int i = 0; i < kNumActionFeatures; ++i) a.chi[i] = chi[i];
  a.feasible = r.As<bool>("feasible");
  // Written since those moves existed; older files mean neither.
  a.loop_over_end = r.Or<bool>("loop_over_end", false);
  a.thread_back = r.Or<bool>("thread_back", false);
  a.past_laid_end = r.Or<bool>("past_laid_end", false);
  if (a.past_laid_end && a.type != MoveType::kNodeDeletion)
    throw Error(where + ": \"past_laid_end\" is true on a move that is not a node deletion");
  if (a.loop_over_end && a.thread_back) throw Error(where + ": \"loop_over_end\" and \"thread_back\" are both true");
  a.drop_rotation_rad = r.Or<double>("drop_rotation_rad", 0.0);
  if (r.Has("via_m")) {
    const nlohmann::json& via = r.Get("via_m");
    if (!via.is_array()) throw Error(where + ": \"via_m\" is not a list of points");
    for (const auto& v : via) a.via_xy_m.push_back(Numbers(v, 2, where, "via_m"));
  }
  if (r.Has("end")) {
    const std::string end = r.As<std::string>("end");
    if (end != "A" && end != "B") throw Error(where + ": \"end\" is '" + end + "', not A or B");
    a.end = end[0];
  }
  a.infeasible_reason = r.Or<std::string>("infeasible_reason", "");
  return a;
}

}  // namespace tangled::manipulation
