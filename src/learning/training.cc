#include "tangled/learning/training.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <sstream>

#include "tangled/core/error.h"
#include "tangled/learning/loss.h"

namespace tangled::learning {
namespace {

std::vector<int> Ids(const inference::Ordering& ordering) {
  std::vector<int> ids;
  ids.reserve(ordering.size());
  for (const auto& s : ordering) ids.push_back(s.segment);
  return ids;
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
      truth_ids_.push_back(s->truth.Ids());
      const inference::Scorer scorer(s->perception.segments, inference::Model{});
      truth_features_.push_back(ToEigen(scorer.JointFeatures(s->truth.ordering)));
    }
  }
  int num_dimensions() const override { return inference::kNumFeatures; }
  int num_samples() const override { return static_cast<int>(scenes_.size()); }
  Eigen::VectorXd TruthFeatures(int sample) const override { return truth_features_[sample]; }

  double SeparationOracle(int sample, const Eigen::VectorXd& w, Eigen::VectorXd* features) const override {
    inference::Model model;
    for (int k = 0; k < inference::kNumFeatures; ++k) model.w[k] = w(k);
    const LabelledScene& scene = *scenes_[sample];
    const inference::Scorer scorer(scene.perception.segments, model);
    inference::ParticleFilterOptions filter = options_.filter;
    // A fresh draw per call, so a search stuck once is not stuck the same way every pass;
    // counted per sample so that the seeds do not depend on how threads interleave.
    const long call = calls_[sample]++;
    filter.seed = options_.seed * 2654435761u + static_cast<std::uint32_t>(sample) * 40503u +
                  static_cast<std::uint32_t>(call);
    const std::vector<int>& truth = truth_ids_[sample];
    filter.score_bonus = [&truth](const inference::Ordering& o) { return OrderingLoss(truth, o); };
    const auto result = inference::RunParticleFilter(scorer, scene.perception.segments, filter);
    inference::Ordering best = result.best;
    double best_loss = OrderingLoss(truth, best);
    double best_value = scorer.Score(best) + best_loss;
    if (options_.oracle_adds_inference) {
      // The answer inference itself gives under w (its full search, no loss term): the
      // mistakes that count at test time. The shorter loss-augmented search can miss them
      // (long jumps a weight made cheap), and then no constraint rules them out.
      inference::ParticleFilterOptions plain = options_.inference_filter;
      plain.seed = filter.seed ^ 0x9e3779b9u;
      plain.score_bonus = nullptr;
      const auto p = inference::RunParticleFilter(scorer, scene.perception.segments, plain);
      const double loss = OrderingLoss(truth, p.best);
      const double value = scorer.Score(p.best) + loss;
      if (value > best_value) {
        best = p.best;
        best_loss = loss;
        best_value = value;
      }
    }
    // An approximate search may return a label less violated than y itself (loss 0): then
    // y is the most violated label found, and the constraint is not given a wrong slope.
    if (best_value < w.dot(truth_features_[sample])) {
      *features = truth_features_[sample];
      return 0.0;
    }
    *features = ToEigen(scorer.JointFeatures(best));
    return best_loss;
  }

 private:
  std::vector<const LabelledScene*> scenes_;
  TrainOptions options_;
  std::vector<std::vector<int>> truth_ids_;
  std::vector<Eigen::VectorXd> truth_features_;
  std::unique_ptr<std::atomic<long>[]> calls_;
};

}  // namespace

double OrderingLoss(const std::vector<int>& truth_ids, const inference::Ordering& inferred) {
  const std::vector<int> ids = Ids(inferred);
  std::vector<int> reversed(truth_ids.rbegin(), truth_ids.rend());
  return std::min(Loss(truth_ids, ids), Loss(reversed, ids));
}

void Validate(const TrainOptions& options) {
  Validate(options.svm);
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
  result.svm = TrainStructuralSvm(problem, options.svm);
  for (int k = 0; k < inference::kNumFeatures; ++k) result.model.w[k] = result.svm.w(k);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::ostringstream d;
  d << "structural SVM (Eq. 3) on " << usable.size() << " scenes, C = " << options.svm.c
    << ", epsilon = " << options.svm.epsilon << ", seed " << options.seed;
  result.model.description = d.str();
  return result;
}

}  // namespace tangled::learning
