// The offline evaluation of §VII-A of the Tangled paper (Table II): per scene the loss
// (Eq. 2), whether the intersection graph is right and the share of nodes right, and
// k-fold cross-validation that trains on the other folds and tests on the held-out one.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tangled/inference/infer.h"
#include "tangled/learning/dataset.h"
#include "tangled/learning/training.h"

namespace tangled::learning {

struct EvaluationOptions {
  // Inference exactly as `tangled infer` (its perception must match the dataset's).
  inference::InferOptions infer;
  // An inferred node (crossing or end) matches a true one within this distance on the
  // table, in rope diameters. The inferred rope runs through segment centres (segments are
  // 2.5 diameters long), so a crossing of it can sit up to ~1.5 d from the true one. In
  // 46 of 50 simulated scenes (seed 20261213) no two true crossings are closer than 3 d;
  // closer pairs (near-tangent strands) are matched one-to-one, nearest first.
  double match_tolerance_diameters = 3.0;
  // A segment is pure when at least this share of its rope points lie on one stretch.
  double purity_share = 0.9;
  // Scenes evaluated in parallel.
  int threads = 1;
  bool progress = false;
};

void Validate(const EvaluationOptions& options);

struct SceneScore {
  std::string path, rope, difficulty;
  int fold = -1;               // the held-out fold it was tested in (-1: no folds)
  double loss = 1;             // Eq. (2), OrderingLoss
  bool int_graph = false;      // same Gauss code up to reversal, all crossings matched
  double nodes = 0;            // |V_inf ∩ V_sol| / max(|V_inf|, |V_sol|), ends included
  int true_crossings = 0, inferred_crossings = 0;
  // Segment purity (issue 5): of the inferred segments that are rope (at least half of
  // their points are rope pixels of the truth), how many are pure: at least
  // `purity_share` of their rope points come from one stretch of the rope, i.e. their
  // arc lengths form one run without a jump of more than 2 rope diameters (two strands
  // at a crossing are far apart along the rope however close they lie on the table).
  int rope_segments = 0, pure_segments = 0;
};

// How an inferred intersection graph compares with the true one (the paper's Int. Graph
// and Nodes metrics), for one perceived rope.
struct GraphMatch {
  bool int_graph = false;  // same Gauss code up to reversal, every crossing matched both ways
  int nodes_right = 0;     // ends within tolerance + matched crossings with the right over strand
  int nodes_total = 0;     // max(true crossings, inferred crossings) + the 2 ends
  double nodes() const { return nodes_total > 0 ? static_cast<double>(nodes_right) / nodes_total : 0.0; }
};

// Compares the inferred rope `rope_W` (its table frame W) and its knot summary with the
// true centreline and crossings (the simulator's table frame T); X_TW maps W to T.
// Ends are paired the better of the two ways; each inferred crossing takes the nearest
// unmatched true one within `tolerance_m` and is right when its over strand is the true
// over strand (where a point of the inferred over strand one diameter beside the crossing
// lies on the true rope).
GraphMatch MatchGraph(const Polyline3& rope_W, const knot::RopeKnotSummary& inferred,
                      const Eigen::Isometry3d& X_TW, const Polyline3& centerline_T,
                      const std::vector<knot::RopeCrossing>& true_crossings, const std::string& true_gauss_code,
                      double rope_diameter_m, double tolerance_m);

// The intersection graph of the rope an ordering of `scene`'s segments walks, judged as
// inference judges it (inference::RopePolyline, then inference::JudgeCrossings with the
// segments and the ordering: each crossing's over/under from the rope points at and beside
// it), compared with the simulator's truth by
// MatchGraph. X_WC is the camera pose in the table frame W the segments are in (the
// perception result's table). The one place where `tangled eval`'s Int. Graph and Nodes
// of a scene and the training loss Δ_graph (GraphLoss, training.h) are computed.
GraphMatch MatchSceneGraph(const LabelledScene& scene, const Eigen::Isometry3d& X_WC, const Polyline3& rope_W,
                           const knot::RopeKnotSummary& knot, double match_tolerance_diameters);
GraphMatch GraphOfOrdering(const LabelledScene& scene, const inference::Ordering& ordering,
                           const inference::CrossingJudgementOptions& crossings, double match_tolerance_diameters);

// Infers the rope of `scene` (re-reading its cloud and the truth's rope pixels) with
// `model` and scores it. Throws tangled::Error for a malformed truth.json.
SceneScore EvaluateScene(const LabelledScene& scene, const inference::Model& model, const EvaluationOptions& options);

// Scores every scene with one model.
std::vector<SceneScore> EvaluateModel(const Dataset& dataset, const inference::Model& model,
                                      const EvaluationOptions& options);

struct CrossValidationResult {
  std::vector<SceneScore> scores;           // every scene, scored by the model not trained on it
  std::vector<std::vector<std::string>> folds;  // scene paths of each fold
  std::vector<inference::Model> models;     // the model trained for each fold
  std::vector<double> train_seconds;
  std::uint32_t seed = 0;                   // of the fold assignment
};

// k-fold cross-validation: scenes are shuffled with `seed` and dealt into `folds` folds
// (40/10 for the paper's 50 scenes and 5 folds); each fold is tested with the model
// trained on the others only. Throws tangled::Error for folds < 2 or more folds than scenes.
CrossValidationResult CrossValidate(const Dataset& dataset, int folds, std::uint32_t seed,
                                    const TrainOptions& train, const EvaluationOptions& options);

// Table II: averages overall, by rope and by difficulty.
//   {"loss", "int_graph", "nodes" (fractions), "purity" (pure / rope segments, pooled over
//    the scenes), "rope_segments", "scenes", "by_rope": {rope: {...}},
//    "by_difficulty": {...}, "per_scene": [...]}
nlohmann::json ScoresJson(const std::vector<SceneScore>& scores);
// The same as a markdown table (percentages), rows by rope, then by difficulty, then all.
std::string ScoresMarkdown(const std::vector<SceneScore>& scores);

}  // namespace tangled::learning
