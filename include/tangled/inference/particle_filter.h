// The particle filter of §IV-A of the Tangled paper: keep the best few orderings
// (particles), grow candidates from each with the moves m1-m8 (and our m9), keep the
// best distinct candidates, repeat until a budget runs out or the best score stops improving.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "tangled/inference/score.h"

namespace tangled::inference {

// The eight moves of §IV-A (Fig. 6).
enum class Move {
  kRemoveWorst = 1,       // m1: drop the included segment whose removal scores best
  kAddExcluded = 2,       // m2: insert an excluded segment at its best place and direction
  kReplace = 3,           // m3: m1 then m2
  kRotate = 4,            // m4: rotate the ordering (as a cycle) so another segment is first
  kRelocateBlock = 5,     // m5: move a run of adjacent segments to its best place
  kSwapBlocks = 6,        // m6: swap two runs of adjacent segments
  kReverseBlock = 7,      // m7: reverse a run of adjacent segments (and each segment in it)
  kRelocateTail = 8,      // m8: re-insert every segment after a point at its best place
  kExtendEnds = 9,        // m9 (ours, ParticleFilterOptions::extend_ends): extend an end of the
                          // ordering to a nearest free segment end, bringing the stretch it heads
};
inline constexpr int kNumMoves = 9;

struct ParticleFilterOptions {
  // Particles kept between iterations (the paper keeps 10).
  int particles = 10;
  // Budget: stop after this many iterations ...
  int max_iterations = 200;
  // ... or after this much wall time (milliseconds; 0 = no time limit) ...
  double max_time_ms = 0;
  // ... or when the best score has not improved by more than `tolerance` for this many
  // iterations in a row.
  int patience = 12;
  double tolerance = 1e-9;
  // Random tries per move and particle (m5, m6, m7 draw blocks; m2 draws excluded segments).
  int tries_per_move = 3;
  // Greedy chains that start the particles: a chain links to the next segment only if the
  // gap is at most this many rope diameters.
  double greedy_max_gap_diameters = 6.0;
  // m9 (ours) extends an end of the ordering to one of the nearest free segment ends
  // beyond it (within greedy_max_gap_diameters): that segment follows the end, bringing
  // the stretch it heads (cut out of the ordering, its hole closed) or the chain of
  // excluded segments it heads. It is for the "false end" (an end of the ordering stopped
  // in the middle of the rope, the stretch from the true end walked elsewhere), a search
  // failure the other moves stop at (docs/PERCEPTION.md, "m9").
  // As a move of the filter: every iteration, each new particle also tries m9, whose
  // candidate competes in the pool like any other's. Off: it changes the filter's path,
  // and on the post-move dev frames (seed 780) that lost 3 scenes and gained 2.
  bool extend_ends = false;
  // As a step of the polish (PolishOrdering, step (d)): taken only where it raises the
  // score, after the filter, whose path it leaves as it was (dev: 500 first frames
  // +2/-0, the 258 frames of seed 780 +1/-0).
  bool polish_extend_ends = true;
  // After the iterations, improve the best ordering by local search (PolishOrdering).
  bool polish = true;
  // Polish: two links are a junction (where they could swap ends, as at a crossing) when
  // the swapped ends lie within this many rope diameters of each other. The hidden gap
  // of an under strand is 2-5 d (more where the sensor drops out), and the gap has to
  // fit: dev seeds 100-103, Int. Graph 90.25 / 91.0 / 91.75 / 92.0 % at 3 / 4 / 5 / 6 d
  // and 92.0 % at 8 d, with the default model (docs/PERCEPTION.md).
  double junction_radius_diameters = 6.0;
  // Polish: at most this many improving steps.
  int max_polish_steps = 100;
  // Seed of the random choices (same seed, same result).
  std::uint32_t seed = 1;
  // Optional term added to the score of every ordering the filter ranks (initial particles
  // and candidates), computed from the whole ordering: the loss-augmented search
  // argmax w.phi + Delta of structural SVM training (learning module). The moves still
  // place segments by the plain score; best_score includes the term. Empty = plain Psi.
  std::function<double(const Ordering&)> score_bonus;
};

// Throws tangled::Error naming the field and value when an option is out of range.
void Validate(const ParticleFilterOptions& options);

enum class StopReason { kNotRun, kConverged, kMaxIterations, kTimeBudget, kNothingToOrder };
// "not run", "converged", "max iterations", "time budget", "nothing to order".
std::string ToString(StopReason reason);

struct ParticleFilterSummary {
  StopReason stop_reason = StopReason::kNotRun;
  int iterations = 0;
  double initial_score = 0;   // best particle before the first iteration
  double final_score = 0;
  double time_ms = 0;
  // How often each move produced the best candidate of an iteration (index 0 = m1).
  std::array<int, kNumMoves> best_move_counts = {};
  // Wall time spent in each move over all iterations and particles (ms; index 0 = m1),
  // and the time spent building the initial particles (greedy chains): where the
  // filter's time goes (bench/infer_bench reports them).
  std::array<double, kNumMoves> move_ms = {};
  double initial_ms = 0;
  // The final local search: improving steps taken and its time (ms).
  int polish_steps = 0;
  double polish_ms = 0;
  std::string Describe() const;  // one line: why it stopped, iterations, scores
};

struct ParticleFilterResult {
  Ordering best;
  double best_score = 0;
  ParticleFilterSummary summary;
};

// Greedy chains (nearest-gap linking with straightness), the filter's initial particles.
std::vector<Ordering> GreedyOrderings(const Scorer& scorer, const perception::SegmentSet& segments, int count,
                                      const ParticleFilterOptions& options, std::mt19937& rng);

// One candidate from applying `move` to `ordering` (with random parameters from `rng`),
// with its feature sums computed incrementally. Returns false when the move does not
// apply (e.g. m2 with nothing excluded, m1 on one segment).
struct Candidate {
  Ordering ordering;
  FeatureSums sums;
  double score = 0;
};
bool ApplyMove(const Scorer& scorer, Move move, const Ordering& ordering, const FeatureSums& sums,
               const ParticleFilterOptions& options, std::mt19937& rng, Candidate* out);

// Local search from `ordering`: repeatedly takes the best-scoring of
//  (a) every reversal of a run that brings a neighbour next to one of its ends (m7 over
//      all starts);
//  (b) every double bridge: two junctions x1 < x2 < y1 < y2 (links x and y whose ends
//      could be swapped: the exit of ordering[x] within junction_radius_diameters of the
//      entry of ordering[y + 1], and the exit of ordering[y] of the entry of
//      ordering[x + 1]) whose ends are swapped at both, which moves the run between links
//      x1 and x2 behind the run ending at link y1. An ordering that comes in on one strand
//      of a crossing and leaves on the other (a "bounce") does so at two crossings at
//      once, or the rope would close a loop; (b) makes it pass through both, which no
//      move of the filter does in one step (it would take the four links apart one at a
//      time, each step losing score);
//  (c) every insertion of a whole chain of excluded segments (linked end to end within
//      greedy_max_gap_diameters), either way round, beside the neighbours of its ends: a
//      left-out loop comes back only as a whole (one segment of it alone, m2, costs a
//      detour its inclusion does not pay for).
//  (d) with options.polish_extend_ends, m9 (the best extension of either end to a
//      nearest free segment end, with the stretch or excluded chain that segment heads):
//      a false end, where the filter stopped although the ordering that walks on into
//      the stretch scores higher.
// Stops when none improves the score, after options.max_polish_steps steps. Returns
// the ordering with its sums and score (never lower than the start's); `steps`, if
// given, receives the number of improving steps. Throws tangled::Error for invalid options.
Candidate PolishOrdering(const Scorer& scorer, const Ordering& ordering, const ParticleFilterOptions& options,
                         int* steps = nullptr);

// Runs the filter from greedy initial orderings, then polishes the best (options.polish).
// Throws tangled::Error for invalid options.
ParticleFilterResult RunParticleFilter(const Scorer& scorer, const perception::SegmentSet& segments,
                                       const ParticleFilterOptions& options = {});

}  // namespace tangled::inference
