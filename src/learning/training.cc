#include "tangled/learning/training.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>

#include "tangled/core/error.h"
#include "tangled/learning/evaluation.h"
#include "tangled/learning/loss.h"

namespace tangled::learning {
namespace {

std::vector<int> Ids(const inference::Ordering& ordering) {
  std::vector<int> ids;
  ids.reserve(ordering.size());
  for (const auto& s : ordering) ids.push_back(s.segment);
  return ids;
}

// Throws tangled::Error "`name` = value; must be > 0" unless `value` is positive and finite.
void RequirePositive(const char* name, double value) {
  if (value > 0 && std::isfinite(value)) return;
  std::ostringstream m;
  m << name << " = " << value << "; must be > 0";
  throw Error(m.str());
}

Eigen::VectorXd ToEigen(const std::array<double, inference::kNumFeatures>& a) {
  Eigen::VectorXd v(inference::kNumFeatures);
  for (int k = 0; k < inference::kNumFeatures; ++k) v(k) = a[k];
  return v;
}

// The rope orderings as a structured problem: x = a scene's segments, y = its true
// ordering, phi = Scorer::JointFeatures, the oracle = the particle filter on w . phi + Delta.
class OrderingProblem : public StructuredProblem {
 public:
  OrderingProblem(std::vector<const LabelledScene*> scenes, const TrainOptions& options)
      : scenes_(std::move(scenes)), options_(options), calls_(new std::atomic<long>[scenes_.size()]) {
    for (std::size_t i = 0; i < scenes_.size(); ++i) calls_[i] = 0;
    for (const auto* s : scenes_) {
      const bool graph = options.loss == TrainingLoss::kGraph;
      losses_.push_back(OrderLoss(*s, graph ? options.graph_surrogate : options.loss));
      if (graph) {
        auto g = std::make_shared<const GraphLoss>(*s, options.crossings, options.match_tolerance_diameters);
        // Δ_graph costs the knot analysis of the ordering's rope (JudgeCrossings analyses
        // it fully), and the same finalists (inference's answer above all) come back pass
        // after pass: remembered per sample. Calls for one sample never overlap (dlib's
        // threads split the samples), the mutex only guards against a future change.
        struct Memo {
          std::mutex mutex;
          std::map<std::vector<int>, double> loss;
        };
        auto memo = std::make_shared<Memo>();
        graph_losses_.push_back([g, memo](const inference::Ordering& o) {
          std::vector<int> key;
          key.reserve(o.size());
          for (const auto& x : o) key.push_back(2 * x.segment + (x.reversed ? 1 : 0));
          {
            const std::lock_guard<std::mutex> lock(memo->mutex);
            const auto it = memo->loss.find(key);
            if (it != memo->loss.end()) return it->second;
          }
          const double loss = (*g)(o);
          const std::lock_guard<std::mutex> lock(memo->mutex);
          if (memo->loss.size() >= 512) memo->loss.clear();  // bounded memory
          memo->loss.emplace(std::move(key), loss);
          return loss;
        });
      }
      const inference::Scorer scorer(s->perception.segments, inference::Model{});
      truth_features_.push_back(Scaled(scorer.JointFeatures(s->truth.ordering)));
    }
  }
  int num_dimensions() const override { return inference::kNumFeatures; }
  int num_samples() const override { return static_cast<int>(scenes_.size()); }
  Eigen::VectorXd TruthFeatures(int sample) const override { return truth_features_[sample]; }

  // The solver works on v = w / s with the features s φ (TrainOptions::weight_scale), so
  // v · (s φ) = w · φ: the oracle scores with w, and every feature vector it returns is s φ.
  double SeparationOracle(int sample, const Eigen::VectorXd& v, Eigen::VectorXd* features) const override {
    inference::Model model;
    for (int k = 0; k < inference::kNumFeatures; ++k) model.w[k] = v(k) * options_.weight_scale[k];
    const LabelledScene& scene = *scenes_[sample];
    const inference::Scorer scorer(scene.perception.segments, model);
    inference::ParticleFilterOptions filter = options_.filter;
    // A fresh draw per call, so a search stuck once is not stuck the same way every pass;
    // counted per sample so that the seeds do not depend on how threads interleave.
    const long call = calls_[sample]++;
    filter.seed = options_.seed * 2654435761u + static_cast<std::uint32_t>(sample) * 40503u +
                  static_cast<std::uint32_t>(call);
    const auto& loss_of = losses_[sample];
    if (options_.loss == TrainingLoss::kGraph) return GraphOracle(sample, scorer, filter, features);
    filter.score_bonus = loss_of;
    const auto result = inference::RunParticleFilter(scorer, scene.perception.segments, filter);
    inference::Ordering best = result.best;
    double best_loss = loss_of(best);
    double best_value = scorer.Score(best) + best_loss;
    if (options_.oracle_adds_inference) {
      // The answer inference itself gives under w (its full search, no loss term): the
      // mistakes that count at test time. The shorter loss-augmented search can miss them
      // (long jumps a weight made cheap), and then no constraint rules them out.
      const inference::Ordering answer = InferenceAnswer(scene, scorer, filter.seed);
      const double loss = loss_of(answer);
      const double value = scorer.Score(answer) + loss;
      if (value > best_value) {
        best = answer;
        best_loss = loss;
        best_value = value;
      }
    }
    // An approximate search may return a label less violated than y itself (loss 0): then
    // y is the most violated label found, and the constraint is not given a wrong slope.
    if (best_value < v.dot(truth_features_[sample])) {  // v · s φ(y) = Ψ(y)
      *features = truth_features_[sample];
      return 0.0;
    }
    *features = Scaled(scorer.JointFeatures(best));
    return best_loss;
  }

 private:
  Eigen::VectorXd Scaled(const std::array<double, inference::kNumFeatures>& phi) const {
    Eigen::VectorXd v = ToEigen(phi);
    for (int k = 0; k < inference::kNumFeatures; ++k) v(k) *= options_.weight_scale[k];
    return v;
  }

  using LossFn = std::function<double(const inference::Ordering&)>;

  LossFn OrderLoss(const LabelledScene& s, TrainingLoss kind) const {
    if (kind == TrainingLoss::kStrandJumps) {
      auto jumps = std::make_shared<const StrandJumpLoss>(s, options_.jump_tolerance_diameters);
      return [jumps](const inference::Ordering& o) { return (*jumps)(o); };
    }
    return [ids = s.truth.Ids()](const inference::Ordering& o) { return OrderingLoss(ids, o); };
  }

  // The separation oracle of --loss graph (TrainOptions::graph_surrogate): finalists from
  // the surrogate-augmented search and inference's own answer, judged by Δ_graph.
  double GraphOracle(int sample, const inference::Scorer& scorer, inference::ParticleFilterOptions filter,
                     Eigen::VectorXd* features) const {
    const LabelledScene& scene = *scenes_[sample];
    const auto& surrogate = losses_[sample];
    const std::size_t keep = static_cast<std::size_t>(options_.graph_finalists);
    std::vector<std::pair<double, inference::Ordering>> finalists;  // best first, distinct
    auto offer = [&finalists, keep](double value, const inference::Ordering& o) {
      if (finalists.size() == keep && value <= finalists.back().first) return;
      for (const auto& f : finalists)
        if (f.second == o) return;
      const auto at = std::find_if(finalists.begin(), finalists.end(), [value](const auto& f) { return value > f.first; });
      finalists.insert(at, {value, o});
      if (finalists.size() > keep) finalists.pop_back();
    };
    // The filter is single-threaded: the bonus sees every ordering it ranks, in turn.
    filter.score_bonus = [&](const inference::Ordering& o) {
      const double bonus = surrogate(o);
      offer(scorer.Score(o) + bonus, o);
      return bonus;
    };
    const auto searched = inference::RunParticleFilter(scorer, scene.perception.segments, filter);
    std::vector<inference::Ordering> candidates;
    candidates.reserve(finalists.size() + 2);
    for (auto& f : finalists) candidates.push_back(std::move(f.second));
    candidates.push_back(searched.best);
    // What inference answers under w (its full search with the polish, no loss term): the
    // mistakes that count at test time.
    candidates.push_back(InferenceAnswer(scene, scorer, filter.seed));
    const auto& graph_loss = graph_losses_[sample];
    // y itself is the baseline: value w·φ(y), loss 0.
    double best_value = w_dot_truth(sample, scorer), best_loss = 0;
    const inference::Ordering* best = nullptr;
    for (const auto& c : candidates) {
      if (c.empty()) continue;
      const double loss = graph_loss(c);
      if (loss <= 0) continue;  // no margin asked for: never more violated than y
      const double value = scorer.Score(c) + loss;
      if (value > best_value) {
        best_value = value;
        best_loss = loss;
        best = &c;
      }
    }
    if (best == nullptr) {
      *features = truth_features_[sample];
      return 0.0;
    }
    *features = Scaled(scorer.JointFeatures(*best));
    return best_loss;
  }

  // What inference answers for `scene` under the scorer's w: the full search of
  // TrainOptions::inference_filter with no loss term, seeded apart from the oracle's own
  // search (`oracle_seed`).
  inference::Ordering InferenceAnswer(const LabelledScene& scene, const inference::Scorer& scorer,
                                      std::uint32_t oracle_seed) const {
    inference::ParticleFilterOptions plain = options_.inference_filter;
    plain.seed = oracle_seed ^ 0x9e3779b9u;
    plain.score_bonus = nullptr;
    return inference::RunParticleFilter(scorer, scene.perception.segments, plain).best;
  }

  double w_dot_truth(int sample, const inference::Scorer& scorer) const {
    return scorer.Score(scenes_[sample]->truth.ordering);
  }

  std::vector<const LabelledScene*> scenes_;
  TrainOptions options_;
  std::vector<LossFn> losses_;  // Δ(y_i, .) of the search (the surrogate with kGraph)
  std::vector<LossFn> graph_losses_;  // Δ_graph(y_i, .) with kGraph
  std::vector<Eigen::VectorXd> truth_features_;
  std::unique_ptr<std::atomic<long>[]> calls_;
};

}  // namespace

double OrderingLoss(const std::vector<int>& truth_ids, const inference::Ordering& inferred) {
  const std::vector<int> ids = Ids(inferred);
  std::vector<int> reversed(truth_ids.rbegin(), truth_ids.rend());
  return std::min(Loss(truth_ids, ids), Loss(reversed, ids));
}

long long StrandJumpLoss::LinkKey(int from, bool from_reversed, int to, bool to_reversed) {
  return ((static_cast<long long>(from) * 2 + from_reversed) << 32) | (static_cast<long long>(to) * 2 + to_reversed);
}

StrandJumpLoss::StrandJumpLoss(const LabelledScene& scene, double tolerance_diameters) {
  RequirePositive("StrandJumpLoss: tolerance_diameters", tolerance_diameters);
  tolerance_m_ = tolerance_diameters * scene.rope_diameter_m;
  const inference::Ordering& y = scene.truth.ordering;
  TANGLED_CHECK(scene.truth.arclength_m.size() == y.size(), "an arc length per segment of y");
  const auto& segments = scene.perception.segments.segments;
  size_ = y.size();
  for (std::size_t k = 0; k < y.size(); ++k) {
    const int id = y[k].segment;
    TANGLED_CHECK(id >= 0 && id < static_cast<int>(segments.size()), "segment id out of range");
    const double half = 0.5 * segments[id].length_m, s = scene.truth.arclength_m[k];
    // y walks a -> b (or b -> a when reversed) with growing arc length.
    ends_[id] = y[k].reversed ? Ends{s + half, s - half} : Ends{s - half, s + half};
    if (k + 1 < y.size()) {
      const auto& next = y[k + 1];
      true_links_.push_back(LinkKey(id, y[k].reversed, next.segment, next.reversed));
      true_links_.push_back(LinkKey(next.segment, !next.reversed, id, !y[k].reversed));  // walked back
    }
  }
  std::sort(true_links_.begin(), true_links_.end());
  if (!y.empty()) {
    const Ends& first = ends_[y.front().segment];
    const Ends& last = ends_[y.back().segment];
    first_arc_m_ = y.front().reversed ? first.arc_b_m : first.arc_a_m;
    last_arc_m_ = y.back().reversed ? last.arc_a_m : last.arc_b_m;
  }
}

double StrandJumpLoss::operator()(const inference::Ordering& inferred) const {
  if (size_ == 0) return inferred.empty() ? 0.0 : 1.0;
  if (inferred.empty()) return 1.0;
  // The true arc length where the walk enters (entry) or leaves (exit) a segment; NaN when
  // the segment is not rope.
  auto arc = [this](const inference::OrderedSegment& o, bool exit) {
    const auto it = ends_.find(o.segment);
    if (it == ends_.end()) return std::nan("");
    return exit != o.reversed ? it->second.arc_b_m : it->second.arc_a_m;
  };
  int bad = 0;
  for (std::size_t k = 0; k + 1 < inferred.size(); ++k) {
    const auto& from = inferred[k];
    const auto& to = inferred[k + 1];
    if (std::binary_search(true_links_.begin(), true_links_.end(),
                           LinkKey(from.segment, from.reversed, to.segment, to.reversed)))
      continue;
    const double jump = std::abs(arc(to, false) - arc(from, true));
    bad += !(jump <= tolerance_m_);  // NaN (not rope) counts as bad
  }
  const double start = arc(inferred.front(), false), end = arc(inferred.back(), true);
  auto off = [this](double a, double b) { return static_cast<int>(!(std::abs(a - b) <= tolerance_m_)); };
  bad += std::min(off(start, first_arc_m_) + off(end, last_arc_m_), off(start, last_arc_m_) + off(end, first_arc_m_));
  return std::min(1.0, static_cast<double>(bad) / static_cast<double>(size_ + 1));
}

GraphLoss::GraphLoss(const LabelledScene& scene, const inference::CrossingJudgementOptions& crossings,
                     double match_tolerance_diameters)
    : scene_(&scene), crossings_(crossings), tolerance_diameters_(match_tolerance_diameters) {
  RequirePositive("GraphLoss: match_tolerance_diameters", match_tolerance_diameters);
  truth_error_ = GraphError(scene.truth.ordering);
}

double GraphLoss::GraphError(const inference::Ordering& ordering) const {
  const GraphMatch m = GraphOfOrdering(*scene_, ordering, crossings_, tolerance_diameters_);
  return 0.5 * (m.int_graph ? 0.0 : 1.0) + 0.5 * (1.0 - m.nodes());
}

double GraphLoss::operator()(const inference::Ordering& inferred) const {
  return std::max(0.0, GraphError(inferred) - truth_error_);
}

TrainingLoss ParseTrainingLoss(const std::string& text) {
  if (text == "eq2") return TrainingLoss::kEq2;
  if (text == "jumps") return TrainingLoss::kStrandJumps;
  if (text == "graph") return TrainingLoss::kGraph;
  throw Error("training loss '" + text + "': must be eq2, jumps or graph");
}

std::string TrainingLossName(TrainingLoss loss) {
  switch (loss) {
    case TrainingLoss::kEq2: return "eq2";
    case TrainingLoss::kStrandJumps: return "jumps";
    case TrainingLoss::kGraph: return "graph";
  }
  return "?";
}

void Validate(const TrainOptions& options) {
  Validate(options.svm);
  RequirePositive("TrainOptions::jump_tolerance_diameters", options.jump_tolerance_diameters);
  if (options.graph_surrogate == TrainingLoss::kGraph)
    throw Error("TrainOptions::graph_surrogate = graph; must be eq2 or jumps (a loss cheap enough for every ordering)");
  if (options.graph_finalists < 1)
    throw Error("TrainOptions::graph_finalists = " + std::to_string(options.graph_finalists) + "; must be >= 1");
  RequirePositive("TrainOptions::match_tolerance_diameters", options.match_tolerance_diameters);
  for (int k = 0; k < inference::kNumFeatures; ++k)
    RequirePositive(("TrainOptions::weight_scale[phi" + std::to_string(k + 1) + "]").c_str(), options.weight_scale[k]);
  inference::Validate(options.crossings);
  inference::Validate(options.filter);
  inference::Validate(options.inference_filter);
}

TrainResult TrainModel(const std::vector<const LabelledScene*>& scenes, const TrainOptions& options) {
  Validate(options);
  std::vector<const LabelledScene*> usable;
  for (const auto* s : scenes) {
    TANGLED_CHECK(s != nullptr, "null scene");
    if (!s->truth.ordering.empty()) usable.push_back(s);
  }
  if (usable.empty()) throw Error("training: no scene with a ground-truth ordering");
  const auto t0 = std::chrono::steady_clock::now();
  const OrderingProblem problem(usable, options);
  TrainResult result;
  Eigen::VectorXd prior;
  if (options.prior) {
    prior = ToEigen(options.prior->w);
    for (int k = 0; k < inference::kNumFeatures; ++k) prior(k) /= options.weight_scale[k];
  }
  result.svm = TrainStructuralSvm(problem, options.svm, options.prior ? &prior : nullptr);
  for (int k = 0; k < inference::kNumFeatures; ++k) result.model.w[k] = result.svm.w(k) * options.weight_scale[k];
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::ostringstream d;
  d << "structural SVM (Eq. 3) on " << usable.size() << " scenes, C = " << options.svm.c
    << ", epsilon = " << options.svm.epsilon << ", loss " << TrainingLossName(options.loss)
    << (options.prior ? ", prior: " + (options.prior->description.empty() ? std::string("given weights")
                                                                          : options.prior->description)
                      : std::string())
    << ", seed " << options.seed;
  for (int k = 0; k < inference::kNumFeatures; ++k)
    if (options.weight_scale[k] != 1.0) d << ", scale phi" << k + 1 << " " << options.weight_scale[k];
  result.model.description = d.str();
  return result;
}

}  // namespace tangled::learning
