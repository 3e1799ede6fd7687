// The Kinect-like camera: exact ray casting, and noise, quantisation, dropout and
// registration that match the sensor model in numbers.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <set>

#include "tangled/core/error.h"
#include "tangled/sim/camera.h"

namespace tangled::sim {
namespace {

// Straight down, the image's x along the table's x.
CameraSetup StraightDown(double height_m) {
  return LookDownAt(CameraOptions{}, height_m, 0.0, 0.0, 0.0, Vec3::Zero());
}

// A straight rope lying on the table along the table's x through the origin.
std::vector<Capsule> StraightRope(double diameter_m, double length_m = 0.4) {
  std::vector<Capsule> capsules;
  const int n = 20;
  for (int i = 0; i < n; ++i) {
    Capsule c;
    c.radius_m = 0.5 * diameter_m;
    c.length_m = length_m / n;
    c.s0_m = i * c.length_m;
    c.p0_W = Vec3(-0.5 * length_m + i * c.length_m, 0, c.radius_m);
    c.p1_W = c.p0_W + Vec3(c.length_m, 0, 0);
    capsules.push_back(c);
  }
  return capsules;
}

Vec3 PixelToTable(const RenderedFrame& f, std::size_t i) {
  const Eigen::Vector3f p = f.cloud.xyz[i];
  const Eigen::Vector4d h(p.x(), p.y(), p.z(), 1.0);
  return (f.camera.X_WC * h).head<3>();
}

TEST(Camera, RayCastHitsTheRopeTopAndTheTableExactly) {
  const CameraSetup camera = StraightDown(0.9);
  const double d = 0.014;
  const RayCastImage cast = RayCast(StraightRope(d), camera);
  Vec2 px;
  ASSERT_TRUE(ProjectToPixel(camera, Vec3(0.01, 0, d), &px));
  const std::size_t i = static_cast<std::size_t>(std::lround(px.y())) * cast.width +
                        static_cast<std::size_t>(std::lround(px.x()));
  EXPECT_GE(cast.link[i], 0);
  // The top of the rope is one diameter above the table; the pixel centre is within a
  // pixel (1.7 mm at 0.9 m) of the ridge, where the capsule drops by < 0.2 mm.
  EXPECT_NEAR(cast.depth_m[i], 0.9 - d, 3e-4);
  EXPECT_NEAR(cast.arclength_m[i], 0.21, 0.002);
  EXPECT_EQ(cast.link[0], -1);  // a corner sees the table
  EXPECT_NEAR(cast.depth_m[0], 0.9, 1e-6);
}

TEST(Camera, TableDepthNoiseAtNineTenthsOfAMeterMatchesTheKinectModel) {
  const CameraSetup camera = StraightDown(0.9);
  const RenderedFrame f = RenderFrame({}, GetRopeParameters(RopeType::kNylon), camera, {}, 11);
  double sum = 0, sum2 = 0;
  int n = 0;
  std::set<int> levels;
  for (std::uint16_t mm : f.depth.depth) {
    if (mm == 0) continue;
    sum += mm;
    sum2 += static_cast<double>(mm) * mm;
    ++n;
    levels.insert(mm);
  }
  ASSERT_GT(n, 300000);
  const double mean = sum / n, sigma = std::sqrt(sum2 / n - mean * mean);
  const double model = 1.425e-3 * 0.9 * 0.9 * 1000;  // 1.154 mm
  // The model sigma plus rounding to whole millimetres (sqrt(1/12) mm) in quadrature;
  // 10 % for the approximate normal draws.
  const double expected = std::sqrt(model * model + 1.0 / 12.0);
  EXPECT_NEAR(sigma, expected, 0.1 * expected) << "mean " << mean;
  EXPECT_NEAR(mean, 900.0, 0.3);
  // Disparity quantisation: depth comes in steps of z^2 / (8 f b) = 2.6 mm, so only a
  // handful of distinct millimetre values appear on a flat table.
  EXPECT_LE(levels.size(), 8u);
}

TEST(Camera, DarkPowerCordDropsFarMoreDepthThanWhiteNylon) {
  const CameraSetup camera = StraightDown(0.9);
  auto missing_fraction = [&](RopeType t) {
    const RopeParameters& rope = GetRopeParameters(t);
    const auto capsules = StraightRope(rope.diameter_m);
    const RayCastImage cast = RayCast(capsules, camera);
    const RenderedFrame f = RenderFrame(capsules, rope, camera, {}, 5);
    int seen = 0, missing = 0;
    for (std::size_t i = 0; i < cast.link.size(); ++i) {
      if (cast.link[i] < 0) continue;
      ++seen;
      missing += f.depth.depth[i] == 0;
    }
    return static_cast<double>(missing) / seen;
  };
  const double nylon = missing_fraction(RopeType::kNylon);
  const double power = missing_fraction(RopeType::kPower);
  EXPECT_LT(nylon, 0.35);   // edges only
  EXPECT_GT(power, nylon + 0.2);
}

TEST(Camera, RopeWidthInPixelsIsItsDiameterOverDistanceTimesFocalLength) {
  const CameraSetup camera = StraightDown(0.9);
  for (RopeType t : AllRopeTypes()) {
    const RopeParameters& rope = GetRopeParameters(t);
    const RayCastImage cast = RayCast(StraightRope(rope.diameter_m), camera);
    Vec2 px;
    ASSERT_TRUE(ProjectToPixel(camera, Vec3(0.0, 0, 0), &px));
    const int u = static_cast<int>(std::lround(px.x()));
    int width = 0;
    for (int v = 0; v < cast.height; ++v) width += cast.link[static_cast<std::size_t>(v) * cast.width + u] >= 0;
    const double model = rope.diameter_m / (0.9 - rope.diameter_m) * 525.0;
    EXPECT_NEAR(width, model, 1.0) << ToString(t);
  }
}

TEST(Camera, RopePixelsCarryTheArcLengthOfTheRopePointTheySee) {
  CameraOptions o;
  const CameraSetup camera = SampleCamera(o, 21, Vec3::Zero());  // tilted, random yaw
  const RopeParameters& rope = GetRopeParameters(RopeType::kManila);
  const auto capsules = StraightRope(rope.diameter_m);
  const RenderedFrame f = RenderFrame(capsules, rope, camera, o, 8);
  ASSERT_GT(f.rope_pixels.size(), 100u);
  for (const auto& [index, s] : f.rope_pixels) {
    ASSERT_NE(f.depth.depth[index], 0);
    const Vec3 p = PixelToTable(f, index);
    const Vec3 on_axis(-0.2 + s, 0, 0.5 * rope.diameter_m);
    // On the rope's surface, one radius from its axis: allow the depth noise (manila
    // 1.6 x 1.4 mm at 1 m, 3 sigma), the 1 mm rounding and a pixel.
    EXPECT_LT((p - on_axis).norm(), 0.5 * rope.diameter_m + 0.01) << "s " << s;
  }
}

TEST(Camera, RgbIsRegisteredAFewPixelsOff) {
  const CameraSetup camera = StraightDown(0.9);
  const RopeParameters& rope = GetRopeParameters(RopeType::kHose);
  int shifted = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const RenderedFrame f = RenderFrame(StraightRope(rope.diameter_m), rope, camera, {}, seed);
    const auto [dx, dy] = f.rgb_offset_px;
    const double r = std::hypot(dx, dy);
    EXPECT_GE(r, 1.4);
    EXPECT_LE(r, 4.5);
    shifted += r > 0;
  }
  EXPECT_EQ(shifted, 10);
}

TEST(Camera, SameSeedSameBytesOtherSeedOtherNoise) {
  const CameraSetup camera = StraightDown(0.85);
  const RopeParameters& rope = GetRopeParameters(RopeType::kPower);
  const auto capsules = StraightRope(rope.diameter_m);
  const RenderedFrame a = RenderFrame(capsules, rope, camera, {}, 4);
  const RenderedFrame b = RenderFrame(capsules, rope, camera, {}, 4);
  const RenderedFrame c = RenderFrame(capsules, rope, camera, {}, 5);
  EXPECT_EQ(a.depth.depth, b.depth.depth);
  EXPECT_EQ(a.rgb.rgb, b.rgb.rgb);
  EXPECT_NE(a.depth.depth, c.depth.depth);
}

TEST(Camera, NoiseOffGivesTheRayCastDepthInMillimetres) {
  const CameraSetup camera = StraightDown(0.9);
  CameraOptions o;
  o.noise = false;
  const RopeParameters& rope = GetRopeParameters(RopeType::kNylon);
  const auto capsules = StraightRope(rope.diameter_m);
  const RayCastImage cast = RayCast(capsules, camera);
  const RenderedFrame f = RenderFrame(capsules, rope, camera, o, 1);
  for (std::size_t i = 0; i < cast.depth_m.size(); i += 97) {
    EXPECT_EQ(f.depth.depth[i], static_cast<std::uint16_t>(std::lround(cast.depth_m[i] * 1000)));
  }
}

// The reusing renderer is an optimisation only: over frames of different scenes, ropes,
// cameras, sizes and noise settings, one FrameRenderer and one RenderedFrame reused give
// exactly what a fresh RenderFrame gives, and the organised cloud is io::CloudFromDepth's.
TEST(Camera, FrameRendererReusingItsBuffersGivesTheSameBytesAsAFreshRender) {
  auto same_floats = [](const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
  };
  FrameRenderer renderer;
  RenderedFrame reused;
  int frames = 0;
  for (RopeType type : {RopeType::kPower, RopeType::kHose, RopeType::kManila, RopeType::kNylon}) {
    const RopeParameters& rope = GetRopeParameters(type);
    std::vector<Capsule> capsules = StraightRope(rope.diameter_m);
    // A second strand lying across the first, so there are edges and shadows over a strand.
    for (Capsule c : StraightRope(rope.diameter_m)) {
      c.p0_W = Vec3(c.p0_W.y() + 0.01, c.p0_W.x(), 3 * c.radius_m);
      c.p1_W = Vec3(c.p1_W.y() + 0.01, c.p1_W.x(), 3 * c.radius_m);
      c.s0_m += 1.0;
      capsules.push_back(c);
    }
    // Variants 3 and 4 keep variant 0's camera while the rope moves (the renderer keeps
    // the table's pass and puts back the pixels the rope covered before).
    for (int variant = 0; variant < 5; ++variant) {
      CameraOptions o;
      if (variant == 1) o.noise = false;
      if (variant >= 3) {
        for (Capsule& c : capsules) {
          c.p0_W += Vec3(0.03, -0.02 * variant, 0);
          c.p1_W += Vec3(0.03, -0.02 * variant, 0);
        }
      }
      if (variant == 2) {
        o.width_px = 320;  // another size: the buffers are resized
        o.height_px = 240;
        o.fx_px = o.fy_px = 262.5;
      }
      const int pose = variant >= 3 ? 0 : variant;
      const CameraSetup camera = LookDownAt(o, 0.85 + 0.05 * pose, 0.1, 0.5 * (frames - variant + pose),
                                            0.3 * (frames - variant + pose), Vec3::Zero());
      const std::uint64_t seed = 100 + frames;
      const RenderedFrame fresh = RenderFrame(capsules, rope, camera, o, seed);
      renderer.Render(capsules, rope, camera, o, seed, &reused);
      ++frames;
      EXPECT_EQ(reused.depth.depth, fresh.depth.depth) << ToString(type) << " " << variant;
      EXPECT_EQ(reused.rgb.rgb, fresh.rgb.rgb) << ToString(type) << " " << variant;
      EXPECT_EQ(reused.rope_pixels, fresh.rope_pixels) << ToString(type) << " " << variant;
      EXPECT_EQ(reused.rgb_offset_px, fresh.rgb_offset_px);
      EXPECT_TRUE(same_floats(reused.cloud.xyz, fresh.cloud.xyz)) << ToString(type) << " " << variant;
      EXPECT_EQ(reused.cloud.rgba, fresh.cloud.rgba);
      EXPECT_GT(fresh.rope_pixels.size(), 100u);
      const io::PointCloud io_cloud = io::CloudFromDepth(fresh.depth, fresh.camera.intrinsics, &fresh.rgb);
      EXPECT_EQ(fresh.cloud.width, io_cloud.width);
      EXPECT_EQ(fresh.cloud.height, io_cloud.height);
      EXPECT_TRUE(same_floats(fresh.cloud.xyz, io_cloud.xyz)) << ToString(type) << " " << variant;
      EXPECT_EQ(fresh.cloud.rgba, io_cloud.rgba);
      EXPECT_EQ(fresh.cloud.viewpoint, io_cloud.viewpoint);
    }
  }
}

TEST(Camera, OptionsAreValidated) {
  CameraOptions o;
  o.fx_px = -1;
  EXPECT_THROW(o.Validate(), Error);
  o = {};
  o.max_height_m = 0.5;  // below min_height_m
  EXPECT_THROW(SampleCamera(o, 1, Vec3::Zero()), Error);
}

}  // namespace
}  // namespace tangled::sim
