#include "tangled/experiments/action_trials.h"

#include <algorithm>

#include "tangled/core/error.h"
#include "tangled/experiments/closed_loop.h"
#include "tangled/sim/rope_physics.h"

namespace tangled::experiments {

std::vector<ActionTrial> RunActionTrials(const sim::SceneSpec& spec, const TrialOptions& options) {
  if (options.film && !(options.film_every_s > 0))
    throw Error("TrialOptions::film_every_s = " + std::to_string(options.film_every_s) + "; must be > 0");
  if (options.max_trials < 1) throw Error("TrialOptions::max_trials = " + std::to_string(options.max_trials) + "; must be >= 1");
  std::vector<manipulation::Action> candidates;
  sim::SceneTruth before;
  {
    sim::Scene scene(spec, options.scene);
    before = scene.Truth();
    manipulation::CandidateOptions c = options.candidates;
    c.rope_diameter_m = scene.rope().diameter_m;
    candidates = manipulation::CandidateActions(before.centerline_W, before.knot, options.model, c);
  }
  // The feasible candidates come best first; trials spread over all of them (the best
  // always among them) so that the labels cover what ω ranks low as well.
  std::vector<manipulation::Action> chosen;
  std::vector<manipulation::Action> feasible;
  for (const manipulation::Action& a : candidates)
    if (a.feasible) feasible.push_back(a);
  auto spread = [&](const std::vector<manipulation::Action>& ranked) {
    const std::size_t n = ranked.size(), k = std::min<std::size_t>(n, options.max_trials);
    for (std::size_t i = 0; i < k; ++i) chosen.push_back(ranked[i * n / k]);
  };
  if (options.families.empty()) {
    spread(feasible);
  } else {
    for (const std::string& family : options.families) {
      std::vector<manipulation::Action> of_family;
      for (const manipulation::Action& a : feasible)
        if (manipulation::MoveFamily(a) == family) of_family.push_back(a);
      spread(of_family);
    }
  }
  std::vector<ActionTrial> trials;
  for (const manipulation::Action& a : chosen) {
    ActionTrial t;
    t.action = a;
    t.crossings_before = static_cast<int>(before.knot.crossings.size());
    t.optimal_before = before.knot.optimal_moves;
    t.knot_before = before.knot.knot;
    sim::Scene scene(spec, options.scene);
    t.rope_diameter_m = scene.rope().diameter_m;
    sim::Scene::MoveObserver record;
    if (options.film)
      record = [&](double time_s) {
        t.film.push_back({time_s, scene.physics().JointPoints(), scene.physics().GripperPosition(0),
                          scene.physics().GripperPosition(1)});
      };
    try {
      t.outcome = scene.Execute(SimAction(a), record, options.film_every_s);
    } catch (const sim::SimulationError& e) {
      t.outcome.reason = e.what();
      trials.push_back(t);
      continue;
    }
    if (t.outcome.status == sim::ActionStatus::kRefused) continue;
    const sim::SceneTruth after = scene.Truth();
    t.crossings_after = static_cast<int>(after.knot.crossings.size());
    t.optimal_after = after.knot.optimal_moves;
    t.knot_after = after.knot.knot;
    t.untangled_after = after.knot.untangled_rigorous == knot::Verdict::kYes;
    t.removed = t.crossings_after <= t.crossings_before - static_cast<int>(a.removes.size());
    t.progress = t.untangled_after || (t.optimal_after >= 0 && t.optimal_after < t.optimal_before);
    if (options.twin) {
      EpisodeOptions rehearse;
      rehearse.scene = options.scene;
      rehearse.rehearse_candidates = 1;
      const Rehearsal r = Rehearse({a}, before.centerline_W, spec.rope, scene.camera(), spec.seed + 1, rehearse);
      t.twin.ran = r.choice == 0;
      if (t.twin.ran) {
        t.twin.crossings_after = r.predicted_crossings;
        t.twin.optimal_after = r.predicted_optimal_moves;
        t.twin.untangled_after = r.predicted_untangled;
        t.twin.knot_after = r.predicted_knot;
        t.twin.progress = t.twin.untangled_after || (t.twin.optimal_after >= 0 && t.twin.optimal_after < t.optimal_before);
      }
    }
    trials.push_back(t);
  }
  return trials;
}

nlohmann::json TrialJson(const ActionTrial& t) {
  // The action as ActionJson writes it (type, removes, chi, score and the move family: end,
  // loop over the end, rotation, hold lift, arc lengths, description), then the trial's.
  nlohmann::json j = manipulation::ActionJson(t.action);
  j.update({{"status", sim::ToString(t.outcome.status)},
            {"reason", t.outcome.reason},
            {"target_reached", t.outcome.target_reached},
            {"grasp_slipped", t.outcome.grasp_slipped},
            {"crossings", {t.crossings_before, t.crossings_after}},
            {"optimal", {t.optimal_before, t.optimal_after}},
            {"knot", {t.knot_before, t.knot_after}},
            {"removed", t.removed},
            {"progress", t.progress},
            {"untangled_after", t.untangled_after},
            {"end", t.action.end ? std::string(1, t.action.end) : std::string()},  // "" for a Reidemeister move
            {"rank_class", t.action.rank_class},
            {"drag_m", (t.action.drop_xy_m - t.action.pick_W.head<2>()).norm()}});
  if (t.twin.ran)
    j["twin"] = {{"crossings", t.twin.crossings_after},
                 {"optimal", t.twin.optimal_after},
                 {"untangled", t.twin.untangled_after},
                 {"progress", t.twin.progress},
                 {"knot", t.twin.knot_after}};
  return j;
}

}  // namespace tangled::experiments
