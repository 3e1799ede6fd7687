#include "record_codec.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <system_error>
#include <type_traits>

#include "tangled/core/error.h"

namespace tangled::io::internal {
namespace {

static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "xyz must be packed float triples");
// PCD binary data and PLY binary_little_endian are copied without swapping.
static_assert(std::endian::native == std::endian::little, "tangled::io assumes a little-endian host");

template <std::size_t N> struct UintOfSize;
template <> struct UintOfSize<2> { using type = std::uint16_t; };
template <> struct UintOfSize<4> { using type = std::uint32_t; };
template <> struct UintOfSize<8> { using type = std::uint64_t; };

inline std::uint16_t Bswap(std::uint16_t v) { return __builtin_bswap16(v); }
inline std::uint32_t Bswap(std::uint32_t v) { return __builtin_bswap32(v); }
inline std::uint64_t Bswap(std::uint64_t v) { return __builtin_bswap64(v); }

template <typename T>
inline T ByteSwap(T v) {
  if constexpr (sizeof(T) == 1) {
    return v;
  } else {
    using U = typename UintOfSize<sizeof(T)>::type;
    U u;
    std::memcpy(&u, &v, sizeof(T));
    u = Bswap(u);
    std::memcpy(&v, &u, sizeof(T));
    return v;
  }
}

template <typename T, bool kSwap>
inline T Load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if constexpr (kSwap) v = ByteSwap(v);
  return v;
}

template <typename T, bool kSwap>
inline void Store(std::uint8_t* p, T v) {
  if constexpr (kSwap) v = ByteSwap(v);
  std::memcpy(p, &v, sizeof(T));
}

// Calls f(T{}) with the C++ type of `scalar`.
template <typename F>
void VisitScalar(Scalar scalar, F&& f) {
  switch (scalar) {
    case Scalar::kI8: return f(std::int8_t{});
    case Scalar::kI16: return f(std::int16_t{});
    case Scalar::kI32: return f(std::int32_t{});
    case Scalar::kI64: return f(std::int64_t{});
    case Scalar::kU8: return f(std::uint8_t{});
    case Scalar::kU16: return f(std::uint16_t{});
    case Scalar::kU32: return f(std::uint32_t{});
    case Scalar::kU64: return f(std::uint64_t{});
    case Scalar::kF32: return f(float{});
    case Scalar::kF64: return f(double{});
  }
}

// Calls f(T{}, std::bool_constant<swap>{}): the swap decision is made once per field.
template <typename F>
void VisitScalarSwap(Scalar scalar, bool swap, F&& f) {
  VisitScalar(scalar, [&](auto tag) {
    if (swap) {
      f(tag, std::true_type{});
    } else {
      f(tag, std::false_type{});
    }
  });
}

template <typename T>
inline float ToFloat(T v) {
  if constexpr (std::is_same_v<T, double>) {
    // Out-of-range doubles become infinities rather than undefined behaviour.
    if (v > std::numeric_limits<float>::max()) return std::numeric_limits<float>::infinity();
    if (v < -std::numeric_limits<float>::max()) return -std::numeric_limits<float>::infinity();
  }
  return static_cast<float>(v);
}

template <typename T>
inline std::uint32_t ToUint32(T v) {
  if constexpr (std::is_floating_point_v<T>) {
    return (v >= 0 && v < 4294967296.0) ? static_cast<std::uint32_t>(v) : 0u;
  } else {
    return static_cast<std::uint32_t>(v);
  }
}

// A colour channel as one byte: uchar as is, ushort scaled, floats as 0..1.
template <typename T>
inline std::uint32_t ToColourByte(T v) {
  if constexpr (std::is_floating_point_v<T>) {
    if (!(v > 0)) return 0;
    if (v >= 1) return 255;
    return static_cast<std::uint32_t>(v * 255 + 0.5);
  } else if constexpr (std::is_same_v<T, std::uint16_t>) {
    return v >> 8;
  } else {
    if constexpr (std::is_signed_v<T>) {
      if (v < 0) return 0;
    }
    return v > 255 ? 255u : static_cast<std::uint32_t>(v);
  }
}

template <typename Dst, typename Convert>
void ConvertColumn(const std::uint8_t* src, std::size_t stride, Scalar scalar, bool swap,
                   std::size_t n, Dst* dst, std::size_t dst_stride, Convert convert) {
  VisitScalarSwap(scalar, swap, [&](auto tag, auto swap_tag) {
    using T = decltype(tag);
    constexpr bool kSwap = decltype(swap_tag)::value;
    for (std::size_t i = 0; i < n; ++i) dst[i * dst_stride] = convert(Load<T, kSwap>(src + i * stride));
  });
}

void SwapElementsInPlace(std::uint8_t* p, std::size_t bytes, int element_size) {
  if (element_size == 1) return;
  for (std::size_t k = 0; k + element_size <= bytes; k += element_size) {
    std::reverse(p + k, p + k + element_size);
  }
}

}  // namespace

std::optional<Scalar> ScalarFromPcd(char type, int size) {
  switch (type) {
    case 'I':
      if (size == 1) return Scalar::kI8;
      if (size == 2) return Scalar::kI16;
      if (size == 4) return Scalar::kI32;
      if (size == 8) return Scalar::kI64;
      return std::nullopt;
    case 'U':
      if (size == 1) return Scalar::kU8;
      if (size == 2) return Scalar::kU16;
      if (size == 4) return Scalar::kU32;
      if (size == 8) return Scalar::kU64;
      return std::nullopt;
    case 'F':
      if (size == 4) return Scalar::kF32;
      if (size == 8) return Scalar::kF64;
      return std::nullopt;
    default:
      return std::nullopt;
  }
}

char PcdType(Scalar scalar) {
  switch (scalar) {
    case Scalar::kI8: case Scalar::kI16: case Scalar::kI32: case Scalar::kI64: return 'I';
    case Scalar::kU8: case Scalar::kU16: case Scalar::kU32: case Scalar::kU64: return 'U';
    case Scalar::kF32: case Scalar::kF64: return 'F';
  }
  return 'F';
}

int SizeOf(Scalar scalar) {
  switch (scalar) {
    case Scalar::kI8: case Scalar::kU8: return 1;
    case Scalar::kI16: case Scalar::kU16: return 2;
    case Scalar::kI32: case Scalar::kU32: case Scalar::kF32: return 4;
    case Scalar::kI64: case Scalar::kU64: case Scalar::kF64: return 8;
  }
  return 1;
}

bool IsValidFieldName(std::string_view name) {
  if (name.empty()) return false;
  for (char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (u <= ' ' || u == 127) return false;
  }
  return true;
}

FieldLayout& AddField(RecordLayout& layout, std::string name, Scalar scalar, std::uint32_t count) {
  FieldLayout field;
  field.name = std::move(name);
  field.scalar = scalar;
  field.count = count;
  field.offset = layout.record_size;
  layout.record_size += field.bytes();
  layout.fields.push_back(std::move(field));
  return layout.fields.back();
}

void AssignSlots(RecordLayout& layout, Dialect dialect, const std::string& name) {
  bool taken[static_cast<int>(Slot::kSkip) + 1] = {};
  for (FieldLayout& field : layout.fields) {
    const std::string& n = field.name;
    Slot slot = Slot::kExtra;
    if (dialect == Dialect::kPcd && n == "_") {
      field.slot = Slot::kSkip;
      continue;
    }
    if (n == "x") slot = Slot::kX;
    else if (n == "y") slot = Slot::kY;
    else if (n == "z") slot = Slot::kZ;
    else if (n == "normal_x" || (dialect == Dialect::kPly && n == "nx")) slot = Slot::kNormalX;
    else if (n == "normal_y" || (dialect == Dialect::kPly && n == "ny")) slot = Slot::kNormalY;
    else if (n == "normal_z" || (dialect == Dialect::kPly && n == "nz")) slot = Slot::kNormalZ;
    else if (n == "intensity") slot = Slot::kIntensity;
    else if (n == "curvature") slot = Slot::kCurvature;
    else if (n == "label") slot = Slot::kLabel;
    else if (n == "rgb" || n == "rgba") slot = Slot::kRgbPacked;
    else if (dialect == Dialect::kPly && (n == "red" || n == "diffuse_red")) slot = Slot::kRed;
    else if (dialect == Dialect::kPly && (n == "green" || n == "diffuse_green")) slot = Slot::kGreen;
    else if (dialect == Dialect::kPly && (n == "blue" || n == "diffuse_blue")) slot = Slot::kBlue;
    else if (dialect == Dialect::kPly && n == "alpha") slot = Slot::kAlpha;

    bool fits = field.count == 1 && !taken[static_cast<int>(slot)];
    if (slot == Slot::kRgbPacked) fits = fits && SizeOf(field.scalar) == 4;
    if (slot == Slot::kLabel) fits = fits && PcdType(field.scalar) != 'F';
    if (slot == Slot::kExtra || !fits) {
      field.slot = Slot::kExtra;
      continue;
    }
    field.slot = slot;
    taken[static_cast<int>(slot)] = true;
  }
  // Packed rgb and separate colour channels cannot both fill rgba: keep the channels raw.
  if (taken[static_cast<int>(Slot::kRgbPacked)]) {
    for (FieldLayout& field : layout.fields) {
      if (field.slot == Slot::kRed || field.slot == Slot::kGreen || field.slot == Slot::kBlue ||
          field.slot == Slot::kAlpha) {
        field.slot = Slot::kExtra;
      }
    }
  }
  if (!taken[static_cast<int>(Slot::kX)] || !taken[static_cast<int>(Slot::kY)] ||
      !taken[static_cast<int>(Slot::kZ)]) {
    throw Error(name + ": no x, y, z fields (each a single number per point)");
  }
}

void DecodeRecords(const std::uint8_t* data, std::size_t n, const RecordLayout& layout,
                   bool column_major, bool big_endian, PointCloud& cloud) {
  bool has_normals = false, has_channels = false, has_packed = false;
  bool has_intensity = false, has_curvature = false, has_label = false;
  for (const FieldLayout& f : layout.fields) {
    has_normals |= f.slot == Slot::kNormalX || f.slot == Slot::kNormalY || f.slot == Slot::kNormalZ;
    has_channels |= f.slot == Slot::kRed || f.slot == Slot::kGreen || f.slot == Slot::kBlue ||
                    f.slot == Slot::kAlpha;
    has_packed |= f.slot == Slot::kRgbPacked;
    has_intensity |= f.slot == Slot::kIntensity;
    has_curvature |= f.slot == Slot::kCurvature;
    has_label |= f.slot == Slot::kLabel;
  }
  cloud.xyz.resize(n);
  if (has_normals) cloud.normals.assign(n, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  if (has_packed) cloud.rgba.resize(n);
  if (has_channels) cloud.rgba.assign(n, 0xFF000000u);  // opaque unless alpha is given
  if (has_intensity) cloud.intensity.resize(n);
  if (has_curvature) cloud.curvature.resize(n);
  if (has_label) cloud.label.resize(n);
  if (n == 0) {
    for (const FieldLayout& f : layout.fields) {
      if (f.slot == Slot::kExtra) {
        cloud.extra.push_back({f.name, PcdType(f.scalar), SizeOf(f.scalar), static_cast<int>(f.count), {}});
      }
    }
    return;
  }

  // The layouts PCL writes most (PointXYZ, PointXYZRGB): plain copies.
  const auto& fs = layout.fields;
  const bool xyz_first = !column_major && !big_endian && fs.size() >= 3 &&
                         fs[0].slot == Slot::kX && fs[1].slot == Slot::kY &&
                         fs[2].slot == Slot::kZ && fs[0].scalar == Scalar::kF32 &&
                         fs[1].scalar == Scalar::kF32 && fs[2].scalar == Scalar::kF32;
  if (xyz_first && fs.size() == 3 && layout.record_size == 12) {
    std::memcpy(cloud.xyz.data()->data(), data, n * 12);
    return;
  }
  if (xyz_first && fs.size() == 4 && fs[3].slot == Slot::kRgbPacked && layout.record_size == 16) {
    float* xyz = cloud.xyz.data()->data();
    std::uint32_t* rgba = cloud.rgba.data();
    for (std::size_t i = 0; i < n; ++i) {
      std::memcpy(xyz + 3 * i, data + 16 * i, 12);
      std::memcpy(rgba + i, data + 16 * i + 12, 4);
    }
    return;
  }

  auto to_float = [](auto v) { return ToFloat(v); };
  for (const FieldLayout& f : fs) {
    const std::uint8_t* base = column_major ? data + n * f.offset : data + f.offset;
    const std::size_t stride = column_major ? f.bytes() : layout.record_size;
    switch (f.slot) {
      case Slot::kX: case Slot::kY: case Slot::kZ:
        ConvertColumn(base, stride, f.scalar, big_endian, n,
                      cloud.xyz.data()->data() + (static_cast<int>(f.slot) - static_cast<int>(Slot::kX)),
                      3, to_float);
        break;
      case Slot::kNormalX: case Slot::kNormalY: case Slot::kNormalZ:
        ConvertColumn(base, stride, f.scalar, big_endian, n,
                      cloud.normals.data()->data() +
                          (static_cast<int>(f.slot) - static_cast<int>(Slot::kNormalX)),
                      3, to_float);
        break;
      case Slot::kIntensity:
        ConvertColumn(base, stride, f.scalar, big_endian, n, cloud.intensity.data(), 1, to_float);
        break;
      case Slot::kCurvature:
        ConvertColumn(base, stride, f.scalar, big_endian, n, cloud.curvature.data(), 1, to_float);
        break;
      case Slot::kLabel:
        ConvertColumn(base, stride, f.scalar, big_endian, n, cloud.label.data(), 1,
                      [](auto v) { return ToUint32(v); });
        break;
      case Slot::kRgbPacked: {
        std::uint32_t* rgba = cloud.rgba.data();
        if (big_endian) {
          for (std::size_t i = 0; i < n; ++i) rgba[i] = Load<std::uint32_t, true>(base + i * stride);
        } else {
          for (std::size_t i = 0; i < n; ++i) rgba[i] = Load<std::uint32_t, false>(base + i * stride);
        }
        break;
      }
      case Slot::kRed: case Slot::kGreen: case Slot::kBlue: case Slot::kAlpha: {
        const int shift = f.slot == Slot::kRed ? 16 : f.slot == Slot::kGreen ? 8 : f.slot == Slot::kBlue ? 0 : 24;
        std::vector<std::uint32_t> bytes(n);
        ConvertColumn(base, stride, f.scalar, big_endian, n, bytes.data(), 1,
                      [](auto v) { return ToColourByte(v); });
        const std::uint32_t mask = ~(0xFFu << shift);
        for (std::size_t i = 0; i < n; ++i) cloud.rgba[i] = (cloud.rgba[i] & mask) | (bytes[i] << shift);
        break;
      }
      case Slot::kExtra: {
        ExtraField extra{f.name, PcdType(f.scalar), SizeOf(f.scalar), static_cast<int>(f.count), {}};
        const std::size_t bytes = f.bytes();
        extra.data.resize(n * bytes);
        if (column_major) {
          std::memcpy(extra.data.data(), base, n * bytes);
        } else {
          for (std::size_t i = 0; i < n; ++i) std::memcpy(extra.data.data() + i * bytes, base + i * stride, bytes);
        }
        if (big_endian) SwapElementsInPlace(extra.data.data(), extra.data.size(), extra.size);
        cloud.extra.push_back(std::move(extra));
        break;
      }
      case Slot::kSkip:
        break;
    }
  }
}

RecordLayout WriterLayout(const PointCloud& cloud, Dialect dialect) {
  const std::size_t n = cloud.size();
  auto check = [&](std::size_t size, const char* channel) {
    if (size != 0 && size != n) {
      throw Error("cloud: channel '" + std::string(channel) + "' has " + std::to_string(size) +
                  " entries for " + std::to_string(n) + " points");
    }
  };
  check(cloud.rgba.size(), "rgba");
  check(cloud.intensity.size(), "intensity");
  check(cloud.normals.size(), "normals");
  check(cloud.curvature.size(), "curvature");
  check(cloud.label.size(), "label");
  if (static_cast<std::uint64_t>(cloud.width) * cloud.height != n) {
    throw Error("cloud: width × height = " + std::to_string(cloud.width) + " × " +
                std::to_string(cloud.height) + " but it has " + std::to_string(n) + " points");
  }
  const bool pcd = dialect == Dialect::kPcd;
  RecordLayout layout;
  AddField(layout, "x", Scalar::kF32, 1).slot = Slot::kX;
  AddField(layout, "y", Scalar::kF32, 1).slot = Slot::kY;
  AddField(layout, "z", Scalar::kF32, 1).slot = Slot::kZ;
  if (cloud.has_rgb()) {
    if (pcd) {
      AddField(layout, "rgb", Scalar::kU32, 1).slot = Slot::kRgbPacked;
    } else {
      AddField(layout, "red", Scalar::kU8, 1).slot = Slot::kRed;
      AddField(layout, "green", Scalar::kU8, 1).slot = Slot::kGreen;
      AddField(layout, "blue", Scalar::kU8, 1).slot = Slot::kBlue;
      bool opaque = true;
      for (std::uint32_t c : cloud.rgba) opaque &= (c >> 24) == 0xFF;
      if (!opaque) AddField(layout, "alpha", Scalar::kU8, 1).slot = Slot::kAlpha;
    }
  }
  if (!cloud.intensity.empty()) AddField(layout, "intensity", Scalar::kF32, 1).slot = Slot::kIntensity;
  if (!cloud.normals.empty()) {
    AddField(layout, pcd ? "normal_x" : "nx", Scalar::kF32, 1).slot = Slot::kNormalX;
    AddField(layout, pcd ? "normal_y" : "ny", Scalar::kF32, 1).slot = Slot::kNormalY;
    AddField(layout, pcd ? "normal_z" : "nz", Scalar::kF32, 1).slot = Slot::kNormalZ;
  }
  if (!cloud.curvature.empty()) AddField(layout, "curvature", Scalar::kF32, 1).slot = Slot::kCurvature;
  if (!cloud.label.empty()) AddField(layout, "label", Scalar::kU32, 1).slot = Slot::kLabel;
  for (std::size_t k = 0; k < cloud.extra.size(); ++k) {
    const ExtraField& e = cloud.extra[k];
    const auto scalar = ScalarFromPcd(e.type, e.size);
    if (!IsValidFieldName(e.name)) {
      throw Error("cloud: extra field name '" + e.name + "' is empty or has spaces or control characters");
    }
    if (!scalar || e.count < 1) {
      throw Error("cloud: extra field '" + e.name + "' has type " + std::string(1, e.type) +
                  ", size " + std::to_string(e.size) + ", count " + std::to_string(e.count));
    }
    const std::size_t expected = n * static_cast<std::size_t>(e.size) * static_cast<std::size_t>(e.count);
    if (e.data.size() != expected) {
      throw Error("cloud: extra field '" + e.name + "' has " + std::to_string(e.data.size()) +
                  " bytes, expected " + std::to_string(expected));
    }
    FieldLayout& f = AddField(layout, e.name, *scalar, static_cast<std::uint32_t>(e.count));
    f.slot = Slot::kExtra;
    f.extra_index = static_cast<int>(k);
  }
  return layout;
}

void EncodeRecords(const PointCloud& cloud, const RecordLayout& layout, bool column_major,
                   bool big_endian, std::uint8_t* out) {
  const std::size_t n = cloud.size();
  if (n == 0) return;
  const auto& fs = layout.fields;
  if (!column_major && !big_endian && fs.size() == 3 && layout.record_size == 12) {
    std::memcpy(out, cloud.xyz.data(), n * 12);
    return;
  }
  auto store_floats = [&](std::uint8_t* base, std::size_t stride, const float* src, std::size_t src_stride) {
    if (big_endian) {
      for (std::size_t i = 0; i < n; ++i) Store<float, true>(base + i * stride, src[i * src_stride]);
    } else {
      for (std::size_t i = 0; i < n; ++i) Store<float, false>(base + i * stride, src[i * src_stride]);
    }
  };
  auto store_words = [&](std::uint8_t* base, std::size_t stride, const std::uint32_t* src) {
    if (big_endian) {
      for (std::size_t i = 0; i < n; ++i) Store<std::uint32_t, true>(base + i * stride, src[i]);
    } else {
      for (std::size_t i = 0; i < n; ++i) Store<std::uint32_t, false>(base + i * stride, src[i]);
    }
  };
  for (const FieldLayout& f : fs) {
    std::uint8_t* base = column_major ? out + n * f.offset : out + f.offset;
    const std::size_t stride = column_major ? f.bytes() : layout.record_size;
    switch (f.slot) {
      case Slot::kX: case Slot::kY: case Slot::kZ:
        store_floats(base, stride, cloud.xyz.data()->data() + (static_cast<int>(f.slot) - static_cast<int>(Slot::kX)), 3);
        break;
      case Slot::kNormalX: case Slot::kNormalY: case Slot::kNormalZ:
        store_floats(base, stride,
                     cloud.normals.data()->data() + (static_cast<int>(f.slot) - static_cast<int>(Slot::kNormalX)), 3);
        break;
      case Slot::kIntensity:
        store_floats(base, stride, cloud.intensity.data(), 1);
        break;
      case Slot::kCurvature:
        store_floats(base, stride, cloud.curvature.data(), 1);
        break;
      case Slot::kLabel:
        store_words(base, stride, cloud.label.data());
        break;
      case Slot::kRgbPacked:
        store_words(base, stride, cloud.rgba.data());
        break;
      case Slot::kRed: case Slot::kGreen: case Slot::kBlue: case Slot::kAlpha: {
        const int shift = f.slot == Slot::kRed ? 16 : f.slot == Slot::kGreen ? 8 : f.slot == Slot::kBlue ? 0 : 24;
        for (std::size_t i = 0; i < n; ++i) base[i * stride] = static_cast<std::uint8_t>(cloud.rgba[i] >> shift);
        break;
      }
      case Slot::kExtra: {
        const ExtraField& e = cloud.extra[static_cast<std::size_t>(f.extra_index)];
        const std::size_t bytes = f.bytes();
        for (std::size_t i = 0; i < n; ++i) {
          std::uint8_t* dst = base + i * stride;
          std::memcpy(dst, e.data.data() + i * bytes, bytes);
          if (big_endian) SwapElementsInPlace(dst, bytes, e.size);
        }
        break;
      }
      case Slot::kSkip:
        for (std::size_t i = 0; i < n; ++i) std::memset(base + i * stride, 0, f.bytes());
        break;
    }
  }
}

namespace {

template <typename T>
const char* ParseInteger(const char* p, const char* end, std::uint8_t* out) {
  using Wide = std::conditional_t<std::is_signed_v<T>, std::int64_t, std::uint64_t>;
  Wide v = 0;
  const auto [q, ec] = std::from_chars(p, end, v);
  if (ec != std::errc() || v < static_cast<Wide>(std::numeric_limits<T>::min()) ||
      v > static_cast<Wide>(std::numeric_limits<T>::max())) {
    return nullptr;
  }
  const T t = static_cast<T>(v);
  std::memcpy(out, &t, sizeof(T));
  return q;
}

template <typename T>
const char* ParseFloating(const char* p, const char* end, std::uint8_t* out) {
  T v = 0;
  auto [q, ec] = std::from_chars(p, end, v);
  if (ec == std::errc::result_out_of_range) {
    // Beyond the type's range: saturate like strtod (to infinity or to zero).
    long double wide = 0;
    const auto [q2, ec2] = std::from_chars(p, end, wide);
    if (ec2 != std::errc()) return nullptr;
    q = q2;
    if (wide > std::numeric_limits<T>::max()) v = std::numeric_limits<T>::infinity();
    else if (wide < -std::numeric_limits<T>::max()) v = -std::numeric_limits<T>::infinity();
    else v = static_cast<T>(wide);
  } else if (ec != std::errc()) {
    return nullptr;
  }
  std::memcpy(out, &v, sizeof(T));
  return q;
}

template <typename T>
void AppendNumber(std::string& text, const std::uint8_t* in) {
  T v;
  std::memcpy(&v, in, sizeof(T));
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), v);
  text.append(buffer, result.ptr);
}

}  // namespace

const char* ParseScalar(const char* p, const char* end, Scalar scalar, std::uint8_t* out) {
  if (p < end && *p == '+') ++p;  // from_chars does not take a leading plus
  switch (scalar) {
    case Scalar::kI8: return ParseInteger<std::int8_t>(p, end, out);
    case Scalar::kI16: return ParseInteger<std::int16_t>(p, end, out);
    case Scalar::kI32: return ParseInteger<std::int32_t>(p, end, out);
    case Scalar::kI64: return ParseInteger<std::int64_t>(p, end, out);
    case Scalar::kU8: return ParseInteger<std::uint8_t>(p, end, out);
    case Scalar::kU16: return ParseInteger<std::uint16_t>(p, end, out);
    case Scalar::kU32: return ParseInteger<std::uint32_t>(p, end, out);
    case Scalar::kU64: return ParseInteger<std::uint64_t>(p, end, out);
    case Scalar::kF32: return ParseFloating<float>(p, end, out);
    case Scalar::kF64: return ParseFloating<double>(p, end, out);
  }
  return nullptr;
}

void AppendScalar(std::string& text, Scalar scalar, const std::uint8_t* in) {
  VisitScalar(scalar, [&](auto tag) { AppendNumber<decltype(tag)>(text, in); });
}

void AppendAsciiRecords(const PointCloud& cloud, const RecordLayout& layout, std::string& out) {
  const std::size_t n = cloud.size();
  std::vector<std::uint8_t> records(n * layout.record_size);
  EncodeRecords(cloud, layout, false, false, records.data());
  out.reserve(out.size() + n * layout.fields.size() * 12);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* record = records.data() + i * layout.record_size;
    bool first = true;
    for (const FieldLayout& f : layout.fields) {
      const int size = SizeOf(f.scalar);
      for (std::uint32_t k = 0; k < f.count; ++k) {
        if (!first) out += ' ';
        first = false;
        AppendScalar(out, f.scalar, record + f.offset + k * size);
      }
    }
    out += '\n';
  }
}

}  // namespace tangled::io::internal
