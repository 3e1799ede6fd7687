// The first move on an overhand, planned on the simulator's true rope and executed: the
// loop carried straight over the long end piece should untie the knot outright (the true
// rope rigorously untangled after one move), so that no tangle is left for perception.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "tangled/core/error.h"
#include "tangled/experiments/action_trials.h"
#include "tangled/experiments/closed_loop.h"
#include "tangled/knot/knot_table.h"
#include "tangled/manipulation/actions.h"
#include "tangled/sim/scene.h"

namespace tangled::manipulation {
namespace {

struct FirstMove {
  bool executed = false;
  bool loop_over_end = false;
  bool thread_back = false;
  bool untangled = false;
  std::string knot_before, knot_after;
};

// The loop's first move on the truth: the best-ranked feasible candidate the simulator
// accepts (the candidates' workspace is the table the camera sees, as the loop's).
FirstMove RunFirstMove(sim::RopeType rope, int configuration, std::uint64_t seed, bool thread_back) {
  sim::SceneSpec spec;
  spec.rope = rope;
  spec.configuration = configuration;
  spec.seed = sim::CellSeed(seed, rope, configuration, 0);
  sim::Scene scene(spec);
  const sim::RenderedFrame frame = scene.Render(0);
  const sim::SceneTruth truth = scene.Truth();
  CandidateOptions o;
  o.rope_diameter_m = scene.rope().diameter_m;
  o.thread_back = thread_back;
  EXPECT_TRUE(experiments::TableWorkspace(frame.cloud, Eigen::Isometry3d(frame.camera.X_WC), 1.0, 0.03,
                                          &o.workspace_min_m, &o.workspace_max_m));
  FirstMove result;
  for (const Action& a : CandidateActions(truth.centerline_W, truth.knot, {}, o)) {
    if (!a.feasible) break;
    if (scene.Execute(experiments::SimAction(a)).status == sim::ActionStatus::kRefused) continue;
    result.executed = true;
    result.loop_over_end = a.loop_over_end;
    result.thread_back = a.thread_back;
    break;
  }
  const sim::SceneTruth after = scene.Truth();
  result.untangled = after.knot.untangled_rigorous == knot::Verdict::kYes;
  result.knot_before = truth.knot.knot;
  result.knot_after = after.knot.knot;
  return result;
}

// Dev seeds 723, 735 and 747 (configurations 1-3, five ropes each): the first move untied
// 0 of 45 overhands with the best-Γ carry first (rotated ±0.3 rad off the chord), 39 of 45
// with the straight carry first. Here scenes of a seed no development looked at, with the
// moves before the end threaded back (CandidateOptions::thread_back off).
TEST(ManipulationOneMove, LoopCarriedStraightOverTheLongEndUntiesMostOverhands) {
#ifdef __SANITIZE_ADDRESS__
  // The simulator runs ~5x slower under the sanitizers.
  const std::vector<std::pair<sim::RopeType, int>> scenes = {{sim::RopeType::kNylon, 1}, {sim::RopeType::kPoly, 3}};
#else
  const std::vector<std::pair<sim::RopeType, int>> scenes = {
      {sim::RopeType::kNylon, 1}, {sim::RopeType::kPoly, 1}, {sim::RopeType::kManila, 3}};
#endif
  const int need = static_cast<int>(scenes.size()) - 1;  // most: all but one
  int untangled = 0, loops = 0;
  for (const auto& [rope, configuration] : scenes) {
    const FirstMove m = RunFirstMove(rope, configuration, 4646, false);
    EXPECT_TRUE(m.executed);
    loops += m.loop_over_end;
    untangled += m.untangled;
  }
  EXPECT_EQ(loops, static_cast<int>(scenes.size()));
  EXPECT_GE(untangled, need) << "of " << scenes.size() << " overhands untied by the first move";
}

// With the end threaded back (on by default, first): dev seed 905's one-move trials untied
// the overhand at its short end 21 times in 29 and took the knot at end A off a two-knot
// rope 52 times in 56. Here scenes of a seed no development looked at: the first move is
// a thread-back, and it unties at least one of two overhands and leaves at least one of a
// granny and a square with a single knot (all four did when this was written; under the
// sanitizers, one scene each and only that the move is made: the simulator is ~5x slower).
TEST(ManipulationOneMove, TheEndThreadedBackFirstUntiesOverhandsAndTakesAKnotOffTwoKnotRopes) {
#ifdef __SANITIZE_ADDRESS__
  const std::vector<std::pair<sim::RopeType, int>> overhands = {{sim::RopeType::kNylon, 1}};
  const std::vector<std::pair<sim::RopeType, int>> two_knots = {{sim::RopeType::kPoly, 8}};
#else
  const std::vector<std::pair<sim::RopeType, int>> overhands = {{sim::RopeType::kNylon, 1}, {sim::RopeType::kPoly, 1}};
  const std::vector<std::pair<sim::RopeType, int>> two_knots = {{sim::RopeType::kPoly, 8}, {sim::RopeType::kNylon, 9}};
#endif
  int untied = 0;
  for (const auto& [rope, configuration] : overhands) {
    const FirstMove m = RunFirstMove(rope, configuration, 4747, true);
    EXPECT_TRUE(m.executed && m.thread_back);
    untied += m.untangled;
  }
  EXPECT_GE(untied, static_cast<int>(overhands.size()) - 1) << "of " << overhands.size() << " overhands";
  // (under the sanitizers size() - 1 is 0: the outcome is checked in the plain build)
  int factor_off = 0;
  for (const auto& [rope, configuration] : two_knots) {
    const FirstMove m = RunFirstMove(rope, configuration, 4747, true);
    EXPECT_TRUE(m.executed && m.thread_back);
    const auto before = knot::PrimeFactors(m.knot_before), after = knot::PrimeFactors(m.knot_after);
    ASSERT_TRUE(before.has_value()) << m.knot_before;
    factor_off += after.has_value() && after->size() + 1 == before->size();
  }
  EXPECT_GE(factor_off, static_cast<int>(two_knots.size()) - 1) << "of " << two_knots.size() << " two-knot ropes";
}

// A trial's JSON names the move family it executed (which end, the loop carried over it or
// a pull, straight or rotated, the held strand's lift), so that trials can be counted per
// family (docs/EXPERIMENTS.md, configurations 7-10).
TEST(ManipulationOneMove, TrialJsonNamesTheMoveFamily) {
  experiments::ActionTrial t;
  t.action.type = MoveType::kNodeDeletion;
  t.action.end = 'B';
  t.action.loop_over_end = true;
  t.action.drop_rotation_rad = 0.3;
  t.action.hold_lift_m = 0.06;
  t.action.rank_class = 2;
  t.action.pick_W = Vec3(0.1, 0.0, 0.003);
  t.action.drop_xy_m = Vec2(0.1, 0.25);
  t.knot_before = "3_1#3_1";
  t.knot_after = "3_1";
  const nlohmann::json j = experiments::TrialJson(t);
  EXPECT_EQ(j.at("end"), "B");
  EXPECT_TRUE(j.at("loop_over_end").get<bool>());
  EXPECT_DOUBLE_EQ(j.at("drop_rotation_rad").get<double>(), 0.3);
  EXPECT_DOUBLE_EQ(j.at("hold_lift_m").get<double>(), 0.06);
  EXPECT_EQ(j.at("rank_class"), 2);
  EXPECT_NEAR(j.at("drag_m").get<double>(), 0.25, 1e-12);
  EXPECT_EQ(j.at("knot"), nlohmann::json({"3_1#3_1", "3_1"}));
  EXPECT_EQ(j.at("family"), "loop_rotated_B");
  t.action.via_xy_m = {Vec2(0.1, 0.1)};
  EXPECT_EQ(experiments::TrialJson(t).at("family"), "loop_along_B");
  t.action.via_xy_m.clear();
  t.action.loop_over_end = false;
  EXPECT_EQ(experiments::TrialJson(t).at("family"), "pull_B");
  t.action.type = MoveType::kReidemeisterI;
  t.action.end = 0;
  EXPECT_EQ(experiments::TrialJson(t).at("end"), "");
}

// Trials kept to move families (TrialOptions::families) execute only candidates of those
// families, at most max_trials of each, a filmed trial keeps the move as simulated, and with
// TrialOptions::twin each executed trial also ran on a twin of the true rope.
TEST(ManipulationOneMove, TrialsKeptToFamiliesAndFilmed) {
  sim::SceneSpec spec;
  spec.rope = sim::RopeType::kNylon;
  spec.configuration = 8;
  spec.seed = sim::CellSeed(4646, spec.rope, spec.configuration, 0);
  experiments::TrialOptions options;
  options.max_trials = 1;
  options.families = {"loop_straight_A", "pull_B"};
  options.film = true;
  options.twin = true;
  const std::vector<experiments::ActionTrial> trials = experiments::RunActionTrials(spec, options);
  ASSERT_FALSE(trials.empty());
  EXPECT_LE(trials.size(), 2u);
  std::set<std::string> seen;
  int filmed = 0;
  for (const experiments::ActionTrial& t : trials) {
    const std::string family = MoveFamily(t.action);
    EXPECT_TRUE(family == "loop_straight_A" || family == "pull_B") << family;
    EXPECT_TRUE(seen.insert(family).second) << family << " twice";
    if (t.outcome.status != sim::ActionStatus::kExecuted) continue;
    ++filmed;
    ASSERT_GE(t.film.size(), 2u);
    EXPECT_NEAR(t.film.front().time_s, 0.0, 0.01);
    for (std::size_t i = 1; i < t.film.size(); ++i) EXPECT_GT(t.film[i].time_s, t.film[i - 1].time_s);
    EXPECT_EQ(t.film.back().rope_W.size(), t.film.front().rope_W.size());
    ASSERT_TRUE(t.twin.ran);
    EXPECT_GE(t.twin.crossings_after, 0);
    EXPECT_EQ(t.twin.progress,
              t.twin.untangled_after || (t.twin.optimal_after >= 0 && t.twin.optimal_after < t.optimal_before));
    const nlohmann::json j = experiments::TrialJson(t);
    ASSERT_TRUE(j.contains("twin"));
    EXPECT_EQ(j["twin"]["crossings"], t.twin.crossings_after);
  }
  EXPECT_GE(filmed, 1);  // the film's checks above ran on at least one executed move
  options.film_every_s = 0;
  EXPECT_THROW(experiments::RunActionTrials(spec, options), Error);
}

}  // namespace
}  // namespace tangled::manipulation
