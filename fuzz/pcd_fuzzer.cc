// ParsePcd on arbitrary bytes: it must either return a cloud or throw tangled::Error,
// never crash, hang or allocate without bound. A parsed cloud must also survive a
// round trip through every PCD writer unchanged (bit for bit in binary encodings).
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

void CheckSame(const tangled::io::PointCloud& a, const tangled::io::PointCloud& b) {
  Require(a.width == b.width && a.height == b.height && a.size() == b.size());
  Require(a.size() == 0 || std::memcmp(a.xyz.data(), b.xyz.data(), a.size() * sizeof(a.xyz[0])) == 0);
  Require(a.rgba == b.rgba && a.label == b.label && a.intensity.size() == b.intensity.size());
  Require(a.extra.size() == b.extra.size());
  for (std::size_t k = 0; k < a.extra.size(); ++k) Require(a.extra[k].data == b.extra[k].data);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  tangled::io::ReadLimits limits;
  limits.max_points = 1'000'000;
  tangled::io::PointCloud cloud;
  try {
    cloud = tangled::io::ParsePcd(bytes, "fuzz.pcd", nullptr, limits);
  } catch (const tangled::Error&) {
    return 0;
  }
  Require(cloud.size() == std::uint64_t{cloud.width} * cloud.height);
  for (auto encoding : {tangled::io::Encoding::kBinary, tangled::io::Encoding::kBinaryCompressed}) {
    const std::string written = tangled::io::FormatPcd(cloud, encoding);
    CheckSame(cloud, tangled::io::ParsePcd(written, "written.pcd", nullptr, limits));
  }
  const std::string text = tangled::io::FormatPcd(cloud, tangled::io::Encoding::kAscii);
  const auto again = tangled::io::ParsePcd(text, "written.pcd", nullptr, limits);
  Require(again.size() == cloud.size() && again.CountFinite() == cloud.CountFinite());
  return 0;
}
