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
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tangled/experiments/closed_loop.h"

namespace tangled::experiments {

struct Table3Row {
  std::string name;  // rope type, or "average"
  int episodes = 0, perceptions = 0, moves = 0, untangled_episodes = 0;
  double node_inference = 0, rope_inference = 0, move_inference = 0, move_execution = 0, untangled = 0;
  double steps = 0;             // mean moves, untangled episodes
  double optimal_steps = 0;     // mean optimal moves, the same episodes
  double optimal_steps_all = 0; // mean optimal moves, all episodes (planner succeeded)
};

// One row per rope type present (in sim::AllRopeTypes() order), then "average" (pooled).
std::vector<Table3Row> Table3(const std::vector<EpisodeResult>& episodes);

// {"by_rope": {rope: row}, "average": row, "episodes": n, "paper": {rope: row}}, shares
// as fractions; each row also has "episodes", "perceptions", "moves".
nlohmann::json Table3Json(const std::vector<EpisodeResult>& episodes);

// Markdown: our rows, then the paper's Table III for comparison.
std::string Table3Markdown(const std::vector<EpisodeResult>& episodes);

}  // namespace tangled::experiments
