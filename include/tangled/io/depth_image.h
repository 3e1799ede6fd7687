// Depth images as RGB-D cameras and ROS tools save them: a 16-bit PNG of depth in
// millimetres (0 = no reading), an optional 8-bit RGB PNG registered to it, and the
// pinhole intrinsics in camera.json. Camera frame: OpenCV (x right, y down, z forward).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string_view>
#include <vector>

#include "tangled/io/point_cloud.h"

namespace tangled::io {

// camera.json: {"fx":..,"fy":..,"cx":..,"cy":..,"width":..,"height":..,
//               "depth_scale_m": 0.001 (optional: meters per depth unit)}
struct CameraIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels
  int width = 0, height = 0;              // pixels
  double depth_scale_m = 0.001;           // meters per unit of the depth PNG
};

struct DepthImage {
  int width = 0, height = 0;
  std::vector<std::uint16_t> depth;  // row-major, 0 = no reading
};

struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, 3 bytes per pixel
};

// Parses camera.json text; `name` is used in messages. Throws tangled::Error naming the
// key when the text is not a JSON object, a key is missing or not a number, fx, fy or
// depth_scale_m is not > 0, or width/height is not an integer in 1..65535.
CameraIntrinsics ParseCameraJson(std::string_view text, const std::string& name);
CameraIntrinsics ReadCameraJson(const std::filesystem::path& path);
void WriteCameraJson(const std::filesystem::path& path, const CameraIntrinsics& camera);

// PNG files. Throw tangled::Error naming the file when it is missing, not a PNG, corrupt
// or truncated, larger than 16384 pixels a side, or (depth) not 16-bit grayscale. RGB
// reading accepts any 8/16-bit colour, grey or palette PNG and drops alpha. Writers go
// through a temporary file and a rename.
DepthImage ReadDepthPng(const std::filesystem::path& path);
void WriteDepthPng(const std::filesystem::path& path, const DepthImage& image);
RgbImage ReadRgbPng(const std::filesystem::path& path);
void WriteRgbPng(const std::filesystem::path& path, const RgbImage& image);

// The organised cloud (camera frame, meters) of a depth image, coloured by `rgb` when
// given (same size as the depth). Throws tangled::Error when sizes disagree.
PointCloud CloudFromDepth(const DepthImage& depth, const CameraIntrinsics& camera,
                          const RgbImage* rgb = nullptr);

// Reads FOLDER/depth.png, FOLDER/camera.json and, if present, FOLDER/rgb.png. Throws
// tangled::Error naming the file when one is missing or bad, or the sizes disagree.
PointCloud ReadDepthFolder(const std::filesystem::path& folder);

}  // namespace tangled::io
