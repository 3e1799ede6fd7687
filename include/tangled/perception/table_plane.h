// Table removal (paper §III, "RGB-D data pre-processing"): the dominant plane of the
// cloud found by RANSAC and refined by least squares, the table frame W it defines
// (z up, origin on the table) and the points standing above it.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

namespace tangled::perception {

struct TablePlaneOptions {
  // Points closer than this to a candidate plane count as its inliers (meters). Large
  // enough for Kinect noise at 1.5 m (sigma ~3 mm), small enough to leave a 6 mm rope out.
  double inlier_distance_m = 0.005;
  // RANSAC hypotheses; more trades time for robustness to clutter.
  int ransac_iterations = 200;
  // RANSAC scores hypotheses on at most this many points, sampled evenly from the cloud.
  int max_sample_points = 4000;
  // The plane must hold at least this share of the finite points to be the table.
  double min_inlier_fraction = 0.2;
  // Least-squares refinement rounds on the inliers after RANSAC.
  int refinement_rounds = 3;
  // Seed of the RANSAC sampler (same seed, same plane).
  std::uint32_t seed = 1;
};

// Throws tangled::Error naming the field and value when an option is out of range.
void Validate(const TablePlaneOptions& options);

enum class TableStatus { kNotRun, kFound, kEmptyCloud, kNoTable };
// "not run", "found", "empty cloud", "no table".
std::string ToString(TableStatus status);

struct TablePlane {
  TableStatus status = TableStatus::kNotRun;
  // Unit normal in the cloud's frame, pointing to the side the sensor is on.
  Eigen::Vector3d normal_C = Eigen::Vector3d::UnitZ();
  // Signed distance of a point p_C above the table: normal_C . p_C + offset_m.
  double offset_m = 0;
  // Transform taking cloud-frame points to the table frame W: table at z = 0, z up
  // (toward the sensor), x along the cloud's x axis projected on the table, origin the
  // foot of the perpendicular from the inliers' centroid.
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  int inlier_count = 0;
  int finite_count = 0;
  // Root mean square distance of the inliers to the refined plane (meters).
  double rms_m = 0;
};

// Fits the table plane to the finite points of `points_C` (meters, any frame;
// `sensor_C` is where the sensor sits in that frame, the origin for camera clouds).
// Never throws for scene content: an empty cloud or one without a plane holding
// `min_inlier_fraction` of the points is reported in `status`.
TablePlane FitTablePlane(const std::vector<Eigen::Vector3f>& points_C,
                         const TablePlaneOptions& options = {},
                         const Eigen::Vector3d& sensor_C = Eigen::Vector3d::Zero());

}  // namespace tangled::perception
