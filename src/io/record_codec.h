// The binary record layout shared by the PCD and PLY readers and writers: which bytes
// of a point hold which field, in which scalar type, and where each field goes in a
// PointCloud. Readers turn every encoding into such records (ASCII is parsed into
// them, binary_compressed is decompressed into them), so one decoder with a copy plan
// computed once per file fills the cloud: no per-point branching on field names.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tangled/io/point_cloud.h"

namespace tangled::io::internal {

enum class Scalar : std::uint8_t { kI8, kI16, kI32, kI64, kU8, kU16, kU32, kU64, kF32, kF64 };

// PCD's TYPE letter ('I', 'U', 'F') and SIZE in bytes; nullopt when not a valid pair.
std::optional<Scalar> ScalarFromPcd(char type, int size);
char PcdType(Scalar scalar);
int SizeOf(Scalar scalar);

// Where a field's values go.
enum class Slot : std::uint8_t {
  kX, kY, kZ,                    // xyz
  kNormalX, kNormalY, kNormalZ,  // normals
  kIntensity, kCurvature,        // float channels
  kLabel,                        // uint32 channel
  kRgbPacked,                    // rgb / rgba: the 4 bytes are the 0xAARRGGBB word
  kRed, kGreen, kBlue, kAlpha,   // one colour byte each (PLY)
  kExtra,                        // kept raw as an ExtraField
  kSkip,                         // padding ('_' in PCD)
};

struct FieldLayout {
  std::string name;
  Scalar scalar = Scalar::kF32;
  std::uint32_t count = 1;   // elements per point
  std::size_t offset = 0;    // byte offset within a row-major record
  Slot slot = Slot::kSkip;
  int extra_index = -1;      // writers: which PointCloud::extra this field comes from
  std::size_t bytes() const { return static_cast<std::size_t>(SizeOf(scalar)) * count; }
};

struct RecordLayout {
  std::vector<FieldLayout> fields;
  std::size_t record_size = 0;  // bytes per point
};

enum class Dialect { kPcd, kPly };

// Field names the writers can write back: non-empty, no whitespace or control bytes.
bool IsValidFieldName(std::string_view name);

// Appends a field at the end of the record and returns it (offset set).
FieldLayout& AddField(RecordLayout& layout, std::string name, Scalar scalar, std::uint32_t count);

// Assigns each field its slot from its name (PCD: normal_x.., PLY: nx.. and red..),
// type and count. A known name whose type cannot hold it (rgb that is not 4 bytes, a
// field with COUNT > 1, a second 'x') is kept as an extra field rather than misread.
// Throws tangled::Error naming `name` when x, y or z is missing.
void AssignSlots(RecordLayout& layout, Dialect dialect, const std::string& name);

// Fills `cloud`'s channels with `n` points from `data`. Row-major: point i's field at
// data + i * record_size + offset. Column-major (PCD binary_compressed): all values of
// a field together, the field starting at data + n * offset. `big_endian`: values are
// stored big endian (PLY binary_big_endian). Width/height are left to the caller.
void DecodeRecords(const std::uint8_t* data, std::size_t n, const RecordLayout& layout,
                   bool column_major, bool big_endian, PointCloud& cloud);

// The inverse: writes `cloud` into `out` (n * record_size bytes) in `layout`, whose
// slots must come from WriterLayout.
void EncodeRecords(const PointCloud& cloud, const RecordLayout& layout, bool column_major,
                   bool big_endian, std::uint8_t* out);

// The layout a writer uses for `cloud`: x y z, rgb (PCD: packed U4; PLY: red green blue
// uchar, alpha only when some alpha is not 255), intensity, normals, curvature, label,
// then the extra fields. Throws tangled::Error when a channel's size is not the point
// count or an extra field is malformed.
RecordLayout WriterLayout(const PointCloud& cloud, Dialect dialect);

// ASCII numbers: parses one value of `scalar` from [p, end) into `out` (native
// byte order). Returns the end of the token, or nullptr when it is not a valid value
// of that type (garbage, out of range). Accepts nan/inf for floating types.
const char* ParseScalar(const char* p, const char* end, Scalar scalar, std::uint8_t* out);
// Appends the value at `in` (native byte order) in its shortest exact text form.
void AppendScalar(std::string& text, Scalar scalar, const std::uint8_t* in);
// Appends every point of `cloud` as one text line in `layout` (values separated by
// single spaces), the body of ASCII PCD and PLY files alike.
void AppendAsciiRecords(const PointCloud& cloud, const RecordLayout& layout, std::string& out);

}  // namespace tangled::io::internal
