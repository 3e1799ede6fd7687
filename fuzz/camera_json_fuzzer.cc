// ParseCameraJson on arbitrary bytes: intrinsics that pass its checks, or
// tangled::Error; never a crash, a hang or another exception.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "tangled/core/error.h"
#include "tangled/io/depth_image.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto camera = tangled::io::ParseCameraJson(text, "fuzz/camera.json");
    if (!(camera.fx > 0 && camera.fy > 0 && camera.depth_scale_m > 0 && std::isfinite(camera.cx) &&
          std::isfinite(camera.cy) && camera.width >= 1 && camera.height >= 1)) {
      std::abort();
    }
  } catch (const tangled::Error&) {
  }
  return 0;
}
