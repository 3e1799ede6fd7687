// Structural SVM training (the Tangled paper's Eq. (3), §IV-B) with dlib's 1-slack
// cutting-plane solver (oca), margin rescaling:
//   min_w ½‖w‖² + C ξ   s.t.  for every sample i and label ŷ:
//                             wᵀφ(x_i, y_i) − wᵀφ(x_i, ŷ) ≥ Δ(y_i, ŷ) − ξ.
// (The paper writes the constraint loosely as wᵀφ(ŷ) ≥ Δ(y, ŷ) − ξ; this is the standard
// form of the cited cutting-plane method of Joachims, Finley and Yu, 2009.)
// The problem is given through its joint features and a loss-augmented separation
// oracle, so the same trainer serves the rope orderings and the manipulation scores.
#pragma once

#include <Eigen/Core>
#include <string>

namespace tangled::learning {

class StructuredProblem {
 public:
  virtual ~StructuredProblem() = default;
  virtual int num_dimensions() const = 0;
  virtual int num_samples() const = 0;
  // φ(x_i, y_i), the joint features of sample i with its true label.
  virtual Eigen::VectorXd TruthFeatures(int sample) const = 0;
  // The most violated label under `w`: ŷ ≈ argmax wᵀφ(x_i, ŷ) + Δ(y_i, ŷ) (an
  // approximate maximiser is fine, e.g. the particle filter); returns Δ(y_i, ŷ) and
  // sets φ(x_i, ŷ). Called from several threads at once when SvmOptions::threads > 1.
  virtual double SeparationOracle(int sample, const Eigen::VectorXd& w,
                                  Eigen::VectorXd* features) const = 0;
};

struct SvmOptions {
  // Weight of the slack ξ against ½‖w‖²; larger fits the training set harder.
  double c = 10.0;
  // Stop when the risk gap of the cutting-plane model is below this (units of Δ).
  double epsilon = 1e-3;
  // Most cutting-plane iterations.
  int max_iterations = 500;
  // Most cached labels per sample (dlib's cache of previous oracle answers); 0 = off.
  int cache_size = 5;
  // Threads calling the separation oracle.
  int threads = 1;
  // A progress line per pass over the samples, on stderr.
  bool progress = false;
};

// Throws tangled::Error naming the field when an option is out of range.
void Validate(const SvmOptions& options);

struct SvmResult {
  Eigen::VectorXd w;
  double objective = 0.0;   // ½‖w‖² + C ξ at the solution
  long oracle_calls = 0;    // separation-oracle calls made
  long passes = 0;          // passes over all samples
  std::string summary;      // one line for a log
};

// Trains w. With `prior` (of the problem's dimension) the regulariser is ½‖w − prior‖²
// instead of ½‖w‖². Throws tangled::Error on invalid options, an empty problem or a prior of
// the wrong size.
SvmResult TrainStructuralSvm(const StructuredProblem& problem, const SvmOptions& options,
                             const Eigen::VectorXd* prior = nullptr);

}  // namespace tangled::learning
