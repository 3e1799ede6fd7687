// Depth folders: 16-bit depth PNG + camera.json (+ RGB PNG) to an organised cloud.
#include <gtest/gtest.h>

#include <cmath>

#include "tangled/core/atomic_file.h"
#include "tangled/core/error.h"
#include "tangled/io/depth_image.h"
#include "tangled/io/point_cloud.h"
#include "test_util.h"

namespace tangled::io {
namespace {

CameraIntrinsics SmallCamera() {
  CameraIntrinsics camera;
  camera.fx = 500;
  camera.fy = 400;
  camera.cx = 31.5;
  camera.cy = 23.5;
  camera.width = 64;
  camera.height = 48;
  return camera;
}

DepthImage Ramp(int width, int height) {
  DepthImage depth;
  depth.width = width;
  depth.height = height;
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) depth.depth.push_back(u % 10 == 0 ? 0 : static_cast<std::uint16_t>(800 + u + 3 * v));
  }
  return depth;
}

TEST(DepthFolder, BackProjectsEveryPixelWithThePinholeModelAndKeepsHolesAsNaN) {
  const auto dir = testing_util::FreshDir("depth_folder");
  const CameraIntrinsics camera = SmallCamera();
  const DepthImage depth = Ramp(64, 48);
  RgbImage rgb{64, 48, {}};
  for (int i = 0; i < 64 * 48; ++i) {
    rgb.rgb.push_back(static_cast<std::uint8_t>(i));
    rgb.rgb.push_back(7);
    rgb.rgb.push_back(200);
  }
  WriteDepthPng(dir / "depth.png", depth);
  WriteRgbPng(dir / "rgb.png", rgb);
  WriteCameraJson(dir / "camera.json", camera);
  CloudFileInfo info;
  const PointCloud cloud = ReadCloud(dir, &info);
  EXPECT_EQ(info.format, CloudFormat::kDepthFolder);
  EXPECT_EQ(cloud.width, 64u);
  EXPECT_EQ(cloud.height, 48u);
  ASSERT_EQ(cloud.size(), 64u * 48u);
  EXPECT_EQ(cloud.CountFinite(), 64u * 48u - 7u * 48u);  // columns 0, 10, .., 60 have no reading
  // Pixel (u, v) = (13, 40): depth 800 + 13 + 120 mm.
  const std::size_t i = 40 * 64 + 13;
  const double z = 0.933;
  EXPECT_NEAR(cloud.xyz[i].z(), z, 1e-6);
  EXPECT_NEAR(cloud.xyz[i].x(), (13 - 31.5) * z / 500, 1e-6);
  EXPECT_NEAR(cloud.xyz[i].y(), (40 - 23.5) * z / 400, 1e-6);
  EXPECT_TRUE(std::isnan(cloud.xyz[40 * 64 + 20].x()));
  EXPECT_EQ(cloud.rgba[i], 0xFF000000u | (static_cast<std::uint32_t>(i & 0xFF) << 16) | (7u << 8) | 200u);
}

TEST(DepthFolder, RgbIsOptionalAndDepthScaleIsHonoured) {
  const auto dir = testing_util::FreshDir("depth_folder_scale");
  CameraIntrinsics camera = SmallCamera();
  camera.depth_scale_m = 0.0002;  // e.g. a sensor writing 0.2 mm units
  WriteDepthPng(dir / "depth.png", Ramp(64, 48));
  WriteCameraJson(dir / "camera.json", camera);
  const PointCloud cloud = ReadDepthFolder(dir);
  EXPECT_FALSE(cloud.has_rgb());
  EXPECT_NEAR(cloud.xyz[1].z(), 801 * 0.0002, 1e-7);
}

TEST(DepthPng, SixteenBitDepthRoundTripsExactly) {
  const auto dir = testing_util::FreshDir("depth_png");
  DepthImage depth = Ramp(33, 17);
  depth.depth[5] = 65535;
  WriteDepthPng(dir / "d.png", depth);
  const DepthImage back = ReadDepthPng(dir / "d.png");
  EXPECT_EQ(back.width, 33);
  EXPECT_EQ(back.height, 17);
  EXPECT_EQ(back.depth, depth.depth);
}

TEST(CameraJson, RoundTripsAndValidatesEveryField) {
  const auto dir = testing_util::FreshDir("camera_json");
  WriteCameraJson(dir / "camera.json", SmallCamera());
  const CameraIntrinsics back = ReadCameraJson(dir / "camera.json");
  EXPECT_EQ(back.fx, 500);
  EXPECT_EQ(back.cy, 23.5);
  EXPECT_EQ(back.width, 64);
  EXPECT_EQ(back.depth_scale_m, 0.001);
  const std::string base = R"("fy": 1, "cx": 0, "cy": 0, "width": 4, "height": 3)";
  auto message = [&](const std::string& text) {
    try {
      ParseCameraJson(text, "cam.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message("{\"fx\": 2, " + base + "}"), "accepted");
  EXPECT_EQ(message("{" + base + "}"), "cam.json: missing \"fx\"");
  EXPECT_EQ(message("{\"fx\": -2, " + base + "}"), "cam.json: \"fx\" = -2.0; must be > 0 (pixels)");
  EXPECT_EQ(message("{\"fx\": \"2\", " + base + "}"), "cam.json: \"fx\" must be a number");
  EXPECT_EQ(message(R"({"fx": 1, "fy": 1, "cx": 0, "cy": 0, "width": 4.5, "height": 3})"),
            "cam.json: \"width\" = 4.5; must be an integer from 1 to 65535");
  EXPECT_EQ(message("{\"fx\": 2, \"depth_scale_m\": 0, " + base + "}"),
            "cam.json: \"depth_scale_m\" = 0.0; must be > 0 (meters per depth unit)");
  EXPECT_EQ(message("[1, 2]"), "cam.json: expected a JSON object with fx, fy, cx, cy, width, height");
  EXPECT_EQ(message("{\"fx\": 2,"), "cam.json: not valid JSON");
}

TEST(CloudFromDepth, RefusesImagesOfDifferentSizes) {
  const DepthImage depth = Ramp(64, 48);
  RgbImage rgb{32, 48, std::vector<std::uint8_t>(32 * 48 * 3, 0)};
  EXPECT_THROW(CloudFromDepth(depth, SmallCamera(), &rgb), Error);
  CameraIntrinsics other = SmallCamera();
  other.width = 640;
  EXPECT_THROW(CloudFromDepth(depth, other), Error);
}

}  // namespace
}  // namespace tangled::io
