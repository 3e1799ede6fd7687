// The closed loop's judgements (JudgeMove, Table III) on hand-made ropes, and the loop
// itself on a few simulated scenes.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <tuple>

#include "tangled/core/error.h"
#include "tangled/core/polyline.h"
#include "tangled/experiments/closed_loop.h"
#include "tangled/experiments/report.h"
#include "tangled/experiments/table3.h"
#include "tangled/knot/rope.h"
#include "tangled/knot/analysis.h"
#include "../manipulation/test_ropes.h"
#include "../sim/sim_test_util.h"

namespace tangled::experiments {
namespace {

using manipulation::Action;
using manipulation::MoveType;

sim::SceneTruth TruthOf(const Polyline3& rope) {
  sim::SceneTruth t;
  t.centerline_W = rope;
  t.knot = knot::AnalyzeRope(rope);
  return t;
}

// The candidates planned on a scene's truth within the part of the table its camera sees,
// as the loop's PlanOnTruth takes it.
std::vector<Action> TruthCandidates(const sim::Scene& scene, const sim::RenderedFrame& frame,
                                    const sim::SceneTruth& truth, bool thread_back = true) {
  manipulation::CandidateOptions o;
  o.rope_diameter_m = scene.rope().diameter_m;
  o.thread_back = thread_back;
  EXPECT_TRUE(TableWorkspace(frame.cloud, Eigen::Isometry3d(frame.camera.X_WC), 1.0, 0.03, &o.workspace_min_m,
                             &o.workspace_max_m));
  return manipulation::CandidateActions(truth.centerline_W, truth.knot, {}, o);
}

manipulation::CandidateOptions Options() {
  manipulation::CandidateOptions o;
  o.rope_diameter_m = test_ropes::kDiameter;
  o.workspace_min_m = Vec2(-1, -1);
  o.workspace_max_m = Vec2(1, 1);
  return o;
}

TEST(JudgeMove, EveryCandidateOfAPerfectPerceptionIsCorrect) {
  manipulation::CandidateOptions options = Options();
  options.thread_back = true;  // the end threaded back beneath its loop as well
  int threaded = 0;
  for (const Polyline3& rope : {test_ropes::OverhandRope(), test_ropes::CurlRope(), test_ropes::BigonRope()}) {
    const sim::SceneTruth truth = TruthOf(rope);
    const auto actions = manipulation::CandidateActions(rope, truth.knot, {}, options);
    ASSERT_FALSE(actions.empty());
    for (const Action& a : actions) threaded += a.thread_back;
    for (const Action& a : actions)
      EXPECT_EQ(JudgeMove(a, truth.knot, Eigen::Isometry3d::Identity(), truth, 0.024), "correct")
          << manipulation::ToString(a.type);
  }
  EXPECT_GT(threaded, 0);
}

// A deletion on past the other end's piece lying on top (node_deletion_past_laid_end) is
// judged on the true diagram read the same way; the same crossings named by a move that
// does not say so are not those of any true end's deletion.
TEST(JudgeMove, ADeletionPastTheEndLaidOnTopIsJudgedAsMade) {
  manipulation::CandidateOptions options = Options();
  options.thread_back = true;
  options.node_deletion_past_laid_end = true;
  const Polyline3 rope = test_ropes::OverhandWithEndBAcrossEndA();
  const sim::SceneTruth truth = TruthOf(rope);
  int past = 0;
  for (const Action& a : manipulation::CandidateActions(rope, truth.knot, {}, options)) {
    EXPECT_EQ(JudgeMove(a, truth.knot, Eigen::Isometry3d::Identity(), truth, 0.024), "correct")
        << manipulation::Describe(a);
    if (!a.past_laid_end) continue;
    ++past;
    Action unsaid = a;
    unsaid.past_laid_end = false;
    EXPECT_EQ(JudgeMove(unsaid, truth.knot, Eigen::Isometry3d::Identity(), truth, 0.024),
              "no true end is pulled out through those crossings");
  }
  EXPECT_GT(past, 0);
}

TEST(JudgeMove, ARopePerceivedFromTheOtherEndInAnotherFrameIsJudgedTheSame) {
  // Perception may run the rope from B to A and fits its own table frame: the judgement
  // maps both back to the truth.
  const Polyline3 rope = test_ropes::OverhandRope();
  const sim::SceneTruth truth = TruthOf(rope);
  const Eigen::Isometry3d X_TW = Eigen::Translation3d(0.2, -0.1, 0) * Eigen::AngleAxisd(0.7, Vec3::UnitZ());
  Polyline3 perceived(rope.rbegin(), rope.rend());
  for (Vec3& p : perceived) p = X_TW.inverse() * p;
  const knot::RopeKnotSummary summary = knot::AnalyzeRope(perceived);
  const auto actions = manipulation::CandidateActions(perceived, summary, {}, Options());
  int node_deletions = 0;
  for (const Action& a : actions) {
    if (a.type != MoveType::kNodeDeletion) continue;
    ++node_deletions;
    EXPECT_EQ(JudgeMove(a, summary, X_TW, truth, 0.024), "correct");
  }
  EXPECT_GT(node_deletions, 0);
}

TEST(JudgeMove, WrongCrossingsAndWrongPickPointsAreNamed) {
  const Polyline3 rope = test_ropes::OverhandRope();
  const sim::SceneTruth truth = TruthOf(rope);
  auto actions = manipulation::CandidateActions(rope, truth.knot, {}, Options());
  auto it = std::find_if(actions.begin(), actions.end(),
                         [](const Action& a) { return a.end == 'A' && !a.thread_back && !a.loop_over_end; });
  ASSERT_NE(it, actions.end());
  // A perception that puts the crossings 10 cm off: none of them is a true one.
  const Eigen::Isometry3d shifted(Eigen::Translation3d(0.1, 0, 0));
  EXPECT_NE(JudgeMove(*it, truth.knot, shifted, truth, 0.024).find("is not a true crossing"), std::string::npos);
  // The pick point moved to end A's side of the under-crossing: pulling there draws the
  // rope further in.
  Action wrong = *it;
  wrong.pick_W = rope.front();
  EXPECT_EQ(JudgeMove(wrong, truth.knot, Eigen::Isometry3d::Identity(), truth, 0.024),
            "the pick point is on the end's side of the under-crossing");
  // The end threaded back picked beyond the crossing instead of on its end piece.
  manipulation::CandidateOptions threading = Options();
  threading.thread_back = true;
  const auto threads = manipulation::CandidateActions(rope, truth.knot, {}, threading);
  auto thread = std::find_if(threads.begin(), threads.end(), [](const Action& a) { return a.thread_back && a.end == 'A'; });
  ASSERT_NE(thread, threads.end());
  Action beyond = *thread;
  beyond.pick_W = PointAtArcLength(rope, it->pick_s_m);  // where the pull picks: past the crossing
  EXPECT_EQ(JudgeMove(beyond, truth.knot, Eigen::Isometry3d::Identity(), truth, 0.024), "the pick point is not on the end piece");
  // An RI claimed on a crossing of the overhand (which has no loop of one crossing).
  Action loop = *it;
  loop.type = MoveType::kReidemeisterI;
  loop.removes = {truth.knot.crossings.front().label};
  EXPECT_EQ(JudgeMove(loop, truth.knot, Eigen::Isometry3d::Identity(), truth, 0.024), "no true loop at that crossing");
}

// An episode of `moves` moves, `perceptions` perceptions each with the given node counts.
EpisodeResult Episode(const std::string& rope, bool untangled, int moves, int optimal,
                      const std::vector<std::pair<int, int>>& nodes, int correct_moves, int ok_moves) {
  EpisodeResult e;
  e.rope = rope;
  e.untangled = untangled;
  e.moves = moves;
  e.optimal_moves = optimal;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    StepRecord s;
    s.match.nodes_right = nodes[i].first;
    s.match.nodes_total = nodes[i].second;
    s.match.int_graph = nodes[i].first == nodes[i].second;
    if (static_cast<int>(i) < moves) {
      s.action = Action{};
      s.move_correct = static_cast<int>(i) < correct_moves;
      s.execution_ok = static_cast<int>(i) < ok_moves;
    }
    e.steps.push_back(s);
  }
  return e;
}

TEST(Table3, PoolsStepsAndEpisodesAsThePaperDefinesThem) {
  const std::vector<EpisodeResult> episodes = {
      Episode("nylon", true, 1, 1, {{5, 5}, {2, 2}}, 1, 1),
      Episode("nylon", false, 2, 2, {{4, 6}, {3, 4}, {2, 2}}, 1, 2),
      Episode("hose", true, 3, 2, {{6, 6}, {4, 6}, {4, 4}, {2, 2}}, 3, 2),
  };
  const std::vector<Table3Row> rows = Table3(episodes);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].name, "nylon");
  EXPECT_EQ(rows[1].name, "hose");
  EXPECT_EQ(rows[2].name, "average");
  EXPECT_NEAR(rows[0].node_inference, 16.0 / 19.0, 1e-12);
  EXPECT_NEAR(rows[0].rope_inference, 3.0 / 5.0, 1e-12);
  EXPECT_NEAR(rows[0].move_inference, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(rows[0].move_execution, 1.0, 1e-12);
  EXPECT_NEAR(rows[0].untangled, 0.5, 1e-12);
  EXPECT_NEAR(rows[0].steps, 1.0, 1e-12);         // the untangled episode only
  EXPECT_NEAR(rows[0].optimal_steps, 1.0, 1e-12);
  EXPECT_NEAR(rows[0].optimal_steps_all, 1.5, 1e-12);
  EXPECT_NEAR(rows[2].untangled, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(rows[2].steps, 2.0, 1e-12);
  EXPECT_NEAR(rows[2].optimal_steps, 1.5, 1e-12);
  EXPECT_NEAR(rows[2].move_execution, 5.0 / 6.0, 1e-12);
  const nlohmann::json j = Table3Json(episodes);
  EXPECT_EQ(j["episodes"], 3);
  EXPECT_TRUE(j["by_rope"].contains("hose"));
  EXPECT_TRUE(j["paper"].contains("average"));
  EXPECT_NE(Table3Markdown(episodes).find("| hose | 1 |"), std::string::npos);
}

TEST(Table3, WilsonIntervalMatchesTheClosedForm) {
  // 27 of 50: p = 0.54, the interval (p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n);
  // the reference values are rounded to 4 decimals, hence the tolerance of half a unit.
  auto [low, high] = WilsonInterval95(27, 50);
  EXPECT_NEAR(low, 0.4040, 5e-4);
  EXPECT_NEAR(high, 0.6703, 5e-4);
  // All or none of 5 still leaves a wide interval, never outside [0, 1].
  std::tie(low, high) = WilsonInterval95(0, 5);
  EXPECT_DOUBLE_EQ(low, 0.0);
  EXPECT_NEAR(high, 0.4345, 5e-4);
  std::tie(low, high) = WilsonInterval95(5, 5);
  EXPECT_NEAR(low, 0.5655, 5e-4);
  EXPECT_DOUBLE_EQ(high, 1.0);
  // Exactly 0 and 1 at the ends, however many trials (the closed form leaves ~1e-17).
  EXPECT_EQ(WilsonInterval95(0, 50).first, 0.0);
  EXPECT_EQ(WilsonInterval95(10, 10).second, 1.0);
  EXPECT_EQ(WilsonInterval95(0, 7).first, 0.0);
  std::tie(low, high) = WilsonInterval95(0, 0);
  EXPECT_DOUBLE_EQ(low, 0.0);
  EXPECT_DOUBLE_EQ(high, 1.0);
}

TEST(Table3, BreaksTheEpisodesDownByConfigurationAndCountsWrongStops) {
  std::vector<EpisodeResult> episodes = {
      Episode("nylon", true, 1, 1, {{5, 5}, {2, 2}}, 1, 1),
      Episode("hose", false, 2, 2, {{4, 6}, {3, 4}, {2, 2}}, 1, 2),
      Episode("hose", true, 3, 2, {{6, 6}, {4, 6}, {4, 4}, {2, 2}}, 3, 2),
  };
  for (EpisodeResult& e : episodes) e.configuration = 8, e.configuration_name = "granny";
  episodes[0].configuration = 1, episodes[0].configuration_name = "loose overhand";
  episodes[1].perceived_untangled = true;  // stopped as untangled, but the true rope is not
  const std::vector<Table3Row> rows = Table3ByConfiguration(episodes);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].name, "1 loose overhand");
  EXPECT_EQ(rows[0].configuration, 1);
  EXPECT_EQ(rows[1].name, "8 granny");
  EXPECT_EQ(rows[1].episodes, 2);
  EXPECT_EQ(rows[1].untangled_episodes, 1);
  EXPECT_EQ(rows[1].wrong_untangled_stops, 1);
  EXPECT_NEAR(rows[1].steps, 3.0, 1e-12);
  EXPECT_EQ(rows[2].name, "average");
  EXPECT_EQ(rows[2].wrong_untangled_stops, 1);
  EXPECT_EQ(Table3(episodes).back().wrong_untangled_stops, 1);
  const auto [low, high] = WilsonInterval95(2, 3);
  EXPECT_DOUBLE_EQ(rows[2].untangled_ci95_low, low);
  EXPECT_DOUBLE_EQ(rows[2].untangled_ci95_high, high);
  const nlohmann::json j = Table3Json(episodes);
  EXPECT_EQ(j["by_configuration"]["8"]["name"], "8 granny");
  EXPECT_EQ(j["by_configuration"]["8"]["episodes"], 2);
  EXPECT_EQ(j["average"]["wrong_untangled_stops"], 1);
  EXPECT_DOUBLE_EQ(j["average"]["untangled_ci95"][0].get<double>(), low);
  const std::string markdown = Table3Markdown(episodes);
  EXPECT_NE(markdown.find("Untangled 2 of 3"), std::string::npos);
  EXPECT_NE(markdown.find("| 8 granny | 2 | 1 (50.0 %) |"), std::string::npos);
}

TEST(EpisodeJson, ReadsBackWhatItWrites) {
  EpisodeResult e = Episode("manila", false, 2, 2, {{4, 6}, {3, 4}, {2, 2}}, 1, 2);
  e.configuration = 8;
  e.configuration_name = "granny";
  e.difficulty = "hard";
  e.seed = 18446744073709551557ull;  // a derived cell seed uses all 64 bits
  e.initial_knot = "3_1#3_1";
  e.final_knot = "3_1";
  e.stop_reason = "move limit";
  e.perceived_untangled = true;
  e.steps[0].perceived_untangled = knot::Verdict::kNo;
  e.steps[1].true_untangled = knot::Verdict::kYes;
  e.steps[1].decision = "confirm untangled";
  Action& a = *e.steps[0].action;
  a.removes = {2, 3};
  a.pick_W = Vec3(0.1, -0.2, 0.01);
  a.drop_xy_m = Vec2(0.3, 0.4);
  a.via_xy_m = {Vec2(0.2, 0.1)};
  a.chi[2] = 0.75;
  a.type = MoveType::kNodeDeletion;  // the end threaded back beneath its loop
  a.end = 'A';
  a.thread_back = true;
  Action& b = *e.steps[1].action;
  b.end = 'B';
  b.loop_over_end = true;
  b.feasible = false;
  b.infeasible_reason = "stretch";
  e.steps[1].outcome.status = sim::ActionStatus::kExecuted;
  e.steps[1].outcome.drop_error_m = 0.012;
  e.steps[0].rehearsal.rehearsed = 3;
  e.steps[0].rehearsal.choice = 2;
  e.steps[0].rehearsal.predicted_crossings = 4;
  e.steps[0].rehearsal.predicted_optimal_moves = 1;
  e.steps[1].rehearsal.note = "twin not built: rope curve has fewer than 2 points";
  const nlohmann::json written = EpisodeJson(e);
  const EpisodeResult read = EpisodeFromJson(written, "test");
  EXPECT_EQ(EpisodeJson(read), written);
  EXPECT_EQ(read.seed, e.seed);
  ASSERT_TRUE(read.steps[0].action.has_value());
  EXPECT_EQ(read.steps[0].action->via_xy_m.size(), 1u);
  EXPECT_EQ(read.steps[1].action->end, 'B');
  EXPECT_TRUE(read.steps[0].action->thread_back);
  EXPECT_FALSE(read.steps[1].action->thread_back);
  EXPECT_EQ(manipulation::MoveFamily(*read.steps[0].action), "thread_back_A");
  EXPECT_EQ(read.steps[0].rehearsal.choice, 2);
  EXPECT_EQ(read.steps[0].rehearsal.predicted_optimal_moves, 1);
  EXPECT_EQ(read.steps[1].rehearsal.note, e.steps[1].rehearsal.note);
  EXPECT_EQ(read.steps[2].rehearsal.choice, -1);
  EXPECT_FALSE(read.steps[2].action.has_value());
  EXPECT_EQ(Table3Json({read}), Table3Json({e}));

  // A missing or mistyped field is named with where it is.
  nlohmann::json broken = written;
  broken["steps"][1].erase("nodes_total");
  try {
    EpisodeFromJson(broken, "run/episodes/x.json");
    FAIL() << "a step without nodes_total was read";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("run/episodes/x.json.steps[1]: no \"nodes_total\""), std::string::npos)
        << error.what();
  }
  broken = written;
  broken["untangled"] = "yes";
  EXPECT_THROW(EpisodeFromJson(broken, "x"), Error);
  broken = written;
  broken["steps"][0]["action"]["type"] = "pull";
  EXPECT_THROW(EpisodeFromJson(broken, "x"), Error);
  broken = written;
  broken["steps"][0]["action"]["loop_over_end"] = true;  // and thread_back: not both
  EXPECT_THROW(EpisodeFromJson(broken, "x"), Error);
  EXPECT_THROW(EpisodeFromJson(nlohmann::json::array(), "x"), Error);
}

TEST(EpisodeOptions, InvalidOptionsNameTheField) {
  EpisodeOptions o;
  o.max_moves = -1;
  try {
    o.Validate();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("max_moves"), std::string::npos);
  }
  o = {};
  o.match_tolerance_diameters = 0;
  EXPECT_THROW(o.Validate(), Error);
  o = {};
  o.pile_height_diameters = 2.0;  // any crossing's over strand would count as a pile
  EXPECT_THROW(o.Validate(), Error);
  o = {};
  o.max_attempts_per_move = -1;
  EXPECT_THROW(o.Validate(), Error);
  o.max_attempts_per_move = 0;  // every feasible candidate
  EXPECT_NO_THROW(o.Validate());
  o = {};
  o.rehearse_candidates = -1;
  EXPECT_THROW(o.Validate(), Error);
  o = {};
  o.rehearse_candidates = 4;
  o.rehearse_per_family = 0;
  EXPECT_THROW(o.Validate(), Error);
}

// With the truth in place of the perception, every move is planned on the true diagram
// (so judged correct) and the loop stops as untangled only when the true rope is.
TEST(ClosedLoop, OraclePerceptionPlansOnTheTruthAndNeverStopsWrongly) {
  EpisodeOptions options;
  options.oracle_perception = true;
  options.max_moves = 2;
  for (int configuration : {1, 4}) {
    sim::SceneSpec spec;
    spec.rope = sim::RopeType::kPoly;
    spec.configuration = configuration;
    spec.seed = 300 + configuration;
    const EpisodeResult e = RunEpisode(spec, inference::DefaultModel(), {}, options);
    int executed = 0;
    for (const StepRecord& s : e.steps) {
      if (!s.action) continue;
      ++executed;
      EXPECT_TRUE(s.move_correct) << s.move_judgement;
    }
    EXPECT_GE(executed, 1);
    if (e.stop_reason == "untangled") {
      EXPECT_TRUE(e.untangled);
    }
    EXPECT_EQ(e.perceived_untangled, e.stop_reason == "untangled");
  }
}

// Loose overhands, planned on the truth and executed in the simulator, with the loop
// carried over the held end tried first (CandidateOptions::loop_over_end; the end threaded
// back, which would come before it, off): most come undone within two moves (dev seed
// 777: 5 of 5 loose overhands in two moves, 4 of 5 with the pulls alone). Scenes of a seed
// no development looked at.
TEST(ClosedLoop, LoopCarriedOverTheEndUntiesMostLooseOverhands) {
  int untangled = 0, loop_moves = 0;
#ifdef __SANITIZE_ADDRESS__
  // The simulator runs ~5x slower under the sanitizers: one rope checks the memory use.
  const std::vector<sim::RopeType> ropes = {sim::RopeType::kNylon};
#else
  const std::vector<sim::RopeType> ropes = {sim::RopeType::kNylon, sim::RopeType::kPoly, sim::RopeType::kHose};
#endif
  // Most: all but one of three, or the one.
  const int need = std::max(1, static_cast<int>(ropes.size()) - 1);
  for (sim::RopeType rope : ropes) {
    sim::SceneSpec spec;
    spec.rope = rope;
    spec.configuration = 1;
    spec.seed = sim::CellSeed(4242, rope, 1, 0);
    sim::Scene scene(spec);
    const sim::RenderedFrame frame = scene.Render(0);
    for (int move = 0; move < 2; ++move) {
      const sim::SceneTruth truth = scene.Truth();
      if (truth.knot.untangled_rigorous == knot::Verdict::kYes) break;
      bool executed = false;
      for (const Action& a : TruthCandidates(scene, frame, truth, /*thread_back=*/false)) {
        if (!a.feasible) break;
        const sim::ActionOutcome out = scene.Execute(SimAction(a));
        if (out.status == sim::ActionStatus::kRefused) continue;
        executed = true;
        loop_moves += a.loop_over_end;
        break;
      }
      if (!executed) break;
    }
    untangled += scene.Truth().knot.untangled_rigorous == knot::Verdict::kYes;
  }
  EXPECT_GE(loop_moves, need);
  EXPECT_GE(untangled, need) << "of " << ropes.size() << " loose overhands";
}

// A twin re-laid from a scene's true rope is the same knot, and its rehearsal passes over a
// candidate that puts the picked point back where it lay (nothing comes undone) for one
// that unties the twin, which then unties the scene itself. The rope, the candidates and
// the camera are handed over in a frame shifted 29 cm from the scene's, as a perceived
// rope is. Loose overhands of a seed no development looked at.
TEST(Rehearse, PassesOverAMoveThatDoesNothingForOneThatUntiesTheRope) {
  const std::vector<sim::RopeType> ropes =
      sim::testing::kUnderAsan ? std::vector<sim::RopeType>{sim::RopeType::kNylon}  // ~5x slower
                               : std::vector<sim::RopeType>{sim::RopeType::kNylon, sim::RopeType::kPoly};
  Eigen::Isometry3d X_PT = Eigen::Isometry3d::Identity();  // the scene's frame -> the one handed over
  X_PT.translation() = Vec3(0.25, -0.15, 0);
  int passed_over = 0, untied = 0;
  for (sim::RopeType rope : ropes) {
    sim::SceneSpec spec;
    spec.rope = rope;
    spec.configuration = 1;
    spec.seed = sim::CellSeed(4343, rope, 1, 0);
    sim::Scene scene(spec);
    const sim::RenderedFrame frame = scene.Render(0);
    const sim::SceneTruth truth = scene.Truth();
    ASSERT_EQ(truth.knot.untangled_rigorous, knot::Verdict::kNo);

    sim::SceneSpec twin_spec;
    twin_spec.rope = rope;
    twin_spec.configuration = 0;
    twin_spec.curve_W = truth.centerline_W;
    const sim::SceneTruth twin = sim::Scene(twin_spec).Truth();
    EXPECT_EQ(twin.knot.knot, truth.knot.knot);
    EXPECT_EQ(twin.knot.crossings.size(), truth.knot.crossings.size());

    std::vector<Action> candidates = TruthCandidates(scene, frame, truth);
    ASSERT_FALSE(candidates.empty());
    ASSERT_TRUE(candidates.front().feasible);
    Action nothing = candidates.front();
    nothing.drop_xy_m = nothing.pick_W.head<2>();
    nothing.via_xy_m.clear();
    nothing.hold_lift_m = 0;
    candidates.insert(candidates.begin(), nothing);
    std::vector<Action> shifted = candidates;
    for (Action& a : shifted) {
      a.pick_W = X_PT * a.pick_W;
      a.hold_W = X_PT * a.hold_W;
      a.drop_xy_m += X_PT.translation().head<2>();
      for (Vec2& v : a.via_xy_m) v += X_PT.translation().head<2>();
    }
    Polyline3 rope_P = truth.centerline_W;
    for (Vec3& p : rope_P) p = X_PT * p;
    sim::CameraSetup camera_P = frame.camera;
    camera_P.X_WC = X_PT.matrix() * frame.camera.X_WC;

    EpisodeOptions options;
    EXPECT_EQ(Rehearse(shifted, rope_P, rope, camera_P, 7, options).rehearsed, 0);  // off
    options.rehearse_candidates = 4;
    const Rehearsal r = Rehearse(shifted, rope_P, rope, camera_P, 7, options);
    EXPECT_TRUE(r.note.empty()) << r.note;
    EXPECT_GE(r.rehearsed, 2);
    ASSERT_GE(r.choice, 0);
    if (r.choice == 0) continue;  // no candidate untied the twin: the one that did least is kept
    ++passed_over;
    const sim::ActionOutcome out = scene.Execute(SimAction(candidates[r.choice]));
    EXPECT_EQ(out.status, sim::ActionStatus::kExecuted) << out.reason;
    untied += scene.Truth().knot.untangled_rigorous == knot::Verdict::kYes;
  }
  // Most: all but one of two, or the one.
  const int need = std::max(1, static_cast<int>(ropes.size()) - 1);
  EXPECT_GE(passed_over, need) << "of " << ropes.size();
  EXPECT_GE(untied, need) << "of " << ropes.size();
}

// One move of the loop on a loose overhand in nylon (dev seed 4344).
EpisodeResult OneMoveOnAnOverhand(EpisodeOptions options) {
  sim::SceneSpec spec;
  spec.rope = sim::RopeType::kNylon;
  spec.configuration = 1;
  spec.seed = sim::CellSeed(4344, spec.rope, 1, 0);
  options.max_moves = 1;
  return RunEpisode(spec, inference::DefaultModel(), {}, options);
}

// Two moves of the loop on a granny in nylon (dev seed 4344).
EpisodeResult TwoMovesOnAGranny(EpisodeOptions options) {
  sim::SceneSpec spec;
  spec.rope = sim::RopeType::kNylon;
  spec.configuration = 8;  // granny
  spec.seed = sim::CellSeed(4344, spec.rope, 8, 0);
  options.max_moves = 2;
  return RunEpisode(spec, inference::DefaultModel(), {}, options);
}

// The loop rehearses before it moves, on the perceived rope, and says so in its record.
TEST(Rehearse, TheLoopRehearsesOnThePerceivedRopeAndRecordsIt) {
  if (sim::testing::kUnderAsan) GTEST_SKIP() << "a whole episode with its rehearsals; the other tests cover the memory";
  EpisodeOptions options;
  options.rehearse_candidates = 2;
  const EpisodeResult e = OneMoveOnAnOverhand(options);
  ASSERT_FALSE(e.steps.empty());
  const StepRecord& first = e.steps.front();
  ASSERT_TRUE(first.action.has_value()) << e.stop_reason;
  EXPECT_GE(first.rehearsal.rehearsed, 1) << first.rehearsal.note;
  EXPECT_LE(first.rehearsal.rehearsed, 2);
  EXPECT_GE(first.rehearsal.choice, 0);
  EXPECT_LT(first.rehearsal.choice, first.candidates);
  EXPECT_EQ(EpisodeJson(e)["steps"][0]["rehearsed"], first.rehearsal.rehearsed);
}

// A rope no twin can be made of is a note, not an exception; nothing is chosen.
TEST(Rehearse, ARopeNoTwinCanBeMadeOfIsANote) {
  EpisodeOptions options;
  options.rehearse_candidates = 3;
  Action a;
  a.pick_s_m = 0.1;
  a.hold_s_m = 0.3;
  const Rehearsal r = Rehearse({a}, Polyline3{Vec3::Zero()}, sim::RopeType::kNylon, sim::CameraSetup{}, 1, options);
  EXPECT_EQ(r.rehearsed, 0);
  EXPECT_EQ(r.choice, -1);
  EXPECT_NE(r.note.find("twin not built"), std::string::npos) << r.note;
}

// A seen "untangled" is doubted when one wrong over/under makes it a knot.
TEST(RobustUntangled, AnUnknotOneSwitchFromATrefoilIsDoubtedThreeKinksAreNot) {
  const knot::RopeKnotSummary overhand = knot::AnalyzeRope(test_ropes::OverhandRope());
  ASSERT_EQ(overhand.crossings.size(), 3u);
  EXPECT_FALSE(UntangledDespiteOneSwitch(overhand));  // not untangled at all

  knot::RopeKnotSummary switched = overhand;  // the overhand with its first crossing misjudged
  auto& c = switched.crossings[0];
  std::swap(c.s_over_m, c.s_under_m);
  std::swap(c.z_over_m, c.z_under_m);
  c.sign = -c.sign;
  ASSERT_EQ(knot::AnalyzeOpenRope(knot::LabelledGaussCode(switched)).untangled_rigorous, knot::Verdict::kYes);
  switched.untangled_rigorous = knot::Verdict::kYes;
  EXPECT_FALSE(UntangledDespiteOneSwitch(switched));

  const knot::RopeKnotSummary curl = knot::AnalyzeRope(test_ropes::CurlRope());
  ASSERT_EQ(curl.untangled_rigorous, knot::Verdict::kYes);
  EXPECT_TRUE(UntangledDespiteOneSwitch(curl));  // fewer than three crossings

  knot::RopeKnotSummary kinks;  // three kinks in a row: O1 U1 O2 U2 O3 U3, unknotted however judged
  for (int k = 0; k < 3; ++k) {
    knot::RopeCrossing x;
    x.label = k + 1;
    x.s_over_m = 0.1 + 0.2 * k;
    x.s_under_m = 0.2 + 0.2 * k;
    x.sign = k % 2 == 0 ? 1 : -1;
    kinks.crossings.push_back(x);
  }
  kinks.untangled_rigorous = knot::Verdict::kYes;
  EXPECT_TRUE(UntangledDespiteOneSwitch(kinks));
}

// With foresight on, the first move is also executed on a twin of the rope it was planned
// on, the step records what the twin was left with (or why there was none), and a twin
// that came out untangled ends the episode there.
TEST(Foresight, TheLoopForeseesTheExecutedMoveAndRecordsIt) {
  if (sim::testing::kUnderAsan) GTEST_SKIP() << "a whole episode with its twin; the other tests cover the memory";
  EpisodeOptions options;  // foresight on: the default
  const EpisodeResult e = OneMoveOnAnOverhand(options);
  ASSERT_FALSE(e.steps.empty());
  const StepRecord& first = e.steps.front();
  ASSERT_TRUE(first.action.has_value()) << e.stop_reason;
  ASSERT_EQ(first.foresight.choice, 0) << first.foresight.note;
  EXPECT_EQ(first.foresight.rehearsed, 1);
  EXPECT_GE(first.foresight.predicted_crossings, 0);
  EXPECT_FALSE(first.foresight.predicted_knot.empty());
  EXPECT_EQ(first.rehearsal.rehearsed, 0);  // foresight is not a rehearsal of candidates
  ASSERT_GE(e.steps.size(), 2u);
  if (first.foresight.predicted_untangled) {
    EXPECT_EQ(e.steps[1].decision, "foreseen untangled");
    EXPECT_EQ(e.stop_reason, "foreseen untangled");
    EXPECT_TRUE(e.perceived_untangled);
  } else {
    EXPECT_NE(e.steps[1].decision, "foreseen untangled");
  }
  const nlohmann::json j = EpisodeJson(e);
  EXPECT_EQ(j["steps"][0]["foresight"]["predicted"]["untangled"], first.foresight.predicted_untangled);
  const EpisodeResult back = EpisodeFromJson(j, "episode");
  EXPECT_EQ(back.steps[0].foresight.predicted_knot, first.foresight.predicted_knot);
  EXPECT_EQ(back.steps[0].foresight.predicted_crossings, first.foresight.predicted_crossings);
  // Off, nothing is foreseen and the JSON has no key.
  options.foresee = false;
  const EpisodeResult plain = OneMoveOnAnOverhand(options);
  ASSERT_FALSE(plain.steps.empty());
  EXPECT_EQ(plain.steps.front().foresight.rehearsed, 0);
  EXPECT_FALSE(EpisodeJson(plain)["steps"][0].contains("foresight"));
}

// With check_foreseen_stop (off by default: it lost on dev seed 914), a foreseen stop is
// not made on a frame seen knotted: the loop goes on from that frame (here to the move
// limit), records it, and the JSON keeps it. A power loose overhand of dev
// seed 913 whose first move untied the rope and its twin, and whose frame after it is seen
// as a trefoil (8 crossings where the truth has 7).
TEST(Foresight, AForeseenStopOnAFrameSeenKnottedIsCheckedWhenAsked) {
  if (sim::testing::kUnderAsan) GTEST_SKIP() << "whole episodes with their twins; the other tests cover the memory";
  sim::SceneSpec spec;
  spec.rope = sim::RopeType::kPower;
  spec.configuration = 1;
  spec.seed = sim::CellSeed(913, spec.rope, 1, 0);
  EpisodeOptions options;  // foresight on, the check off
  options.max_moves = 1;
  const EpisodeResult stopped = RunEpisode(spec, inference::DefaultModel(), {}, options);
  ASSERT_GE(stopped.steps.size(), 2u);
  ASSERT_EQ(stopped.steps[1].decision, "foreseen untangled");
  // The scene this test is about: untangled by the move, seen knotted after it.
  ASSERT_EQ(stopped.steps[1].true_untangled, knot::Verdict::kYes);
  ASSERT_EQ(stopped.steps[1].perceived_untangled, knot::Verdict::kNo);
  EXPECT_FALSE(stopped.steps[1].foreseen_stop_overruled);
  EXPECT_FALSE(EpisodeJson(stopped)["steps"][1].contains("foreseen_stop_overruled"));
  options.check_foreseen_stop = true;
  const EpisodeResult checked = RunEpisode(spec, inference::DefaultModel(), {}, options);
  ASSERT_EQ(checked.steps.size(), 2u);
  EXPECT_TRUE(checked.steps[0].pick_T.isApprox(stopped.steps[0].pick_T));  // the same first move ...
  EXPECT_TRUE(checked.steps[0].drop_T.isApprox(stopped.steps[0].drop_T));
  EXPECT_EQ(checked.steps[1].true_gauss_code, stopped.steps[1].true_gauss_code);
  const StepRecord& overruled = checked.steps[1];
  EXPECT_TRUE(overruled.foreseen_stop_overruled);
  EXPECT_EQ(overruled.decision, "move limit");  // ... then read as any frame seen knotted
  EXPECT_EQ(checked.stop_reason, "move limit");
  EXPECT_FALSE(checked.perceived_untangled);
  const nlohmann::json j = EpisodeJson(checked);
  EXPECT_EQ(j["steps"][1].value("foreseen_stop_overruled", false), true);
  EXPECT_FALSE(j["steps"][0].contains("foreseen_stop_overruled"));
  EXPECT_TRUE(EpisodeFromJson(j, "episode").steps[1].foreseen_stop_overruled);
  // It needs foresight, and the twin followed decides where there is one.
  options.foresee = false;
  EXPECT_THROW(options.Validate(), Error);
  options.foresee = true;
  options.follow_twin = true;
  EXPECT_THROW(options.Validate(), Error);
}

// With foreseen_stop_same_knot_frames (off by default), a foreseen stop is overruled only
// when the frame after the move and the frames perceived again all show the knot seen
// before the move. A power overhand with its tail over (seed 9760) whose first move left
// the trefoil its twin lost, and a manila figure-eight (seed 9763) that the first move
// untied, seen as a figure-eight after it but untangled on the frames perceived again.
TEST(Foresight, AForeseenStopIsOverruledOnlyWhenEveryFrameShowsTheKnotSeenBefore) {
  EpisodeOptions options;
  options.foreseen_stop_same_knot_frames = 9;
  EXPECT_THROW(options.Validate(), Error);
  options.foreseen_stop_same_knot_frames = 3;
  options.check_foreseen_stop = true;
  EXPECT_THROW(options.Validate(), Error);
  options.check_foreseen_stop = false;
  options.foresee = false;
  EXPECT_THROW(options.Validate(), Error);
  options.foresee = true;
  options.follow_twin = true;
  EXPECT_THROW(options.Validate(), Error);
  options.follow_twin = false;
  EXPECT_NO_THROW(options.Validate());
  if (sim::testing::kUnderAsan) GTEST_SKIP() << "whole episodes with their twins; the other tests cover the memory";
  options.max_moves = 1;
  sim::SceneSpec knotted;
  knotted.rope = sim::RopeType::kPower;
  knotted.configuration = 3;
  knotted.seed = sim::CellSeed(9760, knotted.rope, 3, 0);
  const EpisodeResult kept = RunEpisode(knotted, inference::DefaultModel(), {}, options);
  ASSERT_EQ(kept.steps.size(), 2u);
  // The scene this case is about: the move left the knot, its twin came out untangled.
  ASSERT_TRUE(kept.steps[0].foresight.predicted_untangled);
  ASSERT_EQ(kept.steps[1].true_untangled, knot::Verdict::kNo);
  const StepRecord& overruled = kept.steps[1];
  ASSERT_EQ(overruled.foreseen_rereads.size(), 2u);
  for (const std::string& label : overruled.foreseen_rereads) EXPECT_EQ(label, kept.steps[0].perceived_knot);
  EXPECT_EQ(overruled.perceived_knot, kept.steps[0].perceived_knot);
  EXPECT_TRUE(overruled.foreseen_stop_overruled);
  EXPECT_EQ(overruled.decision, "move limit");
  EXPECT_FALSE(kept.perceived_untangled);
  const nlohmann::json j = EpisodeJson(kept);
  EXPECT_EQ(j["steps"][1]["foreseen_rereads"].size(), 2u);
  EXPECT_FALSE(j["steps"][0].contains("foreseen_rereads"));
  EXPECT_EQ(EpisodeFromJson(j, "episode").steps[1].foreseen_rereads, overruled.foreseen_rereads);
  // N = 1: the frame after the move alone decides, nothing is read again.
  options.foreseen_stop_same_knot_frames = 1;
  const EpisodeResult one = RunEpisode(knotted, inference::DefaultModel(), {}, options);
  ASSERT_EQ(one.steps.size(), 2u);
  EXPECT_TRUE(one.steps[1].foreseen_rereads.empty());
  EXPECT_TRUE(one.steps[1].foreseen_stop_overruled);
  EXPECT_EQ(one.steps[1].frame, overruled.frame);
  options.foreseen_stop_same_knot_frames = 3;

  sim::SceneSpec untied;
  untied.rope = sim::RopeType::kManila;
  untied.configuration = 4;
  untied.seed = sim::CellSeed(9763, untied.rope, 4, 0);
  const EpisodeResult stopped = RunEpisode(untied, inference::DefaultModel(), {}, options);
  ASSERT_EQ(stopped.steps.size(), 2u);
  ASSERT_EQ(stopped.steps[1].true_untangled, knot::Verdict::kYes);
  ASSERT_EQ(stopped.steps[1].perceived_knot, stopped.steps[0].perceived_knot);  // seen as before the move ...
  ASSERT_EQ(stopped.steps[1].foreseen_rereads.size(), 2u);
  EXPECT_NE(stopped.steps[1].foreseen_rereads, std::vector<std::string>(2, stopped.steps[0].perceived_knot));  // ... not again
  EXPECT_FALSE(stopped.steps[1].foreseen_stop_overruled);
  EXPECT_EQ(stopped.steps[1].decision, "foreseen untangled");
  EXPECT_TRUE(stopped.perceived_untangled);
}

// With foresee_candidates > 1 the first move is chosen on twins: up to that many are
// tried, the chosen one is executed first, and its twin is the foresight (not another).
TEST(Foresight, TheFirstMoveIsChosenAmongCandidatesOnTwins) {
  EpisodeOptions options;
  options.foresee_candidates = 0;
  EXPECT_THROW(options.Validate(), Error);
  options.foresee_candidates = 21;
  EXPECT_THROW(options.Validate(), Error);
  if (sim::testing::kUnderAsan) GTEST_SKIP() << "a whole episode with its twins; the other tests cover the memory";
  options.foresee_candidates = 3;
  const EpisodeResult e = OneMoveOnAnOverhand(options);
  ASSERT_FALSE(e.steps.empty());
  const StepRecord& first = e.steps.front();
  ASSERT_TRUE(first.action.has_value()) << e.stop_reason;
  ASSERT_GE(first.rehearsal.choice, 0) << first.rehearsal.note;
  EXPECT_GE(first.rehearsal.rehearsed, 1);
  EXPECT_LE(first.rehearsal.rehearsed, 3);
  EXPECT_EQ(first.attempts, 1);  // the chosen one went first and was made
  EXPECT_EQ(first.foresight.choice, 0);
  EXPECT_EQ(first.foresight.predicted_knot, first.rehearsal.predicted_knot);
  EXPECT_EQ(first.foresight.predicted_crossings, first.rehearsal.predicted_crossings);
  EXPECT_EQ(first.foresight.predicted_untangled, first.rehearsal.predicted_untangled);
}

// Following the twin: on a granny, whose first move leaves a knot on its twin, the second
// move is planned on that twin and made on it too; the step says so, in its JSON as well,
// and a twin the moves untangled ends the episode. Without foresight there is no twin.
TEST(FollowTwin, TheMoveAfterTheFirstIsPlannedOnTheTwinAndMadeOnIt) {
  EpisodeOptions options;
  options.follow_twin = true;
  options.foresee = false;
  EXPECT_THROW(options.Validate(), Error);
  if (sim::testing::kUnderAsan) GTEST_SKIP() << "a whole episode with its twin; the other tests cover the memory";
  options.foresee = true;
  const EpisodeResult e = TwoMovesOnAGranny(options);
  ASSERT_GE(e.steps.size(), 2u) << e.stop_reason;
  const StepRecord& first = e.steps[0];
  ASSERT_TRUE(first.action.has_value()) << e.stop_reason;
  ASSERT_EQ(first.foresight.choice, 0) << first.foresight.note;
  ASSERT_FALSE(first.foresight.predicted_untangled) << "one move untied a granny's twin";
  EXPECT_FALSE(first.planned_on_twin);  // planned on the frame, foreseen on a twin
  const StepRecord& second = e.steps[1];
  ASSERT_TRUE(second.action.has_value()) << second.decision;
  EXPECT_TRUE(second.planned_on_twin);
  EXPECT_EQ(second.foresight.rehearsed, 1);
  EXPECT_GT(second.candidates, 0);
  if (second.foresight.choice == 0) {  // the twin made the move: what it left is recorded
    EXPECT_GE(second.foresight.predicted_crossings, 0);
    EXPECT_FALSE(second.foresight.predicted_knot.empty());
    if (second.foresight.predicted_untangled && !second.outcome.grasp_slipped) {
      ASSERT_GE(e.steps.size(), 3u);
      EXPECT_EQ(e.steps[2].decision, "foreseen untangled");
    }
  } else {
    EXPECT_FALSE(second.foresight.note.empty());
  }
  const nlohmann::json j = EpisodeJson(e);
  EXPECT_TRUE(j["steps"][1]["foresight"].value("planned_on_twin", false));
  EXPECT_FALSE(j["steps"][0]["foresight"].contains("planned_on_twin"));
  EXPECT_TRUE(EpisodeFromJson(j, "episode").steps[1].planned_on_twin);
}

// With second_move_on_twin the second move, and only it, is planned on the first move's
// twin: the third is planned on the frame again.
TEST(SecondMoveOnTwin, OnlyTheSecondMoveIsPlannedOnTheFirstMovesTwin) {
  EpisodeOptions options;
  options.second_move_on_twin = true;
  options.foresee = false;
  EXPECT_THROW(options.Validate(), Error);
  options.foresee = true;
  options.follow_twin = true;
  EXPECT_THROW(options.Validate(), Error);
  options.follow_twin = false;
  EXPECT_NO_THROW(options.Validate());
  if (sim::testing::kUnderAsan) GTEST_SKIP() << "a whole episode with its twin; the other tests cover the memory";
  options.other_end_from_first_frame = false;  // no kept move: the second is the twin's
  options.max_moves = 3;
  sim::SceneSpec spec;
  spec.rope = sim::RopeType::kNylon;
  spec.configuration = 8;  // granny: one move leaves a knot
  spec.seed = sim::CellSeed(4344, spec.rope, 8, 0);
  const EpisodeResult e = RunEpisode(spec, inference::DefaultModel(), {}, options);
  ASSERT_GE(e.steps.size(), 2u) << e.stop_reason;
  const StepRecord& first = e.steps[0];
  ASSERT_TRUE(first.action.has_value()) << e.stop_reason;
  ASSERT_EQ(first.foresight.choice, 0) << first.foresight.note;
  ASSERT_FALSE(first.foresight.predicted_untangled) << "one move untied a granny's twin";
  EXPECT_FALSE(first.planned_on_twin);
  int on_twin = 0, later = 0;
  bool twin_dropped = false;
  for (std::size_t k = 1; k < e.steps.size(); ++k) {
    const StepRecord& step = e.steps[k];
    twin_dropped = twin_dropped || step.decision == "no move on the twin";
    if (!step.action) continue;
    if (step.move == 1) {
      // (Unless the twin offered no move the scene made: then the frames are read again.)
      if (!twin_dropped) {
        EXPECT_TRUE(step.planned_on_twin) << "step " << k;
      }
      on_twin += step.planned_on_twin;
      if (step.planned_on_twin) {
        EXPECT_EQ(step.foresight.rehearsed, 1);  // made on the twin too
        if (step.foresight.choice == 0 && step.foresight.predicted_untangled && !step.outcome.grasp_slipped) {
          ASSERT_GT(e.steps.size(), k + 1);
          EXPECT_EQ(e.steps[k + 1].decision, "foreseen untangled");
        }
      }
    } else {
      EXPECT_FALSE(step.planned_on_twin) << "step " << k << ": a later move planned on the twin";
      ++later;
    }
  }
  // On this granny the frame after the first move is not seen untangled, so the second move
  // is made on the twin; it leaves a trefoil there, and the third is planned on its frame.
  EXPECT_EQ(on_twin, 1) << e.stop_reason;
  EXPECT_EQ(later, 1) << e.stop_reason;
}

// With second_move_trials the second move is tried on exact copies of the first move's
// twin: the one chosen leaves the twin as it left its copy, and the episode stops after
// it; the options that would plan on the twin otherwise are refused with it.
TEST(SecondMoveTrials, TheMoveThatUntiedACopyIsMadeAndUntiesTheTwinAgain) {
  EpisodeOptions options;
  options.second_move_trials = 8;
  options.foresee = false;
  EXPECT_THROW(options.Validate(), Error);
  options.foresee = true;
  for (bool* other : {&options.follow_twin, &options.second_move_on_twin}) {
    *other = true;
    EXPECT_THROW(options.Validate(), Error);
    *other = false;
  }
  options.second_move_trial_checks = -1;
  EXPECT_THROW(options.Validate(), Error);
  options.second_move_trial_checks = 2;
  options.second_move_trials_per_family = 0;
  EXPECT_THROW(options.Validate(), Error);
  options.second_move_trials_per_family = 1;
  EXPECT_NO_THROW(options.Validate());
  if (sim::testing::kUnderAsan) GTEST_SKIP() << "a whole episode with its twin; the other tests cover the memory";
  options.max_moves = 2;
  options.second_move_trial_checks = 1;  // (one varied copy is enough to check that path)
  sim::SceneSpec spec;
  spec.rope = sim::RopeType::kNylon;
  spec.configuration = 7;  // cinquefoil: the first move leaves a trefoil on its twin
  spec.seed = 2931063659201547577u;
  const EpisodeResult e = RunEpisode(spec, inference::DefaultModel(), {}, options);
  ASSERT_GE(e.steps.size(), 2u) << e.stop_reason;
  ASSERT_TRUE(e.steps[0].action.has_value()) << e.stop_reason;
  ASSERT_EQ(e.steps[0].foresight.choice, 0) << e.steps[0].foresight.note;
  ASSERT_FALSE(e.steps[0].foresight.predicted_untangled) << "one move untied a cinquefoil's twin";
  EXPECT_EQ(e.steps[0].rehearsal.rehearsed, 0);  // no trials before the first move
  const StepRecord& second = e.steps[1];
  ASSERT_TRUE(second.action.has_value()) << e.stop_reason;
  ASSERT_GT(second.rehearsal.rehearsed, 0) << second.rehearsal.note;
  EXPECT_LE(second.rehearsal.rehearsed, 8);
  // On this cinquefoil the trials find one (were none found, the second move would be
  // planned on the frame, as without the option).
  ASSERT_GE(second.rehearsal.choice, 0) << second.rehearsal.note;
  EXPECT_TRUE(second.planned_on_twin);
  EXPECT_TRUE(second.rehearsal.predicted_untangled);
  ASSERT_EQ(second.foresight.choice, 0) << second.foresight.note;
  EXPECT_TRUE(second.foresight.predicted_untangled);  // made again on the twin, as on its copy
  EXPECT_EQ(second.foresight.predicted_crossings, second.rehearsal.predicted_crossings);
  ASSERT_EQ(e.steps.size(), 3u);
  EXPECT_EQ(e.steps[2].decision, "foreseen untangled");
}

// A rope seen with crossing k + 1 over at arc length over[k] and under at under[k] (all
// positive), and its rigorous verdict.
knot::RopeKnotSummary SeenWithCrossings(const std::vector<double>& over, const std::vector<double>& under) {
  knot::RopeKnotSummary seen;
  for (std::size_t k = 0; k < over.size(); ++k) {
    knot::RopeCrossing x;
    x.label = static_cast<int>(k) + 1;
    x.s_over_m = over[k];
    x.s_under_m = under[k];
    x.sign = 1;
    seen.crossings.push_back(x);
  }
  seen.untangled_rigorous = knot::AnalyzeOpenRope(knot::LabelledGaussCode(seen)).untangled_rigorous;
  return seen;
}

// A move is "planned to untie" the knot seen when the diagram without its crossings is
// untangled: taking a trefoil's crossings off a trefoil with a kink beyond it is; taking
// the kink off is not; nothing is on a rope seen untangled or with labels it lacks.
TEST(TrustAfterUntying, AMoveUntiesTheSeenKnotOnlyWhenWhatItLeavesIsUntangled) {
  // O1 U2 O3 U1 O2 U3, then a kink O4 U4
  knot::RopeKnotSummary seen = SeenWithCrossings({0.1, 0.5, 0.3, 0.8}, {0.4, 0.2, 0.6, 0.9});
  ASSERT_EQ(seen.untangled_rigorous, knot::Verdict::kNo);
  manipulation::Action move;
  move.removes = {1, 2, 3};
  EXPECT_TRUE(MoveUntiesSeenKnot(seen, move));
  move.removes = {4};
  EXPECT_FALSE(MoveUntiesSeenKnot(seen, move));  // the trefoil is left
  move.removes = {};
  EXPECT_FALSE(MoveUntiesSeenKnot(seen, move));
  move.removes = {1, 5};
  EXPECT_FALSE(MoveUntiesSeenKnot(seen, move));  // no crossing 5
  move.removes = {1, 2, 3};
  seen.untangled_rigorous = knot::Verdict::kYes;
  EXPECT_FALSE(MoveUntiesSeenKnot(seen, move));  // nothing to untie
}

// A granny seen on the first frame: the end threaded back at A takes its trefoil's crossings
// 1, 2; the end threaded back at B takes crossing 6 of the other; the two together untie it,
// and the one at B is kept only when it is a feasible thread-back at the other end, apart
// from the first move's crossings and rope.
TEST(OtherEndFromFirstFrame, KeepsTheOtherEndsMoveThatUntiesTheKnotWithTheFirst) {
  // O1 U2 O3 U1 O2 U3 on [0.1, 0.6], O4 U5 O6 U4 O5 U6 on [1.1, 1.6]
  const knot::RopeKnotSummary seen =
      SeenWithCrossings({0.1, 0.5, 0.3, 1.1, 1.5, 1.3}, {0.4, 0.2, 0.6, 1.4, 1.2, 1.6});
  ASSERT_EQ(seen.untangled_rigorous, knot::Verdict::kNo);
  Action a;  // the first move: end A threaded back through crossing 2, its loop held at 0.47
  a.type = manipulation::MoveType::kNodeDeletion;
  a.thread_back = true;
  a.feasible = true;
  a.end = 'A';
  a.removes = {1, 2};
  a.moved_begin_s_m = 0.0;
  a.moved_end_s_m = 0.2;
  a.hold_s_m = 0.47;
  ASSERT_FALSE(MoveUntiesSeenKnot(seen, a));  // the second trefoil is left
  Action b = a;  // end B threaded back through crossing 6, its loop held at 1.33
  b.end = 'B';
  b.removes = {6};
  b.moved_begin_s_m = 1.6;
  b.moved_end_s_m = 1.7;
  b.hold_s_m = 1.33;
  Action pull = b;
  pull.thread_back = false;
  const auto kept = OtherEndMove({a, pull, b}, 0, seen);
  ASSERT_TRUE(kept.has_value());
  EXPECT_EQ(kept->end, 'B');
  EXPECT_TRUE(kept->thread_back);
  EXPECT_FALSE(OtherEndMove({a, b}, 1, seen).has_value());  // from a B move, A's is before it

  const auto refused = [&](Action other) { return !OtherEndMove({a, other}, 0, seen).has_value(); };
  Action same_end = b;
  same_end.end = 'A';
  EXPECT_TRUE(refused(same_end));
  Action infeasible = b;
  infeasible.feasible = false;
  EXPECT_TRUE(refused(infeasible));
  Action shared = b;
  shared.removes = {2, 6};
  EXPECT_TRUE(refused(shared));  // a crossing of the first move
  Action held_in_moved = b;
  held_in_moved.hold_s_m = 0.1;
  EXPECT_TRUE(refused(held_in_moved));  // holds rope the first move moves
  Action moves_held = b;  // moves the rope the first move holds
  moves_held.moved_begin_s_m = 0.3;
  moves_held.moved_end_s_m = 1.7;
  EXPECT_TRUE(refused(moves_held));
  Action overlapping = b;  // its piece reaches into the first move's, both holds outside the other's piece
  overlapping.moved_begin_s_m = 0.15;
  overlapping.moved_end_s_m = 0.45;
  overlapping.hold_s_m = 1.33;
  EXPECT_TRUE(refused(overlapping));
  Action unknown = b;
  unknown.removes = {7};
  EXPECT_TRUE(refused(unknown));  // no crossing 7
  Action nothing = b;
  nothing.removes = {};
  EXPECT_TRUE(refused(nothing));  // removes no crossing
  Action unknown_first = a;  // the first move names a crossing the diagram lacks
  unknown_first.removes = {1, 9};
  EXPECT_FALSE(OtherEndMove({unknown_first, b}, 0, seen).has_value());
  Action not_thread_back = a;
  not_thread_back.thread_back = false;
  EXPECT_FALSE(OtherEndMove({not_thread_back, b}, 0, seen).has_value());
  Action unties = a;  // the first move alone leaves two kinks (O3 U3, O6 U6): nothing to keep
  unties.removes = {1, 2, 4, 5};
  ASSERT_TRUE(MoveUntiesSeenKnot(seen, unties));
  EXPECT_FALSE(OtherEndMove({unties, b}, 0, seen).has_value());
  knot::RopeKnotSummary doubted = seen;  // seen untangled (and acted on): nothing to untie
  doubted.untangled_rigorous = knot::Verdict::kYes;
  EXPECT_FALSE(OtherEndMove({a, b}, 0, doubted).has_value());
}

// The kept move is made only while the rope it grasps lies where it was planned: the pick
// at the same distance from its end, the hold on rope that runs as it ran then.
TEST(OtherEndFromFirstFrame, TheGraspsMustStillLieOnTheRope) {
  const Polyline3 rope = {Vec3(0, 0, 0.004), Vec3(0.5, 0, 0.004)};  // end A at x = 0
  Action a;  // at end B: the pick 0.01 from it, the hold 0.2
  a.end = 'B';
  a.pick_s_m = 0.49;
  a.hold_s_m = 0.3;
  a.pick_W = Vec3(0.49, 0.01, 0.004);
  a.hold_W = Vec3(0.3, -0.01, 0.004);
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  EXPECT_TRUE(GraspsStillOnRope(a, I, rope, rope, I, 0.015, true));
  EXPECT_FALSE(GraspsStillOnRope(a, I, rope, rope, I, 0.005, true));
  const Polyline3 reversed(rope.rbegin(), rope.rend());  // seen from end B now
  EXPECT_TRUE(GraspsStillOnRope(a, I, rope, reversed, I, 0.015, true));
  Eigen::Isometry3d shifted = I;
  shifted.translation() = Vec3(0, 0.03, 0);  // the rope now lies 3 cm over
  EXPECT_FALSE(GraspsStillOnRope(a, I, rope, rope, shifted, 0.015, true));
  EXPECT_TRUE(GraspsStillOnRope(a, shifted, rope, rope, shifted, 0.015, true));  // planned in that frame too
  Polyline3 rope_over = rope;  // the rope 3 cm over, now seen in the table frame itself
  for (Vec3& p : rope_over) p.y() += 0.03;
  EXPECT_TRUE(GraspsStillOnRope(a, shifted, rope, rope_over, I, 0.015, true));
  EXPECT_FALSE(GraspsStillOnRope(a, I, rope, rope_over, shifted, 0.015, true));  // 6 cm off
  Action far = a;
  far.hold_W = Vec3(0.7, 0, 0.004);  // beyond the rope's end
  EXPECT_FALSE(GraspsStillOnRope(far, I, rope, rope, I, 0.015, true));
  // Another piece of rope where the hold was, running across the way the held one ran.
  const Polyline3 longer = {Vec3(0, 0, 0.004),   Vec3(0.2, 0, 0.004),   Vec3(0.2, -0.1, 0.004), Vec3(0.3, -0.1, 0.004),
                            Vec3(0.3, 0.2, 0.004), Vec3(0.49, 0.2, 0.004), Vec3(0.49, 0.01, 0.004)};
  EXPECT_FALSE(GraspsStillOnRope(a, I, rope, longer, I, 0.015, true));
  // The rope at the hold turned by 45 degrees, the pick where it was.
  const Polyline3 turned = {Vec3(0.2, -0.11, 0.004), Vec3(0.4, 0.09, 0.004), Vec3(0.49, 0.01, 0.004)};
  EXPECT_FALSE(GraspsStillOnRope(a, I, rope, turned, I, 0.015, true));
  // The held point at a crossing: end A's piece now comes up across it and lies nearer to
  // it (on it) than the held strand does (1 cm off); the held strand is still there, and it
  // is the one read. The rope seen is longer now, as when the path through the knot is
  // seen wrong: the hold is not judged by its distance along it.
  const Polyline3 crossed = {Vec3(0.3, -0.2, 0.008), Vec3(0.3, 0.1, 0.008), Vec3(0, 0.1, 0.004), Vec3(0, 0, 0.004),
                             Vec3(0.5, 0, 0.004)};
  EXPECT_TRUE(GraspsStillOnRope(a, I, rope, crossed, I, 0.015, true));
  // Without the held strand, only end A's piece across the point: refused.
  const Polyline3 across_only = {Vec3(0.3, -0.2, 0.008), Vec3(0.3, 0.1, 0.008), Vec3(0.49, 0.1, 0.004),
                                 Vec3(0.49, 0.01, 0.004)};
  EXPECT_FALSE(GraspsStillOnRope(a, I, rope, across_only, I, 0.015, true));
  // As first measured (hold_by_direction false), the held point read on the rope nearest
  // it, at its distance along the rope: the crossing is refused, the rest as above.
  EXPECT_FALSE(GraspsStillOnRope(a, I, rope, crossed, I, 0.015, false));
  EXPECT_TRUE(GraspsStillOnRope(a, I, rope, rope, I, 0.015, false));
  EXPECT_TRUE(GraspsStillOnRope(a, I, rope, reversed, I, 0.015, false));
  EXPECT_FALSE(GraspsStillOnRope(a, I, rope, longer, I, 0.015, false));
  // The rope seen with a detour of 0.3 m between the hold and end B (as a path through the
  // knot seen wrong would have): by direction the hold is still there; by distance not.
  const Polyline3 detour = {Vec3(0, 0, 0.004),       Vec3(0.35, 0, 0.004), Vec3(0.35, 0.15, 0.004),
                            Vec3(0.42, 0.15, 0.004), Vec3(0.42, 0, 0.004), Vec3(0.5, 0, 0.004)};
  EXPECT_TRUE(GraspsStillOnRope(a, I, rope, detour, I, 0.015, true));
  EXPECT_FALSE(GraspsStillOnRope(a, I, rope, detour, I, 0.015, false));
  // The rope now runs on past the pick: the pick is 0.21 m from end B, not 0.01.
  const Polyline3 on_past = {Vec3(0, 0, 0.004), Vec3(0.7, 0, 0.004)};
  EXPECT_FALSE(GraspsStillOnRope(a, I, rope, on_past, I, 0.015, true));
  // The direction asked is the first frame's rope's at the hold: there it ran across
  // (along y) where the rope now runs along x.
  const Polyline3 then_across = {Vec3(0.3, -0.3, 0.004), Vec3(0.3, 0, 0.004), Vec3(0.49, 0, 0.004)};
  Action across = a;  // the same points, on that rope: the pick 0.01 from end B, the hold 0.2
  across.pick_s_m = 0.48;
  across.hold_s_m = 0.29;
  EXPECT_FALSE(GraspsStillOnRope(across, I, then_across, rope, I, 0.015, true));
  EXPECT_TRUE(GraspsStillOnRope(across, I, then_across, then_across, I, 0.015, true));
  // A move at end A, its pick 0.01 from it, on the rope seen from either end.
  Action at_a = a;
  at_a.end = 'A';
  at_a.pick_s_m = 0.01;
  at_a.pick_W = Vec3(0.01, 0.01, 0.004);
  EXPECT_TRUE(GraspsStillOnRope(at_a, I, rope, rope, I, 0.015, true));
  EXPECT_TRUE(GraspsStillOnRope(at_a, I, rope, reversed, I, 0.015, true));
  Eigen::Isometry3d back = I;
  back.translation() = Vec3(-0.2, 0, 0);  // the longer rope seen with end A 0.2 m before x = 0
  EXPECT_FALSE(GraspsStillOnRope(at_a, I, rope, on_past, back, 0.015, true));
  Action no_end = a;
  no_end.end = 0;
  EXPECT_FALSE(GraspsStillOnRope(no_end, I, rope, rope, I, 0.015, true));
  EXPECT_FALSE(GraspsStillOnRope(a, I, rope, Polyline3{}, I, 0.015, true));
  EXPECT_FALSE(GraspsStillOnRope(a, I, Polyline3{}, rope, I, 0.015, true));
}

// On a nylon cinquefoil (dev seed 917) the first move threads end B back and the other end's
// move is kept, but after the move its grasps no longer lie on the rope seen; asked to, the
// loop plans the second move on that frame with the other end's thread-backs first (without
// the option the end just threaded back came first again), and says so in the record.
TEST(OtherEndOnFrame, TheSecondMoveThreadsTheOtherEndBackWhenTheKeptMoveHasMoved) {
  EpisodeOptions options;
  EXPECT_FALSE(options.other_end_on_frame);  // off by default
  options.other_end_on_frame = true;
  options.Validate();
  options.other_end_from_first_frame = false;
  EXPECT_THROW(options.Validate(), Error);
  options.other_end_from_first_frame = true;
  if (sim::testing::kUnderAsan) GTEST_SKIP() << "a whole episode with its twins; the other tests cover the memory";
  sim::SceneSpec spec;
  spec.rope = sim::RopeType::kNylon;
  spec.configuration = 7;  // cinquefoil
  spec.seed = sim::CellSeed(917, spec.rope, 7, 0);
  options.max_moves = 2;
  options.foresee = false;  // the same moves (the first is the best-scored one either way), no twin to simulate
  const EpisodeResult e = RunEpisode(spec, inference::DefaultModel(), {}, options);
  ASSERT_GE(e.steps.size(), 2u) << e.stop_reason;
  const StepRecord& first = e.steps[0];
  ASSERT_TRUE(first.action.has_value()) << e.stop_reason;
  EXPECT_TRUE(first.action->thread_back);
  EXPECT_FALSE(first.other_end_first);
  const StepRecord& second = e.steps[1];
  ASSERT_TRUE(second.action.has_value()) << second.decision;
  EXPECT_FALSE(second.planned_on_first_frame);
  ASSERT_TRUE(second.other_end_first) << "the kept move was made, or none was kept";
  EXPECT_TRUE(second.action->thread_back);
  // The picks at the two ends of the true rope: far apart along it.
  EXPECT_GT(std::abs(second.true_pick_s_m - first.true_pick_s_m), 0.3)
      << first.true_pick_s_m << " then " << second.true_pick_s_m;
  const nlohmann::json j = EpisodeJson(e);
  EXPECT_TRUE(j["steps"][1].value("other_end_first", false));
  EXPECT_FALSE(j["steps"][0].contains("other_end_first"));
  const EpisodeResult back = EpisodeFromJson(j, "episode");
  EXPECT_TRUE(back.steps[1].other_end_first);
  EXPECT_FALSE(back.steps[0].other_end_first);
}

// After-move weights that show where they read: rewarding segments left out (phi1 < 0),
// they make a rope of few segments, fewer of whose ends and crossings lie where the true
// ones do.
inference::Model FewSegmentsWeights() {
  inference::Model m = inference::DefaultModel();
  m.w[0] = -40;  // phi1, the segments included
  return m;
}

// The after-move weights read the frames after a move and only those: the first frame, and
// so the first move, come out as with the episode's model, and the same frame after that
// move is read differently.
TEST(AfterMoveModel, ReadsOnlyTheFramesAfterAMove) {
  if (sim::testing::kUnderAsan) GTEST_SKIP() << "two whole episodes; the other tests cover the memory";
  sim::SceneSpec spec;
  spec.rope = sim::RopeType::kNylon;
  spec.configuration = 2;
  spec.seed = sim::CellSeed(901, spec.rope, 2, 0);
  EpisodeOptions options;
  EXPECT_FALSE(options.after_move_model.has_value());  // none by default
  options.max_moves = 1;
  options.foresee = false;  // no twin to simulate
  const EpisodeResult plain = RunEpisode(spec, inference::DefaultModel(), {}, options);
  options.after_move_model = FewSegmentsWeights();
  const EpisodeResult after = RunEpisode(spec, inference::DefaultModel(), {}, options);
  ASSERT_GE(plain.steps.size(), 2u) << plain.stop_reason;
  ASSERT_GE(after.steps.size(), 2u) << after.stop_reason;
  const StepRecord& a0 = plain.steps[0];
  const StepRecord& b0 = after.steps[0];
  EXPECT_EQ(a0.perceived_gauss_code, b0.perceived_gauss_code);
  EXPECT_EQ(a0.match.nodes_right, b0.match.nodes_right);
  ASSERT_TRUE(a0.action.has_value() && b0.action.has_value()) << plain.stop_reason;
  EXPECT_EQ(a0.action->type, b0.action->type);
  EXPECT_NEAR((a0.pick_T - b0.pick_T).norm(), 0.0, 1e-9);
  const StepRecord& a1 = plain.steps[1];
  const StepRecord& b1 = after.steps[1];
  EXPECT_EQ(a1.move, 1);
  EXPECT_EQ(a1.true_gauss_code, b1.true_gauss_code);  // the same move made, the same frame
  EXPECT_LT(b1.match.nodes_right, a1.match.nodes_right)
      << "after-move weights " << b1.match.nodes_right << " of " << b1.match.nodes_total << ", the episode's "
      << a1.match.nodes_right << " of " << a1.match.nodes_total;
  // The episode says which weights read the frames after a move; the JSON keeps it.
  EXPECT_TRUE(plain.after_move_weights.empty());
  EXPECT_EQ(after.after_move_weights.rfind("w = (-40, ", 0), 0u) << after.after_move_weights;
  EXPECT_FALSE(EpisodeJson(plain).contains("after_move_weights"));
  EXPECT_EQ(EpisodeFromJson(EpisodeJson(after), "episode").after_move_weights, after.after_move_weights);
}

// The move is kept only where it acts: not without the thread-back it keeps, nor where the
// moves are planned on twins or on each frame's truth.
TEST(OtherEndFromFirstFrame, IsKeptOnlyWhereItActs) {
  EpisodeOptions options;
  EXPECT_TRUE(KeepsOtherEndMove(options));  // the default
  const auto keeps = [&](auto change) {
    EpisodeOptions o = options;
    change(o);
    return KeepsOtherEndMove(o);
  };
  EXPECT_FALSE(keeps([](EpisodeOptions& o) { o.other_end_from_first_frame = false; }));
  EXPECT_FALSE(keeps([](EpisodeOptions& o) { o.candidates.thread_back = false; }));
  EXPECT_FALSE(keeps([](EpisodeOptions& o) { o.follow_twin = true; }));
  EXPECT_FALSE(keeps([](EpisodeOptions& o) { o.rehearse_candidates = 1; }));
  EXPECT_FALSE(keeps([](EpisodeOptions& o) { o.oracle_perception = true; }));
  EXPECT_TRUE(keeps([](EpisodeOptions& o) { o.foresee = false; }));  // the twin is only its foresight
}

// On a granny (dev seed 4344) the first move threads one end back and leaves the other
// knot; the other end's move kept from the first frame is made second, in the record and its
// JSON, foreseen on the first move's twin, whose result ends the episode or not.
TEST(OtherEndFromFirstFrame, TheKeptMoveIsMadeSecondOnAGranny) {
  EpisodeOptions options;
  EXPECT_TRUE(options.other_end_from_first_frame);  // the default
  options.other_end_max_shift_diameters = 0;
  EXPECT_THROW(options.Validate(), Error);
  options.other_end_max_shift_diameters = 1.5;
  if (sim::testing::kUnderAsan) GTEST_SKIP() << "a whole episode with its twins; the other tests cover the memory";
  const EpisodeResult e = TwoMovesOnAGranny(options);
  ASSERT_GE(e.steps.size(), 2u) << e.stop_reason;
  const StepRecord& first = e.steps[0];
  ASSERT_TRUE(first.action.has_value()) << e.stop_reason;
  EXPECT_TRUE(first.action->thread_back);
  EXPECT_FALSE(first.planned_on_first_frame);
  const StepRecord& second = e.steps[1];
  ASSERT_TRUE(second.action.has_value()) << second.decision;
  ASSERT_TRUE(second.planned_on_first_frame) << "no move kept, or its grasps moved";
  EXPECT_TRUE(second.action->thread_back);
  EXPECT_NE(second.action->end, first.action->end);
  // Judged on the first frame's crossings, in its frame: a wrong one of either would name
  // crossings the truth does not have there, or a pick off the rope the move displaces.
  EXPECT_TRUE(second.move_correct) << second.move_judgement;
  ASSERT_EQ(second.foresight.choice, 0) << second.foresight.note;  // made on the first move's twin
  if (second.foresight.predicted_untangled && !second.outcome.grasp_slipped) {
    ASSERT_GE(e.steps.size(), 3u);
    EXPECT_EQ(e.steps[2].decision, "foreseen untangled");
  }
  const nlohmann::json j = EpisodeJson(e);
  EXPECT_TRUE(j["steps"][1].value("planned_on_first_frame", false));
  EXPECT_FALSE(j["steps"][0].contains("planned_on_first_frame"));
  const EpisodeResult back = EpisodeFromJson(j, "episode");
  EXPECT_TRUE(back.steps[1].planned_on_first_frame);
  EXPECT_FALSE(back.steps[0].planned_on_first_frame);
  // The report says where the move was planned, and whose crossing labels it names.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "tangled_other_end_report";
  std::filesystem::remove_all(dir);
  WriteEpisodeReport(dir, e);
  std::ifstream in(dir / "report.html");
  const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(html.find("planned on the first frame and kept since"), std::string::npos);
  EXPECT_NE(html.find("On the first move's twin it left"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(PiledPoints, CountsRopePointsAboveTheHeightInRopeDiameters) {
  perception::PerceptionResult p;
  p.segments.rope_diameter_m = 0.01;
  for (double z : {0.005, 0.018, 0.02, 0.026, 0.031, 0.04}) p.rope_points_W.push_back(Vec3(0.1, -0.2, z));
  EXPECT_EQ(PiledPoints(p, 2.5), 3);
  EXPECT_EQ(PiledPoints(p, 3.5), 1);
  p.segments.rope_diameter_m = 0.02;  // the same heights are half as many diameters
  EXPECT_EQ(PiledPoints(p, 2.5), 0);
}

// The check must not fire on knots lying loose as laid, or the loop could never stop on a
// rope seen untangled with crossings left: on settled scenes of every rope, the tops of
// crossing strands stay below 2.5 d.
TEST(PiledPoints, LooseSettledKnotsHaveNoPile) {
  const EpisodeOptions defaults;
  for (int i = 0; i < 5; ++i) {
    sim::SceneSpec spec;
    spec.rope = static_cast<sim::RopeType>(i);
    spec.configuration = 1 + (3 * i + 2) % 10;
    spec.seed = sim::CellSeed(4243, spec.rope, spec.configuration, 0);
    const sim::Scene scene(spec);
    const inference::InferResult r = inference::InferRope(scene.Render(0).cloud, inference::DefaultModel());
    ASSERT_TRUE(r.ok()) << spec.configuration;
    EXPECT_LT(PiledPoints(r.perception, defaults.pile_height_diameters), defaults.pile_min_points)
        << sim::ToString(spec.rope) << " configuration " << spec.configuration;
  }
}

// The loop on the simulator. A few seeded scenes per property: each costs a settle and
// several inferences.
TEST(ClosedLoop, ARopeWithoutCrossingsIsSeenUntangledAndNotTouched) {
  for (sim::RopeType rope : {sim::RopeType::kNylon, sim::RopeType::kPower}) {
    sim::SceneSpec spec;
    spec.rope = rope;
    spec.configuration = 0;
    for (int i = 0; i <= 40; ++i) spec.curve_W.push_back(Vec3(-0.3 + 0.015 * i, 0.08 * std::sin(0.15 * i), 0));
    spec.seed = 11;
    const EpisodeResult e = RunEpisode(spec, inference::DefaultModel(), {});
    EXPECT_EQ(e.initial_crossings, 0);
    EXPECT_EQ(e.moves, 0);
    EXPECT_TRUE(e.untangled);
    EXPECT_TRUE(e.perceived_untangled);
    EXPECT_EQ(e.stop_reason, "untangled");
    ASSERT_EQ(e.steps.size(), 2u);  // seen untangled, then confirmed on a second frame
    EXPECT_EQ(e.steps[0].decision, "confirm untangled");
    EXPECT_EQ(e.steps[1].decision, "untangled");
    // Both frames come before any move, so after-move weights read neither: the
    // confirmation frame too is read with the episode's model.
    if (rope != sim::RopeType::kNylon || sim::testing::kUnderAsan) continue;
    EpisodeOptions with_after;
    with_after.after_move_model = FewSegmentsWeights();
    const EpisodeResult a = RunEpisode(spec, inference::DefaultModel(), {}, with_after);
    ASSERT_EQ(a.steps.size(), e.steps.size());
    for (std::size_t i = 0; i < e.steps.size(); ++i) {
      EXPECT_EQ(a.steps[i].match.nodes_right, e.steps[i].match.nodes_right) << "step " << i;
      EXPECT_EQ(a.steps[i].decision, e.steps[i].decision) << "step " << i;
    }
  }
}

TEST(ClosedLoop, EpisodesOnKnotsEndWithAReasonAndTheirStepsAreJudgedOnTheTruth) {
  const std::set<std::string> reasons = {"untangled",          "foreseen untangled", "move limit",
                                         "no feasible action", "no candidate action", "tight knot"};
  for (int configuration : {1, 4}) {
    sim::SceneSpec spec;
    spec.configuration = configuration;
    spec.seed = 100 + configuration;
    EpisodeOptions options;
    options.max_moves = 1;
    int callbacks = 0;
    const EpisodeResult e = RunEpisode(spec, inference::DefaultModel(), {}, options,
                                       [&](const EpisodeResult&, const StepRecord&) { ++callbacks; });
    EXPECT_TRUE(reasons.count(e.stop_reason)) << e.stop_reason;
    ASSERT_FALSE(e.steps.empty());
    EXPECT_EQ(callbacks, static_cast<int>(e.steps.size()));
    EXPECT_LE(e.moves, 1);
    EXPECT_GE(e.optimal_moves, 1);
    EXPECT_EQ(e.steps.front().true_gauss_code, e.initial_gauss_code);
    EXPECT_EQ(e.steps.front().true_crossings, e.initial_crossings);
    int executed = 0;
    for (const StepRecord& s : e.steps) {
      EXPECT_LE(s.match.nodes_right, s.match.nodes_total);
      EXPECT_EQ(s.match.nodes_total, std::max(s.true_crossings, s.perceived_crossings) + 2);
      if (s.action) {
        ++executed;
        EXPECT_FALSE(s.move_judgement.empty());
        EXPECT_EQ(s.move_correct, s.move_judgement == "correct");
        EXPECT_GE(s.attempts, 1);
      }
    }
    EXPECT_EQ(executed, e.moves);
    // The final truth is what the episode reports.
    const nlohmann::json j = EpisodeJson(e);
    EXPECT_EQ(j["untangled"], e.untangled);
    EXPECT_EQ(j["steps"].size(), e.steps.size());
  }
}

}  // namespace
}  // namespace tangled::experiments
