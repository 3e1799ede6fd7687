// tangled plan / untangle / experiment / demo / action-trials / train-actions: what a user
// sees, bad input included.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../test_util.h"
#include "tangled/core/atomic_file.h"
#include "tangled/inference/score.h"
#include "tangled/manipulation/actions.h"

namespace tangled {
namespace {

using testing_util::CountFiles;
using testing_util::FreshDir;
using testing_util::RunCli;

int Lines(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

TEST(PlanCli, ChoosesAnActionForASimulatedCloud) {
  const auto dir = FreshDir("plan_cli");
  ASSERT_EQ(RunCli("simulate --knot figure-eight --rope poly --seed 3 --out " + (dir / "scene").string()).exit_code, 0);
  const auto r = RunCli("plan " + (dir / "scene").string() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j["action"].is_object()) << r.out;
  for (const char* key : {"type", "pick_m", "drop_m", "hold_m", "score"}) EXPECT_TRUE(j["action"].contains(key)) << key;
  EXPECT_EQ(j["action"]["pick_m"].size(), 3u);
  EXPECT_EQ(j["action"]["drop_m"].size(), 2u);
  EXPECT_TRUE(j["action"]["feasible"].get<bool>());
  EXPECT_LE(j["runners_up"].size(), 3u);
  // The thread-back comes first by default, and --no-thread-back takes it out of the list.
  EXPECT_TRUE(j["action"]["thread_back"].get<bool>()) << j["action"].dump();
  const auto off = RunCli("plan " + (dir / "scene").string() + " --json --no-thread-back");
  ASSERT_EQ(off.exit_code, 0) << off.err;
  const nlohmann::json k = nlohmann::json::parse(off.out);
  ASSERT_TRUE(k["action"].is_object()) << off.out;
  EXPECT_FALSE(k["action"]["thread_back"].get<bool>());
  for (const auto& a : k["runners_up"]) EXPECT_FALSE(a["thread_back"].get<bool>()) << a.dump();
  // The plain summary names the move and its three points.
  const auto text = RunCli("plan " + (dir / "scene" / "cloud.pcd").string());
  ASSERT_EQ(text.exit_code, 0) << text.err;
  for (const char* word : {"action:", "pick:", "drop:", "hold:"}) EXPECT_NE(text.out.find(word), std::string::npos);
}

TEST(PlanCli, BadInputIsOneLineAndExitCodeOne) {
  const auto dir = FreshDir("plan_cli_bad");
  WriteFileAtomically(dir / "empty.pcd", "");
  for (const std::string& cloud : {(dir / "missing.pcd").string(), (dir / "empty.pcd").string()}) {
    const auto r = RunCli("plan " + cloud);
    EXPECT_EQ(r.exit_code, 1) << cloud;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_TRUE(r.out.empty());
  }
  WriteFileAtomically(dir / "bad_model.json", R"({"format": "tangled-inference-model", "version": 1,
    "weights": {"phi1": 1, "phi2": 1, "phi3": 1, "phi4": 1, "phi5": 1, "phi6": 1, "phi7": 1, "phi8": 1},
    "actions": {"weights": {"chi1": 1}}})");
  ASSERT_EQ(RunCli("simulate --knot 1 --seed 2 --out " + (dir / "scene").string()).exit_code, 0);
  const auto m = RunCli("plan " + (dir / "scene").string() + " --model " + (dir / "bad_model.json").string());
  EXPECT_EQ(m.exit_code, 1);
  EXPECT_NE(m.err.find("actions.weights.chi2"), std::string::npos) << m.err;
}

TEST(UntangleCli, UsageErrorsExitTwoOrOne) {
  EXPECT_EQ(RunCli("untangle --knot 1 --curve x.csv").exit_code, 2);  // excluded together
  const auto none = RunCli("untangle");
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_NE(none.err.find("exactly one of --knot"), std::string::npos) << none.err;
  const auto bad = RunCli("untangle --knot 1 --max-moves -3");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("--max-moves"), std::string::npos) << bad.err;
  EXPECT_EQ(RunCli("untangle --knot 42").exit_code, 1);
  EXPECT_EQ(RunCli("experiment --seeds 0").exit_code, 1);
  // The off-switch of the default --robust-untangled parses (exit 1 is the --seeds check, 2 a parse error).
  EXPECT_EQ(RunCli("experiment --trust-untangled --seeds 0").exit_code, 1);
  EXPECT_EQ(RunCli("untangle --trust-untangled").exit_code, 1);
  EXPECT_EQ(RunCli("experiment --always-doubt --seeds 0").exit_code, 1);
  EXPECT_EQ(RunCli("untangle --always-doubt").exit_code, 1);
  EXPECT_EQ(RunCli("experiment --foresee --seeds 0").exit_code, 1);
  EXPECT_EQ(RunCli("experiment --no-foresee --seeds 0").exit_code, 1);
  EXPECT_EQ(RunCli("experiment --follow-twin --seeds 0").exit_code, 1);
  const auto candidates = RunCli("untangle --knot 1 --foresee-candidates 0");
  EXPECT_EQ(candidates.exit_code, 1);
  EXPECT_NE(candidates.err.find("foresee_candidates"), std::string::npos) << candidates.err;
  const auto follow = RunCli("untangle --knot 1 --follow-twin --no-foresee");
  EXPECT_EQ(follow.exit_code, 1);
  EXPECT_NE(follow.err.find("follow_twin needs foresee"), std::string::npos) << follow.err;
  const auto check = RunCli("untangle --knot 1 --check-foreseen-stop --no-foresee");
  EXPECT_EQ(check.exit_code, 1);
  EXPECT_NE(check.err.find("check_foreseen_stop needs foresee"), std::string::npos) << check.err;
  const auto second = RunCli("untangle --knot 1 --second-move-on-twin --follow-twin");
  EXPECT_EQ(second.exit_code, 1);
  EXPECT_NE(second.err.find("second_move_on_twin needs foresee without follow_twin"), std::string::npos) << second.err;
  const auto trials = RunCli("untangle --knot 1 --second-move-trials 4 --second-move-on-twin");
  EXPECT_EQ(trials.exit_code, 1);
  EXPECT_NE(trials.err.find("second_move_trials needs foresee without"), std::string::npos) << trials.err;
  const auto checks = RunCli("untangle --knot 1 --second-move-trials 4 --second-move-trial-checks 9");
  EXPECT_EQ(checks.exit_code, 1);
  EXPECT_NE(checks.err.find("second_move_trial_checks"), std::string::npos) << checks.err;
  const auto same = RunCli("untangle --knot 1 --foreseen-stop-same-knot 3 --check-foreseen-stop");
  EXPECT_EQ(same.exit_code, 1);
  EXPECT_NE(same.err.find("foreseen_stop_same_knot_frames needs foresee without"), std::string::npos) << same.err;
  const auto frames = RunCli("untangle --knot 1 --foreseen-stop-same-knot 9");
  EXPECT_EQ(frames.exit_code, 1);
  EXPECT_NE(frames.err.find("foreseen_stop_same_knot_frames"), std::string::npos) << frames.err;
  const auto shift = RunCli("untangle --knot 1 --other-end-from-first-frame --other-end-max-shift 0");
  EXPECT_EQ(shift.exit_code, 1);
  EXPECT_NE(shift.err.find("other_end_max_shift_diameters"), std::string::npos) << shift.err;
  const auto turns = RunCli("untangle --knot 1 --thread-back-rotations=-0.6,2");
  EXPECT_EQ(turns.exit_code, 1);
  EXPECT_NE(turns.err.find("thread_back_rotations_rad[] = 2"), std::string::npos) << turns.err;
  const auto on_frame = RunCli("untangle --knot 1 --other-end-on-frame --no-other-end-from-first-frame");
  EXPECT_EQ(on_frame.exit_code, 1);
  EXPECT_NE(on_frame.err.find("other_end_on_frame needs the other end's move kept"), std::string::npos) << on_frame.err;
  for (const char* flag : {"--other-end-from-first-frame", "--no-other-end-from-first-frame",
                           "--thread-back-follow-end", "--thread-back-straight", "--check-foreseen-stop",
                           "--other-end-hold-by-direction", "--second-move-on-twin", "--second-move-trials=3",
                           "--second-move-trials-per-family=2", "--foreseen-stop-same-knot=3",
                           "--other-end-on-frame", "--past-laid-end", "--thread-back-rotations=-1.2,0,1.2"}) {
    const auto parses = RunCli(std::string("experiment --seeds 0 ") + flag);  // refused for --seeds only
    EXPECT_EQ(parses.exit_code, 1);
    EXPECT_NE(parses.err.find("--seeds"), std::string::npos) << parses.err;
  }
  EXPECT_EQ(RunCli("experiment --ropes silk").exit_code, 1);
  const auto rehearse = RunCli("untangle --knot 1 --rehearse -1");
  EXPECT_EQ(rehearse.exit_code, 1);
  EXPECT_NE(rehearse.err.find("rehearse_candidates"), std::string::npos) << rehearse.err;
  const auto per_family = RunCli("untangle --knot 1 --rehearse 2 --rehearse-per-family 0");
  EXPECT_EQ(per_family.exit_code, 1);
  EXPECT_NE(per_family.err.find("rehearse_per_family"), std::string::npos) << per_family.err;
  const auto dir = FreshDir("experiment_bad_rehearse");
  EXPECT_EQ(RunCli("experiment --rehearse 101 --out " + (dir / "run").string()).exit_code, 1);
  EXPECT_FALSE(std::filesystem::exists(dir / "run"));  // refused before the folder is made
  EXPECT_EQ(RunCli("untangle --knot 1 --rehearse 101 --frames " + (dir / "frames").string()).exit_code, 1);
  EXPECT_FALSE(std::filesystem::exists(dir / "frames"));
  const auto after = RunCli("experiment --after-move-model " + (dir / "none.json").string() + " --out " +
                            (dir / "after").string());
  EXPECT_EQ(after.exit_code, 1);
  EXPECT_NE(after.err.find("none.json"), std::string::npos) << after.err;
  EXPECT_EQ(std::count(after.err.begin(), after.err.end(), '\n'), 1) << after.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "after"));  // refused before the folder is made
  const auto untangle_after = RunCli("untangle --knot 1 --after-move-model " + (dir / "none.json").string() +
                                     " --frames " + (dir / "after_frames").string());
  EXPECT_EQ(untangle_after.exit_code, 1);
  EXPECT_EQ(std::count(untangle_after.err.begin(), untangle_after.err.end(), '\n'), 1) << untangle_after.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "after_frames"));
}

// action-trials refuses, before running any trial, what would otherwise give no trials or
// lose the film at the end.
TEST(ActionTrialsCli, BadFamiliesAndFilmOptionsAreRefusedUpFront) {
  const auto dir = FreshDir("action_trials_cli");
  struct Case {
    std::string args, message;
  };
  for (const Case& c : {Case{"--families pull_C", "'pull_C' is not a move family"},
                        Case{"--families pull_A,pull_A", "'pull_A' is named twice"},
                        Case{"--families loop_along_B", "needs --loop-along-end-piece"},
                        Case{"--no-thread-back --families thread_back_A", "is off with --no-thread-back"},
                        Case{"--film " + (dir / "f").string() + " --film-every 0", "--film-every"},
                        Case{"--film " + (dir / "file.txt" / "f").string(), "film folder"}}) {
    if (c.message == "film folder") WriteFileAtomically(dir / "file.txt", "not a folder");
    const auto r = RunCli("action-trials --knots 1 --ropes nylon " + c.args);
    EXPECT_EQ(r.exit_code, 1) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "f"));
}

TEST(UntangleCli, OneEpisodeAsJsonAndAsAReport) {
  const auto dir = FreshDir("untangle_cli");
  const auto r = RunCli("untangle --knot 4 --rope hose --seed 5 --max-moves 1 --json --out " + (dir / "report").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  for (const char* key : {"untangled", "moves", "optimal_moves", "steps", "stop_reason"}) EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_TRUE(j["untangled"].is_boolean());
  EXPECT_LE(j["moves"].get<int>(), 1);
  ASSERT_FALSE(j["steps"].empty());
  for (const auto& s : j["steps"]) {
    EXPECT_TRUE(s["perceived"].contains("gauss_code"));
    EXPECT_TRUE(s["true"].contains("gauss_code"));
    if (s.contains("action")) {
      EXPECT_TRUE(s["executed_ok"].is_boolean());
    }
  }
  // One progress line per step on stderr.
  EXPECT_EQ(Lines(r.err), static_cast<int>(j["steps"].size())) << r.err;
  const std::string html = ReadFile(dir / "report" / "report.html");
  EXPECT_NE(html.find("</html>"), std::string::npos);
  EXPECT_NE(html.find("step0_rgb.png"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "report" / "step0_truth.svg"));
  EXPECT_TRUE(std::filesystem::exists(dir / "report" / "episode.json"));
  // An executed move is shown as it happened, frame by frame, from t = 0 to rest.
  const bool moved = !j["steps"].empty() && j["steps"][0].contains("action") &&
                     j["steps"][0]["outcome"]["status"] == "executed";
  if (moved) {
    EXPECT_NE(html.find("the move as simulated"), std::string::npos);
    EXPECT_NE(html.find(">t = 0.0 s<"), std::string::npos);
    EXPECT_NE(html.find(">t = 1.0 s<"), std::string::npos);
  }
}

TEST(ExperimentCli, ATinyTableThreeWithTheFiles) {
  const auto dir = FreshDir("experiment_cli");
  const auto frames = FreshDir("experiment_cli_frames");
  const auto r = RunCli("experiment --ropes power --knots 4 --max-moves 1 --json --out " + dir.string() +
                        " --frames " + frames.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["episodes"], 1);
  EXPECT_EQ(j["robust_untangled"], true);  // the default; --trust-untangled turns it off
  EXPECT_EQ(j["trust_after_untying_move"], true);  // the default; --always-doubt turns it off
  EXPECT_EQ(j["foresee"], true);                    // the default; --no-foresee turns it off
  EXPECT_TRUE(j["by_rope"].contains("power"));
  for (const char* key : {"node_inference", "rope_inference", "move_inference", "move_execution", "untangled"})
    EXPECT_TRUE(j["average"].contains(key)) << key;
  // table3.md, table3.json, episodes.json, run.json and episodes/ (one file per finished
  // episode); no temporaries.
  EXPECT_EQ(CountFiles(dir), 5);
  EXPECT_EQ(CountFiles(dir / "episodes"), 1);
  EXPECT_TRUE(std::filesystem::exists(dir / "episodes" / "power-04-figure-eight-0.json"));

  // Resumed, the finished episode is read back, not run again: the same table.
  const auto resumed = RunCli("experiment --ropes power --knots 4 --max-moves 1 --json --resume --out " + dir.string() +
                              " --frames " + frames.string());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("1 of 1 episodes already finished"), std::string::npos) << resumed.err;
  EXPECT_EQ(nlohmann::json::parse(resumed.out), j);
  // The kept other-end move and the tip carried along its end piece are on by default and
  // in run.json; resumed without one, refused with the way to resume a run from before it.
  struct DefaultOn {
    const char* key;
    const char* off_flag;
    const char* option;
  };
  for (const DefaultOn& d : {DefaultOn{"other_end_from_first_frame", "--no-other-end-from-first-frame",
                                       "--other-end-from-first-frame/--no-other-end-from-first-frame"},
                             DefaultOn{"thread_back_follow_end", "--thread-back-straight",
                                       "--thread-back-follow-end/--thread-back-straight"}}) {
    SCOPED_TRACE(d.key);
    EXPECT_EQ(nlohmann::json::parse(ReadFile(dir / "run.json")).value(d.key, false), true);
    const auto without = RunCli(std::string("experiment --ropes power --knots 4 --max-moves 1 --resume ") + d.off_flag +
                                " --out " + dir.string() + " --frames " + frames.string());
    EXPECT_EQ(without.exit_code, 1);
    EXPECT_NE(without.err.find(std::string(d.option) + " true"), std::string::npos) << without.err;
    EXPECT_NE(without.err.find(std::string("resume with ") + d.off_flag), std::string::npos) << without.err;
  }
  // No after-move model is in run.json unless given; resumed with one, refused naming it.
  EXPECT_FALSE(nlohmann::json::parse(ReadFile(dir / "run.json")).contains("after_move_model_hash"));
  const std::filesystem::path after_model = FreshDir("experiment_cli_after") / "model.json";
  WriteFileAtomically(after_model, inference::ModelToJson(inference::DefaultModel()));
  const auto with_after = RunCli("experiment --ropes power --knots 4 --max-moves 1 --resume --after-move-model " +
                                 after_model.string() + " --out " + dir.string() + " --frames " + frames.string());
  EXPECT_EQ(with_after.exit_code, 1);
  EXPECT_NE(with_after.err.find("--after-move-model (its content)"), std::string::npos) << with_after.err;
  // `table3` tabulates the saved episodes again: the folder (its episodes/ files) and
  // episodes.json give the same table; a file that holds no episode is refused.
  for (const std::string& input : {dir.string(), (dir / "episodes.json").string()}) {
    const auto table = RunCli("table3 --json " + input);
    ASSERT_EQ(table.exit_code, 0) << table.err;
    const nlohmann::json t = nlohmann::json::parse(table.out);
    EXPECT_EQ(t["average"], j["average"]) << input;
    EXPECT_EQ(t["by_configuration"], j["by_configuration"]) << input;
  }
  EXPECT_EQ(nlohmann::json::parse(RunCli("table3 --json " + dir.string()).out)["max_moves"], 1);  // run.json's
  const auto not_episodes = RunCli("table3 " + (dir / "table3.json").string());
  EXPECT_EQ(not_episodes.exit_code, 1);
  EXPECT_NE(not_episodes.err.find("table3.json: a Table III, not episodes"), std::string::npos) << not_episodes.err;
  const auto twice = RunCli("table3 " + dir.string() + " " + (dir / "episodes.json").string());
  EXPECT_EQ(twice.exit_code, 1);
  EXPECT_NE(twice.err.find("hold the same episode"), std::string::npos) << twice.err;
  // A run on another base seed (its episode another scene) is pooled with it; one with
  // other options is not.
  const auto other_seed = FreshDir("experiment_cli_seed");
  std::filesystem::create_directories(other_seed / "episodes");
  nlohmann::json run = nlohmann::json::parse(ReadFile(dir / "run.json"));
  run["seed"] = run["seed"].get<std::uint64_t>() + 1000;
  WriteFileAtomically(other_seed / "run.json", run.dump());
  nlohmann::json episode = nlohmann::json::parse(ReadFile(dir / "episodes" / "power-04-figure-eight-0.json"));
  episode["seed"] = episode["seed"].get<std::uint64_t>() + 1;
  WriteFileAtomically(other_seed / "episodes" / "power-04-figure-eight-0.json", episode.dump());
  const auto pooled = RunCli("table3 --json " + dir.string() + " " + other_seed.string());
  ASSERT_EQ(pooled.exit_code, 0) << pooled.err;
  const nlohmann::json p = nlohmann::json::parse(pooled.out);
  EXPECT_EQ(p["episodes"], 2);
  EXPECT_EQ(p["seed"], nlohmann::json::array({run["seed"].get<std::uint64_t>() - 1000, run["seed"]}));
  run["max_moves"] = 3;
  WriteFileAtomically(other_seed / "run.json", run.dump());
  const auto other_options = RunCli("table3 " + dir.string() + " " + other_seed.string());
  EXPECT_EQ(other_options.exit_code, 1);
  EXPECT_NE(other_options.err.find("--max-moves 3"), std::string::npos) << other_options.err;

  // A new run into the folder would overwrite the finished episodes: refused.
  const auto again = RunCli("experiment --ropes power --knots 4 --max-moves 1 --out " + dir.string());
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.err.find("holds 1 finished episodes of an earlier run: add --resume"), std::string::npos)
      << again.err;
  // An episode file that is not one is named.
  const auto episode_file = dir / "episodes" / "power-04-figure-eight-0.json";
  const std::string saved = ReadFile(episode_file);
  WriteFileAtomically(episode_file, "{\"rope\": ");
  const auto corrupt = RunCli("experiment --ropes power --knots 4 --max-moves 1 --resume --out " + dir.string() +
                              " --frames " + frames.string());
  EXPECT_EQ(corrupt.exit_code, 1);
  EXPECT_NE(corrupt.err.find("power-04-figure-eight-0.json: not valid JSON"), std::string::npos) << corrupt.err;
  // An interrupted run (its episode file missing) is resumed by running the episode again:
  // the same episode, the same table.
  std::filesystem::remove(episode_file);
  const auto rerun = RunCli("experiment --ropes power --knots 4 --max-moves 1 --json --resume --out " + dir.string() +
                            " --frames " + frames.string());
  ASSERT_EQ(rerun.exit_code, 0) << rerun.err;
  EXPECT_NE(rerun.err.find("0 of 1 episodes already finished"), std::string::npos) << rerun.err;
  EXPECT_EQ(nlohmann::json::parse(rerun.out)["average"], j["average"]);
  auto steps_without_times = [](const std::string& text) {
    nlohmann::json steps = nlohmann::json::parse(text)["steps"];
    for (auto& step : steps) step.erase("infer_ms");
    return steps;
  };
  EXPECT_EQ(steps_without_times(ReadFile(episode_file)), steps_without_times(saved));
  // A run with other options is not resumed into it.
  const auto other = RunCli("experiment --ropes power --knots 4 --max-moves 2 --resume --out " + dir.string());
  EXPECT_EQ(other.exit_code, 1);
  EXPECT_NE(other.err.find("was run with --max-moves 1, this run has 2"), std::string::npos) << other.err;

  // Every perceived frame was written as a dataset scene that `tangled eval` reads.
  const nlohmann::json episodes = nlohmann::json::parse(ReadFile(dir / "episodes.json"));
  const std::size_t steps = episodes.at(0).at("steps").size();
  const nlohmann::json index = nlohmann::json::parse(ReadFile(frames / "index.json"));
  ASSERT_EQ(index["scenes"].size(), steps);
  EXPECT_EQ(index["scenes"][0]["path"], "power/04-figure-eight/0/step0");
  EXPECT_EQ(index["scenes"][0]["moves_before"], 0);
  const auto eval = RunCli("eval " + frames.string() + " --json");
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  EXPECT_EQ(nlohmann::json::parse(eval.out)["scenes"], steps);
}

TEST(TrainActionsCli, LearnsWeightsFromTrialsAndRefusesBadFiles) {
  const auto dir = FreshDir("train_actions_cli");
  // Trials written by hand: within each scene the good action has the larger chi3.
  nlohmann::json trials = nlohmann::json::array();
  for (int scene = 0; scene < 6; ++scene)
    for (int k = 0; k < 3; ++k) {
      nlohmann::json chi = nlohmann::json::array();
      for (int i = 0; i < manipulation::kNumActionFeatures; ++i) chi.push_back(i == 2 ? (k == 0 ? 0.9 : -0.2 * k) : 0.1 * scene);
      trials.push_back({{"chi", chi}, {"progress", k == 0}, {"rope", "nylon"}, {"configuration", 1}, {"scene_index", scene}});
    }
  WriteFileAtomically(dir / "trials.json", trials.dump());
  const auto r = RunCli("train-actions " + (dir / "trials.json").string() + " --out " + (dir / "m.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const manipulation::ActionModel m = manipulation::ReadActionModel(dir / "m.json");
  EXPECT_GT(m.omega[2], 0.0);
  EXPECT_NO_THROW(inference::ReadModel(dir / "m.json"));  // still an inference model file
  WriteFileAtomically(dir / "bad.json", R"([{"chi": [1, 2], "progress": true}])");
  const auto bad = RunCli("train-actions " + (dir / "bad.json").string() + " --out " + (dir / "m2.json").string());
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("bad.json trial 0"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "m2.json"));
}

}  // namespace
}  // namespace tangled
