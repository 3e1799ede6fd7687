// Training the weights w of Psi = w . phi (§IV-B of the Tangled paper, Eq. (3)) on labelled
// scenes with the structural SVM of structural_svm.h; the loss-augmented separation oracle
// is the particle filter of §IV-A maximising w . phi(y^) + Delta(y, y^).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tangled/inference/particle_filter.h"
#include "tangled/learning/dataset.h"
#include "tangled/learning/structural_svm.h"

namespace tangled::learning {

// Delta of Eq. (2) between the true ordering and an inferred one, taking the better of
// the two directions of y: which end of the rope is "A" is a naming, not something a
// view of the rope shows (phi is the same walked either way), so an inference of the
// reversed rope is as right as the rope itself.
double OrderingLoss(const std::vector<int>& truth_ids, const inference::Ordering& inferred);

struct TrainOptions {
  // c, epsilon, max_iterations (cutting-plane iterations), threads, progress.
  SvmOptions svm;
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
