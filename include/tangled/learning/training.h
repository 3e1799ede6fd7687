// Training the weights w of Psi = w . phi (§IV-B of the Tangled paper, Eq. (3)) on labelled
// scenes with the structural SVM of structural_svm.h; the loss-augmented separation oracle
// is the particle filter of §IV-A maximising w . phi(y^) + Delta(y, y^).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "tangled/inference/infer.h"
#include "tangled/inference/particle_filter.h"
#include "tangled/learning/dataset.h"
#include "tangled/learning/structural_svm.h"

namespace tangled::learning {

// Delta of Eq. (2) between the true ordering and an inferred one, taking the better of
// the two directions of y: which end of the rope is "A" is a naming, not something a
// view of the rope shows (phi is the same walked either way), so an inference of the
// reversed rope is as right as the rope itself.
double OrderingLoss(const std::vector<int>& truth_ids, const inference::Ordering& inferred);

// A training loss aligned with the intersection graph rather than with the order of the
// segments (Eq. 2). The graph of an ordering changes where its rope jumps from one strand
// to another (a "bounce" at a crossing adds or loses crossings), where it leaves out a long
// stretch (a crossing there is lost) and where it ends away from a rope end (an end node);
// it does not change when a few short pieces lying side by side at a crossing are walked in
// another order, which Eq. 2 counts as broken streaks (docs/LEARNING.md, "Why, scene by
// scene"). So:
//   Δ_jump(y, ŷ) = (bad links + bad ends) / (|y| + 1), at most 1,
// where a link of ŷ (exit of one segment to the entry of the next) is bad unless it is a
// link of y (walked either way) or the true arc lengths at its two ends lie within
// `tolerance` of each other (a link to a segment that is not rope is always bad), and an end
// of ŷ is bad when its arc length is farther than `tolerance` from the rope end it is
// paired with (the better pairing of ŷ's two ends with y's). The arc length at a segment's
// ends is its median arc length ∓ half its length, in y's direction. Δ_jump(y, y) = 0 and
// Δ_jump(y, reverse(y)) = 0.
class StrandJumpLoss {
 public:
  // `scene` must outlive the loss. Throws tangled::Error when tolerance_diameters <= 0.
  StrandJumpLoss(const LabelledScene& scene, double tolerance_diameters);
  double operator()(const inference::Ordering& inferred) const;

 private:
  struct Ends {
    double arc_a_m = 0, arc_b_m = 0;  // true arc length at the segment's a and b ends
  };
  static long long LinkKey(int from, bool from_reversed, int to, bool to_reversed);
  std::unordered_map<int, Ends> ends_;  // rope segments of y
  std::vector<long long> true_links_;   // sorted keys of y's links, in both walking directions
  double first_arc_m_ = 0, last_arc_m_ = 0;
  double tolerance_m_ = 0;
  std::size_t size_ = 0;
};

// The training loss that is the graph itself: what Table II's Int. Graph and Nodes count.
// The rope ŷ walks is built and its crossings judged over/under from the depth exactly as
// inference does it, and compared with the simulator's truth as `tangled eval` compares it
// (GraphOfOrdering in evaluation.h, the same code):
//   err(ŷ) = ½ [intersection graph wrong] + ½ (1 − Nodes(ŷ))          (in [0, 1])
//   Δ_graph(y, ŷ) = max(0, err(ŷ) − err(y)).
// Subtracting err(y) makes Δ_graph(y, y) = 0 also in the few scenes where even the true
// ordering's rope misses the true graph (a crossing misjudged from the depth, a stretch
// perception did not see): the SVM is asked for margins only against orderings that are
// worse than y. An ordering walked in another order or direction with the same graph as y
// costs nothing, unlike Eq. 2. About a millisecond per ordering (the crossings are judged
// from the rope points), so the separation oracle only evaluates it on a few finalists.
class GraphLoss {
 public:
  // `scene` must outlive the loss. Throws tangled::Error when match_tolerance_diameters <= 0.
  GraphLoss(const LabelledScene& scene, const inference::CrossingJudgementOptions& crossings,
            double match_tolerance_diameters);
  double GraphError(const inference::Ordering& ordering) const;  // err(ŷ)
  double operator()(const inference::Ordering& inferred) const;  // Δ_graph(y, ŷ)
  double TruthError() const { return truth_error_; }        // err(y)

 private:
  const LabelledScene* scene_;
  inference::CrossingJudgementOptions crossings_;
  double tolerance_diameters_;
  double truth_error_ = 0;
};

// The loss the separation oracle maximises against.
enum class TrainingLoss {
  kEq2,          // Δ of Eq. (2), the paper's (OrderingLoss)
  kStrandJumps,  // StrandJumpLoss
  kGraph,        // GraphLoss, on the oracle's finalists (TrainOptions::graph_*)
};

// "eq2", "jumps" or "graph"; throws tangled::Error naming `text` otherwise.
TrainingLoss ParseTrainingLoss(const std::string& text);
std::string TrainingLossName(TrainingLoss loss);

struct TrainOptions {
  // c, epsilon, max_iterations (cutting-plane iterations), threads, progress.
  SvmOptions svm;
  TrainingLoss loss = TrainingLoss::kEq2;
  // StrandJumpLoss's tolerance, in rope diameters: more than a crossing's hidden gap in the
  // under strand (about one diameter of the over strand plus its shadow).
  double jump_tolerance_diameters = 3.0;
  // When set, training minimises ½‖w − w_prior‖² + C·R(w) instead of ½‖w‖² + C·R(w): it
  // starts from these weights (e.g. the shipped ones) and moves away from them only as far as
  // the training scenes ask.
  std::optional<inference::Model> prior;
  // The oracle's search; its seed is replaced per sample and call (from `seed`). A shorter
  // budget than inference's (the loss term keeps the search improving much longer than Psi
  // alone). It can miss orderings that the longer inference search then finds (on the
  // earlier simulator one fold's model collapsed that way); oracle_adds_inference guards
  // against it (on dev seed 200 it did not change the weights; docs/LEARNING.md).
  inference::ParticleFilterOptions filter = [] {
    inference::ParticleFilterOptions f;
    f.max_iterations = 40;
    f.patience = 6;
    return f;
  }();
  // Also offer the oracle inference's own answer under w (the filter of `inference_filter`,
  // without the loss term) and keep whichever of the two is more violated: the
  // loss-augmented search alone can miss the orderings inference then finds.
  bool oracle_adds_inference = false;
  inference::ParticleFilterOptions inference_filter;  // inference's (tangled infer's) search
  // With loss kGraph. Δ_graph is too slow for every ordering the filter ranks, so the
  // oracle runs the loss-augmented filter with this cheaper surrogate as its bonus (kEq2 or
  // kStrandJumps), keeps the `graph_finalists` distinct orderings it ranked highest under
  // w·φ + Δ_surrogate, adds inference's own answer under w (the inference_filter search:
  // what is tested), and returns the one of these (or y) most violated under
  // w·φ(ŷ) + Δ_graph(ŷ). A cutting-plane method only needs each returned constraint to be
  // valid (it is: the true Δ_graph of a real ordering); taking the best of the finalists
  // instead of the true argmax makes ξ an underestimate, so training may stop early.
  TrainingLoss graph_surrogate = TrainingLoss::kStrandJumps;
  int graph_finalists = 8;
  inference::CrossingJudgementOptions crossings;  // as inference judges them (tangled infer's)
  double match_tolerance_diameters = 3.0;         // as `tangled eval` matches nodes
  // Per weight, how far training may move it for the same cost: the regulariser is
  // ½ Σ_k ((w_k − w_prior,k) / s_k)² (w_prior = 0 without a prior), solved as the standard
  // one on the features s_k φ_k. 1 for every weight is Eq. (3); a larger s_k for a new
  // feature whose prior weight is a guess (phi10, phi11 against the hand-set weights tuned
  // on hundreds of scenes) lets the training scenes set it without moving the others as
  // much. All > 0.
  std::array<double, inference::kNumFeatures> weight_scale = [] {
    std::array<double, inference::kNumFeatures> s;
    s.fill(1.0);
    return s;
  }();
  // Seed of the oracle's random choices (same seed and scenes, same weights).
  std::uint32_t seed = 1;
};

// Throws tangled::Error naming the field and value when an option is out of range.
void Validate(const TrainOptions& options);

struct TrainResult {
  inference::Model model;  // the trained w1..w9 (w8, of the constant phi8, is 0)
  SvmResult svm;
  double seconds = 0;      // wall time
};

// Trains w on `scenes` (pointers into a Dataset, which must outlive the call). Scenes with
// an empty y are left out. Throws tangled::Error for invalid options or no usable scene.
TrainResult TrainModel(const std::vector<const LabelledScene*>& scenes, const TrainOptions& options);

}  // namespace tangled::learning
