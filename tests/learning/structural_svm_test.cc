#include "tangled/learning/structural_svm.h"

#include <gtest/gtest.h>

#include <random>

#include "tangled/core/error.h"

namespace tangled::learning {
namespace {

// Multiclass classification written as a structured problem: φ(x, y) places (x, 1) in
// the block of class y, Δ is the 0/1 loss, and the oracle tries every class. Classes are
// Gaussian blobs around well separated centres, so a linear rule exists.
class BlobProblem : public StructuredProblem {
 public:
  static constexpr int kClasses = 3;
  static constexpr int kBlock = 3;  // x, y, bias

  BlobProblem(int samples, unsigned seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, 0.35);
    for (int i = 0; i < samples; ++i) {
      const int label = i % kClasses;
      const Eigen::Vector2d centre = Centre(label);
      points_.push_back(centre + Eigen::Vector2d(noise(rng), noise(rng)));
      labels_.push_back(label);
    }
  }

  static Eigen::Vector2d Centre(int label) {
    const double angle = 2.0 * 3.14159265358979 * label / kClasses;
    return {2.0 * std::cos(angle), 2.0 * std::sin(angle)};
  }

  int num_dimensions() const override { return kClasses * kBlock; }
  int num_samples() const override { return static_cast<int>(points_.size()); }

  Eigen::VectorXd Features(int sample, int label) const {
    Eigen::VectorXd phi = Eigen::VectorXd::Zero(num_dimensions());
    phi.segment<kBlock>(label * kBlock) << points_[sample], 1.0;
    return phi;
  }
  Eigen::VectorXd TruthFeatures(int sample) const override {
    return Features(sample, labels_[sample]);
  }
  double SeparationOracle(int sample, const Eigen::VectorXd& w,
                          Eigen::VectorXd* features) const override {
    double best = -1e300;
    int best_label = 0;
    for (int label = 0; label < kClasses; ++label) {
      const double loss = label == labels_[sample] ? 0.0 : 1.0;
      const double value = w.dot(Features(sample, label)) + loss;
      if (value > best) best = value, best_label = label;
    }
    *features = Features(sample, best_label);
    return best_label == labels_[sample] ? 0.0 : 1.0;
  }

  int Predict(int sample, const Eigen::VectorXd& w) const {
    int best_label = 0;
    for (int label = 1; label < kClasses; ++label) {
      if (w.dot(Features(sample, label)) > w.dot(Features(sample, best_label))) best_label = label;
    }
    return best_label;
  }
  int label(int sample) const { return labels_[sample]; }

 private:
  std::vector<Eigen::Vector2d> points_;
  std::vector<int> labels_;
};

double Accuracy(const BlobProblem& problem, const Eigen::VectorXd& w) {
  int right = 0;
  for (int i = 0; i < problem.num_samples(); ++i) right += problem.Predict(i, w) == problem.label(i);
  return static_cast<double>(right) / problem.num_samples();
}

TEST(StructuralSvm, LearnsSeparableClassesAndGeneralisesToFreshSamples) {
  // Over several seeds: the blobs are 3.46 apart with sigma 0.35 (about 5 sigma from
  // the boundary), so the Bayes error is far below 1 %; allow 3 % on held-out samples.
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const BlobProblem train(60, seed);
    const BlobProblem test(300, 1000 + seed);
    SvmOptions options;
    options.c = 10.0;
    const SvmResult result = TrainStructuralSvm(train, options);
    EXPECT_GE(Accuracy(train, result.w), 0.98) << "seed " << seed;
    EXPECT_GE(Accuracy(test, result.w), 0.97) << "seed " << seed;
    EXPECT_GT(result.oracle_calls, 0);
  }
}

TEST(StructuralSvm, ThreadedOracleGivesTheSameSolution) {
  const BlobProblem train(45, 7);
  SvmOptions one;
  SvmOptions two;
  two.threads = 2;
  const SvmResult r1 = TrainStructuralSvm(train, one);
  const SvmResult r2 = TrainStructuralSvm(train, two);
  // Each run stops once its risk gap is below epsilon, so each objective is within
  // C * epsilon of the optimum, and the two within twice that of each other.
  EXPECT_NEAR(r1.objective, r2.objective, 2 * one.c * one.epsilon);
  for (int i = 0; i < train.num_samples(); ++i) {
    EXPECT_EQ(train.Predict(i, r1.w), train.Predict(i, r2.w)) << "sample " << i;
  }
}

TEST(StructuralSvm, InvalidOptionsNameTheField) {
  const BlobProblem train(9, 3);
  SvmOptions options;
  options.c = -1;
  try {
    TrainStructuralSvm(train, options);
    FAIL() << "expected tangled::Error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "SvmOptions::c = -1; must be > 0");
  }
  options = {};
  options.threads = 0;
  EXPECT_THROW(TrainStructuralSvm(train, options), Error);
}

}  // namespace
}  // namespace tangled::learning
