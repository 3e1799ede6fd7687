#include "tangled/learning/structural_svm.h"

#include <dlib/optimization.h>
#include <dlib/svm_threaded.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "tangled/core/error.h"

namespace tangled::learning {
namespace {

using DlibVector = dlib::matrix<double, 0, 1>;

DlibVector ToDlib(const Eigen::VectorXd& v) {
  DlibVector out(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) out(i) = v(i);
  return out;
}

Eigen::VectorXd ToEigen(const DlibVector& v) {
  Eigen::VectorXd out(v.size());
  for (long i = 0; i < v.size(); ++i) out(i) = v(i);
  return out;
}

// Adapts a StructuredProblem to dlib's threaded structural SVM problem.
class DlibProblem : public dlib::structural_svm_problem_threaded<DlibVector> {
 public:
  DlibProblem(const StructuredProblem& problem, const SvmOptions& options)
      : dlib::structural_svm_problem_threaded<DlibVector>(
            static_cast<unsigned long>(options.threads)),
        problem_(problem),
        progress_(options.progress) {}

  long get_num_dimensions() const override { return problem_.num_dimensions(); }
  long get_num_samples() const override { return problem_.num_samples(); }

  void get_truth_joint_feature_vector(long idx, DlibVector& psi) const override {
    const Eigen::VectorXd truth = problem_.TruthFeatures(static_cast<int>(idx));
    TANGLED_CHECK(truth.size() == problem_.num_dimensions(), "truth features of the wrong size");
    psi = ToDlib(truth);
  }

  void separation_oracle(const long idx, const DlibVector& current_solution, double& loss,
                         DlibVector& psi) const override {
    Eigen::VectorXd features;
    loss = problem_.SeparationOracle(static_cast<int>(idx), ToEigen(current_solution), &features);
    TANGLED_CHECK(features.size() == problem_.num_dimensions(), "oracle features of the wrong size");
    TANGLED_CHECK(std::isfinite(loss) && loss >= 0, "oracle loss must be finite and >= 0");
    psi = ToDlib(features);
    const long calls = ++oracle_calls_;
    if (calls % problem_.num_samples() == 0) {
      const long pass = calls / problem_.num_samples();
      if (progress_) std::fprintf(stderr, "train: pass %ld (%ld oracle calls)\n", pass, calls);
    }
  }

  long oracle_calls() const { return oracle_calls_; }

 private:
  const StructuredProblem& problem_;
  bool progress_;
  mutable std::atomic<long> oracle_calls_{0};
};

}  // namespace

void Validate(const SvmOptions& o) {
  auto fail = [](const std::string& field, double value, const std::string& rule) {
    std::ostringstream text;
    text << "SvmOptions::" << field << " = " << value << "; must be " << rule;
    throw Error(text.str());
  };
  if (!(o.c > 0) || !std::isfinite(o.c)) fail("c", o.c, "> 0");
  if (!(o.epsilon > 0) || !std::isfinite(o.epsilon)) fail("epsilon", o.epsilon, "> 0");
  if (o.max_iterations < 1) fail("max_iterations", o.max_iterations, ">= 1");
  if (o.cache_size < 0) fail("cache_size", o.cache_size, ">= 0");
  if (o.threads < 1) fail("threads", o.threads, ">= 1");
}

SvmResult TrainStructuralSvm(const StructuredProblem& problem, const SvmOptions& options,
                             const Eigen::VectorXd* prior) {
  Validate(options);
  if (problem.num_samples() < 1) throw Error("structural SVM: no training samples");
  if (problem.num_dimensions() < 1) throw Error("structural SVM: no features");
  if (prior != nullptr && (prior->size() != problem.num_dimensions() || !prior->allFinite()))
    throw Error("structural SVM: the prior must have " + std::to_string(problem.num_dimensions()) +
                " finite weights, it has " + std::to_string(prior->size()));

  DlibProblem dlib_problem(problem, options);
  dlib_problem.set_c(options.c);
  dlib_problem.set_epsilon(options.epsilon);
  dlib_problem.set_max_iterations(static_cast<unsigned long>(options.max_iterations));
  dlib_problem.set_max_cache_size(static_cast<unsigned long>(options.cache_size));

  DlibVector w;
  dlib::oca solver;
  SvmResult result;
  result.objective = prior != nullptr ? solver(dlib_problem, w, ToDlib(*prior)) : solver(dlib_problem, w);
  result.w = ToEigen(w);
  result.oracle_calls = dlib_problem.oracle_calls();
  result.passes = result.oracle_calls / problem.num_samples();
  std::ostringstream summary;
  summary << "structural SVM: objective " << result.objective << " after " << result.passes
          << " passes (" << result.oracle_calls << " oracle calls), C = " << options.c
          << ", epsilon = " << options.epsilon << (prior != nullptr ? ", with a prior" : "");
  result.summary = summary.str();
  return result;
}

}  // namespace tangled::learning
