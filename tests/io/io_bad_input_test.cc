// One test per row of docs/BAD_INPUT.md: each bad input gets exit code 1 and a
// one-line message naming the file and the problem, never a crash, a hang or output.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "tangled/core/error.h"
#include "tangled/io/depth_image.h"
#include "tangled/io/point_cloud.h"
#include <nlohmann/json.hpp>

#include "test_util.h"

namespace tangled::io {
namespace {

namespace fs = std::filesystem;
using testing_util::RunCli;

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = testing_util::FreshDir(std::string("bad_input_") + test->name());
  }
  fs::path Write(const std::string& name, const std::string& bytes) {
    const fs::path path = dir_ / name;
    fs::create_directories(path.parent_path());
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }
  // cloud-info on `path` fails with exit 1 and one line naming `path` and `problem`.
  void ExpectRefused(const fs::path& path, const std::string& problem) {
    const auto result = RunCli("cloud-info '" + path.string() + "'");
    EXPECT_EQ(result.exit_code, 1) << result.err;
    EXPECT_EQ(result.out, "");
    EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
    EXPECT_EQ(result.err.rfind("tangled: error: ", 0), 0u) << result.err;
    EXPECT_NE(result.err.find(path.string()), std::string::npos) << result.err;
    EXPECT_NE(result.err.find(problem), std::string::npos) << result.err;
    // cloud-convert of the same input writes nothing at all, not even a temporary.
    const fs::path out_dir = dir_ / "converted";
    fs::create_directories(out_dir);
    const auto convert = RunCli("cloud-convert '" + path.string() + "' '" + (out_dir / "out.pcd").string() + "'");
    EXPECT_EQ(convert.exit_code, 1);
    EXPECT_EQ(testing_util::CountFiles(out_dir), 0);
  }
  fs::path dir_;
};

const std::string kXyzHeader = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";

std::string Floats(int n) {
  std::string bytes(static_cast<std::size_t>(n) * 4, '\0');
  for (int i = 0; i < n; ++i) {
    const float v = 0.25f * i;
    std::memcpy(bytes.data() + 4 * i, &v, 4);
  }
  return bytes;
}

TEST_F(BadInput, MissingFile) { ExpectRefused(dir_ / "nothing.pcd", "no such file"); }

TEST_F(BadInput, EmptyFile) {
  ExpectRefused(Write("empty.pcd", ""), "file is empty");
  ExpectRefused(Write("empty.ply", ""), "file is empty");
}

TEST_F(BadInput, FolderThatIsNotADepthFolder) {
  fs::create_directories(dir_ / "folder");
  ExpectRefused(dir_ / "folder", "no depth.png");
}

TEST_F(BadInput, UnknownExtension) { ExpectRefused(Write("cloud.xyz", "1 2 3\n"), "unknown extension"); }

TEST_F(BadInput, NotAPcdFile) {
  ExpectRefused(Write("random.pcd", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16)), "not a PCD file");
}

TEST_F(BadInput, TruncatedHeader) { ExpectRefused(Write("header.pcd", kXyzHeader + "WIDTH 3\n"), "no DATA line"); }

TEST_F(BadInput, TruncatedBinaryData) {
  ExpectRefused(Write("short.pcd", kXyzHeader + "WIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n" + Floats(8)),
                "data is truncated: 32 bytes but POINTS 3");
}

TEST_F(BadInput, TruncatedAsciiData) {
  ExpectRefused(Write("short_ascii.pcd", kXyzHeader + "WIDTH 3\nPOINTS 3\nDATA ascii\n1.25 2.25 3.25\n4.25 5.25 6.25\n"),
                "data is truncated: 2 of POINTS 3");
  ExpectRefused(Write("short_line.pcd", kXyzHeader + "WIDTH 2\nPOINTS 2\nDATA ascii\n1.25 2.25 3.25\n4.25 5.25\n"),
                "line 9: 2 values; expected 3");
}

TEST_F(BadInput, TruncatedCompressedData) {
  PointCloud cloud;
  cloud.width = 100;
  for (int i = 0; i < 100; ++i) cloud.xyz.emplace_back(0.01f * i, 1.0f, 2.0f);
  const std::string full = FormatPcd(cloud, Encoding::kBinaryCompressed);
  ExpectRefused(Write("short_compressed.pcd", full.substr(0, full.size() - 10)), "data is truncated");
}

TEST_F(BadInput, TruncatedPlyData) {
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n";
  ExpectRefused(Write("short.ply", header + Floats(11)), "data is truncated in element 'vertex'");
  ExpectRefused(Write("short_ascii.ply",
                      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
                      "end_header\n1 2 3\n4 5\n"),
                "data is truncated in element 'vertex'");
}

TEST_F(BadInput, HeaderLyingAboutThePointCount) {
  ExpectRefused(Write("points.pcd", kXyzHeader + "WIDTH 3\nHEIGHT 1\nPOINTS 4\nDATA binary\n" + Floats(12)),
                "POINTS 4 but WIDTH × HEIGHT = 3 × 1 = 3");
  ExpectRefused(Write("fewer.pcd", kXyzHeader + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary\n" + Floats(12)),
                "24 bytes of data beyond the POINTS 2");
  ExpectRefused(Write("fewer_ascii.pcd", kXyzHeader + "WIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n4 5 6\n"),
                "more data than POINTS 1 claims");
}

TEST_F(BadInput, HeaderLyingAboutFieldSizes) {
  ExpectRefused(Write("sizes.pcd", "FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n"),
                "SIZE has 2 entries but FIELDS has 3");
  ExpectRefused(Write("half.pcd", "FIELDS x y z\nSIZE 4 4 2\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n"),
                "field 'z' has TYPE F SIZE 2");
  // binary_compressed whose stored uncompressed size disagrees with SIZE × POINTS.
  std::string lying = kXyzHeader + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary_compressed\n";
  const std::uint32_t sizes[2] = {13, 12};
  lying.append(reinterpret_cast<const char*>(sizes), 8);
  lying += std::string("\x0b", 1) + Floats(3);
  ExpectRefused(Write("compressed_sizes.pcd", lying), "holds 12 bytes uncompressed but POINTS 2 × 12");
  ExpectRefused(Write("count.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 0\nWIDTH 1\nDATA ascii\n1 2 3\n"),
                "field 'z' has COUNT 0");
}

TEST_F(BadInput, CorruptCompressedData) {
  std::string corrupt = kXyzHeader + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary_compressed\n";
  const std::uint32_t sizes[2] = {4, 24};
  corrupt.append(reinterpret_cast<const char*>(sizes), 8);
  corrupt += std::string("\x20\x10\x00\x00", 4);  // a back reference before the start
  ExpectRefused(Write("corrupt.pcd", corrupt), "compressed data is corrupt");
}

TEST_F(BadInput, UnknownEncodings) {
  ExpectRefused(Write("enc.pcd", kXyzHeader + "WIDTH 1\nDATA binary_lzma\n"), "unknown DATA encoding 'binary_lzma'");
  ExpectRefused(Write("enc.ply", "ply\nformat binary_middle_endian 1.0\nelement vertex 0\nend_header\n"),
                "unknown format 'binary_middle_endian'");
  ExpectRefused(Write("magic.ply", "plx\nformat ascii 1.0\n"), "not a PLY file");
}

TEST_F(BadInput, ValuesThatAreNotNumbers) {
  ExpectRefused(Write("garbage.pcd", kXyzHeader + "WIDTH 1\nDATA ascii\n1 2 x3\n"),
                "'x3' is not a valid F4 value of field 'z'");
  ExpectRefused(Write("range.pcd", "FIELDS x y z a\nSIZE 4 4 4 1\nTYPE F F F U\nWIDTH 1\nDATA ascii\n1 2 3 256\n"),
                "'256' is not a valid U1 value of field 'a'");
}

TEST_F(BadInput, NoCoordinates) {
  ExpectRefused(Write("features.pcd", "FIELDS a b\nSIZE 4 4\nTYPE F F\nWIDTH 1\nDATA ascii\n1 2\n"),
                "no x, y, z fields");
}

TEST_F(BadInput, NaNAndInfinityCoordinatesAreKeptAndCounted) {
  // Not refused: organised clouds need their holes; unorganised clouds keep them too so
  // that reading never silently changes the point count. `finite` tells them apart.
  for (const char* height : {"2", "1"}) {
    const std::string width = std::string(height) == "2" ? "2" : "4";
    const auto path = Write(std::string("nan_h") + height + ".pcd",
                            kXyzHeader + "WIDTH " + width + "\nHEIGHT " + height +
                                "\nDATA ascii\nnan nan nan\n1 2 3\ninf 0 0\n-4 -5 -6\n");
    const auto result = RunCli("cloud-info --json '" + path.string() + "'");
    ASSERT_EQ(result.exit_code, 0) << result.err;
    const auto j = nlohmann::json::parse(result.out);
    EXPECT_EQ(j["points"], 4);
    EXPECT_EQ(j["finite"], 2);
    EXPECT_EQ(j["bounds_min"], (std::vector<double>{-4, -5, -6}));
    EXPECT_EQ(j["bounds_max"], (std::vector<double>{1, 2, 3}));
  }
}

TEST_F(BadInput, BillionsOfPointsAreRefusedBeforeAllocating) {
  ExpectRefused(Write("huge.pcd", kXyzHeader + "WIDTH 4000000000\nHEIGHT 1\nPOINTS 4000000000\nDATA binary\n"),
                "header claims 4000000000 points; the limit is 100000000");
  ExpectRefused(Write("huge2d.pcd", kXyzHeader + "WIDTH 4000000000\nHEIGHT 4000000000\nDATA binary\n"),
                "header claims 16000000000000000000 points");
  ExpectRefused(Write("huge.ply", "ply\nformat ascii 1.0\nelement vertex 3000000000\nproperty float x\n"
                                  "property float y\nproperty float z\nend_header\n1 2 3\n"),
                "header claims 3000000000 vertices");
  // Under the limit but far more than the data can hold: refused from the data size.
  ExpectRefused(Write("big_ascii.pcd", kXyzHeader + "WIDTH 90000000\nDATA ascii\n1 2 3\n"),
                "cannot hold POINTS 90000000");
  std::string compressed = kXyzHeader + "WIDTH 90000000\nDATA binary_compressed\n";
  const std::uint32_t sizes[2] = {4, 1080000000};
  compressed.append(reinterpret_cast<const char*>(sizes), 8);
  compressed += std::string(4, '\0');
  ExpectRefused(Write("big_compressed.pcd", compressed), "4 bytes cannot expand to 1080000000");
  ExpectRefused(Write("big_face.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
                                      "property float y\nproperty float z\nelement face 4000000000\n"
                                      "property list uchar int vertex_indices\nend_header\n" + Floats(3) + "\x03"),
                "data is truncated in element 'face'");
}

class BadDepthFolder : public BadInput {
 protected:
  void WriteGoodCamera() {
    CameraIntrinsics camera;
    camera.fx = camera.fy = 100;
    camera.width = 4;
    camera.height = 3;
    WriteCameraJson(dir_ / "camera.json", camera);
  }
};

TEST_F(BadDepthFolder, DepthThatIsNotAPng) {
  WriteGoodCamera();
  Write("depth.png", "this is a text file\n");
  ExpectRefused(dir_, "depth.png: not a PNG file");
}

TEST_F(BadDepthFolder, EightBitDepth) {
  WriteGoodCamera();
  WriteRgbPng(dir_ / "depth.png", RgbImage{4, 3, std::vector<std::uint8_t>(36, 9)});
  ExpectRefused(dir_, "depth.png: a depth PNG must be 16-bit grayscale (millimetres); this one is 8-bit RGB");
}

std::uint32_t Crc32(const std::string& bytes) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (unsigned char c : bytes) {
    crc ^= c;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

std::string BigEndian32(std::uint32_t v) {
  return {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8), static_cast<char>(v)};
}

TEST_F(BadDepthFolder, ZeroSizedImage) {
  WriteGoodCamera();
  // A PNG whose IHDR (with a valid CRC) says 0 × 3 pixels, 16-bit grayscale.
  const std::string ihdr = "IHDR" + BigEndian32(0) + BigEndian32(3) + std::string("\x10\x00\x00\x00\x00", 5);
  const std::string png = std::string("\x89PNG\r\n\x1a\n", 8) + BigEndian32(13) + ihdr + BigEndian32(Crc32(ihdr)) +
                          BigEndian32(0) + "IEND" + BigEndian32(Crc32("IEND"));
  Write("depth.png", png);
  ExpectRefused(dir_, "depth.png: not a valid PNG: Invalid IHDR data (Image width is zero in IHDR)");
}

TEST_F(BadDepthFolder, TruncatedPng) {
  WriteGoodCamera();
  WriteDepthPng(dir_ / "full.png", DepthImage{4, 3, std::vector<std::uint16_t>(12, 1000)});
  std::ifstream in(dir_ / "full.png", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Write("depth.png", bytes.substr(0, 40));
  fs::remove(dir_ / "full.png");
  ExpectRefused(dir_, "depth.png: not a valid PNG");
}

TEST_F(BadDepthFolder, SizesThatDisagree) {
  WriteGoodCamera();
  WriteDepthPng(dir_ / "depth.png", DepthImage{5, 3, std::vector<std::uint16_t>(15, 1000)});
  ExpectRefused(dir_, "depth.png: image is 5 × 3 but camera.json says 4 × 3");
  WriteDepthPng(dir_ / "depth.png", DepthImage{4, 3, std::vector<std::uint16_t>(12, 1000)});
  WriteRgbPng(dir_ / "rgb.png", RgbImage{4, 2, std::vector<std::uint8_t>(24, 9)});
  ExpectRefused(dir_, "rgb.png: image is 4 × 2 but depth.png is 4 × 3");
}

TEST_F(BadDepthFolder, MissingOrBrokenCameraJson) {
  WriteDepthPng(dir_ / "depth.png", DepthImage{4, 3, std::vector<std::uint16_t>(12, 1000)});
  ExpectRefused(dir_, "no camera.json");
  Write("camera.json", "{\"fx\": 100, \"fy\": 100");
  ExpectRefused(dir_, "camera.json: not valid JSON");
  Write("camera.json", R"({"fx": 0, "fy": 100, "cx": 1, "cy": 1, "width": 4, "height": 3})");
  ExpectRefused(dir_, "camera.json: \"fx\" = 0.0; must be > 0 (pixels)");
}

// Inputs the fuzzers found (fuzz/, docs/FUZZING.md): each must parse or throw
// tangled::Error, and a parsed cloud must be writable again.
TEST(FuzzRegressions, EveryFoundInputIsHandled) {
  int files = 0;
  for (const auto& entry : fs::directory_iterator(TANGLED_IO_TEST_DATA)) {
    const fs::path& path = entry.path();
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string name = path.filename().string();
    SCOPED_TRACE(name);
    ++files;
    try {
      if (name.find("camera") != std::string::npos) {
        ParseCameraJson(bytes, name);
      } else if (path.extension() == ".ply") {
        const PointCloud cloud = ParsePly(bytes, name);
        EXPECT_EQ(ParsePly(FormatPly(cloud, Encoding::kBinary), "again.ply").size(), cloud.size());
      } else {
        const PointCloud cloud = ParsePcd(bytes, name);
        for (Encoding e : {Encoding::kAscii, Encoding::kBinary, Encoding::kBinaryCompressed}) {
          EXPECT_EQ(ParsePcd(FormatPcd(cloud, e), "again.pcd").size(), cloud.size());
        }
      }
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos);
    }
  }
  EXPECT_GE(files, 1);
}

}  // namespace
}  // namespace tangled::io
