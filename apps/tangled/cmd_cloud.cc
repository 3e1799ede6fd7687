// cloud-info and cloud-convert: what a point-cloud file holds, and converting between
// PCD, PLY and their encodings (depth folders are read too).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>

#include "commands.h"
#include "tangled/core/error.h"
#include "tangled/io/point_cloud.h"

namespace tangled::cli {
namespace {

struct CloudInfoOptions {
  std::string file;
  bool json = false;
};

struct CloudConvertOptions {
  std::string in, out;
  std::string encoding = "binary";
};

std::string EncodingLabel(const io::CloudFileInfo& info) {
  return info.format == io::CloudFormat::kDepthFolder ? "png16" : io::ToString(info.encoding);
}

int RunCloudInfo(const CloudInfoOptions& options) {
  io::CloudFileInfo info;
  const io::PointCloud cloud = io::ReadCloud(options.file, &info);
  const std::size_t finite = cloud.CountFinite();
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector3f hi = -lo;
  for (const Eigen::Vector3f& p : cloud.xyz) {
    if (!p.allFinite()) continue;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  if (options.json) {
    nlohmann::json j;
    j["file"] = options.file;
    j["format"] = io::ToString(info.format);
    j["encoding"] = EncodingLabel(info);
    j["points"] = cloud.size();
    j["finite"] = finite;
    j["width"] = cloud.width;
    j["height"] = cloud.height;
    j["organized"] = cloud.organized();
    j["fields"] = info.fields;
    if (finite > 0) {
      j["bounds_min"] = {lo.x(), lo.y(), lo.z()};
      j["bounds_max"] = {hi.x(), hi.y(), hi.z()};
    } else {
      j["bounds_min"] = nullptr;
      j["bounds_max"] = nullptr;
    }
    PrintJson(j);
    return 0;
  }
  std::ostringstream text;
  text << "file:     " << options.file << "\n";
  text << "format:   " << io::ToString(info.format) << ", " << EncodingLabel(info) << "\n";
  text << "points:   " << cloud.size() << " (" << finite << " finite)\n";
  text << "size:     " << cloud.width << " x " << cloud.height << (cloud.organized() ? " (organised)" : " (unorganised)")
       << "\n";
  text << "fields:  ";
  for (const std::string& field : info.fields) text << " " << field;
  text << "\n";
  if (finite > 0) {
    char line[256];
    std::snprintf(line, sizeof(line), "bounds:   x [%.4f, %.4f]  y [%.4f, %.4f]  z [%.4f, %.4f] m\n", lo.x(), hi.x(),
                  lo.y(), hi.y(), lo.z(), hi.z());
    text << line;
  } else {
    text << "bounds:   none (no finite points)\n";
  }
  std::cout << text.str();
  return 0;
}

int RunCloudConvert(const CloudConvertOptions& options) {
  const io::Encoding encoding = io::ParseEncoding(options.encoding);
  const io::CloudFormat out_format = io::FormatOfPath(options.out);
  if (out_format == io::CloudFormat::kDepthFolder) {
    throw Error(options.out + ": is a folder; the output must be a .pcd or .ply file");
  }
  if (out_format == io::CloudFormat::kPcd && encoding == io::Encoding::kBinaryBigEndian) {
    throw Error(options.out + ": PCD has no binary_big_endian encoding; use ascii, binary or binary_compressed");
  }
  if (out_format == io::CloudFormat::kPly && encoding == io::Encoding::kBinaryCompressed) {
    throw Error(options.out + ": PLY has no binary_compressed encoding; use ascii, binary or binary_big_endian");
  }
  const io::PointCloud cloud = io::ReadCloud(options.in);
  io::WriteCloud(options.out, cloud, encoding);
  std::cout << "wrote " << options.out << " (" << io::ToString(out_format) << ", " << options.encoding
            << "): " << cloud.size() << " points, " << cloud.width << " x " << cloud.height << "\n";
  return 0;
}

}  // namespace

void AddCloudCommands(CLI::App& app, Action& action) {
  {
    auto options = std::make_shared<CloudInfoOptions>();
    CLI::App* sub = app.add_subcommand(
        "cloud-info", "Describe a point cloud: format, encoding, point and finite counts, width x height, fields, "
                      "bounds (meters). FILE is a .pcd, a .ply, or a folder with depth.png + camera.json [+ rgb.png].");
    sub->add_option("FILE", options->file, "the cloud file or depth folder")->required();
    sub->add_flag("--json", options->json,
                  "print one JSON object: file, format, encoding, points, finite, width, height, organized, fields, "
                  "bounds_min, bounds_max");
    sub->callback([options, &action] { action = [options] { return RunCloudInfo(*options); }; });
  }
  {
    auto options = std::make_shared<CloudConvertOptions>();
    CLI::App* sub = app.add_subcommand(
        "cloud-convert", "Convert a point cloud (.pcd, .ply or depth folder) to .pcd or .ply, chosen by OUT's "
                         "extension. OUT is written atomically (a temporary file renamed into place).");
    sub->add_option("IN", options->in, "the input cloud file or depth folder")->required();
    sub->add_option("OUT", options->out, "the output file, .pcd or .ply")->required();
    sub->add_option("--encoding", options->encoding,
                    "ascii, binary or binary_compressed (PCD only); binary_big_endian (PLY only); default binary")
        ->check(CLI::IsMember({"ascii", "binary", "binary_compressed", "binary_big_endian"}));
    sub->callback([options, &action] { action = [options] { return RunCloudConvert(*options); }; });
  }
}

}  // namespace tangled::cli
