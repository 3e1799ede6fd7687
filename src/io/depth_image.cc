// Depth and colour PNGs through libpng's classic interface (the simplified png_image
// interface would apply gamma to 16-bit data, changing the millimetres), camera.json
// through nlohmann::json, and the pinhole back-projection of a depth image.
#include "tangled/io/depth_image.h"

#include <png.h>

#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>

#include "tangled/core/atomic_file.h"
#include "tangled/core/error.h"

namespace tangled::io {
namespace {

// Larger images than this per side are refused before decoding (a Kinect is 640 × 480).
constexpr png_uint_32 kMaxPngSide = 16384;
constexpr int kMaxCameraSide = 65535;
constexpr std::size_t kMaxCameraJsonBytes = 1 << 20;

enum class PngKind { kDepth16, kRgb8 };

// Everything libpng's error path may touch lives here, not in locals of the function
// that calls setjmp (whose values would be indeterminate after the longjmp).
struct PngState {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  std::size_t pos = 0;
  std::string* out = nullptr;  // writing
  char message[256] = {};
  char warning[256] = {};  // libpng explains some errors in a warning just before
  png_uint_32 width = 0, height = 0;
  int bit_depth = 0, color_type = 0;
  std::vector<std::uint8_t> pixels;
  std::vector<png_bytep> rows;
  std::string problem;  // a refusal of tangled's own (wrong kind of image)
};

void OnPngError(png_structp png, png_const_charp message) {
  auto* state = static_cast<PngState*>(png_get_error_ptr(png));
  std::snprintf(state->message, sizeof(state->message), "%s", message);
  png_longjmp(png, 1);
}

void OnPngWarning(png_structp png, png_const_charp message) {
  auto* state = static_cast<PngState*>(png_get_error_ptr(png));
  std::snprintf(state->warning, sizeof(state->warning), "%s", message);
}

void ReadFromMemory(png_structp png, png_bytep out, png_size_t length) {
  auto* state = static_cast<PngState*>(png_get_io_ptr(png));
  if (length > state->size - state->pos) png_error(png, "the data is truncated");
  std::memcpy(out, state->data + state->pos, length);
  state->pos += length;
}

void WriteToString(png_structp png, png_bytep data, png_size_t length) {
  auto* state = static_cast<PngState*>(png_get_io_ptr(png));
  state->out->append(reinterpret_cast<const char*>(data), length);
}

void FlushNothing(png_structp) {}

std::string ColorTypeName(int color_type) {
  switch (color_type) {
    case PNG_COLOR_TYPE_GRAY: return "grayscale";
    case PNG_COLOR_TYPE_GRAY_ALPHA: return "grayscale+alpha";
    case PNG_COLOR_TYPE_PALETTE: return "palette";
    case PNG_COLOR_TYPE_RGB: return "RGB";
    case PNG_COLOR_TYPE_RGB_ALPHA: return "RGBA";
    default: return "unknown colour type";
  }
}

// Decodes into state->pixels (2 bytes per pixel in host order for depth, 3 for RGB).
// Returns false with state->message or state->problem set.
bool DecodePng(PngState* state, PngKind kind) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, state, OnPngError, OnPngWarning);
  if (png == nullptr) {
    std::snprintf(state->message, sizeof(state->message), "out of memory");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_set_read_fn(png, state, ReadFromMemory);
  png_set_user_limits(png, kMaxPngSide, kMaxPngSide);
  png_read_info(png, info);
  int interlace = 0;
  png_get_IHDR(png, info, &state->width, &state->height, &state->bit_depth, &state->color_type, &interlace,
               nullptr, nullptr);
  if (kind == PngKind::kDepth16) {
    if (state->color_type != PNG_COLOR_TYPE_GRAY || state->bit_depth != 16) {
      state->problem = "a depth PNG must be 16-bit grayscale (millimetres); this one is " +
                       std::to_string(state->bit_depth) + "-bit " + ColorTypeName(state->color_type);
      png_destroy_read_struct(&png, &info, nullptr);
      return false;
    }
    png_set_swap(png);  // PNG stores 16-bit samples big endian; the host is little endian
  } else {
    if (state->bit_depth == 16) png_set_strip_16(png);
    if (state->color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
    if ((state->color_type & PNG_COLOR_MASK_COLOR) == 0) {
      if (state->bit_depth < 8) png_set_expand_gray_1_2_4_to_8(png);
      png_set_gray_to_rgb(png);
    }
    if (state->color_type & PNG_COLOR_MASK_ALPHA) png_set_strip_alpha(png);
  }
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  const std::size_t channels_bytes = kind == PngKind::kDepth16 ? 2 : 3;
  const std::size_t row_bytes = png_get_rowbytes(png, info);
  if (row_bytes != state->width * channels_bytes) {
    state->problem = "unsupported PNG layout (" + ColorTypeName(state->color_type) + ")";
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  state->pixels.resize(row_bytes * state->height);
  state->rows.resize(state->height);
  for (png_uint_32 y = 0; y < state->height; ++y) state->rows[y] = state->pixels.data() + y * row_bytes;
  png_read_image(png, state->rows.data());
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

void ThrowPngFailure(const std::filesystem::path& path, const PngState& state) {
  if (!state.problem.empty()) throw Error(path.string() + ": " + state.problem);
  std::string detail = state.message;
  if (state.warning[0] != '\0') detail += std::string(" (") + state.warning + ")";
  throw Error(path.string() + ": not a valid PNG: " + detail);
}

PngState DecodePngFile(const std::filesystem::path& path, PngKind kind) {
  const std::string bytes = ReadFile(path);
  PngState state;
  if (bytes.empty()) throw Error(path.string() + ": file is empty");
  if (bytes.size() < 8 || png_sig_cmp(reinterpret_cast<png_const_bytep>(bytes.data()), 0, 8) != 0) {
    throw Error(path.string() + ": not a PNG file");
  }
  state.data = reinterpret_cast<const std::uint8_t*>(bytes.data());
  state.size = bytes.size();
  if (!DecodePng(&state, kind)) ThrowPngFailure(path, state);
  if (state.width == 0 || state.height == 0) throw Error(path.string() + ": image is empty (zero-sized)");
  return state;
}

// Encodes `rows` (each row_bytes long) as a PNG.
std::string EncodePng(const std::filesystem::path& path, int width, int height, int bit_depth, int color_type,
                      const std::uint8_t* pixels, std::size_t row_bytes) {
  std::string out;
  PngState state;
  state.out = &out;
  state.rows.resize(static_cast<std::size_t>(height));
  for (int y = 0; y < height; ++y) state.rows[y] = const_cast<std::uint8_t*>(pixels) + y * row_bytes;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &state, OnPngError, OnPngWarning);
  if (png == nullptr) throw Error(path.string() + ": cannot create PNG writer");
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw Error(path.string() + ": PNG encoding failed: " + std::string(state.message));
  }
  png_set_write_fn(png, &state, WriteToString, FlushNothing);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), bit_depth, color_type,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if (bit_depth == 16) png_set_swap(png);
  png_write_image(png, state.rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out;
}

void CheckImageSize(const std::filesystem::path& path, int width, int height, std::size_t values, int per_pixel) {
  if (width <= 0 || height <= 0 || width > static_cast<int>(kMaxPngSide) || height > static_cast<int>(kMaxPngSide)) {
    throw Error(path.string() + ": image size " + std::to_string(width) + " × " + std::to_string(height) +
                " is not between 1 and " + std::to_string(kMaxPngSide));
  }
  if (values != static_cast<std::size_t>(width) * height * per_pixel) {
    throw Error(path.string() + ": image has " + std::to_string(values) + " values for " + std::to_string(width) +
                " × " + std::to_string(height) + " pixels");
  }
}

}  // namespace

CameraIntrinsics ParseCameraJson(std::string_view text, const std::string& name) {
  const nlohmann::json j = nlohmann::json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) throw Error(name + ": not valid JSON");
  if (!j.is_object()) throw Error(name + ": expected a JSON object with fx, fy, cx, cy, width, height");
  auto number = [&](const char* key, bool required, double fallback) {
    const auto it = j.find(key);
    if (it == j.end()) {
      if (required) throw Error(name + ": missing \"" + key + "\"");
      return fallback;
    }
    if (!it->is_number()) throw Error(name + ": \"" + key + "\" must be a number");
    const double v = it->get<double>();
    if (!std::isfinite(v)) throw Error(name + ": \"" + key + "\" is not finite");
    return v;
  };
  auto side = [&](const char* key) {
    const double v = number(key, true, 0);
    if (v != std::floor(v) || v < 1 || v > kMaxCameraSide) {
      throw Error(name + ": \"" + key + "\" = " + nlohmann::json(v).dump() + "; must be an integer from 1 to " +
                  std::to_string(kMaxCameraSide));
    }
    return static_cast<int>(v);
  };
  CameraIntrinsics camera;
  camera.fx = number("fx", true, 0);
  camera.fy = number("fy", true, 0);
  camera.cx = number("cx", true, 0);
  camera.cy = number("cy", true, 0);
  camera.width = side("width");
  camera.height = side("height");
  camera.depth_scale_m = number("depth_scale_m", false, camera.depth_scale_m);
  if (camera.fx <= 0) throw Error(name + ": \"fx\" = " + nlohmann::json(camera.fx).dump() + "; must be > 0 (pixels)");
  if (camera.fy <= 0) throw Error(name + ": \"fy\" = " + nlohmann::json(camera.fy).dump() + "; must be > 0 (pixels)");
  if (camera.depth_scale_m <= 0) {
    throw Error(name + ": \"depth_scale_m\" = " + nlohmann::json(camera.depth_scale_m).dump() +
                "; must be > 0 (meters per depth unit)");
  }
  return camera;
}

CameraIntrinsics ReadCameraJson(const std::filesystem::path& path) {
  return ParseCameraJson(ReadFile(path, kMaxCameraJsonBytes), path.string());
}

void WriteCameraJson(const std::filesystem::path& path, const CameraIntrinsics& camera) {
  const nlohmann::json j = {{"fx", camera.fx},       {"fy", camera.fy},         {"cx", camera.cx},
                            {"cy", camera.cy},       {"width", camera.width},   {"height", camera.height},
                            {"depth_scale_m", camera.depth_scale_m}};
  WriteFileAtomically(path, j.dump(2) + "\n");
}

DepthImage ReadDepthPng(const std::filesystem::path& path) {
  PngState state = DecodePngFile(path, PngKind::kDepth16);
  DepthImage image;
  image.width = static_cast<int>(state.width);
  image.height = static_cast<int>(state.height);
  image.depth.resize(static_cast<std::size_t>(image.width) * image.height);
  std::memcpy(image.depth.data(), state.pixels.data(), image.depth.size() * 2);
  return image;
}

void WriteDepthPng(const std::filesystem::path& path, const DepthImage& image) {
  CheckImageSize(path, image.width, image.height, image.depth.size(), 1);
  WriteFileAtomically(path, EncodePng(path, image.width, image.height, 16, PNG_COLOR_TYPE_GRAY,
                                      reinterpret_cast<const std::uint8_t*>(image.depth.data()),
                                      static_cast<std::size_t>(image.width) * 2));
}

RgbImage ReadRgbPng(const std::filesystem::path& path) {
  PngState state = DecodePngFile(path, PngKind::kRgb8);
  RgbImage image;
  image.width = static_cast<int>(state.width);
  image.height = static_cast<int>(state.height);
  image.rgb = std::move(state.pixels);
  return image;
}

void WriteRgbPng(const std::filesystem::path& path, const RgbImage& image) {
  CheckImageSize(path, image.width, image.height, image.rgb.size(), 3);
  WriteFileAtomically(path, EncodePng(path, image.width, image.height, 8, PNG_COLOR_TYPE_RGB, image.rgb.data(),
                                      static_cast<std::size_t>(image.width) * 3));
}

PointCloud CloudFromDepth(const DepthImage& depth, const CameraIntrinsics& camera, const RgbImage* rgb) {
  if (depth.width <= 0 || depth.height <= 0 ||
      depth.depth.size() != static_cast<std::size_t>(depth.width) * depth.height) {
    throw Error("depth image of " + std::to_string(depth.width) + " × " + std::to_string(depth.height) +
                " pixels with " + std::to_string(depth.depth.size()) + " values");
  }
  if (depth.width != camera.width || depth.height != camera.height) {
    throw Error("depth image is " + std::to_string(depth.width) + " × " + std::to_string(depth.height) +
                " but the camera is " + std::to_string(camera.width) + " × " + std::to_string(camera.height));
  }
  if (rgb != nullptr && (rgb->width != depth.width || rgb->height != depth.height ||
                         rgb->rgb.size() != depth.depth.size() * 3)) {
    throw Error("RGB image is " + std::to_string(rgb->width) + " × " + std::to_string(rgb->height) +
                " but the depth image is " + std::to_string(depth.width) + " × " + std::to_string(depth.height));
  }
  if (!(camera.fx > 0) || !(camera.fy > 0) || !(camera.depth_scale_m > 0)) {
    throw Error("camera intrinsics need fx, fy and depth_scale_m > 0");
  }
  PointCloud cloud;
  cloud.width = static_cast<std::uint32_t>(depth.width);
  cloud.height = static_cast<std::uint32_t>(depth.height);
  const std::size_t n = depth.depth.size();
  cloud.xyz.resize(n);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double inv_fx = 1.0 / camera.fx, inv_fy = 1.0 / camera.fy;
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * depth.width + u;
      const std::uint16_t d = depth.depth[i];
      if (d == 0) {
        cloud.xyz[i] = Eigen::Vector3f::Constant(nan);
        continue;
      }
      // Pinhole back-projection, camera frame C (x right, y down, z forward).
      const double z_m = d * camera.depth_scale_m;
      cloud.xyz[i] = Eigen::Vector3f(static_cast<float>((u - camera.cx) * z_m * inv_fx),
                                     static_cast<float>((v - camera.cy) * z_m * inv_fy), static_cast<float>(z_m));
    }
  }
  if (rgb != nullptr) {
    cloud.rgba.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint8_t* c = rgb->rgb.data() + 3 * i;
      cloud.rgba[i] = 0xFF000000u | (std::uint32_t{c[0]} << 16) | (std::uint32_t{c[1]} << 8) | c[2];
    }
  }
  return cloud;
}

PointCloud ReadDepthFolder(const std::filesystem::path& folder) {
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec)) throw Error(folder.string() + ": not a folder");
  const auto depth_path = folder / "depth.png";
  const auto camera_path = folder / "camera.json";
  const auto rgb_path = folder / "rgb.png";
  if (!std::filesystem::exists(depth_path, ec)) {
    throw Error(folder.string() + ": no depth.png in this folder (a depth folder holds depth.png, camera.json, rgb.png)");
  }
  if (!std::filesystem::exists(camera_path, ec)) throw Error(folder.string() + ": no camera.json in this folder");
  const CameraIntrinsics camera = ReadCameraJson(camera_path);
  const DepthImage depth = ReadDepthPng(depth_path);
  if (depth.width != camera.width || depth.height != camera.height) {
    throw Error(depth_path.string() + ": image is " + std::to_string(depth.width) + " × " +
                std::to_string(depth.height) + " but camera.json says " + std::to_string(camera.width) + " × " +
                std::to_string(camera.height));
  }
  if (std::filesystem::exists(rgb_path, ec)) {
    const RgbImage rgb = ReadRgbPng(rgb_path);
    if (rgb.width != depth.width || rgb.height != depth.height) {
      throw Error(rgb_path.string() + ": image is " + std::to_string(rgb.width) + " × " + std::to_string(rgb.height) +
                  " but depth.png is " + std::to_string(depth.width) + " × " + std::to_string(depth.height));
    }
    return CloudFromDepth(depth, camera, &rgb);
  }
  return CloudFromDepth(depth, camera, nullptr);
}

}  // namespace tangled::io
