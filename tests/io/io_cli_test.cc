// tangled cloud-info and cloud-convert: output, exit codes 0/1/2, one-line errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "cloud_fixtures.h"
#include "tangled/io/point_cloud.h"
#include "test_util.h"

namespace tangled::io {
namespace {

namespace fs = std::filesystem;
using testing_util::RunCli;

const fs::path kPclDir = fs::path(TANGLED_SHARED_DIR) / "data" / "pcl-written";
const fs::path kSamples = fs::path(TANGLED_DATA_DIR) / "samples";

TEST(CloudInfo, DescribesAPclFileInText) {
  const auto result = RunCli("cloud-info " + (kPclDir / "rope_xyzrgb_compressed.pcd").string());
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_EQ(result.err, "");
  EXPECT_NE(result.out.find("format:   pcd, binary_compressed\n"), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("points:   5000 (5000 finite)\n"), std::string::npos);
  EXPECT_NE(result.out.find("size:     5000 x 1 (unorganised)\n"), std::string::npos);
  EXPECT_NE(result.out.find("fields:   x y z rgb\n"), std::string::npos);
  EXPECT_NE(result.out.find("bounds:   x [-0.3026, 0.3026]"), std::string::npos);
}

TEST(CloudInfo, JsonHasTheDocumentedKeysForEveryKindOfInput) {
  for (const fs::path& input : {kSamples / "rope_table.pcd", kSamples / "rope_points.ply", kSamples / "rope_depth"}) {
    SCOPED_TRACE(input.string());
    const auto result = RunCli("cloud-info --json " + input.string());
    ASSERT_EQ(result.exit_code, 0) << result.err;
    const auto j = nlohmann::json::parse(result.out);
    const PointCloud cloud = ReadCloud(input);
    EXPECT_EQ(j["points"], cloud.size());
    EXPECT_EQ(j["finite"], cloud.CountFinite());
    EXPECT_EQ(j["width"], cloud.width);
    EXPECT_EQ(j["height"], cloud.height);
    EXPECT_EQ(j["fields"][0], "x");
    ASSERT_EQ(j["bounds_min"].size(), 3u);
    for (int k = 0; k < 3; ++k) EXPECT_LE(j["bounds_min"][k].get<double>(), j["bounds_max"][k].get<double>());
  }
  const auto depth = nlohmann::json::parse(RunCli("cloud-info --json " + (kSamples / "rope_depth").string()).out);
  EXPECT_EQ(depth["format"], "depth_folder");
  EXPECT_EQ(depth["organized"], true);
}

class CloudConvert : public ::testing::TestWithParam<std::pair<const char*, const char*>> {};

TEST_P(CloudConvert, WritesTheSameCloudInTheAskedFormatAndEncoding) {
  const auto [extension, encoding] = GetParam();
  const auto dir = testing_util::FreshDir(std::string("convert_") + encoding + (extension + 1));
  const PointCloud cloud = testing::FullCloud(12, 10, 3);
  WritePcd(dir / "in.pcd", cloud, Encoding::kBinary);
  const fs::path out = dir / (std::string("out") + extension);
  const auto result = RunCli("cloud-convert " + (dir / "in.pcd").string() + " " + out.string() + " --encoding " + encoding);
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("wrote " + out.string()), std::string::npos);
  CloudFileInfo info;
  const PointCloud back = ReadCloud(out, &info);
  EXPECT_EQ(ToString(info.encoding), encoding);
  testing::ExpectIdentical(cloud, back, /*compare_extra=*/std::string(extension) == ".pcd");
  EXPECT_EQ(testing_util::CountFiles(dir), 2);  // in + out, no temporary left
}

INSTANTIATE_TEST_SUITE_P(
    FormatsAndEncodings, CloudConvert,
    ::testing::Values(std::pair{".pcd", "ascii"}, std::pair{".pcd", "binary"}, std::pair{".pcd", "binary_compressed"},
                      std::pair{".ply", "ascii"}, std::pair{".ply", "binary"}, std::pair{".ply", "binary_big_endian"}),
    [](const auto& param_info) {
      return std::string(param_info.param.first + 1) + "_" + param_info.param.second;
    });

TEST(CloudConvert, DepthFolderToPcdIsTheDepthCloud) {
  const auto dir = testing_util::FreshDir("convert_depth");
  const auto result = RunCli("cloud-convert " + (kSamples / "rope_depth").string() + " " + (dir / "d.pcd").string());
  ASSERT_EQ(result.exit_code, 0) << result.err;
  testing::ExpectIdentical(ReadCloud(kSamples / "rope_depth"), ReadCloud(dir / "d.pcd"));
}

TEST(CloudConvert, UsageErrorsExitTwoWithOneLine) {
  for (const std::string args : {"cloud-convert a.pcd b.pcd --encoding zip", "cloud-convert a.pcd", "cloud-info",
                                 "cloud-info a.pcd --colour", "cloud-convert a.pcd b.pcd c.pcd"}) {
    SCOPED_TRACE(args);
    const auto result = RunCli(args);
    EXPECT_EQ(result.exit_code, 2);
    EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
    EXPECT_EQ(result.err.rfind("tangled: usage error: ", 0), 0u) << result.err;
  }
}

TEST(CloudConvert, FailuresExitOneNamingTheFileAndLeaveNoOutput) {
  const auto dir = testing_util::FreshDir("convert_fail");
  const std::string in = (kPclDir / "rope_xyz_ascii.pcd").string();
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {in + " " + (dir / "out.xyz").string(), "out.xyz: unknown extension '.xyz'"},
      {in + " " + (dir / "out.ply").string() + " --encoding binary_compressed", "out.ply: PLY has no binary_compressed"},
      {in + " " + (dir / "out.pcd").string() + " --encoding binary_big_endian", "out.pcd: PCD has no binary_big_endian"},
      {in + " " + (dir / "missing" / "out.pcd").string(), "folder '" + (dir / "missing").string() + "' does not exist"},
      {(dir / "none.pcd").string() + " " + (dir / "out.pcd").string(), "none.pcd: no such file"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const auto result = RunCli("cloud-convert " + c.args);
    EXPECT_EQ(result.exit_code, 1);
    EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
    EXPECT_NE(result.err.find(c.message), std::string::npos) << result.err;
    EXPECT_EQ(testing_util::CountFiles(dir), 0);
  }
}

TEST(CloudCommands, HaveHelp) {
  for (const char* command : {"cloud-info", "cloud-convert"}) {
    const auto result = RunCli(std::string(command) + " --help");
    EXPECT_EQ(result.exit_code, 0);
    EXPECT_NE(result.out.find(std::string(command) == "cloud-info" ? "--json" : "--encoding"), std::string::npos);
    EXPECT_NE(result.out.find("Usage"), std::string::npos) << result.out;
  }
}

}  // namespace
}  // namespace tangled::io
