// A Kinect-v1-like RGB-D camera looking down at the table: its own ray caster for the
// rope's capsules and the table plane (each capsule culled to its screen bounding box),
// then the sensor's artefacts, all seeded:
//  - axial noise sigma_z = 1.425e-3 * z^2 m (Khoshelham & Elberink 2012, who measured
//    it on the sensor's output, so it includes the disparity quantisation below);
//  - disparity quantised to 1/8 pixel (baseline 7.5 cm), which is what makes depth
//    come in steps of z^2 / (8 f b) (2.5 mm at 0.9 m);
//  - missing depth at discontinuities: the projector's shadow beside raised objects and
//    random dropout of pixels on depth edges;
//  - missing depth on dark surfaces (RopeParameters::surface_dropout), in blotches;
//  - the RGB image registered a few pixels off the depth image (the paper's Fig. 2).
// Depth is in millimetres, 0 = no reading; camera frame OpenCV (x right, y down, z forward).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <utility>
#include <vector>

#include "tangled/core/geometry.h"
#include "tangled/io/depth_image.h"
#include "tangled/io/point_cloud.h"
#include "tangled/sim/rope_physics.h"
#include "tangled/sim/rope_type.h"

namespace tangled::sim {

struct CameraOptions {
  int width_px = 640;
  int height_px = 480;
  double fx_px = 525.0;
  double fy_px = 525.0;
  // Height of the camera above the table (m), drawn uniformly in this range.
  double min_height_m = 0.8;
  double max_height_m = 1.0;
  // Largest tilt of the optical axis from straight down (rad).
  double max_tilt_rad = 0.15;
  // Simulate the sensor's artefacts; false gives the exact ray-cast depth (still in mm).
  bool noise = true;
  // sigma_z = axial_noise_per_m * z^2 (1/m).
  double axial_noise_per_m = 1.425e-3;
  // Projector-camera baseline (m) and disparity resolution (pixels).
  double baseline_m = 0.075;
  double disparity_step_px = 0.125;
  // A neighbour deeper or shallower by more than this (m) makes a pixel a depth edge ...
  double edge_jump_m = 0.004;
  // ... which then has no reading with this probability.
  double edge_dropout = 0.3;
  // The RGB image is shifted by an offset of 2..max_rgb_offset_px pixels in a random
  // direction (rounded to whole pixels).
  double max_rgb_offset_px = 4.0;
  // Range of the sensor (m); nothing is read outside it.
  double min_range_m = 0.4;
  double max_range_m = 4.0;

  void Validate() const;
};

// Where the camera is: intrinsics and X_WC (camera-frame points to table frame).
struct CameraSetup {
  io::CameraIntrinsics intrinsics;
  Eigen::Matrix4d X_WC = Eigen::Matrix4d::Identity();
};

// A camera at a seeded height and tilt looking at `target_W` (a point on the table).
CameraSetup SampleCamera(const CameraOptions& options, std::uint64_t seed, const Vec3& target_W);
// The camera `height_m` above the table looking at `target_W`, its optical axis tilted
// `tilt_rad` from straight down toward azimuth `azimuth_rad`, the image's x axis along
// table direction `yaw_rad` (both about the table's z from its x axis).
CameraSetup LookDownAt(const CameraOptions& options, double height_m, double tilt_rad,
                       double azimuth_rad, double yaw_rad, const Vec3& target_W);

// Projects a table-frame point to pixel coordinates; false when behind the camera.
bool ProjectToPixel(const CameraSetup& camera, const Vec3& p_W, Vec2* pixel);

// The noise-free ray cast: per pixel (row-major) the depth along the optical axis (m,
// 0 = nothing hit), which link was hit (-1 = table, -2 = nothing) and the rope's arc
// length there (m).
struct RayCastImage {
  int width = 0, height = 0;
  std::vector<float> depth_m;
  std::vector<int> link;
  std::vector<float> arclength_m;
};
RayCastImage RayCast(const std::vector<Capsule>& capsules_W, const CameraSetup& camera);
// The same into `image` (not null), reusing its buffers when the size is unchanged.
void RayCastInto(const std::vector<Capsule>& capsules_W, const CameraSetup& camera, RayCastImage* image);

struct RenderedFrame {
  CameraSetup camera;
  io::DepthImage depth;   // millimetres, 0 = no reading
  io::RgbImage rgb;       // registered `rgb_offset_px` off the depth image
  io::PointCloud cloud;   // organised, camera frame, from `depth` and `rgb`
  // (pixel index v * width + u, arc length from end A in m) for every pixel that has a
  // depth reading and sees the rope.
  std::vector<std::pair<int, double>> rope_pixels;
  std::pair<int, int> rgb_offset_px = {0, 0};
};

// Renders what the camera sees of the rope on the table. Throws tangled::Error for
// invalid options. Allocates every buffer afresh; FrameRenderer reuses them.
RenderedFrame RenderFrame(const std::vector<Capsule>& capsules_W, const RopeParameters& rope,
                          const CameraSetup& camera, const CameraOptions& options,
                          std::uint64_t seed);

// Renders frames bit for bit like RenderFrame, but keeps its scratch buffers (the ray cast,
// the masks, the disparity table) from one frame to the next and writes into the caller's
// RenderedFrame, whose buffers are reused as well: once the sizes are set, a frame
// allocates nothing but the rope_pixels list's growth. One renderer per thread.
class FrameRenderer {
 public:
  // Overwrites *frame (not null). Throws tangled::Error for invalid options.
  void Render(const std::vector<Capsule>& capsules_W, const RopeParameters& rope,
              const CameraSetup& camera, const CameraOptions& options, std::uint64_t seed,
              RenderedFrame* frame);

 private:
  RayCastImage cast_;
  std::vector<std::uint8_t> valid_, visited_;
  std::vector<double> column_offset_;      // u - cx of every column
  std::vector<std::uint16_t> mm_of_step_;  // depth (mm) of each quantised disparity step
  double mm_of_step_fb_ = 0, mm_of_step_step_ = 0;
};

}  // namespace tangled::sim
