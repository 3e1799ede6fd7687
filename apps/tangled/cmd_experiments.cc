// plan, untangle, experiment and demo: choosing untangling actions for a cloud, and the
// closed loop (perceive -> choose -> execute in the simulator -> repeat) of the paper's
// §VII-B, one episode or the whole Table III.
#include <algorithm>
#include <array>
#include <map>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>

#include "commands.h"
#include "grid.h"
#include "tangled/core/atomic_file.h"
#include "tangled/core/error.h"
#include "tangled/core/json.h"
#include "tangled/core/parallel.h"
#include "tangled/core/version.h"
#include "tangled/experiments/action_trials.h"
#include "tangled/experiments/closed_loop.h"
#include "tangled/experiments/report.h"
#include "tangled/experiments/table3.h"
#include "tangled/inference/infer.h"
#include "tangled/io/point_cloud.h"
#include "tangled/manipulation/actions.h"
#include "tangled/perception/perception.h"
#include "tangled/sim/knot_library.h"
#include "tangled/sim/rope_type.h"

namespace tangled::cli {
namespace {

// Both halves of a model file: the inference weights w and the action weights ω.
struct Models {
  inference::Model inference;
  manipulation::ActionModel actions;
};

Models LoadModels(const std::string& path) {
  if (path.empty()) return {inference::DefaultModel(), manipulation::ActionModel{}};
  return {inference::ReadModel(path), manipulation::ReadActionModel(path)};
}

// The inference weights of --after-move-model FILE, if given, for the loop's frames after a move.
std::optional<inference::Model> AfterMoveModel(const std::string& path) {
  if (path.empty()) return std::nullopt;
  return inference::ReadModel(path);
}

std::string Point(const Vec3& p) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "(%.3f, %.3f, %.3f)", p.x(), p.y(), p.z());
  return buf;
}


// ---- plan ---------------------------------------------------------------------------

struct PlanCliOptions {
  std::string cloud, model;
  bool json = false;
  int runners_up = 3;
  std::uint32_t seed = 1;
  manipulation::CandidateOptions candidates;  // the thread-back flags
};

int RunPlan(const PlanCliOptions& o) {
  if (o.runners_up < 0) throw Error("--runners-up " + std::to_string(o.runners_up) + " must be >= 0");
  const io::PointCloud cloud = io::ReadCloud(o.cloud);
  const Models models = LoadModels(o.model);
  inference::InferOptions infer;
  infer.filter.seed = o.seed;
  infer.perception.table.seed = o.seed;
  const inference::InferResult r = inference::InferRope(cloud, models.inference, infer);
  if (!r.ok()) throw Error(o.cloud + ": cannot plan, perception failed (" + perception::ToString(r.perception.status) + ")");
  const std::vector<manipulation::Action> actions = experiments::PlanActions(r, cloud, models.actions, o.candidates);
  const bool has_action = !actions.empty() && actions.front().feasible;
  if (o.json) {
    nlohmann::json runners = nlohmann::json::array();
    for (std::size_t i = 1; i < actions.size() && static_cast<int>(i) <= o.runners_up; ++i)
      runners.push_back(manipulation::ActionJson(actions[i]));
    nlohmann::json j = {{"cloud", o.cloud},
                        {"gauss_code", r.knot.gauss_code},
                        {"knot", r.knot.knot},
                        {"untangled", {{"paper", r.knot.untangled_paper},
                                       {"rigorous", knot::ToString(r.knot.untangled_rigorous)}}},
                        {"candidates", actions.size()},
                        {"action", has_action ? manipulation::ActionJson(actions.front()) : nlohmann::json()},
                        {"runners_up", runners},
                        {"action_model", models.actions.description}};
    PrintJson(j);
    return 0;
  }
  std::ostringstream out;
  out << "rope:       " << r.knot.crossings.size() << " crossings, "
      << (r.knot.gauss_code.empty() ? "(no crossing)" : r.knot.gauss_code) << ", knot " << r.knot.knot
      << ", untangled " << knot::ToString(r.knot.untangled_rigorous) << "\n";
  if (actions.empty()) {
    out << "action:     none (" << (r.knot.crossings.empty() ? "no crossing to remove" : "no candidate") << ")\n";
  } else if (!has_action) {
    out << "action:     none feasible of " << actions.size() << " candidates (best refused: "
        << actions.front().infeasible_reason << ")\n";
  } else {
    const manipulation::Action& a = actions.front();
    out << "action:     " << manipulation::Describe(a) << ", score " << a.score << "\n"
        << "  pick:     " << Point(a.pick_W) << " m (table frame)\n";
    for (const Vec2& v : a.via_xy_m) out << "  via:      " << Point(Vec3(v.x(), v.y(), 0)) << " m (the carry passes here)\n";
    out << "  drop:     " << Point(Vec3(a.drop_xy_m.x(), a.drop_xy_m.y(), 0)) << " m\n"
        << "  hold:     " << Point(a.hold_W) << " m";
    if (a.hold_lift_m > 0) out << ", lifted " << a.hold_lift_m << " m";
    out << "\n";
    for (std::size_t i = 1; i < actions.size() && static_cast<int>(i) <= o.runners_up; ++i)
      out << "runner-up:  " << manipulation::Describe(actions[i]) << ", score " << actions[i].score
          << (actions[i].feasible ? "" : " (infeasible: " + actions[i].infeasible_reason + ")") << "\n";
  }
  std::cout << out.str();
  return 0;
}

// ---- untangle / demo ------------------------------------------------------------------

struct UntangleCliOptions {
  std::string knot, curve, rope = "nylon", model, after_move_model, out, frames;
  std::uint64_t seed = 0;
  int max_moves = 5;
  bool json = false;
  // The loop's decision flags (add_loop_flags) bind here; the defaults are the library's.
  experiments::EpisodeOptions loop;
};

// One progress line per step, on stderr.
void PrintStep(const experiments::StepRecord& s) {
  std::ostringstream line;
  line << "step " << s.index << " (moves " << s.move << "): ";
  if (s.perception_status != "ok") {
    line << "perception failed (" << s.perception_status << ")";
  } else {
    line << "perceived " << s.perceived_crossings << " crossing" << (s.perceived_crossings == 1 ? "" : "s") << " ("
         << s.perceived_knot << "), truth " << s.true_crossings << " (" << s.true_knot << ")";
  }
  line << " -> " << s.decision;
  if (!s.foreseen_rereads.empty()) {
    line << " (seen again:";
    for (const std::string& label : s.foreseen_rereads) line << ' ' << (label.empty() ? "not perceived" : label);
    line << ')';
  }
  if (s.foreseen_stop_overruled) line << " (foreseen untangled, seen knotted: going on)";
  if (!s.action && s.refusals > 0) line << " (" << s.refusals << " refused; first: " << s.first_refusal << ")";
  const experiments::Rehearsal& rehearsal = s.rehearsal;
  if (rehearsal.rehearsed > 0) {
    line << " (rehearsed " << rehearsal.rehearsed;
    if (rehearsal.choice > 0) line << ", chose candidate " << rehearsal.choice + 1;
    if (rehearsal.choice >= 0)
      line << "; its twin: " << (rehearsal.predicted_untangled ? "untangled, " : "") << rehearsal.predicted_crossings
           << " crossings";
    line << ")";
  }
  if (!rehearsal.note.empty()) line << " (" << rehearsal.note << ")";
  if (s.action) {
    line << ": " << manipulation::Describe(*s.action) << (s.planned_on_first_frame ? " (planned on the first frame)" : "")
         << (s.other_end_first ? " (the other end first)" : "")
         << (s.execution_ok ? ", executed" : ", execution failed")
         << ", true crossings now " << s.true_crossings_after;
  }
  const experiments::Rehearsal& foresight = s.foresight;
  if (foresight.choice == 0)
    line << (s.planned_on_twin ? " (planned on the twin; it now: " : " (foreseen: ")
         << (foresight.predicted_untangled ? "untangled" : foresight.predicted_knot) << ", "
         << foresight.predicted_crossings << " crossings)";
  else if (!foresight.note.empty())
    line << (s.planned_on_twin ? " (planned on the twin; dropped: " : " (foresight: ") << foresight.note << ")";
  std::cerr << line.str() << "\n" << std::flush;
}

sim::SceneSpec SpecOf(const UntangleCliOptions& o) {
  if (o.max_moves < 0 || o.max_moves > 100) throw Error("--max-moves " + std::to_string(o.max_moves) + " must be in 0..100");
  return SceneSpecOf(o.knot, o.curve, o.rope, o.seed, "untangle");
}

int RunUntangle(const UntangleCliOptions& o, bool demo) {
  const sim::SceneSpec spec = SpecOf(o);
  const Models models = LoadModels(o.model);
  experiments::EpisodeOptions options = o.loop;
  options.max_moves = o.max_moves;
  options.after_move_model = AfterMoveModel(o.after_move_model);
  options.keep_figures = !o.out.empty();
  options.Validate();  // before any folder is made
  if (!o.frames.empty()) {
    CreateFolder(o.frames, "frames");
    options.frames_dir = o.frames;
  }
  if (demo) {
    std::cerr << "tangled demo: " << sim::FindConfiguration(o.knot).name << " in " << o.rope << " rope, seed "
              << o.seed << "; perceive -> choose -> execute, at most " << o.max_moves << " moves\n";
  }
  const experiments::EpisodeResult e = experiments::RunEpisode(
      spec, models.inference, models.actions, options,
      [](const experiments::EpisodeResult&, const experiments::StepRecord& s) { PrintStep(s); });
  if (!o.frames.empty()) {
    WriteFileAtomically(std::filesystem::path(o.frames) / "index.json",
                        experiments::FramesIndexJson({e}).dump(1) + "\n");
  }
  if (!o.out.empty()) {
    experiments::WriteEpisodeReport(o.out, e);
    WriteFileAtomically(std::filesystem::path(o.out) / "episode.json", experiments::EpisodeJson(e).dump(2) + "\n");
  }
  if (o.json) {
    PrintJson(experiments::EpisodeJson(e));
  } else {
    std::ostringstream out;
    out << (e.untangled ? "untangled" : "NOT untangled") << " (ground truth) after " << e.moves << " move"
        << (e.moves == 1 ? "" : "s") << "; fewest possible " << e.optimal_moves << "; stopped: " << e.stop_reason
        << "; " << static_cast<int>(e.wall_s + 0.5) << " s\n";
    if (!o.out.empty()) out << "report: " << (std::filesystem::path(o.out) / "report.html").string() << "\n";
    std::cout << out.str();
  }
  return 0;
}

// ---- experiment -------------------------------------------------------------------------

struct ExperimentCliOptions {
  int seeds = 1;
  std::uint64_t seed = 1;
  std::string out, ropes, knots, model, after_move_model, frames;
  int jobs = 2;
  int max_moves = 5;
  bool json = false;
  bool resume = false;
  // The loop's decision flags (add_loop_flags) bind here; the defaults are the library's.
  experiments::EpisodeOptions loop;
};

// FNV-1a (64 bits) of `text` in hex: a content hash that is the same on every platform.
std::string ContentHash(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// The keys of a run's fingerprint (run.json) that must agree for --resume, and the option
// that sets each, for the refusal's message. ("model" is the path, for information only:
// the same model may be named another way.)
struct FingerprintKey {
  const char* key;
  const char* option;
};
constexpr FingerprintKey kFingerprintKeys[] = {
    {"version", "tangled version"},
    {"seed", "--seed"},
    {"max_moves", "--max-moves"},
    {"model_hash", "--model (its content)"},
    {"after_move_model_hash", "--after-move-model (its content)"},
    {"oracle_perception", "--oracle-perception"},
    {"robust_untangled", "--robust-untangled/--trust-untangled"},
    {"trust_after_untying_move", "--trust-after-untying/--always-doubt"},
    {"loop_along_end_piece", "--loop-along-end-piece"},
    {"loop_along_end_piece_min_curl", "--loop-along-min-curl"},
    {"thread_back", "--thread-back/--no-thread-back"},
    {"thread_back_chi5_laid", "--thread-back-chi5-laid"},
    {"thread_back_sized_carry", "--thread-back-sized-carry/--whole-carry"},
    {"thread_back_follow_end", "--thread-back-follow-end/--thread-back-straight"},
    {"thread_back_rotations_rad", "--thread-back-rotations"},
    {"node_deletion_past_laid_end", "--past-laid-end"},
    {"rehearse_candidates", "--rehearse"},
    {"rehearse_per_family", "--rehearse-per-family"},
    {"foresee", "--foresee/--no-foresee"},
    {"follow_twin", "--follow-twin"},
    {"second_move_on_twin", "--second-move-on-twin"},
    {"second_move_trials", "--second-move-trials"},
    {"second_move_trial_checks", "--second-move-trial-checks"},
    {"second_move_trials_per_family", "--second-move-trials-per-family"},
    {"other_end_from_first_frame", "--other-end-from-first-frame/--no-other-end-from-first-frame"},
    {"other_end_max_shift_diameters", "--other-end-max-shift"},
    {"other_end_hold_by_direction", "--other-end-hold-by-direction"},
    {"other_end_on_frame", "--other-end-on-frame"},
    {"foresee_candidates", "--foresee-candidates"},
    {"check_foreseen_stop", "--check-foreseen-stop"},
    {"foreseen_stop_same_knot_frames", "--foreseen-stop-same-knot"},
    {"polish_extend_ends", "the search (its end extension m9 in the polish; runs before it have none)"},
    {"frames", "--frames"},
};

// `key` of a fingerprint as JSON text; "unknown" when it has none.
std::string FingerprintValue(const nlohmann::json& fingerprint, const char* key) {
  return fingerprint.is_object() && fingerprint.contains(key) ? fingerprint[key].dump() : "unknown";
}

// The first key on which two fingerprints differ, or nullptr. For `pooling` (table3) the
// base seed and the frames folder are not compared: runs on other seeds are what a pooled
// table adds up, and where the frames went does not change a result.
const FingerprintKey* FirstDifference(const nlohmann::json& a, const nlohmann::json& b, bool pooling) {
  for (const FingerprintKey& k : kFingerprintKeys) {
    if (pooling && (k.key == std::string("frames") || k.key == std::string("seed"))) continue;
    if (FingerprintValue(a, k.key) != FingerprintValue(b, k.key)) return &k;
  }
  return nullptr;
}

// What decides an episode's outcome besides its cell, and where its frames go.
nlohmann::json RunFingerprint(const ExperimentCliOptions& o) {
  nlohmann::json fingerprint = {{"version", Version()},
          {"seed", o.seed},
          {"max_moves", o.max_moves},
          {"model", o.model.empty() ? std::string("built in") : o.model},
          {"model_hash", o.model.empty() ? std::string("built in") : ContentHash(ReadFile(o.model))},
          {"oracle_perception", o.loop.oracle_perception},
          {"robust_untangled", o.loop.robust_untangled},
          {"trust_after_untying_move", o.loop.trust_after_untying_move},
          {"polish_extend_ends", o.loop.infer.filter.polish_extend_ends},
          {"frames", o.frames.empty() ? std::string() : std::filesystem::absolute(o.frames).lexically_normal().string()}};
  // Written only when given (none by default), so that the runs without it resume and pool
  // with the runs from before the option.
  if (!o.after_move_model.empty()) {
    fingerprint["after_move_model"] = o.after_move_model;
    fingerprint["after_move_model_hash"] = ContentHash(ReadFile(o.after_move_model));
  }
  // Written only when on, so that the runs from before the option still resume.
  if (o.loop.candidates.loop_along_end_piece) fingerprint["loop_along_end_piece"] = true;
  if (o.loop.candidates.loop_along_end_piece && o.loop.candidates.loop_along_end_piece_min_curl > 0)
    fingerprint["loop_along_end_piece_min_curl"] = o.loop.candidates.loop_along_end_piece_min_curl;
  // Written only when on (now the default), so that a --no-thread-back run resumes and
  // pools with the runs from before the move.
  if (o.loop.candidates.thread_back) fingerprint["thread_back"] = true;
  // (Written only when on, and only with the move they refine: runs from before the sized
  // carry, and --whole-carry runs, have no thread_back_sized_carry key.)
  if (o.loop.candidates.thread_back && o.loop.candidates.thread_back_chi5_laid)
    fingerprint["thread_back_chi5_laid"] = true;
  if (o.loop.candidates.thread_back && o.loop.candidates.thread_back_sized_carry)
    fingerprint["thread_back_sized_carry"] = true;
  if (o.loop.candidates.thread_back && o.loop.candidates.thread_back_follow_end)
    fingerprint["thread_back_follow_end"] = true;  // (on by default; runs before it lack the key)
  if (o.loop.candidates.thread_back &&
      o.loop.candidates.thread_back_rotations_rad != manipulation::CandidateOptions{}.thread_back_rotations_rad)
    fingerprint["thread_back_rotations_rad"] = o.loop.candidates.thread_back_rotations_rad;  // (only when changed)
  if (o.loop.candidates.node_deletion_past_laid_end) fingerprint["node_deletion_past_laid_end"] = true;  // (off by default)
  if (o.loop.rehearse_candidates > 0) {
    fingerprint["rehearse_candidates"] = o.loop.rehearse_candidates;
    fingerprint["rehearse_per_family"] = o.loop.rehearse_per_family;
  }
  // Written only when on (foresight does nothing under --oracle-perception, nor its options
  // without it), so that a --no-foresee run resumes the runs from before the option.
  if (o.loop.foresee && !o.loop.oracle_perception) {
    fingerprint["foresee"] = true;
    if (o.loop.follow_twin) fingerprint["follow_twin"] = true;
    if (o.loop.second_move_on_twin) fingerprint["second_move_on_twin"] = true;
    if (o.loop.second_move_trials > 0) {
      fingerprint["second_move_trials"] = o.loop.second_move_trials;
      fingerprint["second_move_trial_checks"] = o.loop.second_move_trial_checks;
      if (o.loop.second_move_trials_per_family > 1)
        fingerprint["second_move_trials_per_family"] = o.loop.second_move_trials_per_family;
    }
    if (o.loop.foresee_candidates > 1) fingerprint["foresee_candidates"] = o.loop.foresee_candidates;
    if (o.loop.check_foreseen_stop) fingerprint["check_foreseen_stop"] = true;
    if (o.loop.foreseen_stop_same_knot_frames > 0)
      fingerprint["foreseen_stop_same_knot_frames"] = o.loop.foreseen_stop_same_knot_frames;
  }
  // Written only when it acts (on by default; not with --follow-twin, --rehearse,
  // --no-thread-back or --oracle-perception), so that the runs without it resume and pool
  // with the runs from before the option.
  if (experiments::KeepsOtherEndMove(o.loop)) {
    fingerprint["other_end_from_first_frame"] = true;
    fingerprint["other_end_max_shift_diameters"] = o.loop.other_end_max_shift_diameters;
    if (o.loop.other_end_hold_by_direction) fingerprint["other_end_hold_by_direction"] = true;  // (off by default)
    if (o.loop.other_end_on_frame) fingerprint["other_end_on_frame"] = true;                    // (off by default)
  }
  return fingerprint;
}

// OUT/episodes/<rope>-<NN-knot>-<k>.json: each episode as soon as it has finished.
std::filesystem::path EpisodeFile(const std::string& out, const GridCell& cell) {
  std::string name = cell.Folder();
  for (char& c : name)
    if (c == '/') c = '-';
  return std::filesystem::path(out) / "episodes" / (name + ".json");
}

// The saved episode files in OUT/episodes (none when the folder does not exist).
std::vector<std::filesystem::path> SavedEpisodeFiles(const std::filesystem::path& out) {
  std::vector<std::filesystem::path> files;
  const std::filesystem::path folder = out / "episodes";
  if (!std::filesystem::is_directory(folder)) return files;
  for (const auto& entry : std::filesystem::directory_iterator(folder))
    if (entry.is_regular_file() && entry.path().extension() == ".json") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  return files;
}

// How a run from before an option that is now on by default resumes: "; runs from before
// ... resume with FLAG", or "" for the other keys.
std::string ResumeHint(const std::string& key) {
  struct Hint {
    const char* key;
    const char* what;
    const char* flag;
  };
  constexpr Hint kHints[] = {
      {"foresee", "foresight", "--no-foresee"},
      {"thread_back_sized_carry", "the sized carry", "--whole-carry"},
      {"thread_back_follow_end", "the tip carried along its end piece", "--thread-back-straight"},
      {"other_end_from_first_frame", "the kept other-end move", "--no-other-end-from-first-frame"},
  };
  for (const Hint& h : kHints)
    if (key == h.key) return std::string("; runs from before ") + h.what + " resume with " + h.flag;
  return "";
}

// The episodes of `cells` already finished in o.out by a run with the same fingerprint
// (--resume); throws tangled::Error when there is no such run or a file does not fit.
// A cell's scene depends only on the seed and the cell, so a resumed run may also add
// cells (more --seeds, other --ropes or --knots).
std::vector<bool> ResumeEpisodes(const ExperimentCliOptions& o, const std::vector<GridCell>& cells,
                                 std::vector<experiments::EpisodeResult>* episodes) {
  const std::filesystem::path run_file = std::filesystem::path(o.out) / "run.json";
  if (!std::filesystem::exists(run_file))
    throw Error("--resume: " + run_file.string() + " does not exist (no experiment was started with --out there)");
  const nlohmann::json run = ReadJsonFile(run_file);
  const nlohmann::json fingerprint = RunFingerprint(o);
  if (const FingerprintKey* k = FirstDifference(run, fingerprint, false))
    throw Error("--resume: " + o.out + " was run with " + k->option + " " + FingerprintValue(run, k->key) +
                ", this run has " + FingerprintValue(fingerprint, k->key) +
                " (resume with the same options, or give another --out" + ResumeHint(k->key) + ")");
  std::vector<bool> done(cells.size(), false);
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const std::filesystem::path file = EpisodeFile(o.out, cells[i]);
    if (!std::filesystem::exists(file)) continue;
    experiments::EpisodeResult e = experiments::EpisodeFromJson(ReadJsonFile(file), file.string());
    const sim::SceneSpec spec = cells[i].Spec(o.seed);
    if (e.rope != sim::ToString(spec.rope) || e.configuration != spec.configuration || e.seed != spec.seed)
      throw Error(file.string() + ": holds another episode (" + e.rope + ", configuration " +
                  std::to_string(e.configuration) + ", seed " + std::to_string(e.seed) + ") than its cell");
    (*episodes)[i] = std::move(e);
    done[i] = true;
  }
  return done;
}

// Before a run that is not resumed: never overwrite another run's finished episodes, and
// clear the tables a previous run left, so the folder never shows a table of other options.
void StartRun(const ExperimentCliOptions& o) {
  const std::filesystem::path out = o.out;
  CreateFolder(o.out, "output");
  const std::size_t saved = SavedEpisodeFiles(out).size();
  if (saved > 0)
    throw Error(o.out + " holds " + std::to_string(saved) +
                " finished episodes of an earlier run: add --resume to continue it, or give another --out");
  for (const char* stale : {"table3.md", "table3.json", "episodes.json"}) std::filesystem::remove(out / stale);
  WriteFileAtomically(out / "run.json", RunFingerprint(o).dump(1) + "\n");
}

std::string TableMarkdown(const std::vector<experiments::EpisodeResult>& episodes, bool oracle_perception) {
  return std::string(oracle_perception ? "Moves decided and planned on the true rope (--oracle-perception).\n\n" : "") +
         experiments::Table3Markdown(episodes);
}

int RunExperiment(const ExperimentCliOptions& o) {
  if (o.seeds < 1 || o.seeds > 1000) throw Error("--seeds " + std::to_string(o.seeds) + " must be in 1..1000");
  if (o.jobs < 1 || o.jobs > 64) throw Error("--jobs " + std::to_string(o.jobs) + " must be in 1..64");
  if (o.max_moves < 0 || o.max_moves > 100) throw Error("--max-moves " + std::to_string(o.max_moves) + " must be in 0..100");
  if (o.resume && o.out.empty()) throw Error("--resume needs --out DIR, the folder of the run to resume");
  o.loop.Validate();  // before any folder is made
  const Models models = LoadModels(o.model);
  const std::optional<inference::Model> after_move_model = AfterMoveModel(o.after_move_model);
  const std::vector<GridCell> cells = GridCells(o.ropes, o.knots, o.seeds);
  std::vector<experiments::EpisodeResult> episodes(cells.size());
  std::vector<bool> done(cells.size(), false);
  if (o.resume) {
    done = ResumeEpisodes(o, cells, &episodes);
    std::cerr << "resuming " << o.out << ": " << std::count(done.begin(), done.end(), true) << " of " << cells.size()
              << " episodes already finished\n";
  } else if (!o.out.empty()) {
    StartRun(o);
  }
  if (!o.out.empty()) CreateFolder((std::filesystem::path(o.out) / "episodes").string(), "episodes");
  if (!o.frames.empty()) CreateFolder(o.frames, "frames");
  experiments::EpisodeOptions options = o.loop;
  options.max_moves = o.max_moves;
  options.after_move_model = after_move_model;
  options.frames_dir = o.frames;
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < cells.size(); ++i)
    if (!done[i]) todo.push_back(i);
  ParallelFor(todo.size(), o.jobs, "experiment", true, [&](std::size_t k) {
    const std::size_t i = todo[k];
    experiments::EpisodeOptions episode = options;
    episode.frames_prefix = cells[i].Folder();
    episodes[i] = experiments::RunEpisode(cells[i].Spec(o.seed), models.inference, models.actions, episode);
    // Saved at once, so that an interrupted run loses at most the episodes in progress.
    if (!o.out.empty())
      WriteFileAtomically(EpisodeFile(o.out, cells[i]), experiments::EpisodeJson(episodes[i]).dump(1) + "\n");
    return episodes[i].rope + " " + std::to_string(episodes[i].configuration) +
           (episodes[i].untangled ? " untangled" : " not untangled");
  });

  nlohmann::json table = experiments::Table3Json(episodes);
  table.update(RunFingerprint(o));
  table["seeds_per_cell"] = o.seeds;
  const std::string markdown = TableMarkdown(episodes, o.loop.oracle_perception);
  if (!o.out.empty()) {
    const std::filesystem::path out = o.out;
    nlohmann::json all = nlohmann::json::array();
    for (const auto& e : episodes) all.push_back(experiments::EpisodeJson(e));
    WriteFileAtomically(out / "episodes.json", all.dump(1) + "\n");
    WriteFileAtomically(out / "table3.json", table.dump(2) + "\n");
    WriteFileAtomically(out / "table3.md", markdown);
  }
  if (!o.frames.empty()) {
    nlohmann::json index = experiments::FramesIndexJson(episodes);
    index["seed"] = o.seed;
    WriteFileAtomically(std::filesystem::path(o.frames) / "index.json", index.dump(1) + "\n");
  }
  if (o.json) {
    PrintJson(table);
  } else {
    std::cout << markdown;
  }
  return 0;
}

// ---- table3 ---------------------------------------------------------------------------

struct Table3CliOptions {
  std::vector<std::string> inputs;
  bool json = false;
};

// Saved episodes, each with where it was read from, and the fingerprint (run.json) of the
// run that wrote them when there is one.
struct SavedEpisodes {
  std::vector<experiments::EpisodeResult> episodes;
  std::vector<std::string> sources;
  nlohmann::json fingerprint;  // null: unknown (no run.json beside them)
};

// The episodes in `path`: a folder written by `experiment --out` (its episodes/ files, so
// a run still going is read as far as it got) or by `untangle --out` (its episode.json),
// an episodes.json (a list) or one episode's file. An experiment's run.json, in the folder
// or beside the file, gives the fingerprint.
SavedEpisodes ReadEpisodes(const std::string& path) {
  SavedEpisodes saved;
  auto add = [&saved](const nlohmann::json& j, const std::string& where) {
    if (j.is_object() && !j.contains("rope") && (j.contains("by_rope") || j.contains("average")))
      throw Error(where + ": a Table III, not episodes (give an experiment --out folder, its episodes.json or an "
                          "episode.json)");
    saved.episodes.push_back(experiments::EpisodeFromJson(j, where));
    saved.sources.push_back(where);
  };
  const bool folder = std::filesystem::is_directory(path);
  const std::filesystem::path base = folder ? std::filesystem::path(path) : std::filesystem::path(path).parent_path();
  if (std::filesystem::is_regular_file(base / "run.json")) saved.fingerprint = ReadJsonFile(base / "run.json");
  if (folder) {
    const std::filesystem::path single = base / "episode.json";  // untangle --out
    if (!std::filesystem::is_directory(base / "episodes") && std::filesystem::exists(single)) {
      add(ReadJsonFile(single), single.string());
      return saved;
    }
    if (!std::filesystem::is_directory(base / "episodes"))
      throw Error(path + ": no episodes/ folder or episode.json (not written by `tangled experiment --out` or "
                         "`tangled untangle --out`)");
    for (const auto& file : SavedEpisodeFiles(base)) add(ReadJsonFile(file), file.string());
    return saved;
  }
  const nlohmann::json j = ReadJsonFile(path);
  if (!j.is_array()) {
    add(j, path);
  } else {
    for (std::size_t i = 0; i < j.size(); ++i) add(j[i], path + " episode " + std::to_string(i));
  }
  return saved;
}

int RunTable3(const Table3CliOptions& o) {
  std::vector<experiments::EpisodeResult> episodes;
  std::map<std::tuple<std::string, int, std::uint64_t>, std::string> seen;  // (rope, configuration, seed) -> source
  nlohmann::json fingerprint;
  std::string fingerprint_source;
  bool fingerprints_known = true;
  std::set<std::uint64_t> base_seeds;
  for (const std::string& input : o.inputs) {
    SavedEpisodes saved = ReadEpisodes(input);
    if (saved.episodes.empty()) throw Error(input + ": holds no episodes");
    // Episodes of runs with other options (moves allowed, oracle, model, ...) are not pooled;
    // runs on other base seeds are.
    if (saved.fingerprint.is_object() && saved.fingerprint.contains("seed") &&
        saved.fingerprint["seed"].is_number_unsigned())
      base_seeds.insert(saved.fingerprint["seed"].get<std::uint64_t>());
    if (saved.fingerprint.is_null()) {
      fingerprints_known = false;
    } else if (fingerprint.is_null()) {
      fingerprint = saved.fingerprint;
      fingerprint_source = input;
    } else {
      if (const FingerprintKey* k = FirstDifference(saved.fingerprint, fingerprint, true))
        throw Error(input + " was run with " + k->option + " " + FingerprintValue(saved.fingerprint, k->key) + ", " +
                    fingerprint_source + " with " + FingerprintValue(fingerprint, k->key) + ": not pooled into one table");
    }
    for (std::size_t i = 0; i < saved.episodes.size(); ++i) {
      experiments::EpisodeResult& e = saved.episodes[i];
      const auto [it, fresh] = seen.insert({{e.rope, e.configuration, e.seed}, saved.sources[i]});
      if (!fresh)
        throw Error(saved.sources[i] + " and " + it->second + " hold the same episode (" + e.rope + ", configuration " +
                    std::to_string(e.configuration) + ", seed " + std::to_string(e.seed) + "); give each episode once");
      episodes.push_back(std::move(e));
    }
  }
  const bool oracle = fingerprints_known && fingerprint.value("oracle_perception", false);
  if (o.json) {
    nlohmann::json table = experiments::Table3Json(episodes);
    if (fingerprints_known) {
      table.update(fingerprint);
      if (base_seeds.size() > 1) table["seed"] = base_seeds;  // pooled over these base seeds
    }
    PrintJson(table);
  } else {
    std::cout << TableMarkdown(episodes, oracle);
  }
  return 0;
}

// ---- action-trials ------------------------------------------------------------------------

struct TrialsCliOptions {
  int seeds = 1;
  std::uint64_t seed = 1;
  std::string ropes, knots, out, families, film;
  double film_every_s = experiments::StepFigures::kMoveFrameInterval_s;
  int jobs = 2;
  int max_trials = 8;
  manipulation::CandidateOptions candidates;  // the pull, lift, loop-along and thread-back flags
  bool twin = false;
  bool json = false;
};

// `folder`/index.html: each trial's move as simulated (a strip of top views) under what it
// did.
void WriteTrialFilms(const std::filesystem::path& folder, const std::vector<GridCell>& cells,
                     const std::vector<std::vector<experiments::ActionTrial>>& trials) {
  std::ostringstream html;
  html << "<!doctype html><html><head><meta charset=\"utf-8\"><title>action trials</title><style>"
          "body{font-family:sans-serif;margin:16px} h3{font-size:14px;margin:18px 0 4px 0} "
          "svg{width:100%;height:auto;border:1px solid #ddd}</style></head><body>";
  for (std::size_t i = 0; i < cells.size(); ++i)
    for (std::size_t k = 0; k < trials[i].size(); ++k) {
      const experiments::ActionTrial& t = trials[i][k];
      html << "<h3 id=\"" << sim::ToString(cells[i].rope) << '-' << cells[i].configuration << '-' << cells[i].index
           << '-' << k << "\">" << sim::ToString(cells[i].rope) << ", configuration " << cells[i].configuration
           << ", scene " << cells[i].index << ", trial " << k << ": " << manipulation::MoveFamily(t.action) << " — "
           << manipulation::Describe(t.action) << "; " << sim::ToString(t.outcome.status)
           << (t.outcome.grasp_slipped ? " (slipped)" : "") << "; " << t.knot_before << " → " << t.knot_after
           << ", crossings " << t.crossings_before << " → " << t.crossings_after << "</h3>"
           << experiments::MoveStripSvg(t.film, t.rope_diameter_m) << "\n";
    }
  html << "</body></html>\n";
  WriteFileAtomically(folder / "index.html", html.str());
}

int RunTrials(const TrialsCliOptions& o) {
  if (o.seeds < 1 || o.seeds > 1000) throw Error("--seeds " + std::to_string(o.seeds) + " must be in 1..1000");
  if (o.jobs < 1 || o.jobs > 64) throw Error("--jobs " + std::to_string(o.jobs) + " must be in 1..64");
  experiments::TrialOptions options;
  options.max_trials = o.max_trials;
  options.families = SplitList(o.families);
  const std::vector<std::string>& known = manipulation::MoveFamilyNames();
  for (std::size_t i = 0; i < options.families.size(); ++i) {
    const std::string& f = options.families[i];
    if (std::find(known.begin(), known.end(), f) == known.end()) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      throw Error("--families: '" + f + "' is not a move family; expected some of " + list);
    }
    if (std::find(options.families.begin(), options.families.begin() + i, f) != options.families.begin() + i)
      throw Error("--families: '" + f + "' is named twice");
    if (f.rfind("loop_along_", 0) == 0 && !o.candidates.loop_along_end_piece)
      throw Error("--families: '" + f + "' needs --loop-along-end-piece (the family is off without it)");
    if (f.rfind("thread_back_", 0) == 0 && !o.candidates.thread_back)
      throw Error("--families: '" + f + "' is off with --no-thread-back");
  }
  options.twin = o.twin;
  options.film = !o.film.empty();
  options.film_every_s = o.film_every_s;
  if (options.film && !(o.film_every_s > 0))
    throw Error("--film-every " + std::to_string(o.film_every_s) + " must be > 0");
  if (options.film) CreateFolder(o.film, "film");
  options.candidates = o.candidates;
  manipulation::Validate(options.candidates);
  const std::vector<GridCell> cells = GridCells(o.ropes, o.knots, o.seeds);
  std::vector<std::vector<experiments::ActionTrial>> trials(cells.size());
  ParallelFor(cells.size(), o.jobs, "action-trials", true, [&](std::size_t i) {
    trials[i] = experiments::RunActionTrials(cells[i].Spec(o.seed), options);
    return std::string();
  });
  // Summary by move type: executed, removed as intended, progress toward untangled.
  std::map<std::string, std::array<int, 4>> by_type;  // trials, executed ok, removed, progress
  nlohmann::json all = nlohmann::json::array();
  for (std::size_t i = 0; i < cells.size(); ++i) {
    for (const auto& t : trials[i]) {
      auto& row = by_type[manipulation::ToString(t.action.type)];
      ++row[0];
      row[1] += t.outcome.status == sim::ActionStatus::kExecuted && !t.outcome.grasp_slipped;
      row[2] += t.removed;
      row[3] += t.progress;
      nlohmann::json j = experiments::TrialJson(t);
      j["rope"] = sim::ToString(cells[i].rope);
      j["configuration"] = cells[i].configuration;
      j["scene_index"] = cells[i].index;
      all.push_back(j);
    }
  }
  if (!o.out.empty()) WriteFileAtomically(o.out, all.dump(1) + "\n");
  if (!o.film.empty()) WriteTrialFilms(o.film, cells, trials);
  nlohmann::json summary = nlohmann::json::object();
  for (const auto& [type, row] : by_type)
    summary[type] = {{"trials", row[0]}, {"executed", row[1]}, {"removed", row[2]}, {"progress", row[3]}};
  // How often the twin of the true rope foresaw what the move did: trials run on it,
  // progress foreseen right, crossings after equal, progress on the twin, on the scene.
  std::array<int, 5> twin = {0, 0, 0, 0, 0};
  for (const auto& scene_trials : trials)
    for (const auto& t : scene_trials) {
      if (!t.twin.ran) continue;
      ++twin[0];
      twin[1] += t.twin.progress == t.progress;
      twin[2] += t.twin.crossings_after == t.crossings_after;
      twin[3] += t.twin.progress;
      twin[4] += t.progress;
    }
  if (o.json) {
    const manipulation::CandidateOptions& c = o.candidates;
    nlohmann::json j = {{"by_type", summary},
                        {"trials", all.size()},
                        {"pull_factor", c.pull_factor},
                        {"lift_m", c.lift_height_m},
                        {"thread_back", c.thread_back},
                        {"thread_back_sized_carry", c.thread_back_sized_carry},
                        {"thread_back_chi5_laid", c.thread_back_chi5_laid},
                        {"thread_back_follow_end", c.thread_back_follow_end}};
    // (Only when changed, so that the default's summary reads as before.)
    if (c.thread_back_rotations_rad != manipulation::CandidateOptions{}.thread_back_rotations_rad)
      j["thread_back_rotations_rad"] = c.thread_back_rotations_rad;
    if (c.node_deletion_past_laid_end) j["node_deletion_past_laid_end"] = true;
    if (o.twin)
      j["twin"] = {{"trials", twin[0]}, {"progress_agree", twin[1]}, {"crossings_agree", twin[2]},
                   {"twin_progress", twin[3]}, {"scene_progress", twin[4]}};
    PrintJson(j);
    return 0;
  }
  std::ostringstream out;
  out << "| move | trials | executed | removed as intended | progress |\n|---|---|---|---|---|\n";
  for (const auto& [type, row] : by_type)
    out << "| " << type << " | " << row[0] << " | " << row[1] << " | " << row[2] << " | " << row[3] << " |\n";
  if (o.twin)
    out << "\ntwin: " << twin[0] << " trials ran on it; progress foreseen right " << twin[1] << " of " << twin[0]
        << " (twin " << twin[3] << ", scene " << twin[4] << " with progress), crossings after equal " << twin[2]
        << " of " << twin[0] << "\n";
  std::cout << out.str();
  return 0;
}

// ---- train-actions -----------------------------------------------------------------------

struct TrainActionsCliOptions {
  std::vector<std::string> trials;
  std::string out, base;
  double c = 1.0;
};

int RunTrainActions(const TrainActionsCliOptions& o) {
  // Trials of one scene form one ranking group: good (closer to untangled) above bad.
  std::map<std::string, std::vector<manipulation::LabelledAction>> groups;
  for (const std::string& path : o.trials) {
    const nlohmann::json all = ReadJsonFile(path);
    if (!all.is_array()) throw Error(path + ": expected the JSON array `tangled action-trials --out` writes");
    for (std::size_t i = 0; i < all.size(); ++i) {
      const nlohmann::json& t = all[i];
      const std::string where = path + " trial " + std::to_string(i);
      if (!t.is_object() || !t.contains("chi") || !t["chi"].is_array() ||
          t["chi"].size() != static_cast<std::size_t>(manipulation::kNumActionFeatures) ||
          !t.contains("progress") || !t["progress"].is_boolean())
        throw Error(where + ": needs \"chi\" (" + std::to_string(manipulation::kNumActionFeatures) +
                    " numbers) and \"progress\" (bool)");
      manipulation::LabelledAction a;
      for (int k = 0; k < manipulation::kNumActionFeatures; ++k) {
        if (!t["chi"][k].is_number()) throw Error(where + ": chi[" + std::to_string(k) + "] is not a number");
        a.chi[k] = t["chi"][k].get<double>();
      }
      a.good = t["progress"].get<bool>();
      const std::string key = path + "|" + t.value("rope", std::string()) + "|" +
                              std::to_string(t.value("configuration", 0)) + "|" +
                              std::to_string(t.value("scene_index", 0));
      groups[key].push_back(a);
    }
  }
  std::vector<std::vector<manipulation::LabelledAction>> list;
  for (auto& [key, g] : groups) list.push_back(std::move(g));
  const manipulation::ActionModel hand_set;
  const manipulation::ActionModel learned =
      manipulation::TrainActionModel(list, o.c, "ranking SVM (C = " + std::to_string(o.c) + ") on " +
                                                    std::to_string(list.size()) + " scenes of action trials");
  // The model file: the base's inference weights, with the learned "actions".
  const inference::Model base = o.base.empty() ? inference::DefaultModel() : inference::ReadModel(o.base);
  nlohmann::json model = nlohmann::json::parse(inference::ModelToJson(base));
  model["actions"] = manipulation::ActionModelJson(learned);
  WriteFileAtomically(o.out, model.dump(2) + "\n");
  std::ostringstream out;
  out << "scenes: " << list.size() << "; pairs ordered right: hand-set "
      << manipulation::PairwiseAccuracy(hand_set, list) * 100 << " %, learned "
      << manipulation::PairwiseAccuracy(learned, list) * 100 << " % (training data)\nomega:";
  for (double w : learned.omega) out << ' ' << w;
  out << "\nwrote " << o.out << "\n";
  std::cout << out.str();
  return 0;
}

// The options of a command that runs over the rope x knot grid.
void AddGridOptions(CLI::App* cmd, int* seeds, std::uint64_t* seed, std::string* ropes, std::string* knots,
                    int* jobs) {
  cmd->add_option("--seeds", *seeds, "scenes per rope x knot cell (default 1)");
  cmd->add_option("--seed", *seed, "base seed; a cell's scene seed is derived from it");
  cmd->add_option("--ropes", *ropes, "comma-separated rope types (default all five)");
  cmd->add_option("--knots", *knots, "comma-separated configurations, 1..10 or names (default all ten)");
  cmd->add_option("--jobs", *jobs, "scenes run in parallel (default 2)");
}

// The thread-back's flags, the same on `plan`, `untangle`, `experiment` and `action-trials`.
void AddThreadBackFlags(CLI::App* cmd, manipulation::CandidateOptions* candidates) {
  cmd->add_flag("--thread-back,!--no-thread-back", candidates->thread_back,
                "(the default) also offer each node deletion as the end threaded back beneath its lifted loop "
                "(move family thread_back_A / thread_back_B), before every other move "
                "(CandidateOptions::thread_back); --no-thread-back: the moves before it");
  cmd->add_flag("--thread-back-chi5-laid", candidates->thread_back_chi5_laid,
                "score the end threaded back by the rope it would be laid across (chi5 from the carry's last "
                "waypoint to the drop) instead of the straight pick-drop line "
                "(CandidateOptions::thread_back_chi5_laid; off by default)");
  cmd->add_flag("--thread-back-sized-carry,!--whole-carry", candidates->thread_back_sized_carry,
                "(the default) carry the end threaded back only as far as its end piece reaches (scale 1: the "
                "rope at the crossing stays put; CandidateOptions::thread_back_sized_carry); --whole-carry: the "
                "end piece's whole length past the crossing, as the move was first measured");
  cmd->add_flag("--thread-back-follow-end,!--thread-back-straight", candidates->thread_back_follow_end,
                "(the default) carry the tip threaded back along its own end piece to the crossing where the "
                "straight way there would cross the rope and the end piece crosses nothing before the crossing "
                "(CandidateOptions::thread_back_follow_end); --thread-back-straight: always straight there, as "
                "the move was first measured");
  cmd->add_flag("--past-laid-end", candidates->node_deletion_past_laid_end,
                "a node deletion at an end goes on past the crossings beneath the other end's piece lying on top "
                "(its passages from the other tip to its first under-crossing) to the end's first under-crossing "
                "beneath the rest of the rope (CandidateOptions::node_deletion_past_laid_end; off by default)");
  cmd->add_option("--thread-back-rotations", candidates->thread_back_rotations_rad,
                  "comma-separated turns (radians, each in [-1.6, 1.6]) of the end threaded back's carry past the "
                  "crossing, away from the end piece's direction there: one candidate per turn "
                  "(CandidateOptions::thread_back_rotations_rad; default -0.6,0,0.6)")
      ->delimiter(',')
      ->expected(1, 20);
}

}  // namespace

void AddExperimentCommands(CLI::App& app, Action& action) {
  {
    auto o = std::make_shared<PlanCliOptions>();
    CLI::App* cmd = app.add_subcommand("plan", "Choose the untangling action (and runners-up) for a cloud");
    cmd->add_option("CLOUD", o->cloud, "a .pcd, a .ply, or a folder with depth.png + camera.json (+ rgb.png)")
        ->required();
    cmd->add_option("--model", o->model, "model file (inference weights + action weights); default: built in");
    cmd->add_option("--runners-up", o->runners_up, "how many next-best candidates to list (default 3)");
    cmd->add_option("--seed", o->seed, "seed of the inference's random choices");
    AddThreadBackFlags(cmd, &o->candidates);
    cmd->add_flag("--json", o->json, "print one JSON object");
    cmd->callback([o, &action] { action = [o] { return RunPlan(*o); }; });
  }
  // The closed loop's decision flags, the same on `untangle` and `experiment`.
  auto add_loop_flags = [](CLI::App* cmd, experiments::EpisodeOptions* loop) {
    cmd->add_flag("--oracle-perception", loop->oracle_perception,
                  "ablation: decide and plan on the simulator's true rope instead of the perceived one "
                  "(perception is still run and judged)");
    cmd->add_flag("--robust-untangled,!--trust-untangled", loop->robust_untangled,
                  "(the default) believe a perceived untangled rope with 3 or more crossings only if it stays "
                  "untangled with any one crossing switched, otherwise act on its crossings; "
                  "--trust-untangled believes every perceived untangled rope");
    cmd->add_flag("--loop-along-end-piece", loop->candidates.loop_along_end_piece,
                  "on ropes of two knots, also carry the loop over each held end along the end piece's own path, "
                  "before every other move (CandidateOptions::loop_along_end_piece; off by default)");
    cmd->add_option("--loop-along-min-curl", loop->candidates.loop_along_end_piece_min_curl,
                    "with --loop-along-end-piece, also on any rope at an end piece at least this many times "
                    "longer than its chord (a tip lying back by its knot; default 0: never)");
    AddThreadBackFlags(cmd, &loop->candidates);
    cmd->add_option("--rehearse", loop->rehearse_candidates,
                    "before each move, try up to N of the best feasible candidates on a simulated twin of the rope "
                    "as perceived and execute the one whose twin ended best (EpisodeOptions::rehearse_candidates; "
                    "default 0: off)");
    cmd->add_option("--rehearse-per-family", loop->rehearse_per_family,
                    "with --rehearse, at most this many candidates of one move family and crossings (default 2)");
    cmd->add_flag("--foresee,!--no-foresee", loop->foresee,
                  "(the default) also execute the first move on a twin of the rope it was planned on, and stop "
                  "after the move as untangled if the twin came out untangled, whatever is seen then (but see "
                  "--check-foreseen-stop and --foreseen-stop-same-knot) "
                  "(EpisodeOptions::foresee); --no-foresee reads the frames after it as any other");
    cmd->add_flag("--check-foreseen-stop", loop->check_foreseen_stop,
                  "with foresight, stop after a move whose twin came out untangled only if the frame after it "
                  "is not seen knotted; seen knotted, go on from it (EpisodeOptions::check_foreseen_stop; needs "
                  "foresight, not with --follow-twin; off by default: it lost on dev seed 914)");
    cmd->add_option("--foreseen-stop-same-knot", loop->foreseen_stop_same_knot_frames,
                    "with foresight, do not stop after a move whose twin came out untangled when the frame after "
                    "it and N-1 frames more are all seen knotted with the knot seen before the move; go on from "
                    "it (EpisodeOptions::foreseen_stop_same_knot_frames; 0..8, needs foresight, not with "
                    "--follow-twin or --check-foreseen-stop; default 0: off)");
    cmd->add_option("--foresee-candidates", loop->foresee_candidates,
                    "with foresight, choose the first move among up to N feasible candidates (one per move family "
                    "and crossings) by what they leave on twins of the rope, untangled first "
                    "(EpisodeOptions::foresee_candidates; default 1: the best-scored one alone)");
    cmd->add_flag("--follow-twin", loop->follow_twin,
                  "when the first move's twin kept a knot, plan every later move on that twin as the moves "
                  "leave it, and stop once a move untangles it (EpisodeOptions::follow_twin; needs foresight; "
                  "off by default)");
    cmd->add_flag("--second-move-on-twin", loop->second_move_on_twin,
                  "when the first move's twin kept a knot, the other end's kept move is not offered and the "
                  "frame after the first move is not seen untangled, plan the second move on that twin, for that "
                  "move alone, and stop after it if it untangles the twin (but see --check-foreseen-stop) "
                  "(EpisodeOptions::second_move_on_twin; needs foresight, not with --follow-twin; off by default)");
    cmd->add_option("--second-move-trials", loop->second_move_trials,
                    "where --second-move-on-twin would plan the second move on the first move's twin, try up to N "
                    "feasible candidates planned on it (--second-move-trials-per-family per move family and crossings) each on an exact copy of "
                    "that twin; make the first that leaves it untangled, on its copy and on the varied copies of "
                    "--second-move-trial-checks, and stop after it (but see --check-foreseen-stop); when none does, "
                    "plan the second move on the frame (EpisodeOptions::second_move_trials, 0..50; needs foresight, "
                    "not with --follow-twin, --second-move-on-twin or --rehearse; default 0: off)");
    cmd->add_option("--second-move-trials-per-family", loop->second_move_trials_per_family,
                    "with --second-move-trials, try at most this many candidates of one move family and crossings "
                    "(they differ in drop and hold; default 1)");
    cmd->add_option("--second-move-trial-checks", loop->second_move_trial_checks,
                    "with --second-move-trials, take a candidate only if it also unties this many more copies, "
                    "the k-th with pick and hold shifted ceil(k/2) rope diameters along the rope and the drop as "
                    "far aside (0..8; 0: the exact copy alone; default 2; ignored without --second-move-trials)");
    cmd->add_flag("--other-end-from-first-frame,!--no-other-end-from-first-frame", loop->other_end_from_first_frame,
                  "(the default) when the first move threads one end back and the knot seen first is untied by it "
                  "together with the end threaded back at the other end, make that other move second, as planned "
                  "on the first frame, if the rope it grasps still lies there "
                  "(EpisodeOptions::other_end_from_first_frame; not with --follow-twin or --rehearse); "
                  "--no-other-end-from-first-frame plans the second move on its own frame");
    cmd->add_option("--other-end-max-shift", loop->other_end_max_shift_diameters,
                    "with --other-end-from-first-frame, how far (rope diameters) the kept move's pick and hold "
                    "may lie from the rope seen after the first move (default 1.5)");
    cmd->add_flag("--other-end-hold-by-direction", loop->other_end_hold_by_direction,
                  "with --other-end-from-first-frame, accept the kept move's hold on any rope seen near it that runs "
                  "as the rope ran there on the first frame (within 30 degrees), whatever its distance along the rope "
                  "(EpisodeOptions::other_end_hold_by_direction; off by default: +2 / -0 on dev seed 916, "
                  "+0 / -0 on fresh seed 9762); without it, pick and hold are each read on the rope nearest them, "
                  "at their distances along it from the move's end");
    cmd->add_flag("--other-end-on-frame", loop->other_end_on_frame,
                  "with --other-end-from-first-frame, when the kept move's grasps no longer lie on the rope seen "
                  "after the first move, plan the second move on that frame with the other end's thread-backs "
                  "before every other candidate (EpisodeOptions::other_end_on_frame; off by default)");
    cmd->add_flag("--trust-after-untying,!--always-doubt", loop->trust_after_untying_move,
                  "(the default) right after a move planned to untie the knot seen before it, believe a "
                  "perceived untangled rope (still confirmed on a second frame); --always-doubt doubts it there too");
  };
  auto add_episode_options = [](CLI::App* cmd, UntangleCliOptions* o) {
    cmd->add_option("--rope", o->rope, "nylon | hose | manila | poly | power");
    cmd->add_option("--seed", o->seed, "seed of the scene (and of everything random in the episode)");
    cmd->add_option("--max-moves", o->max_moves, "moves allowed (default 5, as in the paper)");
    cmd->add_option("--model", o->model, "model file (inference weights + action weights); default: built in");
    cmd->add_option("--after-move-model", o->after_move_model,
                    "a model file whose inference weights read the frames after a move (the first frame keeps "
                    "--model's); default: --model's on every frame");
    cmd->add_option("--frames", o->frames,
                    "also write every perceived frame with its truth here (episode/step<i>/, a `tangled dataset` "
                    "folder for `tangled eval`, `infer` and `plan`)");
  };
  {
    auto o = std::make_shared<UntangleCliOptions>();
    CLI::App* cmd = app.add_subcommand(
        "untangle", "One closed-loop episode in the simulator: perceive, choose, execute, until untangled");
    auto* knot = cmd->add_option("--knot", o->knot, "knot configuration: 1..10 or a name (see `simulate`)");
    auto* curve = cmd->add_option("--curve", o->curve, "a rope curve: CSV of x,y,z rows in meters, end A to end B");
    knot->excludes(curve);
    add_episode_options(cmd, o.get());
    add_loop_flags(cmd, &o->loop);
    cmd->add_option("--out", o->out, "write the HTML report (report.html + images) and episode.json here");
    cmd->add_flag("--json", o->json, "print the episode as one JSON object");
    cmd->callback([o, &action] { action = [o] { return RunUntangle(*o, false); }; });
  }
  {
    auto o = std::make_shared<ExperimentCliOptions>();
    CLI::App* cmd = app.add_subcommand(
        "experiment", "The paper's Table III: closed-loop episodes over 5 ropes x 10 knots x K seeds");
    AddGridOptions(cmd, &o->seeds, &o->seed, &o->ropes, &o->knots, &o->jobs);
    cmd->add_option("--max-moves", o->max_moves, "moves allowed per episode (default 5)");
    cmd->add_option("--model", o->model, "model file (inference weights + action weights); default: built in");
    cmd->add_option("--after-move-model", o->after_move_model,
                    "a model file whose inference weights read the frames after a move (the first frame keeps "
                    "--model's); default: --model's on every frame");
    cmd->add_option("--out", o->out,
                    "write table3.md, table3.json and episodes.json here (and, as each finishes, "
                    "episodes/<rope>-<NN-knot>-<k>.json, with the run's options in run.json; without --resume "
                    "a folder holding finished episodes is refused)");
    cmd->add_flag("--resume", o->resume,
                  "continue the interrupted run in --out: keep its finished episodes, run the rest "
                  "(refused unless the version, seed, max moves, model content, frames folder, loop flags and search "
                  "are the same)");
    cmd->add_option("--frames", o->frames,
                    "also write every perceived frame with its truth here, as a `tangled dataset` folder "
                    "(~6 MB per frame) for `tangled eval`");
    add_loop_flags(cmd, &o->loop);
    cmd->add_flag("--json", o->json, "print Table III as JSON");
    cmd->callback([o, &action] { action = [o] { return RunExperiment(*o); }; });
  }
  {
    auto o = std::make_shared<Table3CliOptions>();
    CLI::App* cmd = app.add_subcommand(
        "table3", "Table III of saved episodes: of `experiment --out` folders (also while they run), their "
                  "episodes.json, or `untangle --out`'s episode.json; several are pooled");
    cmd->add_option("INPUT", o->inputs, "experiment --out folders, episodes.json or episode.json files")->required();
    cmd->add_flag("--json", o->json, "print Table III as JSON");
    cmd->callback([o, &action] { action = [o] { return RunTable3(*o); }; });
  }
  {
    auto o = std::make_shared<TrialsCliOptions>();
    CLI::App* cmd = app.add_subcommand(
        "action-trials", "Execute each scene's best candidate actions (planned on the truth) and label the outcomes");
    AddGridOptions(cmd, &o->seeds, &o->seed, &o->ropes, &o->knots, &o->jobs);
    cmd->add_option("--max-trials", o->max_trials, "feasible candidates executed per scene (default 8)");
    cmd->add_option("--pull-factor", o->candidates.pull_factor, "node deletion: pull this many end-piece lengths (default 1)");
    cmd->add_option("--lift", o->candidates.lift_height_m, "carry height of the picked point, m (default 0.05)");
    cmd->add_option("--out", o->out, "write every trial (features, outcome, labels) to this JSON file");
    cmd->add_option("--families", o->families,
                    "only these move families, up to --max-trials of each (comma-separated: reidemeister_1, "
                    "reidemeister_2, pull_A, pull_B, loop_straight_A, loop_rotated_A, ...; default: all, spread "
                    "over the ranking)");
    cmd->add_flag("--loop-along-end-piece", o->candidates.loop_along_end_piece,
                  "also offer the loop carried along the end piece's own path on ropes of two knots (family "
                  "loop_along_A / loop_along_B)");
    cmd->add_option("--loop-along-min-curl", o->candidates.loop_along_end_piece_min_curl,
                    "with --loop-along-end-piece, also at end pieces this many times longer than their chord");
    AddThreadBackFlags(cmd, &o->candidates);
    cmd->add_flag("--twin", o->twin,
                  "also execute each trial on a twin re-laid from the true rope (as --rehearse does) and count how "
                  "often the twin foresaw the scene's outcome");
    cmd->add_option("--film", o->film, "write each trial's move as simulated (top views) to FOLDER/index.html");
    cmd->add_option("--film-every", o->film_every_s, "simulated seconds between the film's frames (default 0.5)");
    cmd->add_flag("--json", o->json, "print the summary as JSON");
    cmd->callback([o, &action] { action = [o] { return RunTrials(*o); }; });
  }
  {
    auto o = std::make_shared<TrainActionsCliOptions>();
    CLI::App* cmd = app.add_subcommand("train-actions", "Learn the action weights from action trials (ranking SVM)");
    cmd->add_option("TRIALS", o->trials, "JSON files written by `tangled action-trials --out`")->required();
    cmd->add_option("--out", o->out, "model file to write (the base's inference weights + the learned ones)")
        ->required();
    cmd->add_option("--base", o->base, "model file whose inference weights to keep (default: the shipped one)");
    cmd->add_option("--c", o->c, "SVM regularisation C (default 1)");
    cmd->callback([o, &action] { action = [o] { return RunTrainActions(*o); }; });
  }
  {
    auto o = std::make_shared<UntangleCliOptions>();
    o->knot = "loose-overhand";
    o->out = "out/demo";
    CLI::App* cmd = app.add_subcommand(
        "demo", "The main job: untangle an overhand knot in nylon rope (seed 0) and write out/demo/report.html");
    cmd->add_option("--out", o->out, "report folder (default out/demo)");
    cmd->add_option("--knot", o->knot, "knot configuration (default loose-overhand)");
    add_episode_options(cmd, o.get());
    cmd->callback([o, &action] { action = [o] { return RunUntangle(*o, true); }; });
  }
}

}  // namespace tangled::cli
