// PLY reading and writing: round trips of every encoding, other elements skipped,
// PCL's camera element giving the organised size.
#include <gtest/gtest.h>

#include <cstring>

#include "cloud_fixtures.h"
#include "tangled/core/error.h"
#include "tangled/io/point_cloud.h"
#include "test_util.h"

namespace tangled::io {
namespace {

using testing::ExpectIdentical;
using testing::FullCloud;

class PlyRoundTrip : public ::testing::TestWithParam<Encoding> {};

TEST_P(PlyRoundTrip, OrganisedCloudWithEveryChannelAndNaNHolesComesBackIdentical) {
  const PointCloud cloud = FullCloud(20, 15, 5);
  const PointCloud back = ParsePly(FormatPly(cloud, GetParam()), "round.ply");
  // PLY has no COUNT: the 3-float descriptor comes back as descriptor_0.._2.
  ExpectIdentical(cloud, back, /*compare_extra=*/false);
  ASSERT_EQ(back.extra.size(), 4u);
  EXPECT_EQ(back.extra[0].data, cloud.extra[0].data);
  EXPECT_EQ(back.extra[1].name, "descriptor_0");
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    ASSERT_EQ(std::memcmp(back.extra[2].data.data() + 4 * i, cloud.extra[1].data.data() + 12 * i + 4, 4), 0);
  }
  for (int k = 0; k < 7; ++k) EXPECT_NEAR(back.viewpoint[k], cloud.viewpoint[k], 1e-6) << k;
}

TEST_P(PlyRoundTrip, TranslucentColoursKeepTheirAlpha) {
  PointCloud cloud = FullCloud(10, 1, 9);
  cloud.rgba[3] = 0x80102030u;
  const PointCloud back = ParsePly(FormatPly(cloud, GetParam()), "alpha.ply");
  EXPECT_EQ(back.rgba, cloud.rgba);
}

TEST_P(PlyRoundTrip, WritesAtomicallyAndReportsTheEncoding) {
  const auto dir = testing_util::FreshDir("ply_write_" + ToString(GetParam()));
  const PointCloud cloud = FullCloud(8, 4, 2);
  WriteCloud(dir / "cloud.PLY", cloud, GetParam());
  EXPECT_EQ(testing_util::CountFiles(dir), 1);
  CloudFileInfo info;
  ExpectIdentical(cloud, ReadCloud(dir / "cloud.PLY", &info), false);
  EXPECT_EQ(info.format, CloudFormat::kPly);
  EXPECT_EQ(info.encoding, GetParam());
}

INSTANTIATE_TEST_SUITE_P(AllEncodings, PlyRoundTrip,
                         ::testing::Values(Encoding::kAscii, Encoding::kBinary, Encoding::kBinaryBigEndian),
                         [](const auto& param_info) { return ToString(param_info.param); });

TEST(Ply, SkipsFacesBeforeAndAfterTheVerticesAndReadsDoublesAndNormals) {
  std::string bytes =
      "ply\nformat binary_little_endian 1.0\ncomment a mesh\nobj_info scanner\n"
      "element face 2\nproperty list uchar int vertex_indices\nproperty uchar flags\n"
      "element vertex 2\nproperty double x\nproperty double y\nproperty double z\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "element edge 1\nproperty list ushort uint pair\nend_header\n";
  auto put = [&](const auto& v) { bytes.append(reinterpret_cast<const char*>(&v), sizeof(v)); };
  put(std::uint8_t{3});
  for (std::int32_t i : {0, 1, 2}) put(i);
  put(std::uint8_t{7});
  put(std::uint8_t{0});
  put(std::uint8_t{9});
  for (int i = 0; i < 2; ++i) {
    put(0.25 + i);
    put(-1.5);
    put(2.0);
    put(0.0f);
    put(0.0f);
    put(1.0f);
  }
  put(std::uint16_t{2});
  put(std::uint32_t{0});
  put(std::uint32_t{1});
  CloudFileInfo info;
  const PointCloud cloud = ParsePly(bytes, "mesh.ply", &info);
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.xyz[1], Eigen::Vector3f(1.25f, -1.5f, 2.0f));
  EXPECT_EQ(cloud.normals[0], Eigen::Vector3f(0, 0, 1));
  EXPECT_EQ(info.fields, (std::vector<std::string>{"x", "y", "z", "nx", "ny", "nz"}));
}

TEST(Ply, AsciiFacesAndCameraElementAreSkippedAndGiveTheOrganisedSize) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "element face 1\nproperty list uchar int vertex_indices\n"
      "element camera 1\nproperty float view_px\nproperty float view_py\nproperty float view_pz\n"
      "property int viewportx\nproperty int viewporty\nend_header\n"
      "0 0 1 255 0 0\n1 0 1 0 255 0\nnan nan nan 0 0 0\n1 1 1 1 2 3\n3 0 1 2\n0.5 0 0 2 2\n";
  const PointCloud cloud = ParsePly(text, "organised.ply");
  EXPECT_EQ(cloud.width, 2u);
  EXPECT_EQ(cloud.height, 2u);
  EXPECT_EQ(cloud.rgba[0], 0xFFFF0000u);
  EXPECT_EQ(cloud.rgba[3], 0xFF010203u);
  EXPECT_TRUE(std::isnan(cloud.xyz[2].z()));
  EXPECT_DOUBLE_EQ(cloud.viewpoint[0], 0.5);
}

TEST(Ply, CameraViewportThatDisagreesWithTheVertexCountLeavesTheCloudUnorganised) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element camera 1\nproperty int viewportx\nproperty int viewporty\nend_header\n0 0 0\n1 1 1\n2 2 2\n2 2\n";
  const PointCloud cloud = ParsePly(text, "odd_camera.ply");
  EXPECT_EQ(cloud.width, 3u);
  EXPECT_EQ(cloud.height, 1u);
}

TEST(Ply, ColoursStoredAsFloatsOrShortsBecomeBytes) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
      "property float red\nproperty ushort green\nproperty uchar blue\nend_header\n0 0 0 1.0 65535 7\n";
  EXPECT_EQ(ParsePly(text, "colours.ply").rgba, (std::vector<std::uint32_t>{0xFFFFFF07u}));
}

TEST(Ply, RefusesWhatItCannotStore) {
  PointCloud cloud = FullCloud(3, 1, 1);
  cloud.extra.push_back({"stamp", 'U', 8, 1, std::vector<std::uint8_t>(24, 0)});
  EXPECT_THROW(FormatPly(cloud, Encoding::kBinary), Error);
  EXPECT_THROW(FormatPly(FullCloud(3, 1, 1), Encoding::kBinaryCompressed), Error);
}

}  // namespace
}  // namespace tangled::io
