// Simulated trials of untangling actions: a scene's candidate actions, computed on its
// ground truth, each executed on a fresh copy of the scene and labelled by what it did.
// The labels say which executions work (how far to pull, how high to lift) and are the
// data ω is learned from (the paper learned Γ = ωᵀχ from robot trials).
#pragma once

#include <vector>

#include <nlohmann/json.hpp>

#include "tangled/experiments/closed_loop.h"
#include "tangled/manipulation/actions.h"
#include "tangled/sim/scene.h"

namespace tangled::experiments {

struct TrialOptions {
  sim::SceneOptions scene;
  manipulation::CandidateOptions candidates;  // rope_diameter_m is set from the rope
  manipulation::ActionModel model;            // orders the candidates; the best are tried
  // Feasible candidates executed per scene (each on a fresh scene): the best one and
  // others evenly spread down the ranking.
  int max_trials = 8;
  // Empty: the trials above. Otherwise only candidates of these families
  // (manipulation::MoveFamily) are executed, up to `max_trials` of each family, spread
  // over its ranking (the best first): a family's one-move rate measured on all its moves.
  std::vector<std::string> families;
  // Keep each trial's move as it was simulated (ActionTrial::film), every `film_every_s`.
  bool film = false;
  double film_every_s = StepFigures::kMoveFrameInterval_s;
  // Also execute each trial on a twin of the true rope (Rehearse with that one candidate),
  // so that what the twin foresaw can be set against what the scene did (ActionTrial::twin).
  bool twin = false;
};

struct ActionTrial {
  manipulation::Action action;  // on the true rope (simulator table frame)
  sim::ActionOutcome outcome;
  int crossings_before = 0, crossings_after = 0;
  int optimal_before = -1, optimal_after = -1;  // knot planner, before and after
  std::string knot_before, knot_after;
  // The intended crossings are gone and none came instead: at least |removes| fewer.
  bool removed = false;
  // Closer to untangled: fewer optimal moves left, or rigorously untangled after.
  bool progress = false;
  bool untangled_after = false;  // rigorous test on the true rope after the move
  // What the same move did on a twin of the true rope (TrialOptions::twin): whether it ran
  // there, and the twin's crossings, optimal moves and rigorous verdict after it; progress
  // as for the scene (fewer optimal moves than the scene had before, or untangled).
  struct Twin {
    bool ran = false;
    int crossings_after = 0, optimal_after = -1;
    bool untangled_after = false, progress = false;
    std::string knot_after;
  } twin;
  // The move as simulated (TrialOptions::film): the true rope and the grippers.
  std::vector<StepFigures::MoveFrame> film;
  double rope_diameter_m = 0.008;
};

// Runs the trials of one scene. Throws tangled::Error for an invalid spec or options;
// a physics failure of one trial is recorded as its outcome's reason (status kNotRun).
std::vector<ActionTrial> RunActionTrials(const sim::SceneSpec& spec, const TrialOptions& options);

// One trial as JSON: the action's fields (manipulation::ActionJson), its rank class and drag
// length, "end" ("" for a Reidemeister move), then the outcome and the labels (crossings,
// optimal moves and knot type before and after, removed, progress, untangled_after), and
// "twin" ({crossings, optimal, untangled, progress, knot} after the move on the twin) when it ran there.
nlohmann::json TrialJson(const ActionTrial& trial);

}  // namespace tangled::experiments
