// From a point cloud to the rope's segments (paper §III): table removal, the rope points
// above the table, over-segmentation. The entry point of `tangled infer`'s first stages.
#pragma once

#include <string>
#include <vector>

#include "tangled/core/geometry.h"
#include "tangled/io/point_cloud.h"
#include "tangled/perception/segmentation.h"
#include "tangled/perception/table_plane.h"

namespace tangled::perception {

struct RopePointOptions {
  // Points whose (smoothed) height above the table lies in [min, max] are rope (meters).
  // min sits above the table's smoothed noise, max leaves tall clutter out.
  double min_height_m = 0.0025;
  double max_height_m = 0.08;
  // A rope point must lie within this distance (in the table plane) of table inliers;
  // clutter beyond the table's edges is left out (meters).
  double table_margin_m = 0.04;
  // Fewer rope points than this: "no rope".
  int min_rope_points = 40;
};

// Throws tangled::Error naming the field and value when an option is out of range.
void Validate(const RopePointOptions& options);

struct PerceptionOptions {
  TablePlaneOptions table;
  RopePointOptions rope;
  SegmentationOptions segmentation;
};

enum class PerceptionStatus { kNotRun, kOk, kEmptyCloud, kNoTable, kNoRope };
// "not run", "ok", "empty cloud", "no table", "no rope".
std::string ToString(PerceptionStatus status);

struct PerceptionResult {
  PerceptionStatus status = PerceptionStatus::kNotRun;
  // True when the cloud's coordinates were in millimetres (median distance > 30 units,
  // beyond any depth camera's range in meters) and were scaled to meters.
  bool input_in_millimetres = false;
  TablePlane table;
  std::vector<Vec3> rope_points_W;   // table frame, meters
  std::vector<int> rope_cloud_index; // index of each rope point in the input cloud
  // Spread (sigma) of the smoothed heights of table points: the sensor's noise as the
  // segmentation sees it (meters).
  double height_noise_m = 0;
  SegmentSet segments;
  // Wall time of each stage (milliseconds).
  double table_ms = 0, rope_points_ms = 0, segmentation_ms = 0;
};

// Runs table removal, rope point extraction and segmentation on `cloud` (meters, or
// millimetres: detected and converted). Outcomes about the scene (empty, no table, no
// rope) go to `status`; throws tangled::Error only for invalid options.
PerceptionResult Perceive(const io::PointCloud& cloud, const PerceptionOptions& options = {});

}  // namespace tangled::perception
