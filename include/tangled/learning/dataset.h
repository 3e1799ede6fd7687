// A simulator dataset (the folder `tangled dataset` writes, read through its index.json)
// with what training and evaluation need of each scene: the perception result (segments),
// the ground-truth ordering y and the simulator's crossings.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tangled/core/geometry.h"
#include "tangled/inference/infer.h"
#include "tangled/knot/rope.h"
#include "tangled/learning/ground_truth.h"

namespace tangled::learning {

struct LabelledScene {
  std::string path;                   // relative to the dataset folder (index.json "path")
  std::filesystem::path folder;       // the scene folder (cloud.pcd, truth.json)
  std::string rope;                   // nylon | hose | manila | poly | power
  int configuration = 0;              // 1..10
  std::string difficulty;             // easy | medium | hard (configurations 1-3, 4-7, 8-10)
  perception::PerceptionResult perception;  // segments of the scene's cloud
  GroundTruthOrdering truth;          // y
  // The simulator's truth, in its table frame T (meters).
  std::vector<knot::RopeCrossing> crossings;  // p_xy_m, s_over_m, s_under_m used
  std::string gauss_code;
  Polyline3 centerline_T;             // end A to end B
  Eigen::Isometry3d X_TC = Eigen::Isometry3d::Identity();  // camera frame -> T
  double rope_diameter_m = 0;
};

struct DatasetOptions {
  // Perception as `tangled infer` runs it; training and evaluation must use the same.
  perception::PerceptionOptions perception;
  GroundTruthOptions ground_truth;
  // Scenes perceived in parallel.
  int threads = 1;
  // A progress bar on stderr (shown on a terminal only).
  bool progress = false;
};

struct Dataset {
  std::filesystem::path folder;
  std::uint64_t seed = 0;                  // index.json "seed" (the dataset's)
  std::vector<LabelledScene> scenes;       // in index.json order
  std::vector<std::string> skipped;        // "path: reason" of scenes left out (simulation failed)
  // "path: reason" of scenes kept with an empty y (perception found no rope, no segment
  // is rope): training leaves them out, evaluation scores them as failures.
  std::vector<std::string> unlabelled;
};

// Reads DATASET/index.json and every scene it lists. Scenes the simulator failed on (an
// "error" entry) are skipped and listed. Throws
// tangled::Error for a missing or malformed index.json or truth.json, a missing cloud, a
// dataset without a usable scene, or invalid options.
Dataset LoadDataset(const std::filesystem::path& folder, const DatasetOptions& options = {});

// "easy", "medium" or "hard" for configurations 1-3, 4-7, 8-10 (Table II's grouping).
std::string DifficultyOf(int configuration);

}  // namespace tangled::learning
