// The paper's Table III (robot experiment results) computed from closed-loop episodes,
// per rope type and pooled over all episodes:
//   Node inference   share of true nodes (crossings and ends) perceived right, over all
//                    perceptions of all steps (learning::MatchGraph)
//   Rope inference   share of perceptions with every node right and the intersection
//                    graph right
//   Move inference   share of executed moves that were correct on the true rope
//                    (JudgeMove) and accepted by the simulator (feasible)
//   Move execution   share of executed moves that ran without a slip and reached the drop
//   Untangled        share of episodes whose true rope is untangled at the end
//   #steps           mean moves of the untangled episodes; optimal #steps is the knot
//                    planner's count on their initial true diagrams (and over all episodes)
// With K = 1 Table III has 50 episodes, so the untangled share carries a binomial
// uncertainty of several points; each row (and its JSON) also carries its 95 % Wilson score
// interval (the markdown prints it for the pooled count and per configuration), and
// a second table breaks the episodes down by knot configuration.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "tangled/experiments/closed_loop.h"

namespace tangled::experiments {

struct Table3Row {
  std::string name;  // rope type, "average", or (by configuration) "1 loose overhand"
  int configuration = -1;  // by configuration: its number (0 = a user's curve); else -1
  int episodes = 0, perceptions = 0, moves = 0, untangled_episodes = 0;
  // Episodes that stopped because the loop saw the rope untangled while its true rope
  // was not (a wrong "untangled" stop).
  int wrong_untangled_stops = 0;
  double node_inference = 0, rope_inference = 0, move_inference = 0, move_execution = 0, untangled = 0;
  double steps = 0;             // mean moves, untangled episodes
  double optimal_steps = 0;     // mean optimal moves, the same episodes
  double optimal_steps_all = 0; // mean optimal moves, all episodes (planner succeeded)
  // 95 % Wilson score interval of `untangled` (0..1; [0, 1] when there are no episodes).
  double untangled_ci95_low = 0, untangled_ci95_high = 1;
};

// The 95 % Wilson score interval of a binomial share of `successes` in `trials`
// ([0, 1] for trials = 0). Precondition: 0 <= successes <= trials.
std::pair<double, double> WilsonInterval95(int successes, int trials);

// One row per rope type present (in sim::AllRopeTypes() order), then "average" (pooled).
std::vector<Table3Row> Table3(const std::vector<EpisodeResult>& episodes);

// One row per knot configuration present (by number, named "N name"; a user's curve is
// configuration 0), then "average".
std::vector<Table3Row> Table3ByConfiguration(const std::vector<EpisodeResult>& episodes);

// {"by_rope": {rope: row}, "by_configuration": {"N": row}, "average": row, "episodes": n,
// "paper": {rope: row}}, shares as fractions; each row also has "episodes",
// "perceptions", "moves", "wrong_untangled_stops" and "untangled_ci95": [low, high].
nlohmann::json Table3Json(const std::vector<EpisodeResult>& episodes);

// Markdown: our rows, the untangled count with its interval, the rows by configuration,
// then the paper's Table III for comparison.
std::string Table3Markdown(const std::vector<EpisodeResult>& episodes);

}  // namespace tangled::experiments
