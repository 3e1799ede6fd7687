#include "tangled/io/point_cloud.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "tangled/core/error.h"
#include "tangled/io/depth_image.h"

namespace tangled::io {

std::size_t PointCloud::CountFinite() const {
  std::size_t finite = 0;
  for (const Eigen::Vector3f& p : xyz) finite += std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
  return finite;
}

std::string ToString(CloudFormat format) {
  switch (format) {
    case CloudFormat::kPcd: return "pcd";
    case CloudFormat::kPly: return "ply";
    case CloudFormat::kDepthFolder: return "depth_folder";
  }
  return "unknown";
}

std::string ToString(Encoding encoding) {
  switch (encoding) {
    case Encoding::kAscii: return "ascii";
    case Encoding::kBinary: return "binary";
    case Encoding::kBinaryCompressed: return "binary_compressed";
    case Encoding::kBinaryBigEndian: return "binary_big_endian";
  }
  return "unknown";
}

Encoding ParseEncoding(std::string_view text) {
  if (text == "ascii") return Encoding::kAscii;
  if (text == "binary") return Encoding::kBinary;
  if (text == "binary_compressed") return Encoding::kBinaryCompressed;
  if (text == "binary_big_endian") return Encoding::kBinaryBigEndian;
  throw Error("unknown encoding '" + std::string(text) +
              "'; expected ascii, binary, binary_compressed or binary_big_endian");
}

CloudFormat FormatOfPath(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return CloudFormat::kDepthFolder;
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (extension == ".pcd") return CloudFormat::kPcd;
  if (extension == ".ply") return CloudFormat::kPly;
  throw Error(path.string() + ": unknown extension '" + path.extension().string() +
              "'; expected .pcd, .ply or a folder with depth.png and camera.json");
}

PointCloud ReadCloud(const std::filesystem::path& path, CloudFileInfo* info, const ReadLimits& limits) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(path.string() + ": no such file or folder");
  switch (FormatOfPath(path)) {
    case CloudFormat::kPcd: return ReadPcd(path, info, limits);
    case CloudFormat::kPly: return ReadPly(path, info, limits);
    case CloudFormat::kDepthFolder: {
      PointCloud cloud = ReadDepthFolder(path);
      if (info != nullptr) {
        info->format = CloudFormat::kDepthFolder;
        info->encoding = Encoding::kBinary;
        info->fields = {"x", "y", "z"};
        if (cloud.has_rgb()) info->fields.push_back("rgb");
      }
      return cloud;
    }
  }
  throw Error(path.string() + ": unknown format");
}

void WriteCloud(const std::filesystem::path& path, const PointCloud& cloud, Encoding encoding) {
  const CloudFormat format = FormatOfPath(path);
  if (format == CloudFormat::kPcd) return WritePcd(path, cloud, encoding);
  if (format == CloudFormat::kPly) return WritePly(path, cloud, encoding);
  throw Error(path.string() + ": is a folder; write a .pcd or .ply file");
}

}  // namespace tangled::io
