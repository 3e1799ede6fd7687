// A synthetic RGB-D view of a rope lying on a table, for the io benchmark and the
// sample files in data/samples/: the table plane seen by a downward-tilted pinhole
// camera (Kinect-like: fx = fy = 525 px at 640 × 480, scaled with the resolution), a
// loose open trefoil of 10 mm rope splatted with a z-buffer, missing readings beyond
// the table's edge and a seeded 2 % dropout, depth quantised to millimetres.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

#include "tangled/io/depth_image.h"

namespace tangled::io::testing {

struct RopeScene {
  CameraIntrinsics camera;
  DepthImage depth;  // mm, 0 = no reading
  RgbImage rgb;
};

inline RopeScene MakeRopeScene(int width, int height, unsigned seed) {
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kTableHalfX_m = 0.6, kTableHalfY_m = 0.4;
  constexpr double kRopeRadius_m = 0.005;
  constexpr double kDropout = 0.02;
  RopeScene scene;
  CameraIntrinsics& camera = scene.camera;
  camera.width = width;
  camera.height = height;
  camera.fx = camera.fy = 525.0 * width / 640.0;
  camera.cx = (width - 1) / 2.0;
  camera.cy = (height - 1) / 2.0;
  // Camera 0.8 m above the table, 0.5 m back, looking at the table's centre (frame W:
  // table z = 0, z up). Columns of R_WC: the camera's x (right), y (down), z (forward).
  const Eigen::Vector3d p_WC(0, -0.5, 0.8);
  const Eigen::Vector3d forward = (Eigen::Vector3d::Zero() - p_WC).normalized();
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Matrix3d R_WC;
  R_WC.col(0) = right;
  R_WC.col(1) = down;
  R_WC.col(2) = forward;

  const std::size_t n = static_cast<std::size_t>(width) * height;
  std::vector<double> z_buffer(n, 0);
  std::vector<std::uint32_t> colour(n, 0);
  // The table: intersect each pixel's ray with z = 0.
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const Eigen::Vector3d ray_C((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0);
      const Eigen::Vector3d ray_W = R_WC * ray_C;
      if (ray_W.z() >= 0) continue;
      const double t = -p_WC.z() / ray_W.z();  // ray_C has z = 1, so t is the depth
      const Eigen::Vector3d p_W = p_WC + t * ray_W;
      if (std::abs(p_W.x()) > kTableHalfX_m || std::abs(p_W.y()) > kTableHalfY_m) continue;
      const std::size_t i = static_cast<std::size_t>(v) * width + u;
      z_buffer[i] = t;
      const bool grain = (static_cast<int>(std::floor(p_W.x() * 50)) + static_cast<int>(std::floor(p_W.y() * 50))) % 2;
      colour[i] = grain ? 0x8B7355u : 0x86704Fu;
    }
  }
  // The rope: an open trefoil, its strands lifted where they cross over.
  const int samples = 4000, ring = 16;
  for (int s = 0; s < samples; ++s) {
    const double t = 0.3 + (2 * kPi - 0.6) * s / (samples - 1);
    auto centre = [](double a) {
      return Eigen::Vector3d(0.06 * (std::sin(a) + 2 * std::sin(2 * a)), 0.06 * (std::cos(a) - 2 * std::cos(2 * a)),
                             kRopeRadius_m * (1.0 + 0.9 * (1 + std::sin(3 * a))));
    };
    const Eigen::Vector3d c = centre(t);
    const Eigen::Vector3d tangent = (centre(t + 1e-4) - centre(t - 1e-4)).normalized();
    const Eigen::Vector3d a = tangent.unitOrthogonal();
    const Eigen::Vector3d b = tangent.cross(a);
    for (int k = 0; k < ring; ++k) {
      const double phi = 2 * kPi * k / ring;
      const Eigen::Vector3d normal = std::cos(phi) * a + std::sin(phi) * b;
      const Eigen::Vector3d p_W = c + kRopeRadius_m * normal;
      if (normal.dot(p_WC - p_W) <= 0) continue;  // faces away from the camera
      const Eigen::Vector3d p_C = R_WC.transpose() * (p_W - p_WC);
      const int u = static_cast<int>(std::lround(camera.fx * p_C.x() / p_C.z() + camera.cx));
      const int v = static_cast<int>(std::lround(camera.fy * p_C.y() / p_C.z() + camera.cy));
      if (u < 0 || v < 0 || u >= width || v >= height) continue;
      const std::size_t i = static_cast<std::size_t>(v) * width + u;
      if (z_buffer[i] == 0 || p_C.z() < z_buffer[i]) {
        z_buffer[i] = p_C.z();
        const double shade = 0.6 + 0.4 * std::max(0.0, normal.dot((p_WC - p_W).normalized()));
        colour[i] = (static_cast<std::uint32_t>(40 * shade) << 16) | (static_cast<std::uint32_t>(90 * shade) << 8) |
                    static_cast<std::uint32_t>(220 * shade);
      }
    }
  }
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(0, 1);
  scene.depth = DepthImage{width, height, std::vector<std::uint16_t>(n, 0)};
  scene.rgb = RgbImage{width, height, std::vector<std::uint8_t>(3 * n, 0)};
  for (std::size_t i = 0; i < n; ++i) {
    scene.rgb.rgb[3 * i] = static_cast<std::uint8_t>(colour[i] >> 16);
    scene.rgb.rgb[3 * i + 1] = static_cast<std::uint8_t>(colour[i] >> 8);
    scene.rgb.rgb[3 * i + 2] = static_cast<std::uint8_t>(colour[i]);
    if (z_buffer[i] == 0 || uniform(rng) < kDropout) continue;
    scene.depth.depth[i] = static_cast<std::uint16_t>(std::lround(z_buffer[i] * 1000));
  }
  return scene;
}

}  // namespace tangled::io::testing
