#include "tangled/learning/evaluation.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <sstream>

#include "tangled/core/json.h"
#include "tangled/core/error.h"
#include "tangled/core/parallel.h"
#include "tangled/core/polyline.h"
#include "tangled/io/point_cloud.h"

namespace tangled::learning {
namespace {

struct Tally {
  int scenes = 0;
  double loss = 0, int_graph = 0, nodes = 0;
  long rope_segments = 0, pure_segments = 0;
  void Add(const SceneScore& s) {
    ++scenes;
    loss += s.loss;
    int_graph += s.int_graph;
    nodes += s.nodes;
    rope_segments += s.rope_segments;
    pure_segments += s.pure_segments;
  }
  nlohmann::json Json() const {
    const double n = std::max(scenes, 1);
    // Purity pools the segments of all scenes (a scene with many segments weighs more).
    const double purity = static_cast<double>(pure_segments) / static_cast<double>(std::max(rope_segments, 1L));
    return {{"scenes", scenes}, {"loss", loss / n},     {"int_graph", int_graph / n},
            {"nodes", nodes / n}, {"purity", purity}, {"rope_segments", rope_segments}};
  }
};

// Counts the rope segments of `perception` and the pure ones among them (SceneScore).
void CountPureSegments(const perception::PerceptionResult& perception, const PixelArcLengths& pixels,
                       double rope_diameter_m, double purity_share, SceneScore* score) {
  std::vector<double> s;
  for (const auto& seg : perception.segments.segments) {
    s.clear();
    for (int k : seg.point_indices) {
      const auto it = pixels.find(perception.rope_cloud_index[k]);
      if (it != pixels.end()) s.push_back(it->second);
    }
    if (s.empty() || 2 * s.size() < seg.point_indices.size()) continue;  // not rope
    ++score->rope_segments;
    std::sort(s.begin(), s.end());
    std::size_t best = 1, run = 1;
    for (std::size_t k = 1; k < s.size(); ++k) {
      run = s[k] - s[k - 1] > 2 * rope_diameter_m ? 1 : run + 1;
      best = std::max(best, run);
    }
    score->pure_segments += static_cast<double>(best) >= purity_share * static_cast<double>(s.size());
  }
}

}  // namespace

void Validate(const EvaluationOptions& options) {
  inference::Validate(options.infer.filter);
  inference::Validate(options.infer.crossings);
  if (!(options.match_tolerance_diameters > 0) || !std::isfinite(options.match_tolerance_diameters)) {
    std::ostringstream m;
    m << "EvaluationOptions::match_tolerance_diameters = " << options.match_tolerance_diameters << "; must be > 0";
    throw Error(m.str());
  }
  if (!(options.purity_share > 0 && options.purity_share <= 1)) {
    std::ostringstream m;
    m << "EvaluationOptions::purity_share = " << options.purity_share << "; must be in (0, 1]";
    throw Error(m.str());
  }
  if (options.threads < 1)
    throw Error("EvaluationOptions::threads = " + std::to_string(options.threads) + "; must be >= 1");
}

GraphMatch MatchGraph(const Polyline3& rope_W, const knot::RopeKnotSummary& inferred,
                      const Eigen::Isometry3d& X_TW, const Polyline3& centerline_T,
                      const std::vector<knot::RopeCrossing>& true_crossings, const std::string& true_gauss_code,
                      double rope_diameter_m, double tolerance_m) {
  GraphMatch match;
  const int true_count = static_cast<int>(true_crossings.size());
  const int inferred_count = static_cast<int>(inferred.crossings.size());
  match.nodes_total = std::max(true_count, inferred_count) + 2;
  if (rope_W.size() < 2 || centerline_T.size() < 2) return match;
  const double d = rope_diameter_m;
  // Ends: the better of the two ways of pairing our ends with the true ones.
  {
    const Vec2 a = (X_TW * rope_W.front()).head<2>(), b = (X_TW * rope_W.back()).head<2>();
    const Vec2 A = centerline_T.front().head<2>(), B = centerline_T.back().head<2>();
    const int same = ((a - A).norm() < tolerance_m) + ((b - B).norm() < tolerance_m);
    const int swapped = ((a - B).norm() < tolerance_m) + ((b - A).norm() < tolerance_m);
    match.nodes_right += std::max(same, swapped);
  }
  // Crossings: each inferred one takes the nearest unmatched true one within tolerance; it
  // counts as a right node when its over strand is the true over strand, judged by where
  // a point of our over strand one diameter beside the crossing lies on the true rope.
  std::vector<char> used(true_crossings.size(), 0);
  bool all_matched = true;
  for (const auto& c : inferred.crossings) {
    const Vec2 p = (X_TW * Vec3(c.p_xy_m.x(), c.p_xy_m.y(), 0)).head<2>();
    int best = -1;
    double best_d = tolerance_m;
    for (std::size_t k = 0; k < true_crossings.size(); ++k) {
      const double dist = (p - true_crossings[k].p_xy_m).norm();
      if (!used[k] && dist < best_d) {
        best_d = dist;
        best = static_cast<int>(k);
      }
    }
    if (best < 0) {
      all_matched = false;
      continue;
    }
    used[best] = 1;
    const Vec3 over_W = PointAtArcLength(rope_W, c.s_over_m + (c.s_over_m > d ? -d : d));
    const double s_true = NearestArcLength(centerline_T, Vec2((X_TW * over_W).head<2>()));
    const auto& t = true_crossings[best];
    if (std::abs(s_true - t.s_over_m) < std::abs(s_true - t.s_under_m)) ++match.nodes_right;
  }
  if (std::count(used.begin(), used.end(), 1) != static_cast<long>(true_crossings.size())) all_matched = false;
  try {
    match.int_graph = all_matched && knot::SameGaussCodeUpToReversal(inferred.gauss_code, true_gauss_code);
  } catch (const Error&) {
    match.int_graph = false;  // an unparsable code (e.g. none inferred) is not the truth's
  }
  return match;
}

GraphMatch MatchSceneGraph(const LabelledScene& scene, const Eigen::Isometry3d& X_WC, const Polyline3& rope_W,
                           const knot::RopeKnotSummary& knot, double match_tolerance_diameters) {
  // Our table frame W (fitted by perception) -> the simulator's table frame T.
  const Eigen::Isometry3d X_TW = scene.X_TC * X_WC.inverse();
  return MatchGraph(rope_W, knot, X_TW, scene.centerline_T, scene.crossings, scene.gauss_code, scene.rope_diameter_m,
                    match_tolerance_diameters * scene.rope_diameter_m);
}

GraphMatch GraphOfOrdering(const LabelledScene& scene, const inference::Ordering& ordering,
                           const inference::CrossingJudgementOptions& crossings, double match_tolerance_diameters) {
  const auto& segments = scene.perception.segments;
  Polyline3 rope_W = inference::RopePolyline(segments, ordering);
  if (rope_W.size() < 2) {
    GraphMatch none;
    none.nodes_total = static_cast<int>(scene.crossings.size()) + 2;
    return none;
  }
  std::vector<inference::CrossingEvidence> evidence;
  const knot::RopeKnotSummary knot =
      inference::JudgeCrossings(&rope_W, scene.perception.rope_points_W, segments, ordering, crossings, &evidence);
  return MatchSceneGraph(scene, scene.perception.table.X_WC, rope_W, knot, match_tolerance_diameters);
}

SceneScore EvaluateScene(const LabelledScene& scene, const inference::Model& model, const EvaluationOptions& options) {
  SceneScore score;
  score.path = scene.path;
  score.rope = scene.rope;
  score.difficulty = scene.difficulty;
  score.true_crossings = static_cast<int>(scene.crossings.size());
  const io::PointCloud cloud = io::ReadCloud(scene.folder / "cloud.pcd");
  const inference::InferResult r = inference::InferRope(cloud, model, options.infer);
  if (r.ok()) {
    const auto truth_path = scene.folder / "truth.json";
    const nlohmann::json truth = ReadJsonFile(truth_path);
    CountPureSegments(r.perception, ParseRopePixels(truth, truth_path.string()), scene.rope_diameter_m,
                      options.purity_share, &score);
  }
  if (!r.ok() || r.rope_W.size() < 2 || scene.truth.ordering.empty()) {
    score.loss = 1.0;
    return score;  // nothing inferred: loss 1, graph wrong, no node right
  }
  score.loss = OrderingLoss(scene.truth.Ids(), r.filter.best);
  score.inferred_crossings = static_cast<int>(r.knot.crossings.size());
  const GraphMatch match =
      MatchSceneGraph(scene, r.perception.table.X_WC, r.rope_W, r.knot, options.match_tolerance_diameters);
  score.nodes = match.nodes();
  score.int_graph = match.int_graph;
  return score;
}

std::vector<SceneScore> EvaluateModel(const Dataset& dataset, const inference::Model& model,
                                      const EvaluationOptions& options) {
  Validate(options);
  std::vector<SceneScore> scores(dataset.scenes.size());
  ParallelFor(scores.size(), options.threads, "evaluate", options.progress, [&](std::size_t i) {
    scores[i] = EvaluateScene(dataset.scenes[i], model, options);
    return dataset.scenes[i].path;
  });
  return scores;
}

CrossValidationResult CrossValidate(const Dataset& dataset, int folds, std::uint32_t seed, const TrainOptions& train,
                                    const EvaluationOptions& options) {
  Validate(train);
  Validate(options);
  const int n = static_cast<int>(dataset.scenes.size());
  if (folds < 2) throw Error("--folds = " + std::to_string(folds) + "; must be >= 2");
  if (folds > n)
    throw Error("--folds = " + std::to_string(folds) + "; more folds than the dataset's " + std::to_string(n) +
                " scenes");
  CrossValidationResult out;
  out.seed = seed;
  // Fold assignment: a seeded shuffle (Fisher-Yates on our own draws, so the same seed
  // deals the same folds with any standard library) dealt round-robin.
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937 rng(seed);
  for (int i = n - 1; i > 0; --i) std::swap(order[i], order[rng() % static_cast<unsigned>(i + 1)]);
  std::vector<int> fold_of(n);
  for (int k = 0; k < n; ++k) fold_of[order[k]] = k % folds;
  out.folds.resize(folds);
  for (int i = 0; i < n; ++i) out.folds[fold_of[i]].push_back(dataset.scenes[i].path);

  out.scores.resize(n);
  for (int f = 0; f < folds; ++f) {
    std::vector<const LabelledScene*> training;
    Dataset test;
    test.folder = dataset.folder;
    std::vector<int> test_index;
    for (int i = 0; i < n; ++i) {
      if (fold_of[i] == f) {
        test.scenes.push_back(dataset.scenes[i]);
        test_index.push_back(i);
      } else {
        training.push_back(&dataset.scenes[i]);
      }
    }
    if (train.svm.progress)
      std::fprintf(stderr, "fold %d/%d: training on %zu scenes, testing on %zu\n", f + 1, folds, training.size(),
                   test.scenes.size());
    const TrainResult trained = TrainModel(training, train);
    out.models.push_back(trained.model);
    out.train_seconds.push_back(trained.seconds);
    const auto scores = EvaluateModel(test, trained.model, options);
    for (std::size_t k = 0; k < scores.size(); ++k) {
      out.scores[test_index[k]] = scores[k];
      out.scores[test_index[k]].fold = f;
    }
  }
  return out;
}

nlohmann::json ScoresJson(const std::vector<SceneScore>& scores) {
  Tally all;
  std::map<std::string, Tally> by_rope, by_difficulty;
  nlohmann::json per_scene = nlohmann::json::array();
  for (const auto& s : scores) {
    all.Add(s);
    by_rope[s.rope].Add(s);
    by_difficulty[s.difficulty].Add(s);
    nlohmann::json j = {{"path", s.path},
                        {"rope", s.rope},
                        {"difficulty", s.difficulty},
                        {"loss", s.loss},
                        {"int_graph", s.int_graph},
                        {"nodes", s.nodes},
                        {"true_crossings", s.true_crossings},
                        {"inferred_crossings", s.inferred_crossings},
                        {"rope_segments", s.rope_segments},
                        {"pure_segments", s.pure_segments}};
    if (s.fold >= 0) j["fold"] = s.fold;
    per_scene.push_back(j);
  }
  nlohmann::json out = all.Json();
  out["by_rope"] = nlohmann::json::object();
  for (const auto& [k, t] : by_rope) out["by_rope"][k] = t.Json();
  out["by_difficulty"] = nlohmann::json::object();
  for (const auto& [k, t] : by_difficulty) out["by_difficulty"][k] = t.Json();
  out["per_scene"] = per_scene;
  return out;
}

std::string ScoresMarkdown(const std::vector<SceneScore>& scores) {
  const nlohmann::json j = ScoresJson(scores);
  std::ostringstream out;
  out << "| | scenes | Loss | Int. Graph (%) | Nodes (%) | Purity (%) |\n|---|---:|---:|---:|---:|---:|\n";
  auto row = [&out](const std::string& name, const nlohmann::json& t) {
    char line[200];
    std::snprintf(line, sizeof(line), "| %s | %d | %.3f | %.1f | %.1f | %.1f |\n", name.c_str(),
                  t["scenes"].get<int>(), t["loss"].get<double>(), 100 * t["int_graph"].get<double>(),
                  100 * t["nodes"].get<double>(), 100 * t["purity"].get<double>());
    out << line;
  };
  for (const char* rope : {"nylon", "hose", "manila", "poly", "power"})
    if (j["by_rope"].contains(rope)) row(rope, j["by_rope"][rope]);
  for (const auto& [k, t] : j["by_rope"].items())
    if (k != "nylon" && k != "hose" && k != "manila" && k != "poly" && k != "power") row(k, t);
  for (const char* level : {"easy", "medium", "hard", "curve"})
    if (j["by_difficulty"].contains(level)) row(level, j["by_difficulty"][level]);
  row("**average**", j);
  return out.str();
}

}  // namespace tangled::learning
