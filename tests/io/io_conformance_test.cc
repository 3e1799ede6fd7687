// Every file PCL 1.13's own writers wrote (shared/data/pcl-written/) reads back with the
// point counts, organisation and coordinate sums its manifest records.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tangled/io/point_cloud.h"

namespace tangled::io {
namespace {

const std::filesystem::path kPclDir = std::filesystem::path(TANGLED_SHARED_DIR) / "data" / "pcl-written";

nlohmann::json Manifest() {
  std::ifstream in(kPclDir / "manifest.json");
  return nlohmann::json::parse(in);
}

TEST(PclWritten, ManifestListsEveryFileInTheFolder) {
  const auto manifest = Manifest();
  int clouds = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kPclDir)) {
    const std::string name = entry.path().filename().string();
    if (name == "manifest.json") continue;
    ++clouds;
    EXPECT_TRUE(manifest.contains(name)) << name << " is not in manifest.json, so no test checks it";
  }
  EXPECT_EQ(clouds, static_cast<int>(manifest.size()));
}

TEST(PclWritten, EveryFileMatchesTheManifest) {
  const auto manifest = Manifest();
  ASSERT_GE(manifest.size(), 5u);
  for (const auto& [name, expected] : manifest.items()) {
    SCOPED_TRACE(name);
    CloudFileInfo info;
    const PointCloud cloud = ReadCloud(kPclDir / name, &info);
    EXPECT_EQ(cloud.size(), expected["points"].get<std::size_t>());
    EXPECT_EQ(cloud.CountFinite(), expected["finite"].get<std::size_t>());
    EXPECT_EQ(cloud.width, expected["width"].get<std::uint32_t>());
    EXPECT_EQ(cloud.height, expected["height"].get<std::uint32_t>());
    double sum[3] = {0, 0, 0};
    for (const auto& p : cloud.xyz) {
      if (!p.allFinite()) continue;
      for (int k = 0; k < 3; ++k) sum[k] += p[k];
    }
    // The manifest rounds the sums to 6 decimals; float coordinates summed in double
    // stay far within 1e-3 of PCL's sum.
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(sum[k], expected["sum_xyz"][k].get<double>(), 1e-3) << "axis " << k;
    const bool has_rgb = name.find("rgb") != std::string::npos;
    EXPECT_EQ(cloud.has_rgb(), has_rgb);
    EXPECT_EQ(info.format, name.ends_with(".pcd") ? CloudFormat::kPcd : CloudFormat::kPly);
  }
}

TEST(PclWritten, AllEncodingsOfTheSameCloudAgree) {
  // The binary, compressed and PLY files hold the same 5000 points: binary encodings
  // agree bit for bit; ASCII PLY agrees to PCL's 8 significant digits (a float needs 9
  // to round-trip, so the last bit may differ: one float ulp, relative error <= 2^-23).
  const PointCloud binary = ReadCloud(kPclDir / "rope_xyzrgb_binary.pcd");
  for (const char* name : {"rope_xyzrgb_compressed.pcd", "rope_xyzrgb_binary.ply", "rope_xyzrgb_ascii.ply"}) {
    SCOPED_TRACE(name);
    const bool text = std::string(name).find("ascii") != std::string::npos;
    const PointCloud other = ReadCloud(kPclDir / name);
    ASSERT_EQ(other.size(), binary.size());
    int differing_xyz = 0, beyond_text_precision = 0, differing_rgb = 0;
    for (std::size_t i = 0; i < binary.size(); ++i) {
      differing_xyz += other.xyz[i] != binary.xyz[i];
      for (int k = 0; k < 3; ++k) {
        beyond_text_precision += std::abs(other.xyz[i][k] - binary.xyz[i][k]) > 1.2e-7 * std::abs(binary.xyz[i][k]);
      }
      differing_rgb += other.rgba[i] != binary.rgba[i];
    }
    if (!text) {
      EXPECT_EQ(differing_xyz, 0);
    }
    EXPECT_EQ(beyond_text_precision, 0);
    EXPECT_EQ(differing_rgb, 0);
  }
}

TEST(PclWritten, EncodingsAndFieldsAreReported) {
  CloudFileInfo info;
  ReadCloud(kPclDir / "rope_xyzrgb_compressed.pcd", &info);
  EXPECT_EQ(info.encoding, Encoding::kBinaryCompressed);
  EXPECT_EQ(info.fields, (std::vector<std::string>{"x", "y", "z", "rgb"}));
  ReadCloud(kPclDir / "rope_xyzrgb_binary.ply", &info);
  EXPECT_EQ(info.encoding, Encoding::kBinary);
  EXPECT_EQ(info.fields, (std::vector<std::string>{"x", "y", "z", "red", "green", "blue"}));
  ReadCloud(kPclDir / "rope_xyz_ascii.pcd", &info);
  EXPECT_EQ(info.encoding, Encoding::kAscii);
}

}  // namespace
}  // namespace tangled::io
