// PLY 1.0 (Stanford polygon format): a text header of elements and their properties,
// then the elements' instances in order, as text or binary (little or big endian).
// tangled reads the `vertex` element as points, PCL's `camera` element for the
// viewpoint and the organised width × height (PCL's viewportx/viewporty), and skips
// every other element (faces with list properties, ...).
#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <limits>

#include "mapped_file.h"
#include "record_codec.h"
#include "tangled/core/atomic_file.h"
#include "tangled/core/error.h"
#include "tangled/io/point_cloud.h"
#include "text_util.h"

namespace tangled::io {
namespace {

using internal::FieldLayout;
using internal::RecordLayout;
using internal::Scalar;

struct PlyProperty {
  std::string name;
  Scalar scalar = Scalar::kF32;  // the item type for lists
  bool is_list = false;
  Scalar count_scalar = Scalar::kU8;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
  bool has_list() const {
    for (const auto& p : properties) {
      if (p.is_list) return true;
    }
    return false;
  }
};

std::optional<Scalar> PlyScalar(std::string_view type) {
  if (type == "char" || type == "int8") return Scalar::kI8;
  if (type == "uchar" || type == "uint8") return Scalar::kU8;
  if (type == "short" || type == "int16") return Scalar::kI16;
  if (type == "ushort" || type == "uint16") return Scalar::kU16;
  if (type == "int" || type == "int32") return Scalar::kI32;
  if (type == "uint" || type == "uint32") return Scalar::kU32;
  if (type == "float" || type == "float32") return Scalar::kF32;
  if (type == "double" || type == "float64") return Scalar::kF64;
  return std::nullopt;
}

const char* PlyTypeName(Scalar scalar) {
  switch (scalar) {
    case Scalar::kI8: return "char";
    case Scalar::kU8: return "uchar";
    case Scalar::kI16: return "short";
    case Scalar::kU16: return "ushort";
    case Scalar::kI32: return "int";
    case Scalar::kU32: return "uint";
    case Scalar::kF32: return "float";
    case Scalar::kF64: return "double";
    default: return nullptr;  // PLY has no 64-bit integers
  }
}

struct PlyHeader {
  Encoding encoding = Encoding::kAscii;
  std::vector<PlyElement> elements;
  std::size_t data_offset = 0;
};

PlyHeader ParseHeader(std::string_view bytes, const std::string& name) {
  if (bytes.empty()) throw Error(name + ": file is empty");
  PlyHeader header;
  std::size_t pos = 0;
  std::string_view line;
  internal::NextLine(bytes, pos, line);
  if (line != "ply") throw Error(name + ": not a PLY file (the first line is not 'ply')");
  std::size_t line_number = 1;
  bool seen_format = false, seen_end = false;
  auto fail = [&](const std::string& problem) {
    return Error(name + ": header line " + std::to_string(line_number) + ": " + problem);
  };
  while (internal::NextLine(bytes, pos, line)) {
    ++line_number;
    const auto words = internal::Words(line);
    if (words.empty()) continue;
    const std::string_view key = words[0];
    if (key == "comment" || key == "obj_info") continue;
    if (key == "end_header") {
      seen_end = true;
      break;
    }
    if (key == "format") {
      if (seen_format) throw fail("a second format line");
      seen_format = true;
      if (words.size() != 3) throw fail("format needs an encoding and a version");
      if (words[1] == "ascii") header.encoding = Encoding::kAscii;
      else if (words[1] == "binary_little_endian") header.encoding = Encoding::kBinary;
      else if (words[1] == "binary_big_endian") header.encoding = Encoding::kBinaryBigEndian;
      else throw fail("unknown format '" + internal::Printable(words[1]) +
                      "'; expected ascii, binary_little_endian or binary_big_endian");
      if (words[2] != "1.0" && words[2] != "1") {
        throw fail("PLY version '" + internal::Printable(words[2]) + "'; only 1.0 is known");
      }
    } else if (key == "element") {
      PlyElement element;
      if (words.size() != 3 || !internal::ParseWhole(words[2], element.count)) {
        throw fail("element needs a name and a non-negative count");
      }
      element.name = std::string(words[1]);
      header.elements.push_back(std::move(element));
    } else if (key == "property") {
      if (header.elements.empty()) throw fail("property before any element");
      PlyProperty property;
      if (words.size() == 5 && words[1] == "list") {
        const auto count = PlyScalar(words[2]);
        const auto item = PlyScalar(words[3]);
        if (!count || !item || internal::PcdType(*count) == 'F') {
          throw fail("list property '" + internal::Printable(words[4]) + "' has unknown or non-integer types");
        }
        property.is_list = true;
        property.count_scalar = *count;
        property.scalar = *item;
        property.name = std::string(words[4]);
      } else if (words.size() == 3) {
        const auto scalar = PlyScalar(words[1]);
        if (!scalar) throw fail("property '" + internal::Printable(words[2]) + "' has unknown type '" +
                                internal::Printable(words[1]) + "'");
        property.scalar = *scalar;
        property.name = std::string(words[2]);
      } else {
        throw fail("malformed property line");
      }
      if (!internal::IsValidFieldName(property.name)) {
        throw fail("property name '" + internal::Printable(property.name) + "' has control characters");
      }
      header.elements.back().properties.push_back(std::move(property));
    } else {
      throw fail("unknown header keyword '" + internal::Printable(key) + "'");
    }
  }
  if (!seen_end) throw Error(name + ": no end_header line (a truncated header)");
  if (!seen_format) throw Error(name + ": header has no format line");
  header.data_offset = pos;
  return header;
}

// Reads one value of `scalar` at p as a double.
double LoadAsDouble(const std::uint8_t* p, Scalar scalar, bool big_endian) {
  std::uint8_t buffer[8];
  const int size = internal::SizeOf(scalar);
  std::memcpy(buffer, p, size);
  if (big_endian) std::reverse(buffer, buffer + size);
  auto get = [&](auto tag) {
    decltype(tag) v;
    std::memcpy(&v, buffer, sizeof(v));
    return static_cast<double>(v);
  };
  switch (scalar) {
    case Scalar::kI8: return get(std::int8_t{});
    case Scalar::kU8: return get(std::uint8_t{});
    case Scalar::kI16: return get(std::int16_t{});
    case Scalar::kU16: return get(std::uint16_t{});
    case Scalar::kI32: return get(std::int32_t{});
    case Scalar::kU32: return get(std::uint32_t{});
    case Scalar::kI64: return get(std::int64_t{});
    case Scalar::kU64: return get(std::uint64_t{});
    case Scalar::kF32: return get(float{});
    case Scalar::kF64: return get(double{});
  }
  return 0;
}

// PCL's camera element: the sensor origin, its axes (rows of the rotation), and the
// organised viewport size.
struct PlyCamera {
  bool present = false;
  std::array<double, 12> pose = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  double viewport_x = -1, viewport_y = -1;
};

void TakeCameraValue(PlyCamera& camera, const std::string& property, double v) {
  static const char* const kPose[12] = {"view_px", "view_py", "view_pz", "x_axisx", "x_axisy", "x_axisz",
                                        "y_axisx", "y_axisy", "y_axisz", "z_axisx", "z_axisy", "z_axisz"};
  for (int k = 0; k < 12; ++k) {
    if (property == kPose[k]) camera.pose[k] = v;
  }
  if (property == "viewportx") camera.viewport_x = v;
  if (property == "viewporty") camera.viewport_y = v;
}

// A cursor over the ASCII body: whitespace-separated tokens.
struct TextCursor {
  const char* p;
  const char* end;
  const char* Next() {
    while (p < end && internal::IsSpace(*p)) ++p;
    return p < end ? p : nullptr;
  }
  void SkipToken() {
    while (p < end && !internal::IsSpace(*p)) ++p;
  }
};

void CheckSeparated(const char* q, const char* end, const std::string& name, const std::string& element,
                    const std::string& property) {
  if (q == nullptr || (q < end && !internal::IsSpace(*q))) {
    throw Error(name + ": element '" + internal::Printable(element) + "' property '" + internal::Printable(property) +
                "': not a valid number");
  }
}

}  // namespace

PointCloud ParsePly(std::string_view bytes, const std::string& name, CloudFileInfo* info, const ReadLimits& limits) {
  const PlyHeader header = ParseHeader(bytes, name);
  const PlyElement* vertex = nullptr;
  for (const auto& element : header.elements) {
    if (element.name == "vertex") {
      if (vertex != nullptr) throw Error(name + ": two vertex elements");
      vertex = &element;
    }
  }
  if (vertex == nullptr) throw Error(name + ": no vertex element");
  if (vertex->count > limits.max_points) {
    throw Error(name + ": header claims " + std::to_string(vertex->count) + " vertices; the limit is " +
                std::to_string(limits.max_points) + " (ReadLimits::max_points)");
  }
  RecordLayout layout;
  for (const auto& property : vertex->properties) {
    if (property.is_list) {
      throw Error(name + ": vertex property '" + internal::Printable(property.name) +
                  "' is a list; tangled reads only single-valued vertex properties");
    }
    internal::AddField(layout, property.name, property.scalar, 1);
  }
  internal::AssignSlots(layout, internal::Dialect::kPly, name);
  const std::size_t n = vertex->count;

  PointCloud cloud;
  PlyCamera camera;
  const bool big_endian = header.encoding == Encoding::kBinaryBigEndian;
  if (header.encoding != Encoding::kAscii) {
    const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
    std::size_t pos = header.data_offset;
    const std::size_t size = bytes.size();
    auto truncated = [&](const PlyElement& element) {
      return Error(name + ": data is truncated in element '" + internal::Printable(element.name) + "' (" +
                   std::to_string(element.count) + " claimed)");
    };
    for (const auto& element : header.elements) {
      if (element.properties.empty() || element.count == 0) continue;
      if (!element.has_list()) {
        std::size_t row = 0;
        for (const auto& property : element.properties) row += internal::SizeOf(property.scalar);
        if (element.count > (size - pos) / row) throw truncated(element);
        if (&element == vertex) {
          internal::DecodeRecords(data + pos, n, layout, false, big_endian, cloud);
        } else if (element.name == "camera") {
          camera.present = true;
          std::size_t offset = pos;
          for (const auto& property : element.properties) {
            TakeCameraValue(camera, property.name, LoadAsDouble(data + offset, property.scalar, big_endian));
            offset += internal::SizeOf(property.scalar);
          }
        }
        pos += element.count * row;
        continue;
      }
      // Elements with lists (faces): walk them, every instance takes at least a byte.
      for (std::uint64_t i = 0; i < element.count; ++i) {
        for (const auto& property : element.properties) {
          const std::size_t item = internal::SizeOf(property.is_list ? property.count_scalar : property.scalar);
          if (size - pos < item) throw truncated(element);
          if (property.is_list) {
            const double count = LoadAsDouble(data + pos, property.count_scalar, big_endian);
            pos += item;
            const std::size_t item_size = internal::SizeOf(property.scalar);
            if (count < 0 || count > static_cast<double>((size - pos) / item_size)) throw truncated(element);
            pos += static_cast<std::size_t>(count) * item_size;
          } else {
            pos += item;
          }
        }
      }
    }
  } else {
    TextCursor cursor{bytes.data() + header.data_offset, bytes.data() + bytes.size()};
    const std::size_t available = bytes.size() - header.data_offset;
    auto truncated = [&](const PlyElement& element) {
      return Error(name + ": data is truncated in element '" + internal::Printable(element.name) + "' (" +
                   std::to_string(element.count) + " claimed)");
    };
    for (const auto& element : header.elements) {
      if (element.properties.empty() || element.count == 0) continue;
      // Every value takes at least one character and a separator.
      if (element.count > (available + 1) / (2 * element.properties.size())) throw truncated(element);
      if (&element == vertex) {
        std::vector<std::uint8_t> records(n * layout.record_size);
        for (std::size_t i = 0; i < n; ++i) {
          std::uint8_t* record = records.data() + i * layout.record_size;
          for (const FieldLayout& f : layout.fields) {
            const char* p = cursor.Next();
            if (p == nullptr) throw truncated(element);
            const char* q = internal::ParseScalar(p, cursor.end, f.scalar, record + f.offset);
            CheckSeparated(q, cursor.end, name, element.name, f.name);
            cursor.p = q;
          }
        }
        internal::DecodeRecords(records.data(), n, layout, false, false, cloud);
        continue;
      }
      const bool is_camera = element.name == "camera";
      for (std::uint64_t i = 0; i < element.count; ++i) {
        for (const auto& property : element.properties) {
          const char* p = cursor.Next();
          if (p == nullptr) throw truncated(element);
          if (property.is_list) {
            std::uint64_t count = 0;
            const auto [q, ec] = std::from_chars(p, cursor.end, count);
            CheckSeparated(ec == std::errc() ? q : nullptr, cursor.end, name, element.name, property.name);
            cursor.p = q;
            for (std::uint64_t k = 0; k < count; ++k) {
              if (cursor.Next() == nullptr) throw truncated(element);
              cursor.SkipToken();
            }
          } else if (is_camera && i == 0) {
            std::uint8_t value[8];
            const char* q = internal::ParseScalar(p, cursor.end, property.scalar, value);
            CheckSeparated(q, cursor.end, name, element.name, property.name);
            cursor.p = q;
            camera.present = true;
            TakeCameraValue(camera, property.name, LoadAsDouble(value, property.scalar, false));
          } else {
            cursor.SkipToken();
          }
        }
      }
    }
  }

  cloud.width = static_cast<std::uint32_t>(n);
  cloud.height = 1;
  if (camera.present) {
    const double w = camera.viewport_x, h = camera.viewport_y;
    if (w >= 1 && h > 1 && w <= 4294967295.0 && h <= 4294967295.0 && w == std::floor(w) && h == std::floor(h) &&
        static_cast<std::uint64_t>(w) * static_cast<std::uint64_t>(h) == n) {
      cloud.width = static_cast<std::uint32_t>(w);
      cloud.height = static_cast<std::uint32_t>(h);
    }
    bool finite = true;
    for (double v : camera.pose) finite &= std::isfinite(v);
    if (finite) {
      Eigen::Matrix3d rotation;
      rotation << camera.pose[3], camera.pose[4], camera.pose[5], camera.pose[6], camera.pose[7], camera.pose[8],
          camera.pose[9], camera.pose[10], camera.pose[11];
      const Eigen::Quaterniond q(rotation);
      cloud.viewpoint = {camera.pose[0], camera.pose[1], camera.pose[2], q.w(), q.x(), q.y(), q.z()};
    }
  }
  if (info != nullptr) {
    info->format = CloudFormat::kPly;
    info->encoding = header.encoding;
    info->fields.clear();
    for (const auto& property : vertex->properties) info->fields.push_back(property.name);
  }
  return cloud;
}

std::string FormatPly(const PointCloud& cloud, Encoding encoding) {
  if (encoding == Encoding::kBinaryCompressed) {
    throw Error("PLY has no binary_compressed encoding; use ascii, binary or binary_big_endian");
  }
  const RecordLayout layout = internal::WriterLayout(cloud, internal::Dialect::kPly);
  const std::size_t n = cloud.size();
  std::string out = "ply\nformat ";
  out += encoding == Encoding::kAscii    ? "ascii"
         : encoding == Encoding::kBinary ? "binary_little_endian"
                                         : "binary_big_endian";
  out += " 1.0\ncomment written by tangled\nelement vertex " + std::to_string(n) + "\n";
  for (const FieldLayout& f : layout.fields) {
    const char* type = PlyTypeName(f.scalar);
    if (type == nullptr) {
      throw Error("cloud: extra field '" + f.name + "' holds 64-bit integers, which PLY cannot store");
    }
    if (f.count == 1) {
      out += std::string("property ") + type + " " + f.name + "\n";
    } else {
      for (std::uint32_t k = 0; k < f.count; ++k) {
        out += std::string("property ") + type + " " + f.name + "_" + std::to_string(k) + "\n";
      }
    }
  }
  // PCL's camera element, so that PCL (and tangled) read organised clouds back as such.
  static const char* const kCameraFloats[] = {"view_px", "view_py", "view_pz", "x_axisx", "x_axisy", "x_axisz",
                                              "y_axisx", "y_axisy", "y_axisz", "z_axisx", "z_axisy", "z_axisz",
                                              "focal",   "scalex",  "scaley",  "centerx", "centery"};
  out += "element camera 1\n";
  for (const char* property : kCameraFloats) out += std::string("property float ") + property + "\n";
  out += "property int viewportx\nproperty int viewporty\nproperty float k1\nproperty float k2\nend_header\n";

  const auto& vp = cloud.viewpoint;
  const Eigen::Matrix3d rotation = Eigen::Quaterniond(vp[3], vp[4], vp[5], vp[6]).normalized().toRotationMatrix();
  std::array<float, 17> camera_floats = {};
  for (int k = 0; k < 3; ++k) camera_floats[k] = static_cast<float>(vp[k]);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) camera_floats[3 + 3 * r + c] = static_cast<float>(rotation(r, c));
  }
  const std::array<std::int32_t, 2> viewport = {static_cast<std::int32_t>(std::min<std::uint32_t>(cloud.width, INT32_MAX)),
                                                static_cast<std::int32_t>(std::min<std::uint32_t>(cloud.height, INT32_MAX))};
  const std::array<float, 2> distortion = {0, 0};

  const std::size_t data_bytes = n * layout.record_size;
  if (encoding == Encoding::kAscii) {
    internal::AppendAsciiRecords(cloud, layout, out);
    bool first = true;
    auto append = [&](Scalar scalar, const void* value) {
      if (!first) out += ' ';
      first = false;
      internal::AppendScalar(out, scalar, static_cast<const std::uint8_t*>(value));
    };
    for (const float& v : camera_floats) append(Scalar::kF32, &v);
    for (const std::int32_t& v : viewport) append(Scalar::kI32, &v);
    for (const float& v : distortion) append(Scalar::kF32, &v);
    out += '\n';
  } else {
    const bool big_endian = encoding == Encoding::kBinaryBigEndian;
    const std::size_t header_size = out.size();
    out.resize(header_size + data_bytes);
    internal::EncodeRecords(cloud, layout, false, big_endian, reinterpret_cast<std::uint8_t*>(out.data() + header_size));
    auto append = [&](const void* value) {
      char bytes4[4];
      std::memcpy(bytes4, value, 4);
      if (big_endian) std::reverse(bytes4, bytes4 + 4);
      out.append(bytes4, 4);
    };
    for (const float& v : camera_floats) append(&v);
    for (const std::int32_t& v : viewport) append(&v);
    for (const float& v : distortion) append(&v);
  }
  return out;
}

void WritePly(const std::filesystem::path& path, const PointCloud& cloud, Encoding encoding) {
  const std::string bytes = FormatPly(cloud, encoding);
  WriteFileAtomically(path, bytes);
}

PointCloud ReadPly(const std::filesystem::path& path, CloudFileInfo* info, const ReadLimits& limits) {
  const internal::MappedFile file(path);
  return ParsePly(file.bytes(), path.string(), info, limits);
}

}  // namespace tangled::io
