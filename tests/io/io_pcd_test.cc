// PCD reading and writing: round trips of every encoding, SIZE/TYPE/COUNT of every
// kind, PCL's conventions (packed rgb, '_' padding, NaN holes in organised clouds).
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

class PcdRoundTrip : public ::testing::TestWithParam<Encoding> {};

TEST_P(PcdRoundTrip, OrganisedCloudWithEveryChannelAndNaNHolesComesBackIdentical) {
  const PointCloud cloud = FullCloud(32, 24, 7);
  const PointCloud back = ParsePcd(FormatPcd(cloud, GetParam()), "round.pcd");
  ExpectIdentical(cloud, back);
  EXPECT_EQ(back.viewpoint, cloud.viewpoint);
  EXPECT_EQ(back.CountFinite(), cloud.CountFinite());
  EXPECT_LT(back.CountFinite(), back.size());  // the holes were kept, not dropped
}

TEST_P(PcdRoundTrip, XyzOnlyAndEmptyCloudsComeBackIdentical) {
  PointCloud xyz = FullCloud(100, 1, 3);
  xyz.rgba.clear();
  xyz.intensity.clear();
  xyz.normals.clear();
  xyz.curvature.clear();
  xyz.label.clear();
  xyz.extra.clear();
  ExpectIdentical(xyz, ParsePcd(FormatPcd(xyz, GetParam()), "xyz.pcd"));
  PointCloud empty;
  const PointCloud back = ParsePcd(FormatPcd(empty, GetParam()), "empty.pcd");
  EXPECT_EQ(back.size(), 0u);
  EXPECT_EQ(back.width, 0u);
}

TEST_P(PcdRoundTrip, WritesThroughATemporaryFileAndReadsBackFromDisk) {
  const auto dir = testing_util::FreshDir("pcd_write_" + ToString(GetParam()));
  const PointCloud cloud = FullCloud(16, 8, 11);
  WritePcd(dir / "cloud.pcd", cloud, GetParam());
  EXPECT_EQ(testing_util::CountFiles(dir), 1);  // no temporary left behind
  CloudFileInfo info;
  ExpectIdentical(cloud, ReadCloud(dir / "cloud.pcd", &info));
  EXPECT_EQ(info.encoding, GetParam());
  EXPECT_EQ(info.fields, (std::vector<std::string>{"x", "y", "z", "rgb", "intensity", "normal_x", "normal_y",
                                                   "normal_z", "curvature", "label", "ring", "descriptor"}));
}

INSTANTIATE_TEST_SUITE_P(AllEncodings, PcdRoundTrip,
                         ::testing::Values(Encoding::kAscii, Encoding::kBinary, Encoding::kBinaryCompressed),
                         [](const auto& param_info) { return ToString(param_info.param); });

TEST(Pcd, CompressedFilesOfRepetitiveCloudsAreSmallerThanBinary) {
  PointCloud cloud;
  cloud.width = 640;
  cloud.height = 48;
  for (std::uint32_t v = 0; v < cloud.height; ++v) {
    for (std::uint32_t u = 0; u < cloud.width; ++u) cloud.xyz.emplace_back(0.001f * u, 0.001f * v, 1.0f);
  }
  const std::size_t binary = FormatPcd(cloud, Encoding::kBinary).size();
  const std::size_t compressed = FormatPcd(cloud, Encoding::kBinaryCompressed).size();
  EXPECT_LT(compressed, binary * 3 / 4);  // z is constant: its column compresses to almost nothing
}

TEST(Pcd, HonoursSizeTypeAndCountOfEveryScalarKind) {
  // Coordinates as doubles, intensity as uint8, label as int16, and unknown fields of
  // every remaining kind, in ASCII; then the same values as binary records.
  const std::string header =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity label a b c d e f\n"
      "SIZE 8 8 8 1 2 1 2 4 8 8 4\nTYPE F F F U I I U I U I F\nCOUNT 1 1 1 1 1 1 1 1 1 1 2\n"
      "WIDTH 2\nHEIGHT 1\nPOINTS 2\n";
  const std::string ascii = header + "DATA ascii\n0.5 -1.25 3 255 7 -128 65535 -2147483648 18446744073709551615 "
                                     "-9223372036854775808 1.5 -2.5\n1 2 3 0 0 127 0 2147483647 0 9223372036854775807 0 0\n";
  CloudFileInfo info;
  const PointCloud cloud = ParsePcd(ascii, "kinds.pcd", &info);
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.xyz[0], Eigen::Vector3f(0.5f, -1.25f, 3.0f));
  EXPECT_EQ(cloud.intensity[0], 255.0f);
  EXPECT_EQ(cloud.label[0], 7u);
  ASSERT_EQ(cloud.extra.size(), 6u);
  auto value = [&](int field, int point, auto tag) {
    decltype(tag) v;
    const ExtraField& e = cloud.extra[field];
    std::memcpy(&v, e.data.data() + point * e.size * e.count, sizeof(v));
    return v;
  };
  EXPECT_EQ(value(0, 0, std::int8_t{}), -128);
  EXPECT_EQ(value(1, 0, std::uint16_t{}), 65535);
  EXPECT_EQ(value(2, 0, std::int32_t{}), -2147483647 - 1);
  EXPECT_EQ(value(3, 0, std::uint64_t{}), 18446744073709551615ull);
  EXPECT_EQ(value(4, 1, std::int64_t{}), 9223372036854775807ll);
  EXPECT_EQ(cloud.extra[5].count, 2);
  EXPECT_EQ(cloud.extra[5].type, 'F');
  EXPECT_EQ(info.fields.size(), 11u);
  // Written back (binary) and read again: the same bytes in every extra field.
  ExpectIdentical(cloud, ParsePcd(FormatPcd(cloud, Encoding::kBinary), "again.pcd"));
}

TEST(Pcd, ReadsPackedRgbWrittenAsFloatOrUint) {
  const float packed_as_float = [] {
    const std::uint32_t word = 0x00C81E28u;  // r 200, g 30, b 40 as PCL packs it into a float
    float f;
    std::memcpy(&f, &word, 4);
    return f;
  }();
  std::string binary = "FIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\n";
  const float xyz[3] = {1, 2, 3};
  binary.append(reinterpret_cast<const char*>(xyz), 12);
  binary.append(reinterpret_cast<const char*>(&packed_as_float), 4);
  EXPECT_EQ(ParsePcd(binary, "float_rgb.pcd").rgba, (std::vector<std::uint32_t>{0x00C81E28u}));
  // Older PCL writes the float's value in ASCII; newer writes rgb as a U4 integer.
  const std::string ascii_float =
      "FIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3 1.8370974e-38\n";
  const std::string ascii_uint =
      "FIELDS x y z rgba\nSIZE 4 4 4 4\nTYPE F F F U\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3 4291305000\n";
  EXPECT_EQ(ParsePcd(ascii_uint, "uint_rgba.pcd").rgba, (std::vector<std::uint32_t>{0xFFC81E28u}));
  const auto from_float = ParsePcd(ascii_float, "float_rgb.pcd").rgba;
  float expected = 1.8370974e-38f;
  std::uint32_t expected_word;
  std::memcpy(&expected_word, &expected, 4);
  EXPECT_EQ(from_float, (std::vector<std::uint32_t>{expected_word}));
  // PCL's ASCII writer prints a float rgb as the integer of its bits.
  const std::string ascii_bits =
      "FIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3 4291305000\n";
  EXPECT_EQ(ParsePcd(ascii_bits, "bits_rgb.pcd").rgba, (std::vector<std::uint32_t>{0xFFC81E28u}));
}

TEST(Pcd, SkipsUnderscorePaddingInBinaryAndInBothAsciiForms) {
  std::string binary =
      "FIELDS x y z _ intensity\nSIZE 4 4 4 1 4\nTYPE F F F U F\nCOUNT 1 1 1 4 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary\n";
  for (int i = 0; i < 2; ++i) {
    const float xyz[3] = {1.0f + i, 2.0f, 3.0f};
    const float intensity = 9.0f + i;
    binary.append(reinterpret_cast<const char*>(xyz), 12);
    binary.append("\xAA\xAA\xAA\xAA", 4);
    binary.append(reinterpret_cast<const char*>(&intensity), 4);
  }
  CloudFileInfo info;
  const PointCloud cloud = ParsePcd(binary, "padded.pcd", &info);
  EXPECT_EQ(cloud.intensity, (std::vector<float>{9.0f, 10.0f}));
  EXPECT_EQ(cloud.xyz[1].x(), 2.0f);
  EXPECT_TRUE(cloud.extra.empty());
  EXPECT_EQ(info.fields, (std::vector<std::string>{"x", "y", "z", "intensity"}));
  const std::string head = "FIELDS x y z _ intensity\nSIZE 4 4 4 1 4\nTYPE F F F U F\nCOUNT 1 1 1 4 1\nWIDTH 1\nPOINTS 1\nDATA ascii\n";
  EXPECT_EQ(ParsePcd(head + "1 2 3 0 0 0 0 9\n", "with_padding.pcd").intensity, (std::vector<float>{9.0f}));
  EXPECT_EQ(ParsePcd(head + "1 2 3 9\n", "without_padding.pcd").intensity, (std::vector<float>{9.0f}));
}

TEST(Pcd, KnownNamesOfTheWrongShapeAreKeptAsExtraFieldsNotMisread) {
  // rgb of 2 bytes cannot be PCL's packed colour, a second x is not the coordinate,
  // a label of floats is not a label: all are kept raw.
  const std::string text =
      "FIELDS x y z rgb x label\nSIZE 4 4 4 2 4 4\nTYPE F F F U F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3 7 99 0.5\n";
  const PointCloud cloud = ParsePcd(text, "odd.pcd");
  EXPECT_EQ(cloud.xyz[0], Eigen::Vector3f(1, 2, 3));
  EXPECT_FALSE(cloud.has_rgb());
  EXPECT_TRUE(cloud.label.empty());
  ASSERT_EQ(cloud.extra.size(), 3u);
  EXPECT_EQ(cloud.extra[0].name, "rgb");
  EXPECT_EQ(cloud.extra[1].name, "x");
  EXPECT_EQ(cloud.extra[2].name, "label");
}

TEST(Pcd, OrganisedNaNAndInfinityAreKeptWhereTheyAre) {
  const std::string text =
      "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA ascii\n"
      "1 1 1\nnan nan nan\ninf -inf 0\n2 2 2\n";
  const PointCloud cloud = ParsePcd(text, "holes.pcd");
  EXPECT_TRUE(cloud.organized());
  ASSERT_EQ(cloud.size(), 4u);
  EXPECT_TRUE(std::isnan(cloud.xyz[1].x()));
  EXPECT_TRUE(std::isinf(cloud.xyz[2].x()));
  EXPECT_EQ(cloud.xyz[3], Eigen::Vector3f(2, 2, 2));
  EXPECT_EQ(cloud.CountFinite(), 2u);
}

TEST(Pcd, AcceptsCrlfLineEndingsAndCommentsAndMissingOptionalLines) {
  const std::string text =
      "# written on Windows\r\nVERSION .7\r\nFIELDS x y z\r\nSIZE 4 4 4\r\nTYPE F F F\r\nWIDTH 2\r\nDATA ascii\r\n"
      "1 2 3\r\n4 5 6\r\n";
  const PointCloud cloud = ParsePcd(text, "crlf.pcd");
  ASSERT_EQ(cloud.size(), 2u);  // COUNT, HEIGHT, POINTS default to 1, 1, WIDTH × HEIGHT
  EXPECT_EQ(cloud.xyz[1], Eigen::Vector3f(4, 5, 6));
}

}  // namespace
}  // namespace tangled::io
