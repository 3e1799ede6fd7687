// The sample clouds in data/samples/ are what tests/io/rope_scene.h makes, in each of
// the formats users bring. Run with TANGLED_WRITE_SAMPLES=1 to (re)write them.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "cloud_fixtures.h"
#include "rope_scene.h"
#include "tangled/io/depth_image.h"
#include "tangled/io/point_cloud.h"

namespace tangled::io {
namespace {

namespace fs = std::filesystem;
const fs::path kSamples = fs::path(TANGLED_DATA_DIR) / "samples";

bool IsRopeColour(std::uint32_t rgba) {
  const int r = (rgba >> 16) & 0xFF, b = rgba & 0xFF;
  return b > r + 60;
}

// The finite points of rope colour, unorganised.
PointCloud RopePoints(const PointCloud& scene) {
  PointCloud rope;
  for (std::size_t i = 0; i < scene.size(); ++i) {
    if (!scene.xyz[i].allFinite() || !IsRopeColour(scene.rgba[i])) continue;
    rope.xyz.push_back(scene.xyz[i]);
    rope.rgba.push_back(scene.rgba[i]);
  }
  rope.width = static_cast<std::uint32_t>(rope.size());
  return rope;
}

class Samples : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new testing::RopeScene(testing::MakeRopeScene(320, 240, 1));
    if (std::getenv("TANGLED_WRITE_SAMPLES") != nullptr) {
      fs::create_directories(kSamples / "rope_depth");
      WriteDepthPng(kSamples / "rope_depth" / "depth.png", scene_->depth);
      WriteRgbPng(kSamples / "rope_depth" / "rgb.png", scene_->rgb);
      WriteCameraJson(kSamples / "rope_depth" / "camera.json", scene_->camera);
      const PointCloud cloud = CloudFromDepth(scene_->depth, scene_->camera, &scene_->rgb);
      WritePcd(kSamples / "rope_table.pcd", cloud, Encoding::kBinaryCompressed);
      WritePly(kSamples / "rope_points.ply", RopePoints(cloud), Encoding::kAscii);
    }
  }
  static void TearDownTestSuite() { delete scene_; }
  static testing::RopeScene* scene_;
};
testing::RopeScene* Samples::scene_ = nullptr;

TEST_F(Samples, DepthFolderHoldsTheSceneImages) {
  EXPECT_EQ(ReadDepthPng(kSamples / "rope_depth" / "depth.png").depth, scene_->depth.depth);
  EXPECT_EQ(ReadRgbPng(kSamples / "rope_depth" / "rgb.png").rgb, scene_->rgb.rgb);
  const CameraIntrinsics camera = ReadCameraJson(kSamples / "rope_depth" / "camera.json");
  EXPECT_EQ(camera.fx, scene_->camera.fx);
  EXPECT_EQ(camera.width, 320);
}

TEST_F(Samples, OrganisedPcdIsTheDepthFolderCloud) {
  CloudFileInfo info;
  const PointCloud pcd = ReadCloud(kSamples / "rope_table.pcd", &info);
  EXPECT_EQ(info.encoding, Encoding::kBinaryCompressed);
  EXPECT_EQ(pcd.width, 320u);
  EXPECT_EQ(pcd.height, 240u);
  testing::ExpectIdentical(ReadCloud(kSamples / "rope_depth"), pcd);
  // Table beyond its edges and 2 % dropout leave holes; the rest are readings.
  EXPECT_LT(pcd.CountFinite(), pcd.size());
  EXPECT_GT(pcd.CountFinite(), pcd.size() / 2);
}

TEST_F(Samples, PlyHoldsTheRopePointsOfTheScene) {
  const PointCloud rope = ReadCloud(kSamples / "rope_points.ply");
  const PointCloud expected = RopePoints(ReadCloud(kSamples / "rope_table.pcd"));
  EXPECT_GT(rope.size(), 300u);
  testing::ExpectIdentical(expected, rope);
}

}  // namespace
}  // namespace tangled::io
