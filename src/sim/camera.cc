#include "tangled/sim/camera.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "tangled/core/error.h"

namespace tangled::sim {
namespace {

// Counter-based random numbers: the same (seed, stream, index) always gives the same
// value, so every pixel's noise is independent of the order pixels are visited in.
std::uint64_t Mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
// Uniform01(index) in (0, 1) and an approximately standard normal Gaussian(index) of one
// random stream of a frame: the seed and the stream are hashed once into the key (per
// frame, not per pixel), the index per call. The Gaussian is the sum of four 16-bit
// uniforms of one hash (Irwin-Hall, rescaled to unit variance; tails end at 3.46 sigma),
// ~10x cheaper than Box-Muller, which matters at 300k pixels per frame.
struct StreamKey {
  std::uint64_t key;
  StreamKey(std::uint64_t seed, std::uint64_t stream) : key(Mix(seed ^ (stream * 0xD1B54A32D192ED03ull))) {}
  double Uniform01(std::uint64_t index) const {
    const std::uint64_t h = Mix(key + index);
    return (static_cast<double>(h >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
  double Gaussian(std::uint64_t index) const {
    const std::uint64_t h = Mix(key + index);
    const double sum = static_cast<double>((h & 0xFFFF) + ((h >> 16) & 0xFFFF) +
                                           ((h >> 32) & 0xFFFF) + (h >> 48));
    constexpr double kMean = 2.0 * 65535.0, kInvSigma = 1.0 / (65536.0 * 0.5773502691896258);
    return (sum - kMean) * kInvSigma;
  }
};

enum Stream : std::uint64_t {
  kDepthNoise = 1,
  kEdgeDropout,
  kSurfaceBlock,
  kSurfacePixel,
  kColourNoise,
  kTableTexture,
};

// Ray o + t d against the capsule a-b of radius r (d need not be unit length): the
// smallest t > 0, or +inf. Cylinder body by the quadratic in t, end caps as spheres.
double RayCapsule(const Vec3& o, const Vec3& d, const Vec3& a, const Vec3& b, double r) {
  const Vec3 ba = b - a, oa = o - a;
  const double baba = ba.dot(ba), bard = ba.dot(d), baoa = ba.dot(oa);
  const double dd = d.dot(d), rdoa = d.dot(oa), oaoa = oa.dot(oa);
  const double qa = baba * dd - bard * bard;
  const double qb = baba * rdoa - baoa * bard;
  const double qc = baba * oaoa - baoa * baoa - r * r * baba;
  const double h = qb * qb - qa * qc;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (h < 0) return kInf;
  if (qa > 1e-18) {
    const double t = (-qb - std::sqrt(h)) / qa;
    const double y = baoa + t * bard;
    if (y > 0 && y < baba) return t > 0 ? t : kInf;
  }
  // End caps: spheres at both ends.
  double best = kInf;
  for (const Vec3* c : {&a, &b}) {
    const Vec3 oc = o - *c;
    const double bb = d.dot(oc), cc = oc.dot(oc) - r * r;
    const double hh = bb * bb - dd * cc;
    if (hh < 0) continue;
    const double t = (-bb - std::sqrt(hh)) / dd;
    if (t > 0) best = std::min(best, t);
  }
  return best;
}

// x >= 0 rounded to the nearest integer, without the libm call (hot in the pixel loops).
inline long RoundPositive(double x) { return static_cast<long>(x + 0.5); }

}  // namespace

void CameraOptions::Validate() const {
  auto fail = [](const std::string& field, double v, const std::string& need) {
    throw Error("CameraOptions::" + field + " = " + std::to_string(v) + "; must be " + need);
  };
  if (width_px < 8 || width_px > 8192) fail("width_px", width_px, "in [8, 8192]");
  if (height_px < 8 || height_px > 8192) fail("height_px", height_px, "in [8, 8192]");
  if (!(fx_px > 0)) fail("fx_px", fx_px, "> 0");
  if (!(fy_px > 0)) fail("fy_px", fy_px, "> 0");
  if (!(min_height_m > 0.1)) fail("min_height_m", min_height_m, "> 0.1");
  if (!(max_height_m >= min_height_m)) fail("max_height_m", max_height_m, ">= min_height_m");
  if (!(max_tilt_rad >= 0 && max_tilt_rad < 1.0)) fail("max_tilt_rad", max_tilt_rad, "in [0, 1)");
  if (!(axial_noise_per_m >= 0)) fail("axial_noise_per_m", axial_noise_per_m, ">= 0");
  if (!(baseline_m > 0)) fail("baseline_m", baseline_m, "> 0");
  if (!(disparity_step_px >= 0)) fail("disparity_step_px", disparity_step_px, ">= 0");
  if (!(edge_jump_m > 0)) fail("edge_jump_m", edge_jump_m, "> 0");
  if (!(edge_dropout >= 0 && edge_dropout <= 1)) fail("edge_dropout", edge_dropout, "in [0, 1]");
  if (!(max_rgb_offset_px >= 0 && max_rgb_offset_px <= 20)) {
    fail("max_rgb_offset_px", max_rgb_offset_px, "in [0, 20]");
  }
  if (!(min_range_m > 0 && max_range_m > min_range_m)) {
    fail("min_range_m/max_range_m", min_range_m, "0 < min_range_m < max_range_m");
  }
}

CameraSetup SampleCamera(const CameraOptions& options, std::uint64_t seed, const Vec3& target_W) {
  options.Validate();
  std::mt19937_64 rng(Mix(seed ^ 0xC0FFEEull));
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double h = options.min_height_m + (options.max_height_m - options.min_height_m) * u01(rng);
  const double tilt = options.max_tilt_rad * std::sqrt(u01(rng));
  const double azimuth = 2 * M_PI * u01(rng);
  const double yaw = 2 * M_PI * u01(rng);
  return LookDownAt(options, h, tilt, azimuth, yaw, target_W);
}

CameraSetup LookDownAt(const CameraOptions& options, double height_m, double tilt_rad,
                       double azimuth_rad, double yaw_rad, const Vec3& target_W) {
  options.Validate();
  const Vec3 up(std::sin(tilt_rad) * std::cos(azimuth_rad), std::sin(tilt_rad) * std::sin(azimuth_rad),
                std::cos(tilt_rad));
  const Vec3 position = target_W + (height_m / std::cos(tilt_rad)) * up;
  const Vec3 z_C = -up;
  const Vec3 a(std::cos(yaw_rad), std::sin(yaw_rad), 0);
  const Vec3 x_C = (a - a.dot(z_C) * z_C).normalized();
  const Vec3 y_C = z_C.cross(x_C);
  CameraSetup camera;
  camera.intrinsics.fx = options.fx_px;
  camera.intrinsics.fy = options.fy_px;
  camera.intrinsics.cx = 0.5 * (options.width_px - 1);
  camera.intrinsics.cy = 0.5 * (options.height_px - 1);
  camera.intrinsics.width = options.width_px;
  camera.intrinsics.height = options.height_px;
  camera.intrinsics.depth_scale_m = 0.001;
  camera.X_WC.setIdentity();
  camera.X_WC.block<3, 1>(0, 0) = x_C;
  camera.X_WC.block<3, 1>(0, 1) = y_C;
  camera.X_WC.block<3, 1>(0, 2) = z_C;
  camera.X_WC.block<3, 1>(0, 3) = position;
  return camera;
}

bool ProjectToPixel(const CameraSetup& camera, const Vec3& p_W, Vec2* pixel) {
  const Eigen::Matrix3d R = camera.X_WC.block<3, 3>(0, 0);
  const Vec3 t = camera.X_WC.block<3, 1>(0, 3);
  const Vec3 p_C = R.transpose() * (p_W - t);
  if (p_C.z() <= 1e-6) return false;
  *pixel = Vec2(camera.intrinsics.fx * p_C.x() / p_C.z() + camera.intrinsics.cx,
                camera.intrinsics.fy * p_C.y() / p_C.z() + camera.intrinsics.cy);
  return true;
}

RayCastImage RayCast(const std::vector<Capsule>& capsules_W, const CameraSetup& camera) {
  RayCastImage image;
  RayCastInto(capsules_W, camera, &image);
  return image;
}

void RayCastInto(const std::vector<Capsule>& capsules_W, const CameraSetup& camera, RayCastImage* out) {
  TANGLED_CHECK(out != nullptr, "RayCastInto needs an image");
  RayCastImage& image = *out;
  const auto& K = camera.intrinsics;
  const int w = K.width, h = K.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  image.width = w;
  image.height = h;
  // resize() keeps the capacity (no allocation when the size is unchanged); the table
  // pass below writes every pixel.
  image.depth_m.resize(n);
  image.link.resize(n);
  image.arclength_m.resize(n);
  const Eigen::Matrix3d R = camera.X_WC.block<3, 3>(0, 0);
  const Vec3 o = camera.X_WC.block<3, 1>(0, 3);
  const Vec3 n_C = R.transpose() * Vec3::UnitZ();  // table normal in the camera frame
  const double plane_offset = o.z();               // camera height above the table plane
  // The rays' x' = (u - cx) / fx of every column, computed once.
  std::vector<double> xu(w);
  for (int u = 0; u < w; ++u) xu[u] = (u - K.cx) / K.fx;

  // Table: z_C along a pixel's ray (x', y', 1) hits z_W = 0 where o.z + z (R ray).z = 0.
  for (int v = 0; v < h; ++v) {
    const double yv = (v - K.cy) / K.fy;
    float* depth_row = image.depth_m.data() + static_cast<std::size_t>(v) * w;
    int* link_row = image.link.data() + static_cast<std::size_t>(v) * w;
    float* arclength_row = image.arclength_m.data() + static_cast<std::size_t>(v) * w;
    for (int u = 0; u < w; ++u) {
      const double denom = n_C.x() * xu[u] + n_C.y() * yv + n_C.z();
      arclength_row[u] = 0.0f;
      if (denom >= -1e-9) {  // ray parallel to or away from the table: nothing
        depth_row[u] = 0.0f;
        link_row[u] = -2;
        continue;
      }
      depth_row[u] = static_cast<float>(-plane_offset / denom);
      link_row[u] = -1;
    }
  }
  // Capsules, each over the pixels of its screen bounding box.
  for (std::size_t c = 0; c < capsules_W.size(); ++c) {
    const Capsule& cap = capsules_W[c];
    const Vec3 lo = cap.p0_W.cwiseMin(cap.p1_W).array() - cap.radius_m;
    const Vec3 hi = cap.p0_W.cwiseMax(cap.p1_W).array() + cap.radius_m;
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    bool behind = false;
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3 p((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(),
                   (corner & 4) ? hi.z() : lo.z());
      Vec2 px;
      if (!ProjectToPixel(camera, p, &px)) {
        behind = true;
        break;
      }
      umin = std::min(umin, px.x());
      umax = std::max(umax, px.x());
      vmin = std::min(vmin, px.y());
      vmax = std::max(vmax, px.y());
    }
    if (behind) continue;  // a rope behind the camera is never seen
    const int u0 = std::max(0, static_cast<int>(std::floor(umin)));
    const int u1 = std::min(w - 1, static_cast<int>(std::ceil(umax)));
    const int v0 = std::max(0, static_cast<int>(std::floor(vmin)));
    const int v1 = std::min(h - 1, static_cast<int>(std::ceil(vmax)));
    // Intersect in the camera frame with the ray (x', y', 1): t is then the depth.
    const Vec3 a_C = R.transpose() * (cap.p0_W - o), b_C = R.transpose() * (cap.p1_W - o);
    const Vec3 ba = cap.p1_W - cap.p0_W;
    const double baba = std::max(ba.squaredNorm(), 1e-18);
    for (int v = v0; v <= v1; ++v) {
      const double yv = (v - K.cy) / K.fy;
      for (int u = u0; u <= u1; ++u) {
        const Vec3 ray_C(xu[u], yv, 1.0);
        const double z = RayCapsule(Vec3::Zero(), ray_C, a_C, b_C, cap.radius_m);
        if (!std::isfinite(z)) continue;
        const std::size_t i = static_cast<std::size_t>(v) * w + u;
        if (image.link[i] >= 0 && image.depth_m[i] <= z) continue;
        if (image.link[i] == -1 && image.depth_m[i] < z) continue;  // below the table
        const Vec3 p = o + R * (z * ray_C);
        const double along = std::clamp((p - cap.p0_W).dot(ba) / baba, 0.0, 1.0);
        image.depth_m[i] = static_cast<float>(z);
        image.link[i] = static_cast<int>(c);
        image.arclength_m[i] = static_cast<float>(cap.s0_m + along * cap.length_m);
      }
    }
  }
}

RenderedFrame RenderFrame(const std::vector<Capsule>& capsules_W, const RopeParameters& rope,
                          const CameraSetup& camera, const CameraOptions& options,
                          std::uint64_t seed) {
  FrameRenderer renderer;
  RenderedFrame frame;
  renderer.Render(capsules_W, rope, camera, options, seed, &frame);
  return frame;
}

void FrameRenderer::Render(const std::vector<Capsule>& capsules_W, const RopeParameters& rope,
                           const CameraSetup& camera, const CameraOptions& options,
                           std::uint64_t seed, RenderedFrame* out) {
  TANGLED_CHECK(out != nullptr, "FrameRenderer::Render needs a frame");
  options.Validate();
  RenderedFrame& frame = *out;
  RayCastInto(capsules_W, camera, &cast_);
  const RayCastImage& cast = cast_;
  const int w = cast.width, h = cast.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  const double fb = camera.intrinsics.fx * options.baseline_m;  // disparity = fb / z (px)
  // The per-stream half of the counter-based hash, once per frame instead of per pixel.
  const StreamKey edge_key(seed, kEdgeDropout), block_key(seed, kSurfaceBlock),
      pixel_key(seed, kSurfacePixel), noise_key(seed, kDepthNoise), colour_key(seed, kColourNoise),
      texture_key(seed, kTableTexture);

  const std::vector<float>& z = cast.depth_m;  // the true depth (m), 0 = none
  const int* link = cast.link.data();
  std::vector<std::uint8_t>& valid = valid_;
  valid.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    valid[i] = link[i] != -2 && z[i] >= options.min_range_m && z[i] <= options.max_range_m;
  }
  if (options.noise) {
    // Edges: a 4-neighbour more than edge_jump_m away in depth. The table is a plane
    // (neighbours differ by < 0.5 mm at any allowed tilt), so edges only occur at rope
    // pixels and their neighbours: only those are visited.
    std::vector<std::uint8_t>& visited = visited_;
    visited.assign(n, 0);
    for (int rv = 0; rv < h; ++rv) {
      for (int ru = 0; ru < w; ++ru) {
        if (link[static_cast<std::size_t>(rv) * w + ru] < 0) continue;
        for (int c = 0; c < 5; ++c) {
          const int u = ru + (c == 1) - (c == 2), v = rv + (c == 3) - (c == 4);
          if (u < 0 || v < 0 || u >= w || v >= h) continue;
          const std::size_t i = static_cast<std::size_t>(v) * w + u;
          if (visited[i] || !valid[i]) continue;
          visited[i] = 1;
          bool edge = false;
          const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
          for (int k = 0; k < 4 && !edge; ++k) {
            const int uu = u + du[k], vv = v + dv[k];
            if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
            const std::size_t j = static_cast<std::size_t>(vv) * w + uu;
            edge = link[j] != -2 && std::abs(z[j] - z[i]) > options.edge_jump_m;
          }
          if (edge && edge_key.Uniform01(i) < options.edge_dropout) valid[i] = 0;
        }
      }
    }
    // Projector shadow: the projector sits baseline_m along +x of the camera, so a raised
    // surface hides the pixels just to its +u side on the deeper surface behind it.
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * w + u;
        if (link[i] < 0) continue;
        const double zf = z[i];
        for (int k = 1; k <= 4 && u + k < w; ++k) {
          const std::size_t j = i + k;
          const double zb = z[j];
          if (zb <= zf + options.edge_jump_m) continue;
          if (k < fb * (1.0 / zf - 1.0 / zb)) valid[j] = 0;
        }
      }
    }
    // Dark surfaces: blotches of 3x3 pixel blocks plus single pixels.
    if (rope.surface_dropout > 0) {
      for (int v = 0; v < h; ++v) {
        for (int u = 0; u < w; ++u) {
          const std::size_t i = static_cast<std::size_t>(v) * w + u;
          if (link[i] < 0 || !valid[i]) continue;
          const std::uint64_t block = static_cast<std::uint64_t>(v / 3) * 100003ull + u / 3;
          const bool dropped = block_key.Uniform01(block) < 0.7 * rope.surface_dropout ||
                               pixel_key.Uniform01(i) < 0.3 * rope.surface_dropout;
          if (dropped) valid[i] = 0;
        }
      }
    }
  }
  frame.camera = camera;
  frame.depth.width = w;
  frame.depth.height = h;
  frame.depth.depth.resize(n);  // every pixel is written below
  frame.rope_pixels.clear();
  // Noise in disparity space, where sigma_z = c z^2 is a constant sigma_d = c f b (pixels)
  // and the quantisation a constant step; quantised disparities map to millimetres
  // through a table.
  const double step = options.disparity_step_px;
  const bool quantise = options.noise && step > 0;
  if (quantise) {
    const int k_max = static_cast<int>(std::ceil(fb / (options.min_range_m * step))) + 64;
    if (mm_of_step_fb_ != fb || mm_of_step_step_ != step || static_cast<int>(mm_of_step_.size()) != k_max + 1) {
      mm_of_step_.assign(k_max + 1, 0);
      for (int k = 1; k <= k_max; ++k) {
        const long mm = RoundPositive(1000.0 * fb / (k * step));
        mm_of_step_[k] = static_cast<std::uint16_t>(std::min(mm, 65535L));
      }
      mm_of_step_fb_ = fb;
      mm_of_step_step_ = step;
    }
  }
  auto sigma_disparity = [&](double factor) {
    const double sigma_d = factor * options.axial_noise_per_m * fb;
    // The total sigma is what the sensor was measured to have; quantisation supplies
    // step^2 / 12 of its variance.
    return std::sqrt(std::max(sigma_d * sigma_d - step * step / 12.0, 0.0));
  };
  const double sigma_table = sigma_disparity(1.0), sigma_rope = sigma_disparity(rope.depth_noise_factor);
  std::uint16_t* depth_out = frame.depth.depth.data();
  const long k_last = static_cast<long>(mm_of_step_.size()) - 1;
  // Dividing by a power of two is multiplying by its exact reciprocal (the default 1/8 px).
  int step_exponent = 0;
  const bool step_power_of_two = quantise && std::frexp(step, &step_exponent) == 0.5;
  const double inv_step = step_power_of_two ? 1.0 / step : 0.0;
  // The organised cloud is filled in the same pass: the back-projection of
  // io::CloudFromDepth (same expressions, tested equal), into reused buffers.
  io::PointCloud& cloud = frame.cloud;
  cloud.width = static_cast<std::uint32_t>(w);
  cloud.height = static_cast<std::uint32_t>(h);
  cloud.xyz.resize(n);
  cloud.rgba.resize(n);
  cloud.intensity.clear();
  cloud.normals.clear();
  cloud.curvature.clear();
  cloud.label.clear();
  cloud.extra.clear();
  cloud.viewpoint = io::PointCloud{}.viewpoint;
  const auto& K = camera.intrinsics;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double inv_fx = 1.0 / K.fx, inv_fy = 1.0 / K.fy;
  column_offset_.resize(w);
  for (int u = 0; u < w; ++u) column_offset_[u] = u - K.cx;
  Eigen::Vector3f* xyz = cloud.xyz.data();
  const std::uint8_t* valid_px = valid.data();
  const float* z_px = z.data();
  const std::uint16_t* mm_table = mm_of_step_.data();
  const double scale_m = K.depth_scale_m;
  const double* column_offset = column_offset_.data();
  for (int v = 0; v < h; ++v) {
    const double row_offset = v - K.cy;
    const std::size_t row = static_cast<std::size_t>(v) * w;
    for (int u = 0; u < w; ++u) {
      const std::size_t i = row + u;
      long mm = 0;
      if (valid_px[i]) {
        const bool on_rope = link[i] >= 0;
        if (quantise) {
          const double disparity = fb / z_px[i] + (on_rope ? sigma_rope : sigma_table) * noise_key.Gaussian(i);
          const double positive = std::max(disparity, 0.0);
          const double steps = step_power_of_two ? positive * inv_step : positive / step;
          mm = mm_table[std::clamp(RoundPositive(steps), 1L, k_last)];
        } else {
          double depth = z_px[i];
          if (options.noise) {
            const double factor = on_rope ? rope.depth_noise_factor : 1.0;
            depth += factor * options.axial_noise_per_m * depth * depth * noise_key.Gaussian(i);
          }
          mm = depth > 0 ? RoundPositive(depth * 1000.0) : 0;
        }
        if (mm > 65535) mm = 0;
      }
      depth_out[i] = static_cast<std::uint16_t>(mm);
      if (mm > 0) {
        const double z_m = static_cast<std::uint16_t>(mm) * scale_m;
        xyz[i] = Eigen::Vector3f(static_cast<float>(column_offset[u] * z_m * inv_fx),
                                 static_cast<float>(row_offset * z_m * inv_fy), static_cast<float>(z_m));
      } else {
        xyz[i] = Eigen::Vector3f::Constant(nan);
      }
    }
  }
  // Rope pixels with a reading, in pixel order.
  for (std::size_t i = 0; i < n; ++i) {
    if (link[i] >= 0 && depth_out[i] != 0) frame.rope_pixels.emplace_back(static_cast<int>(i), cast.arclength_m[i]);
  }

  // RGB: Lambert shading under a light from above, registered a few pixels off.
  std::mt19937_64 rng(seed ^ 0x5EEDull);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int dx = 0, dy = 0;
  if (options.noise && options.max_rgb_offset_px >= 2) {
    const double r = 2.0 + (options.max_rgb_offset_px - 2.0) * u01(rng);
    const double a = 2 * M_PI * u01(rng);
    dx = static_cast<int>(std::lround(r * std::cos(a)));
    dy = static_cast<int>(std::lround(r * std::sin(a)));
  }
  frame.rgb_offset_px = {dx, dy};
  frame.rgb.width = w;
  frame.rgb.height = h;
  frame.rgb.rgb.resize(3 * n);  // every pixel is written below
  const Vec3 light = Vec3(0.3, -0.2, 1.0).normalized();
  const Eigen::Matrix3d R = camera.X_WC.block<3, 3>(0, 0);
  const Vec3 o = camera.X_WC.block<3, 1>(0, 3);
  std::uint8_t* rgb_out = frame.rgb.rgb.data();
  std::uint32_t* rgba = cloud.rgba.data();
  // Table grain is one value per 4 consecutive source pixels: remember the last one.
  std::size_t grain_block = static_cast<std::size_t>(-1);
  double grain = 0;
  for (int v = 0; v < h; ++v) {
    const int sv = std::clamp(v - dy, 0, h - 1);
    for (int u = 0; u < w; ++u) {
      const int su = std::clamp(u - dx, 0, w - 1);
      const std::size_t src = static_cast<std::size_t>(sv) * w + su;
      const std::size_t dst = static_cast<std::size_t>(v) * w + u;
      double rgb[3] = {30, 30, 30};  // beyond the table
      const int hit = link[src];
      if (hit == -1) {
        // Light wood with a faint grain along the table's x.
        if (src / 4 != grain_block) {
          grain_block = src / 4;
          grain = 6.0 * (texture_key.Uniform01(grain_block) - 0.5);
        }
        rgb[0] = 196 + grain;
        rgb[1] = 178 + grain;
        rgb[2] = 150 + grain;
      } else if (hit >= 0) {
        // Surface normal from the hit point and the capsule's axis.
        const Capsule& cap = capsules_W[hit];
        const Vec3 ray_C((su - K.cx) / K.fx, (sv - K.cy) / K.fy, 1.0);
        const Vec3 p = o + R * (static_cast<double>(cast.depth_m[src]) * ray_C);
        const Vec3 ba = cap.p1_W - cap.p0_W;
        const double along = std::clamp((p - cap.p0_W).dot(ba) / std::max(ba.squaredNorm(), 1e-18), 0.0, 1.0);
        const Vec3 normal = (p - (cap.p0_W + along * ba)).normalized();
        const double shade = 0.45 + 0.55 * std::max(0.0, normal.dot(light));
        for (int k = 0; k < 3; ++k) rgb[k] = rope.color_rgb[k] * shade;
      }
      // Sensor noise of the colour camera, as brightness noise (one draw per pixel).
      const double noise = options.noise ? 3.0 * colour_key.Gaussian(dst) : 0.0;
      std::uint8_t c[3];
      for (int k = 0; k < 3; ++k) {
        c[k] = static_cast<std::uint8_t>(RoundPositive(std::clamp(rgb[k] + noise, 0.0, 255.0)));
        rgb_out[3 * dst + k] = c[k];
      }
      rgba[dst] = 0xFF000000u | (std::uint32_t{c[0]} << 16) | (std::uint32_t{c[1]} << 8) | c[2];
    }
  }
}

}  // namespace tangled::sim
