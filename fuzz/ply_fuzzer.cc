// ParsePly on arbitrary bytes: a cloud or tangled::Error, never a crash, hang or
// unbounded allocation. A parsed cloud must survive the binary PLY writers unchanged.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "tangled/core/error.h"
#include "tangled/io/point_cloud.h"

namespace {
void Require(bool condition) {
  if (!condition) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  tangled::io::ReadLimits limits;
  limits.max_points = 1'000'000;
  tangled::io::PointCloud cloud;
  try {
    cloud = tangled::io::ParsePly(bytes, "fuzz.ply", nullptr, limits);
  } catch (const tangled::Error&) {
    return 0;
  }
  Require(cloud.size() == std::uint64_t{cloud.width} * cloud.height);
  for (auto encoding : {tangled::io::Encoding::kBinary, tangled::io::Encoding::kBinaryBigEndian}) {
    std::string written;
    try {
      written = tangled::io::FormatPly(cloud, encoding);
    } catch (const tangled::Error&) {
      return 0;  // e.g. an extra field of 64-bit integers, which PLY cannot store
    }
    const auto again = tangled::io::ParsePly(written, "written.ply", nullptr, limits);
    Require(again.width == cloud.width && again.height == cloud.height);
    Require(cloud.size() == 0 ||
            std::memcmp(again.xyz.data(), cloud.xyz.data(), cloud.size() * sizeof(cloud.xyz[0])) == 0);
    Require(again.rgba == cloud.rgba && again.label == cloud.label);
  }
  return 0;
}
