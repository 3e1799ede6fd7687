#include "tangled/manipulation/actions.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <iomanip>
#include <sstream>
#include <tuple>
#include <utility>

#include "tangled/core/error.h"
#include "tangled/core/polyline.h"
#include "tangled/knot/analysis.h"
#include "tangled/knot/reidemeister.h"
#include "tangled/sim/knot_library.h"
#include "test_ropes.h"

namespace tangled::manipulation {
namespace {

using namespace test_ropes;

// Moves the rope as a Reidemeister II action would, to first order: the moved arc goes
// with the pick point, lifted above everything, and the rope beside it follows with a
// weight falling to 0 over one arc length on each side. A geometric check of the drop
// directions (an RI loop instead slides through its crossing, which this does not model).
Polyline3 ApplyRoughly(const Polyline3& rope, const Action& a) {
  std::vector<double> s(rope.size(), 0.0);
  for (std::size_t i = 1; i < rope.size(); ++i) s[i] = s[i - 1] + (rope[i] - rope[i - 1]).norm();
  const double span = std::max(a.moved_end_s_m - a.moved_begin_s_m, 0.02);
  const Vec2 shift = a.drop_xy_m - a.pick_W.head<2>();
  Polyline3 out = rope;
  for (std::size_t i = 0; i < rope.size(); ++i) {
    double w = 1.0;
    if (s[i] < a.moved_begin_s_m) w = std::max(0.0, 1 - (a.moved_begin_s_m - s[i]) / span);
    if (s[i] > a.moved_end_s_m) w = std::max(0.0, 1 - (s[i] - a.moved_end_s_m) / span);
    out[i].head<2>() += w * shift;
    if (w > 0) out[i].z() += 0.05 * w;
  }
  return out;
}

// The moves before the end threaded back, whose rules most tests here are about
// (ThreadBackCarriesTheTipBeneathTheLiftedLoop and the random ropes turn it on).
CandidateOptions Options() {
  CandidateOptions options;
  options.rope_diameter_m = kDiameter;
  options.thread_back = false;
  return options;
}

TEST(CandidateActions, CurlGetsAReidemeisterIThatRemovesItsCrossing) {
  const Polyline3 rope = CurlRope();
  const knot::RopeKnotSummary summary = knot::AnalyzeRope(rope);
  ASSERT_EQ(summary.crossings.size(), 1u);
  const std::vector<Action> actions = CandidateActions(rope, summary, {}, Options());
  ASSERT_FALSE(actions.empty());
  const Action& best = actions.front();
  EXPECT_TRUE(best.feasible) << best.infeasible_reason;
  EXPECT_EQ(best.type, MoveType::kReidemeisterI);
  EXPECT_EQ(best.removes, std::vector<int>({1}));
  // The pick is on the loop, the hold outside it.
  const knot::RopeCrossing& c = summary.crossings[0];
  const double s1 = std::min(c.s_over_m, c.s_under_m), s2 = std::max(c.s_over_m, c.s_under_m);
  EXPECT_GT(best.pick_s_m, s1);
  EXPECT_LT(best.pick_s_m, s2);
  EXPECT_TRUE(best.hold_s_m < s1 || best.hold_s_m > s2);
  // The drop lies on the far side of the crossing from the loop's apex.
  const Vec2 apex = best.pick_W.head<2>() - c.p_xy_m, drop = best.drop_xy_m - c.p_xy_m;
  EXPECT_LT(apex.dot(drop), 0.0);
}

// On an unknot's diagram, with CandidateOptions::reidemeister_first_on_unknot, the moves
// that drag an end or carry a loop over it (node deletions) come after the Reidemeister
// moves, which cannot tie a knot; off, Γ orders them together.
TEST(CandidateActions, ReidemeisterMovesFirstOnAnUnknotWhenAsked) {
  const Polyline3 rope = BigonRope();
  const knot::RopeKnotSummary summary = knot::AnalyzeRope(rope);
  ASSERT_EQ(summary.knot, "unknot");
  CandidateOptions options = Options();
  options.reidemeister_first_on_unknot = true;
  const std::vector<Action> actions = CandidateActions(rope, summary, {}, options);
  bool deletion_seen = false;
  int reidemeister = 0, deletions = 0;
  for (const Action& a : actions) {
    if (!a.feasible) break;
    if (a.type == MoveType::kNodeDeletion) {
      deletion_seen = true;
      ++deletions;
      EXPECT_EQ(a.rank_class, 2);
    } else {
      EXPECT_FALSE(deletion_seen) << "a Reidemeister move after a node deletion";
      ++reidemeister;
    }
  }
  EXPECT_GT(reidemeister, 0);
  EXPECT_GT(deletions, 0);
  options.reidemeister_first_on_unknot = false;
  for (const Action& a : CandidateActions(rope, summary, {}, options))
    if (a.type == MoveType::kNodeDeletion && !a.loop_over_end) {
      EXPECT_EQ(a.rank_class, 1);
    }
}

TEST(CandidateActions, BigonGetsReidemeisterIIMovesOfEitherStrand) {
  const Polyline3 rope = BigonRope();
  const knot::RopeKnotSummary summary = knot::AnalyzeRope(rope);
  ASSERT_EQ(summary.crossings.size(), 2u);
  const std::vector<Action> actions = CandidateActions(rope, summary, {}, Options());
  bool over_moved = false, under_moved = false;
  for (const Action& a : actions) {
    if (a.type != MoveType::kReidemeisterII) continue;
    EXPECT_EQ(a.removes, std::vector<int>({1, 2}));
    // Pick and hold on different strands: one on the dip (high), one on y = 0 (low).
    EXPECT_GT(std::abs(a.pick_W.z() - a.hold_W.z()), 0.5 * (kHigh - kLow));
    over_moved |= a.pick_W.z() > a.hold_W.z();
    under_moved |= a.pick_W.z() < a.hold_W.z();
  }
  EXPECT_TRUE(over_moved);
  EXPECT_TRUE(under_moved);
}

TEST(CandidateActions, BestRIIDropOfTheOverStrandClearsTheUnderStrand) {
  const Polyline3 rope = BigonRope();
  const knot::RopeKnotSummary summary = knot::AnalyzeRope(rope);
  const std::vector<Action> actions = CandidateActions(rope, summary, {}, Options());
  int checked = 0;
  for (const Action& a : actions) {
    if (a.type != MoveType::kReidemeisterII || !a.feasible || a.pick_W.z() < 0.5 * (kLow + kHigh)) continue;
    // The dip's middle goes above the strand along y = 0 (which it crossed twice).
    EXPECT_GT(a.drop_xy_m.y(), 0.02);
    EXPECT_EQ(knot::AnalyzeRope(ApplyRoughly(rope, a)).crossings.size(), 0u);
    ++checked;
  }
  EXPECT_GT(checked, 0);
}

// The under strand of a bigon can only leave from beneath: its moves lift the held over
// strand and carry the picked arc low; the over strand's moves hold the under strand down.
TEST(CandidateActions, UnderStrandOfABigonPassesBeneathTheLiftedOverStrand) {
  const Polyline3 rope = BigonRope();
  const knot::RopeKnotSummary summary = knot::AnalyzeRope(rope);
  const CandidateOptions options = Options();
  int under = 0, over = 0;
  for (const Action& a : CandidateActions(rope, summary, {}, options)) {
    if (a.type != MoveType::kReidemeisterII) continue;
    if (a.pick_W.z() < a.hold_W.z()) {
      ++under;
      EXPECT_EQ(a.hold_lift_m, options.under_pass_hold_lift_m);
      EXPECT_EQ(a.lift_height_m, options.under_pass_height_m);
      EXPECT_DOUBLE_EQ(a.chi[8], options.under_pass_hold_lift_m / 0.1);
      // Its middle (on y = 0, inside the dip's V) goes below the bottom of the dip (y =
      // -6 cm), where the rest of the strand lies outside the V already.
      EXPECT_LT(a.drop_xy_m.y(), -0.06);
    } else {
      ++over;
      EXPECT_EQ(a.hold_lift_m, 0.0);
      EXPECT_EQ(a.chi[8], 0.0);
    }
  }
  EXPECT_GT(under, 0);
  EXPECT_GT(over, 0);
}

TEST(CandidateActions, NodeDeletionsAreAlsoTriedWithTheHeldStrandLifted) {
  const Polyline3 rope = OverhandRope();
  const knot::RopeKnotSummary summary = knot::AnalyzeRope(rope);
  CandidateOptions options = Options();
  int lifted = 0, down = 0;
  for (const Action& a : CandidateActions(rope, summary, {}, options))
    if (a.type == MoveType::kNodeDeletion) (a.hold_lift_m > 0 ? lifted : down)++;
  EXPECT_GT(lifted, 0);
  EXPECT_GT(down, lifted);  // the slack holds far along the rope stay down
  options.node_deletion_hold_lift_m = 0;
  for (const Action& a : CandidateActions(rope, summary, {}, options)) EXPECT_EQ(a.hold_lift_m, 0.0);
}

TEST(CandidateActions, OverhandOffersNodeDeletionsAtBothEnds) {
  const Polyline3 rope = OverhandRope();
  const knot::RopeKnotSummary summary = knot::AnalyzeRope(rope);
  ASSERT_EQ(summary.crossings.size(), 3u);
  ASSERT_FALSE(summary.untangled_paper);
  const std::vector<Action> actions = CandidateActions(rope, summary, {}, Options());
  bool end_a = false, end_b = false;
  for (const Action& a : actions) {
    EXPECT_EQ(a.type, MoveType::kNodeDeletion);  // a trefoil has no RI loop or RII bigon
    end_a |= a.end == 'A' && a.feasible;
    end_b |= a.end == 'B' && a.feasible;
    // The pick is beyond the crossing, away from its end: the end piece slides out.
    const knot::RopeCrossing& c = summary.crossings[a.removes.back() - 1];
    if (a.end == 'A') {
      EXPECT_GT(a.pick_s_m, std::min(c.s_under_m, c.s_over_m));
    }
  }
  EXPECT_TRUE(end_a);
  EXPECT_TRUE(end_b);
  EXPECT_TRUE(actions.front().feasible);
  // One node deletion leaves one crossing with the rope over-then-under: untangled in
  // the paper's sense, so each is a first step of a one-move plan.
  EXPECT_EQ(summary.optimal_moves, 1);
  EXPECT_EQ(actions.front().chi[6], 1.0);
}

// The node deletion the other way round: the end's tip held, the loop it passes through
// (the over strand of its first under-crossing) carried past the tip. Offered at both
// ends of an overhand, feasible however long the end piece, and ordered by it.
TEST(CandidateActions, OverhandOffersTheLoopCarriedOverEitherHeldEnd) {
  const Polyline3 rope = OverhandRope();
  const knot::RopeKnotSummary summary = knot::AnalyzeRope(rope);
  const CandidateOptions options = Options();
  const std::vector<Action> actions = CandidateActions(rope, summary, {}, options);
  ASSERT_FALSE(actions.empty());
  EXPECT_TRUE(actions.front().feasible);
  double length = 0;
  for (std::size_t i = 1; i < rope.size(); ++i) length += (rope[i] - rope[i - 1]).norm();
  std::set<char> ends;
  int last_class = 0;
  for (const Action& a : actions) {
    if (!a.feasible) continue;
    // Feasible candidates come in their order classes: a loop carried over a long end
    // piece first (0), the other moves (1), a loop carried over a short one last (2).
    EXPECT_GE(a.rank_class, last_class);
    last_class = a.rank_class;
    if (!a.loop_over_end) {
      EXPECT_EQ(a.rank_class, 1);
      continue;
    }
    EXPECT_NE(a.rank_class, 1);
    EXPECT_EQ(a.type, MoveType::kNodeDeletion);
    ends.insert(a.end);
    // The picked point is an over strand, close to its crossing.
    double nearest_over = 1e9;
    for (const knot::RopeCrossing& c : summary.crossings) nearest_over = std::min(nearest_over, std::abs(a.pick_s_m - c.s_over_m));
    EXPECT_LE(nearest_over, options.crossing_clearance_diameters * kDiameter + 1e-9);
    // The held point is the tip; the drop lies past it, and the grippers only come closer.
    const double tip_s = a.end == 'A' ? 0.0 : length;
    EXPECT_NEAR(a.hold_s_m, tip_s, 2 * kDiameter);
    const Vec2 hold_xy = a.hold_W.head<2>();
    EXPECT_LT((a.drop_xy_m - hold_xy).norm(), (a.pick_W.head<2>() - hold_xy).norm());
    const Vec2 tip_xy = rope[a.end == 'A' ? 0 : rope.size() - 1].head<2>();
    EXPECT_GT((a.drop_xy_m - a.pick_W.head<2>()).norm(), (tip_xy - a.pick_W.head<2>()).norm() * 0.8);
  }
  EXPECT_EQ(ends, (std::set<char>{'A', 'B'}));
  // With every end piece long enough (this rope's are shorter than their loops), the
  // first feasible candidates are the loops carried straight along the chord (both sides
  // of the over strand, both carry lengths), then the rotated ones.
  CandidateOptions first = options;
  first.loop_over_end_first_ratio = 0;
  first.loop_over_end_first_knots = {summary.knot};  // this one may be the mirror image
  const std::vector<Action> firsts = CandidateActions(rope, summary, {}, first);
  ASSERT_EQ(firsts.front().rank_class, 0);
  std::size_t straight = 0;
  while (straight < firsts.size() && firsts[straight].rank_class == 0 && firsts[straight].drop_rotation_rad == 0) {
    EXPECT_TRUE(firsts[straight].loop_over_end);
    ++straight;
  }
  EXPECT_GE(straight, 2u);
  std::size_t rotated = 0;
  for (std::size_t i = straight; i < firsts.size() && firsts[i].rank_class == 0; ++i, ++rotated)
    EXPECT_NE(firsts[i].drop_rotation_rad, 0.0);
  EXPECT_GE(rotated, 2u);
  first.loop_over_end_straight_first = false;  // without the rule, best Γ first within the class
  const std::vector<Action> by_score = CandidateActions(rope, summary, {}, first);
  for (std::size_t i = 1; i < by_score.size() && by_score[i].rank_class == 0; ++i)
    EXPECT_GE(by_score[i - 1].score, by_score[i].score);

  CandidateOptions off = options;
  off.loop_over_end = false;
  for (const Action& a : CandidateActions(rope, summary, {}, off)) EXPECT_FALSE(a.loop_over_end);
  // Carried along the end piece instead of its chord, the carry has waypoints on it.
  CandidateOptions follow = options;
  follow.loop_over_end_follow_end = true;
  bool with_via = false;
  for (const Action& a : CandidateActions(rope, summary, {}, follow))
    if (a.loop_over_end && a.feasible) {
      with_via = true;
      ASSERT_FALSE(a.via_xy_m.empty());
      for (const Vec2& v : a.via_xy_m) {
        double nearest = 1e9;
        for (std::size_t i = 1; i < rope.size(); ++i) {
          const Vec2 p = rope[i - 1].head<2>(), q = rope[i].head<2>();
          const double t = std::clamp((v - p).dot(q - p) / std::max((q - p).squaredNorm(), 1e-12), 0.0, 1.0);
          nearest = std::min(nearest, (p + t * (q - p) - v).norm());
        }
        EXPECT_LT(nearest, kDiameter);
      }
    }
  EXPECT_TRUE(with_via);
}

// The simulator's diagram of knot configuration `id` (seed `seed`) and its knot analysis.
std::pair<Polyline3, knot::RopeKnotSummary> ConfigurationRope(int id, std::uint64_t seed) {
  sim::DiagramOptions diagram;
  diagram.seed = seed;
  diagram.rope_diameter_m = kDiameter;
  Polyline3 rope = sim::ConfigurationCurve(id, diagram);
  knot::RopeKnotSummary summary = knot::AnalyzeRope(rope);
  return {std::move(rope), std::move(summary)};
}

// On a rope of two knots each end threads the knot nearest it. With the factor rule on
// (CandidateOptions::loop_over_end_first_factors, off by default), the loop carried over
// an end comes first at an end whose node deletion takes a trefoil factor off (the rope's
// knot type loses that factor), whatever the end piece's length, and not at an end whose
// deletion takes a figure-eight off. The ropes are the simulator's diagrams of
// configurations 8-10 (granny, square, overhand then figure-eight) over a few seeds.
TEST(CandidateActions, TwoKnotRopesCarryTheLoopOverTheEndOfTheirTrefoil) {
  for (int id : {8, 9, 10}) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      const auto [rope, summary] = ConfigurationRope(id, seed);
      SCOPED_TRACE("configuration " + std::to_string(id) + ", seed " + std::to_string(seed) + ": " + summary.knot);
      ASSERT_NE(summary.knot.find('#'), std::string::npos);
      const knot::GaussCode code = knot::LabelledGaussCode(summary);
      knot::PlanOptions no_plan;
      no_plan.max_states = 1;
      // What each end's node deletion leaves.
      std::map<char, std::string> left;
      CandidateOptions on = Options();
      on.loop_over_end_first_factors = {"3_1"};
      for (const Action& a : CandidateActions(rope, summary, {}, on)) {
        if (a.type != MoveType::kNodeDeletion || left.count(a.end)) continue;
        std::vector<int> ids;
        for (int label : a.removes) ids.push_back(label - 1);
        left[a.end] = knot::AnalyzeOpenRope(knot::RemoveCrossings(code, ids), no_plan).closure_a.knot;
      }
      ASSERT_EQ(left.size(), 2u);
      const std::vector<Action> actions = CandidateActions(rope, summary, {}, on);
      ASSERT_TRUE(actions.front().feasible);
      for (const Action& a : actions) {
        if (!a.feasible || !a.loop_over_end) continue;
        // A trefoil's end leaves the other factor: 3_1 (or its mirror) for 8 and 9, 4_1 for 10.
        const bool trefoil_end = id == 10 ? left[a.end] == "4_1" : left[a.end].rfind("3_1", 0) == 0;
        EXPECT_EQ(a.rank_class, trefoil_end ? 0 : 2) << "end " << a.end << " leaves " << left[a.end];
      }
      EXPECT_TRUE(actions.front().loop_over_end);
      EXPECT_EQ(actions.front().rank_class, 0);
      // Without the factor rule (the default) the loop over the end comes last on these ropes.
      for (const Action& a : CandidateActions(rope, summary, {}, Options())) {
        if (a.loop_over_end && a.feasible && a.end == actions.front().end) {
          EXPECT_NE(a.rank_class, 0);
        }
      }
    }
  }
}

// On a rope of two knots, CandidateOptions::loop_along_end_piece (off by default) adds
// the loop carried over each held tip along the end piece's own path: waypoints on the end
// piece from its first under-crossing to the tip, the drop out of the tip, the pick on that
// crossing's over strand, offered before every other feasible candidate. Never on an
// overhand, and nothing of the kind with the option off.
TEST(CandidateActions, TwoKnotRopesCarryTheLoopAlongTheEndPiece) {
  auto distance_to_piece = [](const Polyline3& rope, const Vec2& v, double s_lo, double s_hi) {
    double nearest = 1e9, s = 0;
    for (std::size_t i = 1; i < rope.size(); ++i) {
      const double step = (rope[i] - rope[i - 1]).norm();
      if (s + step >= s_lo - 1e-9 && s <= s_hi + 1e-9) {
        const Vec2 p = rope[i - 1].head<2>(), q = rope[i].head<2>();
        const double t = std::clamp((v - p).dot(q - p) / std::max((q - p).squaredNorm(), 1e-12), 0.0, 1.0);
        nearest = std::min(nearest, (p + t * (q - p) - v).norm());
      }
      s += step;
    }
    return nearest;
  };
  CandidateOptions on = Options();
  on.loop_along_end_piece = true;
  for (int id : {8, 9, 10}) {
    for (std::uint64_t seed : {1u, 2u}) {
      const auto [rope, summary] = ConfigurationRope(id, seed);
      SCOPED_TRACE("configuration " + std::to_string(id) + ", seed " + std::to_string(seed) + ": " + summary.knot);
      const double length = PolylineLength(rope);
      for (const Action& a : CandidateActions(rope, summary, {}, Options()))
        EXPECT_NE(MoveFamily(a).rfind("loop_along_", 0), 0u) << MoveFamily(a);
      const std::vector<Action> actions = CandidateActions(rope, summary, {}, on);
      std::set<char> ends;
      for (const Action& a : actions) {
        if (MoveFamily(a).rfind("loop_along_", 0) != 0) continue;
        ends.insert(a.end);
        EXPECT_EQ(MoveFamily(a), std::string("loop_along_") + a.end);
        EXPECT_TRUE(a.loop_over_end);
        EXPECT_EQ(a.rank_class, 0);
        // The end's first under-crossing, and its end piece (tip to that crossing).
        const knot::RopeCrossing* under = nullptr;
        for (const knot::RopeCrossing& c : summary.crossings)
          if (!under || (a.end == 'A' ? c.s_under_m < under->s_under_m : c.s_under_m > under->s_under_m))
            under = &c;
        const double tip_s = a.end == 'A' ? 0.0 : length;
        EXPECT_NEAR(std::abs(a.pick_s_m - under->s_over_m), on.crossing_clearance_diameters * kDiameter, 1e-9);
        EXPECT_NEAR(a.hold_s_m, tip_s + (a.end == 'A' ? 1 : -1) * on.loop_over_end_hold_diameters * kDiameter, 1e-9);
        // Every waypoint on the end piece, the first by the crossing, the last the tip.
        ASSERT_GE(a.via_xy_m.size(), 2u);
        const double lo = std::min(tip_s, under->s_under_m), hi = std::max(tip_s, under->s_under_m);
        for (const Vec2& v : a.via_xy_m) EXPECT_LT(distance_to_piece(rope, v, lo, hi), 0.5 * kDiameter);
        EXPECT_LT((a.via_xy_m.front() - under->p_xy_m).norm(), on.crossing_clearance_diameters * kDiameter + 1e-3);
        const Vec2 tip_xy = rope[a.end == 'A' ? 0 : rope.size() - 1].head<2>();
        EXPECT_LT((a.via_xy_m.back() - tip_xy).norm(), 1e-9);
        // The drop: out of the tip, one or two margins beyond it.
        const double out = (a.drop_xy_m - tip_xy).norm();
        EXPECT_TRUE(std::abs(out - on.loop_over_end_margin_m) < 1e-9 || std::abs(out - 2 * on.loop_over_end_margin_m) < 1e-9)
            << out;
      }
      EXPECT_EQ(ends, (std::set<char>{'A', 'B'}));
      // Offered first whenever one of them is feasible.
      const bool any_feasible = std::any_of(actions.begin(), actions.end(), [](const Action& a) {
        return a.feasible && MoveFamily(a).rfind("loop_along_", 0) == 0;
      });
      if (any_feasible) {
        EXPECT_EQ(MoveFamily(actions.front()).rfind("loop_along_", 0), 0u);
      }
    }
  }
  // Not on an overhand (a single knot), unless its knot type is listed.
  const Polyline3 overhand = OverhandRope();
  const knot::RopeKnotSummary summary = knot::AnalyzeRope(overhand);
  for (const Action& a : CandidateActions(overhand, summary, {}, on)) EXPECT_TRUE(a.via_xy_m.empty());
  CandidateOptions listed = on;
  listed.loop_along_end_piece_knots = {summary.knot};
  int along = 0;
  for (const Action& a : CandidateActions(overhand, summary, {}, listed)) along += !a.via_xy_m.empty();
  EXPECT_GT(along, 0);
}

// With loop_along_end_piece_min_curl the loop carried along the end piece is also offered
// on a single knot, at an end whose end piece curls back (at least that many times its
// chord): a loop of rope from the knot back to a tip lying by it (the trefoil left after a
// factor came off a granny, dev seed 831: 0.77 m of end piece, its chord 3 cm). Not on the
// end pieces of the diagrams of configurations 1-6 (their long end pieces double back, up
// to 3.6 times their chord).
TEST(CandidateActions, CurledEndPieceGetsTheLoopCarriedAlongIt) {
  CandidateOptions on = Options();
  on.loop_along_end_piece = true;
  on.loop_along_end_piece_min_curl = 5.0;  // the diagrams' end pieces curl up to 3.6 times their chord
  for (int id = 1; id <= 6; ++id)
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      const auto [rope, summary] = ConfigurationRope(id, seed);
      for (const Action& a : CandidateActions(rope, summary, {}, on))
        EXPECT_TRUE(a.via_xy_m.empty()) << "configuration " << id << ", seed " << seed << ": " << MoveFamily(a);
    }
  // An overhand whose end B piece leaves the knot, runs out 45 cm and comes back beside
  // itself to end 5 cm from where it left.
  Polyline3 rope = OverhandRope();
  rope.pop_back();
  const Vec3 from = rope.back();
  const Vec3 out = Vec3(0.866, 0.5, 0);
  const Vec3 side = Vec3(-0.5, 0.866, 0);
  LineTo(&rope, from + 0.45 * out, 60);
  LineTo(&rope, from + 0.45 * out + 0.05 * side);
  LineTo(&rope, from + 0.05 * side, 60);
  const knot::RopeKnotSummary summary = knot::AnalyzeRope(rope);
  ASSERT_EQ(summary.crossings.size(), 3u);
  std::set<char> ends;
  for (const Action& a : CandidateActions(rope, summary, {}, on))
    if (!a.via_xy_m.empty()) {
      ends.insert(a.end);
      EXPECT_EQ(a.rank_class, 0);
    }
  EXPECT_EQ(ends, std::set<char>{'B'});
  on.loop_along_end_piece_min_curl = 0;
  for (const Action& a : CandidateActions(rope, summary, {}, on)) EXPECT_TRUE(a.via_xy_m.empty());
  on.loop_along_end_piece_min_curl = -1;
  EXPECT_THROW(Validate(on), Error);
}

// The factor rule can be kept to short end pieces (loop_over_end_first_factor_max_ratio):
// then a loop carried over an end comes first only where that end piece is at most the
// given share of the loop it passes through (one-move trials: over the long end piece of a
// two-knot rope the loop never took a factor off).
TEST(CandidateActions, FactorRuleKeptToShortEndPieces) {
  int first_bounded = 0, first_unbounded = 0;
  for (int id : {8, 9, 10}) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      const auto [rope, summary] = ConfigurationRope(id, seed);
      SCOPED_TRACE("configuration " + std::to_string(id) + ", seed " + std::to_string(seed));
      const double length = PolylineLength(rope);
      // Each end's first under-crossing: its end piece over its loop.
      std::map<char, double> ratio;
      const knot::RopeCrossing* a = nullptr;
      const knot::RopeCrossing* b = nullptr;
      for (const knot::RopeCrossing& c : summary.crossings) {
        if (!a || c.s_under_m < a->s_under_m) a = &c;
        if (!b || c.s_under_m > b->s_under_m) b = &c;
      }
      ratio['A'] = a->s_under_m / std::abs(a->s_over_m - a->s_under_m);
      ratio['B'] = (length - b->s_under_m) / std::abs(b->s_over_m - b->s_under_m);
      CandidateOptions on = Options();
      on.loop_over_end_first_factors = {"3_1", "4_1"};
      for (const Action& x : CandidateActions(rope, summary, {}, on))
        first_unbounded += x.feasible && x.rank_class == 0;
      on.loop_over_end_first_factor_max_ratio = 0.8;
      for (const Action& x : CandidateActions(rope, summary, {}, on)) {
        if (!x.feasible || x.rank_class != 0) continue;
        ++first_bounded;
        EXPECT_TRUE(x.loop_over_end);
        EXPECT_LE(ratio[x.end], 0.8 + 1e-9) << "end " << x.end;
      }
    }
  }
  EXPECT_GT(first_bounded, 0);
  EXPECT_LT(first_bounded, first_unbounded);
  CandidateOptions bad = Options();
  bad.loop_over_end_first_factor_max_ratio = -1;
  EXPECT_THROW(Validate(bad), Error);
}

// When no full pull fits (here a workspace shrunk around the knot), shorter node-deletion
// pulls are offered: in the pull's direction, drawing part of the end piece out.
TEST(CandidateActions, PartialPullsWhenNoFullPullFits) {
  const Polyline3 rope = OverhandRope();
  const knot::RopeKnotSummary summary = knot::AnalyzeRope(rope);
  Vec2 centre = Vec2::Zero();
  for (const knot::RopeCrossing& c : summary.crossings) centre += c.p_xy_m / 3.0;
  bool found = false;
  for (double half = 0.4; half > 0.02 && !found; half *= 0.9) {
    CandidateOptions options = Options();
    options.workspace_min_m = centre.array() - half;
    options.workspace_max_m = centre.array() + half;
    options.partial_pull_scales = {};
    options.loop_over_end = false;  // about the pulls only
    const std::vector<Action> full = CandidateActions(rope, summary, {}, options);
    ASSERT_FALSE(full.empty());
    if (full.front().feasible) continue;  // some full pull still fits
    options.partial_pull_scales = {0.4, 0.6};
    const std::vector<Action> partial = CandidateActions(rope, summary, {}, options);
    if (!partial.front().feasible) break;  // the box is too small even for those
    found = true;
    EXPECT_GT(partial.size(), full.size());
    EXPECT_EQ(partial.front().type, MoveType::kNodeDeletion);
    // The partial pull goes the same way as one of the full pulls of that site, shorter.
    double shortest_full = 1e9;
    for (const Action& a : full)
      if (a.end == partial.front().end) shortest_full = std::min(shortest_full, (a.drop_xy_m - a.pick_W.head<2>()).norm());
    EXPECT_LT((partial.front().drop_xy_m - partial.front().pick_W.head<2>()).norm(), shortest_full);
  }
  EXPECT_TRUE(found) << "no workspace left the full pulls out and a partial one in";
}

TEST(CandidateActions, NoCrossingNoAction) {
  Polyline3 rope = {{-0.2, 0, kLow}};
  LineTo(&rope, {0.2, 0.05, kLow});
  EXPECT_TRUE(CandidateActions(rope, knot::AnalyzeRope(rope), {}, Options()).empty());
}

TEST(CandidateActions, RandomRopesGiveSortedFeasibleActionsThatRespectTheLimits) {
  // Random walks with random heights: whatever the tangle, every feasible action keeps
  // its drop in the workspace and the grippers no farther apart than the rope allows.
  std::mt19937 rng(424242);
  std::uniform_real_distribution<double> turn(-0.9, 0.9), height(kLow, kHigh);
  CandidateOptions options = Options();
  options.thread_back = true;
  int with_actions = 0, with_crossings = 0;
  for (int trial = 0; trial < 40; ++trial) {
    Polyline3 rope = {{-0.1, 0, kLow}};
    double heading = 0;
    for (int i = 0; i < 60; ++i) {
      heading += turn(rng);
      const Vec3 step(0.012 * std::cos(heading), 0.012 * std::sin(heading), 0);
      rope.push_back(rope.back() + step);
      rope.back().z() = height(rng);
    }
    const knot::RopeKnotSummary summary = knot::AnalyzeRope(rope);
    const std::vector<Action> actions = CandidateActions(rope, summary, {}, options);
    with_actions += !actions.empty();
    with_crossings += !summary.crossings.empty();
    for (std::size_t i = 0; i < actions.size(); ++i) {
      const Action& a = actions[i];
      ASSERT_TRUE(std::isfinite(a.score));
      // Within an order class best Γ first; in the first class the loops carried straight
      // (CandidateOptions::loop_over_end_straight_first) before the rotated ones.
      // The ends threaded back before them, the shorter end piece first.
      auto straight = [](const Action& x) { return x.rank_class == 0 && x.loop_over_end && x.drop_rotation_rad == 0; };
      auto threaded = [](const Action& x) { return x.rank_class == 0 && x.thread_back; };
      auto piece = [](const Action& x) { return x.moved_end_s_m - x.moved_begin_s_m; };
      if (i > 0 && actions[i - 1].feasible == a.feasible &&
          (!a.feasible || (actions[i - 1].rank_class == a.rank_class && straight(actions[i - 1]) == straight(a) &&
                           threaded(actions[i - 1]) == threaded(a) && (!threaded(a) || piece(actions[i - 1]) == piece(a))))) {
        EXPECT_GE(actions[i - 1].score, a.score);
      }
      if (i > 0 && a.feasible && actions[i - 1].rank_class == a.rank_class) {
        EXPECT_TRUE(threaded(actions[i - 1]) || !threaded(a));
        if (threaded(a) && threaded(actions[i - 1])) {
          EXPECT_LE(piece(actions[i - 1]), piece(a));
        }
        if (!threaded(a) && !threaded(actions[i - 1])) {
          EXPECT_TRUE(straight(actions[i - 1]) || !straight(a));
        }
      }
      if (i > 0) {
        EXPECT_TRUE(actions[i - 1].feasible || !a.feasible);
      }
      if (!a.feasible) continue;
      EXPECT_TRUE((a.drop_xy_m.array() >= options.workspace_min_m.array()).all());
      EXPECT_TRUE((a.drop_xy_m.array() <= options.workspace_max_m.array()).all());
      EXPECT_LE((a.drop_xy_m - a.hold_W.head<2>()).norm(),
                options.max_stretch * std::abs(a.pick_s_m - a.hold_s_m) + 1e-12);
      EXPECT_FALSE(a.removes.empty());
      EXPECT_GE(a.chi[0], 0.05);
    }
  }
  // Every rope with a crossing can be worked on: each crossing has an under passage, so
  // a node deletion is always among the candidates.
  EXPECT_EQ(with_actions, with_crossings);
  EXPECT_GE(with_crossings, 5);
}

// CandidateOptions::thread_back (on by default) adds, at each end with an under-crossing,
// the end threaded back beneath its lifted loop: the tip picked, the over strand of the
// end's first under-crossing held lifted on either side of it, the carry low, through the
// crossing along the end piece's direction there and on into the knot; it removes what
// the pull at that end removes, and comes first. Nothing of the kind with the option off.
TEST(CandidateActions, ThreadBackCarriesTheTipBeneathTheLiftedLoop) {
  CandidateOptions on = Options();
  on.thread_back = CandidateOptions().thread_back;  // on by default
  ASSERT_TRUE(on.thread_back);
  on.thread_back_follow_end = false;  // straight to the crossing (ThreadBackFollows... below)
  const CandidateOptions off = Options();
  for (int id : {1, 2, 8}) {
    const auto [rope, summary] = ConfigurationRope(id, 3);
    SCOPED_TRACE("configuration " + std::to_string(id) + ": " + summary.knot);
    const double length = PolylineLength(rope);
    for (const Action& a : CandidateActions(rope, summary, {}, off)) EXPECT_FALSE(a.thread_back);
    const std::vector<Action> actions = CandidateActions(rope, summary, {}, on);
    std::map<char, std::vector<int>> pull_removes;
    for (const Action& a : actions)
      if (MoveFamily(a) == std::string("pull_") + a.end) pull_removes[a.end] = a.removes;
    std::set<char> ends;
    for (const Action& a : actions) {
      if (!a.thread_back) continue;
      ends.insert(a.end);
      EXPECT_EQ(MoveFamily(a), std::string("thread_back_") + a.end);
      EXPECT_FALSE(a.loop_over_end);
      EXPECT_EQ(a.removes, pull_removes[a.end]);
      const double sign = a.end == 'A' ? 1 : -1;
      const double tip_s = a.end == 'A' ? 0.0 : length;
      EXPECT_NEAR(a.pick_s_m, tip_s + sign * on.loop_over_end_hold_diameters * kDiameter, 1e-9);
      // The end's first under-crossing: its over strand is held, lifted.
      const knot::RopeCrossing* under = nullptr;
      for (const knot::RopeCrossing& c : summary.crossings)
        if (!under || sign * c.s_under_m < sign * under->s_under_m) under = &c;
      EXPECT_NEAR(std::abs(a.hold_s_m - under->s_over_m), on.crossing_clearance_diameters * kDiameter, 1e-9);
      EXPECT_GT(a.hold_lift_m, 0.05);
      EXPECT_LT(a.lift_height_m, 0.5 * a.hold_lift_m);
      // Through the crossing, along the end piece's direction there, and on.
      ASSERT_EQ(a.via_xy_m.size(), 2u);
      const Vec2 through = (a.via_xy_m[1] - a.via_xy_m[0]).normalized();
      // ... the way the rope runs from the end piece into the knot there.
      const Vec2 into = PointAtArcLength(rope, under->s_under_m + sign * kDiameter).head<2>() -
                        PointAtArcLength(rope, under->s_under_m - sign * kDiameter).head<2>();
      EXPECT_GT(through.dot(into.normalized()), 0.8);
      EXPECT_NEAR(((a.via_xy_m[0] + a.via_xy_m[1]) / 2 - under->p_xy_m).norm(), 0.0, 1e-9);
      EXPECT_GT((a.drop_xy_m - a.via_xy_m[1]).normalized().dot(through), std::cos(0.61));
    }
    // Not at configuration 2's end A: the loop it passes through is its own twist loop,
    // part of the end piece that would be dragged.
    EXPECT_EQ(ends, (id == 2 ? std::set<char>{'B'} : std::set<char>{'A', 'B'}));
    // Offered first, at the end with the shorter end piece when one of its is feasible.
    std::map<char, double> end_piece;
    for (const Action& a : actions)
      if (a.thread_back) end_piece[a.end] = a.moved_end_s_m - a.moved_begin_s_m;
    ASSERT_TRUE(end_piece.count('B'));
    const char shorter = end_piece.count('A') && end_piece['A'] < end_piece['B'] ? 'A' : 'B';
    auto feasible_at = [&](char end) {
      return std::any_of(actions.begin(), actions.end(),
                         [&](const Action& a) { return a.feasible && a.thread_back && a.end == end; });
    };
    if (id != 2) {
      ASSERT_TRUE(feasible_at(shorter)) << "shorter end " << shorter;
    }
    if (feasible_at('A') || feasible_at('B')) {
      EXPECT_TRUE(actions.front().thread_back);
      EXPECT_EQ(actions.front().end, feasible_at(shorter) ? shorter : (shorter == 'A' ? 'B' : 'A'));
    }
    CandidateOptions not_first = on;
    not_first.thread_back_first = false;
    for (const Action& a : CandidateActions(rope, summary, {}, not_first)) {
      if (a.thread_back) {
        EXPECT_EQ(a.rank_class, 1);
      }
    }
  }
}

// How many segments of `rope` outside the arc-length interval [b, e] the segment pq
// crosses (parametric intersection, strictly inside both segments).
int CrossingsOfSegment(const Polyline3& rope, const Vec2& p, const Vec2& q, double b, double e) {
  int count = 0;
  double s = 0;
  for (std::size_t i = 0; i + 1 < rope.size(); ++i) {
    const double s_next = s + (rope[i + 1] - rope[i]).norm();
    const bool inside = s_next > b && s < e;
    s = s_next;
    if (inside) continue;
    const Vec2 a = rope[i].head<2>(), r = rope[i + 1].head<2>() - a, d = q - p;
    const double denom = d.x() * r.y() - d.y() * r.x();
    if (denom == 0) continue;
    const Vec2 ap = a - p;
    const double t = (ap.x() * r.y() - ap.y() * r.x()) / denom;  // along pq
    const double u = (ap.x() * d.y() - ap.y() * d.x()) / denom;  // along the rope segment
    if (t > 0 && t < 1 && u > 0 && u < 1) ++count;
  }
  return count;
}

// With CandidateOptions::thread_back_chi5_laid, χ5 of the end threaded back counts the rope
// the carry crosses from its last waypoint to the drop (where the end piece is laid), not
// the straight pick-drop line; every other candidate keeps its features.
TEST(CandidateActions, ThreadBackLaidChi5CountsTheRopeTheEndIsLaidAcross) {
  CandidateOptions off = Options();
  off.thread_back = true;
  ASSERT_FALSE(off.thread_back_chi5_laid);  // off by default
  CandidateOptions on = off;
  on.thread_back_chi5_laid = true;
  int thread_backs = 0, changed = 0;
  for (int id : {1, 3, 8, 9, 10}) {
    const auto [rope, summary] = ConfigurationRope(id, 5);
    SCOPED_TRACE("configuration " + std::to_string(id));
    // The same candidates either way, told apart by where they go.
    auto key = [](const Action& a) {
      std::ostringstream k;
      k << std::setprecision(17) << MoveFamily(a) << ' ' << a.pick_s_m << ' ' << a.hold_s_m << ' ' << a.hold_lift_m << ' '
        << a.drop_xy_m.x() << ' ' << a.drop_xy_m.y();
      return k.str();
    };
    std::map<std::string, Action> before;
    for (const Action& a : CandidateActions(rope, summary, {}, off)) before.emplace(key(a), a);
    const std::vector<Action> after = CandidateActions(rope, summary, {}, on);
    ASSERT_EQ(after.size(), before.size());
    for (const Action& a : after) {
      ASSERT_TRUE(before.count(key(a))) << key(a);
      const Action& b = before.at(key(a));
      if (!a.thread_back) {
        EXPECT_EQ(a.chi, b.chi) << key(a);
        continue;
      }
      ++thread_backs;
      ASSERT_FALSE(a.via_xy_m.empty());
      EXPECT_EQ(a.chi[4], CrossingsOfSegment(rope, a.via_xy_m.back(), a.drop_xy_m, a.moved_begin_s_m,
                                             a.moved_end_s_m))
          << key(a);
      EXPECT_EQ(b.chi[4], CrossingsOfSegment(rope, b.pick_W.head<2>(), b.drop_xy_m, b.moved_begin_s_m,
                                             b.moved_end_s_m))
          << key(a);
      changed += a.chi[4] != b.chi[4];
      for (int i = 0; i < kNumActionFeatures; ++i) {
        if (i != 4) {
          EXPECT_EQ(a.chi[i], b.chi[i]) << "chi" << i + 1 << " of " << key(a);
        }
      }
    }
  }
  EXPECT_GT(thread_backs, 0);
  EXPECT_GT(changed, 0) << "no thread-back whose laid path crosses other rope than its straight line";
}

// With CandidateOptions::thread_back_follow_end the tip threaded back is carried along its
// own end piece to the crossing where the straight way there would cross the rope and the
// end piece crosses nothing before it: the square's end B, whose first crossing is under and
// whose end piece curls around the knot, and the same end piece as end A of the square read
// the other way; its path there then crosses no rope. Never the granny's end B, whose end
// piece passes over a crossing first. With the option off, and everywhere else, straight
// there; nothing else about the move changes.
TEST(CandidateActions, ThreadBackFollowsAnEndPieceThatCurlsAroundTheKnot) {
  CandidateOptions on = Options();
  on.thread_back = true;
  ASSERT_TRUE(on.thread_back_follow_end);  // on by default
  CandidateOptions off = on;
  off.thread_back_follow_end = false;
  const double spacing = on.loop_over_end_via_spacing_m;
  // (configuration, seed, read from end B to end A) -> the ends whose moves followed / went straight.
  std::map<std::tuple<int, int, bool>, std::pair<std::set<char>, std::set<char>>> seen;
  for (int id : {1, 8, 9, 10}) {
    for (int seed : {1, 2, 3}) {
      for (bool reversed : {false, true}) {
        if (reversed && id != 9) continue;
        auto [rope, summary] = ConfigurationRope(id, static_cast<std::uint64_t>(seed));
        if (reversed) {
          std::reverse(rope.begin(), rope.end());
          summary = knot::AnalyzeRope(rope);
        }
        SCOPED_TRACE("configuration " + std::to_string(id) + ", seed " + std::to_string(seed) +
                     (reversed ? ", reversed" : ""));
        const std::vector<Action> straight = CandidateActions(rope, summary, {}, off);
        const std::vector<Action> actions = CandidateActions(rope, summary, {}, on);
        ASSERT_EQ(actions.size(), straight.size());
        for (std::size_t k = 0; k < actions.size(); ++k) {
          const Action& a = actions[k];
          const Action& b = straight[k];
          ASSERT_EQ(MoveFamily(a), MoveFamily(b));
          EXPECT_EQ(a.pick_s_m, b.pick_s_m);
          EXPECT_EQ(a.hold_s_m, b.hold_s_m);
          EXPECT_EQ(a.drop_xy_m, b.drop_xy_m);
          EXPECT_EQ(a.chi, b.chi);
          EXPECT_EQ(a.feasible, b.feasible);
          if (!a.thread_back) {
            EXPECT_EQ(a.via_xy_m, b.via_xy_m);
            continue;
          }
          ASSERT_EQ(b.via_xy_m.size(), 2u);
          ASSERT_GE(a.via_xy_m.size(), 2u);
          // Through the crossing as before.
          EXPECT_EQ(a.via_xy_m[a.via_xy_m.size() - 2], b.via_xy_m[0]);
          EXPECT_EQ(a.via_xy_m.back(), b.via_xy_m[1]);
          const bool followed = a.via_xy_m.size() > 2;
          auto& [followed_ends, straight_ends] = seen[{id, seed, reversed}];
          (followed ? followed_ends : straight_ends).insert(a.end);
          if (!followed) continue;
          // The end piece, from the tip to the crossing: the rope the carry drags.
          const double lo = a.moved_begin_s_m, hi = a.moved_end_s_m;
          // The straight way to the carry's start, and the way taken: pick, waypoints, start.
          std::vector<Vec2> path = {a.pick_W.head<2>()};
          path.insert(path.end(), a.via_xy_m.begin(), a.via_xy_m.end() - 1);
          int path_crossings = 0;
          for (std::size_t w = 0; w + 1 < path.size(); ++w)
            path_crossings += CrossingsOfSegment(rope, path[w], path[w + 1], lo, hi);
          EXPECT_GT(CrossingsOfSegment(rope, a.pick_W.head<2>(), b.via_xy_m[0], lo, hi), 0)
              << "followed where the straight way crosses no rope";
          EXPECT_EQ(path_crossings, 0) << "the way along the end piece crosses the rope";
          // The waypoints lie on the end piece as planned, every `spacing` from the pick on,
          // up to within a spacing and a half (and a diameter) of the carry's start.
          const double sign = a.end == 'A' ? 1.0 : -1.0;
          for (std::size_t w = 0; w + 2 < a.via_xy_m.size(); ++w) {
            const Vec2 on_rope =
                PointAtArcLength(rope, a.pick_s_m + sign * spacing * static_cast<double>(w + 1)).head<2>();
            EXPECT_LT((a.via_xy_m[w] - on_rope).norm(), 1e-9) << "waypoint " << w;
          }
          EXPECT_LT((a.via_xy_m[a.via_xy_m.size() - 3] - b.via_xy_m[0]).norm(), 1.5 * spacing + kDiameter);
        }
      }
    }
  }
  for (int seed : {1, 2, 3}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const auto& square = seen[std::make_tuple(9, seed, false)];
    const auto& square_reversed = seen[std::make_tuple(9, seed, true)];
    const auto& granny = seen[std::make_tuple(8, seed, false)];
    EXPECT_EQ(square.first.count('B'), 1u) << "the square's end B";
    EXPECT_EQ(square_reversed.first.count('A'), 1u) << "the square read the other way, its end A";
    EXPECT_EQ(granny.first.count('B'), 0u) << "the granny's end B";
    EXPECT_EQ(granny.second.count('B'), 1u) << "the granny's end B offers no thread-back";
  }
}

// With CandidateOptions::thread_back_sized_carry the end threaded back is carried past the
// crossing only as far as its end piece reaches (the rope behind the pick and the 3 d
// before the carry's start left out; at least 3 d), times the scale; without, its whole
// length, 4.5 d farther than the end piece reaches at scale 1.
TEST(CandidateActions, ThreadBackSizedCarryGoesAsFarAsTheEndPieceReaches) {
  CandidateOptions sized = Options();
  sized.thread_back = true;
  ASSERT_TRUE(sized.thread_back_sized_carry);  // on by default
  CandidateOptions whole = sized;
  whole.thread_back_sized_carry = false;
  const double pick_behind = sized.loop_over_end_hold_diameters * kDiameter;
  const double clearance = sized.crossing_clearance_diameters * kDiameter;
  std::set<char> ends;
  for (int id : {1, 4, 8, 10}) {
    const auto [rope, summary] = ConfigurationRope(id, 6);
    SCOPED_TRACE("configuration " + std::to_string(id));
    for (const bool is_sized : {false, true}) {
      int seen = 0;
      for (const Action& a : CandidateActions(rope, summary, {}, is_sized ? sized : whole)) {
        if (!a.thread_back) continue;
        ++seen;
        ends.insert(a.end);
        // The rope from the pick to the crossing, and the path the tip takes past it: to the
        // carry's start, 3 d past the crossing, then on to the drop.
        const double end_piece = a.moved_end_s_m - a.moved_begin_s_m;
        const double rope_to_crossing = end_piece - pick_behind;
        const double path_past_crossing = clearance + (a.drop_xy_m - a.via_xy_m.back()).norm();
        const double longest = *std::max_element(sized.thread_back_scales.begin(), sized.thread_back_scales.end());
        if (is_sized) {
          // No farther than the end piece reaches (at scales up to 1), unless the end piece
          // is so short that the carry's floor of 3 d past its start already reaches beyond.
          if (rope_to_crossing > 2 * clearance) {
            EXPECT_LE(path_past_crossing, std::max(longest, 1.0) * rope_to_crossing + 1e-9) << end_piece;
          }
        } else {
          // The whole end piece past the carry's start, at the longest scale.
          EXPECT_LE(path_past_crossing, clearance + longest * end_piece + 1e-9);
        }
        bool at_a_scale = false;
        const double reach = is_sized ? std::max(rope_to_crossing - clearance, clearance) : end_piece;
        for (double scale : sized.thread_back_scales)
          at_a_scale |= std::abs(path_past_crossing - clearance - scale * reach) < 1e-9;
        EXPECT_TRUE(at_a_scale) << "carried " << path_past_crossing << " m past the crossing, end piece "
                                << end_piece << " m";
      }
      EXPECT_GT(seen, 0);
    }
  }
  EXPECT_EQ(ends, (std::set<char>{'A', 'B'}));
}

// An overhand whose end B, led on past its tail, lies across end A's tail on top (as an
// end threaded back lies across the knot): end A's first under-crossing is beneath it, and
// sliding A out from there alone leaves the trefoil. With node_deletion_past_laid_end, A's
// deletions go on past that crossing to A's first under-crossing in the knot, which unties
// it; without it they stop there. End B's deletions are the same either way.
TEST(CandidateActions, NodeDeletionGoesOnPastTheOtherEndLaidOnTop) {
  const Polyline3 rope = OverhandWithEndBAcrossEndA();
  const knot::RopeKnotSummary summary = knot::AnalyzeRope(rope);
  const knot::GaussCode code = knot::LabelledGaussCode(summary);
  ASSERT_EQ(summary.crossings.size(), 4u) << knot::ToString(code);
  ASSERT_FALSE(code.visits.front().over) << knot::ToString(code);  // A starts beneath B's piece
  ASSERT_TRUE(code.visits.back().over) << knot::ToString(code);
  ASSERT_EQ(code.visits.front().crossing, code.visits.back().crossing) << knot::ToString(code);
  const auto untangled_without = [&](const Action& a) {
    std::vector<int> ids;
    for (int label : a.removes) ids.push_back(label - 1);
    return knot::AnalyzeOpenRope(knot::RemoveCrossings(code, ids)).untangled_rigorous == knot::Verdict::kYes;
  };
  CandidateOptions past = Options();
  past.thread_back = true;
  CandidateOptions stop = past;
  ASSERT_FALSE(stop.node_deletion_past_laid_end);  // off by default
  past.node_deletion_past_laid_end = true;
  std::map<bool, std::set<std::vector<int>>> removes_a, removes_b;
  for (bool on : {false, true})
    for (const Action& a : CandidateActions(rope, summary, {}, on ? past : stop)) {
      if (a.type != MoveType::kNodeDeletion) continue;
      SCOPED_TRACE(Describe(a));
      (a.end == 'A' ? removes_a : removes_b)[on].insert(a.removes);
      if (a.end == 'B' || !on) {
        EXPECT_FALSE(a.past_laid_end);
        if (a.end == 'A') {
          EXPECT_FALSE(untangled_without(a));  // B's piece slid off alone
        }
      } else {
        EXPECT_TRUE(a.past_laid_end);
        EXPECT_TRUE(untangled_without(a));
        EXPECT_GT(a.removes.size(), 1u);
        EXPECT_NE(Describe(a).find("past the other end's piece"), std::string::npos);
        EXPECT_TRUE(ActionFromJson(ActionJson(a), "action").past_laid_end);
      }
    }
  EXPECT_EQ(removes_a[false].size(), 1u);
  EXPECT_EQ(removes_a[true].size(), 1u);
  EXPECT_NE(removes_a[false], removes_a[true]);
  EXPECT_EQ(removes_b[false], removes_b[true]);
  EXPECT_FALSE(removes_b[true].empty());
}

TEST(CandidateActions, InvalidOptionsNameTheField) {
  {
    CandidateOptions o = Options();
    o.partial_pull_scales = {1.2};  // not shorter than the full pull
    EXPECT_THROW(Validate(o), Error);
  }
  {
    CandidateOptions o = Options();
    o.loop_over_end_rotations_rad = {};
    EXPECT_THROW(Validate(o), Error);
    o.loop_over_end_rotations_rad = {0.0, 2.0};
    try {
      Validate(o);
      FAIL() << "expected tangled::Error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("loop_over_end_rotations_rad"), std::string::npos) << e.what();
    }
  }
  {
    CandidateOptions o = Options();
    o.thread_back = true;
    o.thread_back_hold_lifts_m = {0.3};  // higher than a gripper lifts
    try {
      Validate(o);
      FAIL() << "expected tangled::Error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("thread_back_hold_lifts_m"), std::string::npos) << e.what();
    }
  }
  CandidateOptions options = Options();
  options.max_stretch = 1.5;
  const Polyline3 rope = CurlRope();
  try {
    CandidateActions(rope, knot::AnalyzeRope(rope), {}, options);
    FAIL() << "expected tangled::Error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "CandidateOptions::max_stretch = 1.5; must be in (0, 1]");
  }
}

}  // namespace
}  // namespace tangled::manipulation
