// Point clouds as tangled reads and writes them: PCD v0.7 (ascii, binary,
// binary_compressed), PLY 1.0 (ascii, binary little/big endian), and depth PNG +
// camera.json folders. No PCL needed; files written by PCL's own writers read back
// identically. Units: meters.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tangled::io {

// A field that tangled has no named slot for, kept as raw bytes so that a read-write
// round trip preserves it. `type` is PCD's 'I' (signed), 'U' (unsigned) or 'F' (float).
struct ExtraField {
  std::string name;
  char type = 'F';
  int size = 4;   // bytes per element
  int count = 1;  // elements per point
  std::vector<std::uint8_t> data;  // size * count bytes per point, point after point
};

// An organised (height > 1, row-major, width × height) or unorganised (height = 1)
// cloud. Organised clouds keep points without a reading as NaN coordinates. Optional
// channels are empty when absent, else hold one entry per point.
struct PointCloud {
  std::uint32_t width = 0;
  std::uint32_t height = 1;
  std::vector<Eigen::Vector3f> xyz;
  std::vector<std::uint32_t> rgba;          // 0xAARRGGBB, PCL's packing of rgb/rgba
  std::vector<float> intensity;
  std::vector<Eigen::Vector3f> normals;     // normal_x, normal_y, normal_z
  std::vector<float> curvature;
  std::vector<std::uint32_t> label;
  std::vector<ExtraField> extra;
  // PCD VIEWPOINT: translation tx ty tz, then quaternion qw qx qy qz.
  std::array<double, 7> viewpoint = {0, 0, 0, 1, 0, 0, 0};

  std::size_t size() const { return xyz.size(); }
  bool organized() const { return height > 1; }
  bool has_rgb() const { return !rgba.empty(); }
  std::size_t CountFinite() const;
};

enum class CloudFormat { kPcd, kPly, kDepthFolder };
enum class Encoding { kAscii, kBinary, kBinaryCompressed, kBinaryBigEndian };

// What a file held besides the points: its format, encoding and field names.
struct CloudFileInfo {
  CloudFormat format = CloudFormat::kPcd;
  Encoding encoding = Encoding::kAscii;
  std::vector<std::string> fields;
};

std::string ToString(CloudFormat format);
std::string ToString(Encoding encoding);  // "ascii", "binary", "binary_compressed", ...
// Parses "ascii", "binary", "binary_compressed" (and "binary_big_endian", PLY only);
// throws tangled::Error otherwise.
Encoding ParseEncoding(std::string_view text);

// Limits that protect against files whose headers claim absurd sizes: refused before
// any allocation.
struct ReadLimits {
  std::uint64_t max_points = 100'000'000;
};

// Parse from bytes already in memory; `name` is used in error messages. All throw
// tangled::Error with a one-line message naming `name` and the problem.
PointCloud ParsePcd(std::string_view bytes, const std::string& name, CloudFileInfo* info = nullptr,
                    const ReadLimits& limits = {});
PointCloud ParsePly(std::string_view bytes, const std::string& name, CloudFileInfo* info = nullptr,
                    const ReadLimits& limits = {});

// Read a .pcd, a .ply, or a folder with depth.png + camera.json (+ rgb.png), chosen by
// the extension (or by being a folder).
PointCloud ReadCloud(const std::filesystem::path& path, CloudFileInfo* info = nullptr,
                     const ReadLimits& limits = {});
PointCloud ReadPcd(const std::filesystem::path& path, CloudFileInfo* info = nullptr,
                   const ReadLimits& limits = {});
PointCloud ReadPly(const std::filesystem::path& path, CloudFileInfo* info = nullptr,
                   const ReadLimits& limits = {});

// Writers go through a temporary file and a rename (tangled/core/atomic_file.h).
// PCD encodings: kAscii, kBinary, kBinaryCompressed. PLY: kAscii, kBinary (little
// endian), kBinaryBigEndian.
void WritePcd(const std::filesystem::path& path, const PointCloud& cloud, Encoding encoding);
void WritePly(const std::filesystem::path& path, const PointCloud& cloud, Encoding encoding);
// Chooses the writer by extension (.pcd or .ply); throws tangled::Error for another.
void WriteCloud(const std::filesystem::path& path, const PointCloud& cloud, Encoding encoding);

// The bytes WritePcd / WritePly would write. Throw tangled::Error when the encoding
// does not exist for the format (PCD has no big endian, PLY no binary_compressed), when
// a channel's size is not the point count, width × height is not the point count, or an
// extra field is malformed (or, for PLY, holds 64-bit integers).
std::string FormatPcd(const PointCloud& cloud, Encoding encoding);
std::string FormatPly(const PointCloud& cloud, Encoding encoding);

// Which format a path names: a folder is a depth folder, else .pcd / .ply by extension
// (any case). Throws tangled::Error for another extension.
CloudFormat FormatOfPath(const std::filesystem::path& path);

}  // namespace tangled::io
