// PCD v0.7 (PCL's Point Cloud Data format): header, then DATA ascii | binary |
// binary_compressed. binary stores points one after another; binary_compressed stores
// each field's values together (all x, then all y, ...), LZF-compressed, after two
// little-endian uint32: the compressed and the uncompressed size.
#include <cmath>
#include <cstring>
#include <limits>

#include "lzf.h"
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

constexpr std::uint32_t kMaxFieldCount = 1u << 20;   // elements per field
constexpr std::size_t kMaxRecordBytes = 1u << 20;    // bytes per point
// LZF's densest token, a 3-byte back reference, expands to 264 bytes.
constexpr std::uint64_t kLzfMaxRatio = 88;

struct PcdHeader {
  RecordLayout layout;
  std::uint64_t width = 0, height = 1, points = 0;
  Encoding encoding = Encoding::kAscii;
  std::array<double, 7> viewpoint = {0, 0, 0, 1, 0, 0, 0};
  std::size_t data_offset = 0;
  std::size_t header_lines = 0;
};

PcdHeader ParseHeader(std::string_view bytes, const std::string& name, const ReadLimits& limits) {
  if (bytes.empty()) throw Error(name + ": file is empty");
  std::vector<std::string_view> fields, sizes, types, counts;
  bool seen_fields = false, seen_size = false, seen_type = false, seen_count = false;
  bool seen_width = false, seen_height = false, seen_points = false, seen_viewpoint = false;
  PcdHeader header;
  std::size_t pos = 0;
  std::string_view line;
  std::size_t line_number = 0;
  bool found_data = false;
  auto fail = [&](const std::string& problem) -> Error {
    return Error(name + ": header line " + std::to_string(line_number) + ": " + problem);
  };
  auto once = [&](bool& seen, std::string_view key) {
    if (seen) throw fail("a second " + std::string(key) + " line");
    seen = true;
  };
  auto parse_dimension = [&](std::string_view key, const std::vector<std::string_view>& words) {
    std::uint64_t v = 0;
    if (words.size() != 2 || !internal::ParseWhole(words[1], v)) {
      throw fail(std::string(key) + " needs one non-negative integer");
    }
    return v;
  };
  while (internal::NextLine(bytes, pos, line)) {
    ++line_number;
    const auto words = internal::Words(line);
    if (words.empty() || words[0][0] == '#') continue;
    const std::string_view key = words[0];
    if (key == "VERSION") {
      continue;
    } else if (key == "FIELDS" || key == "COLUMNS") {
      once(seen_fields, "FIELDS");
      fields.assign(words.begin() + 1, words.end());
    } else if (key == "SIZE") {
      once(seen_size, "SIZE");
      sizes.assign(words.begin() + 1, words.end());
    } else if (key == "TYPE") {
      once(seen_type, "TYPE");
      types.assign(words.begin() + 1, words.end());
    } else if (key == "COUNT") {
      once(seen_count, "COUNT");
      counts.assign(words.begin() + 1, words.end());
    } else if (key == "WIDTH") {
      once(seen_width, "WIDTH");
      header.width = parse_dimension(key, words);
    } else if (key == "HEIGHT") {
      once(seen_height, "HEIGHT");
      header.height = parse_dimension(key, words);
    } else if (key == "POINTS") {
      once(seen_points, "POINTS");
      header.points = parse_dimension(key, words);
    } else if (key == "VIEWPOINT") {
      once(seen_viewpoint, "VIEWPOINT");
      if (words.size() != 8) throw fail("VIEWPOINT needs 7 numbers (tx ty tz qw qx qy qz)");
      for (int k = 0; k < 7; ++k) {
        if (!internal::ParseWhole(words[k + 1], header.viewpoint[k])) {
          throw fail("VIEWPOINT value '" + internal::Printable(words[k + 1]) + "' is not a number");
        }
      }
    } else if (key == "DATA") {
      if (words.size() != 2) throw fail("DATA needs one encoding");
      if (words[1] == "ascii") header.encoding = Encoding::kAscii;
      else if (words[1] == "binary") header.encoding = Encoding::kBinary;
      else if (words[1] == "binary_compressed") header.encoding = Encoding::kBinaryCompressed;
      else throw fail("unknown DATA encoding '" + internal::Printable(words[1]) +
                      "'; expected ascii, binary or binary_compressed");
      found_data = true;
      break;
    } else {
      throw fail("unknown header keyword '" + internal::Printable(key) + "'" +
                 (line_number == 1 ? " (not a PCD file?)" : ""));
    }
  }
  if (!found_data) throw Error(name + ": no DATA line (a truncated header, or not a PCD file)");
  header.data_offset = pos;
  header.header_lines = line_number;

  auto missing = [&](const char* key) { return Error(name + ": header has no " + std::string(key) + " line"); };
  if (!seen_fields) throw missing("FIELDS");
  if (!seen_size) throw missing("SIZE");
  if (!seen_type) throw missing("TYPE");
  if (!seen_width) throw missing("WIDTH");
  if (fields.empty()) throw Error(name + ": FIELDS lists no fields");
  auto same_length = [&](const std::vector<std::string_view>& list, const char* key) {
    if (list.size() != fields.size()) {
      throw Error(name + ": " + key + " has " + std::to_string(list.size()) + " entries but FIELDS has " +
                  std::to_string(fields.size()));
    }
  };
  same_length(sizes, "SIZE");
  same_length(types, "TYPE");
  if (seen_count) same_length(counts, "COUNT");
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const std::string field = internal::Printable(fields[i]);
    if (!internal::IsValidFieldName(fields[i])) {
      throw Error(name + ": field name '" + field + "' has control characters");
    }
    int size = 0;
    if (!internal::ParseWhole(sizes[i], size)) {
      throw Error(name + ": SIZE of field '" + field + "' is '" + internal::Printable(sizes[i]) + "', not a number");
    }
    const auto scalar = types[i].size() == 1 ? internal::ScalarFromPcd(types[i][0], size) : std::nullopt;
    if (!scalar) {
      throw Error(name + ": field '" + field + "' has TYPE " + internal::Printable(types[i]) + " SIZE " +
                  internal::Printable(sizes[i]) + "; expected I or U of size 1, 2, 4, 8 or F of size 4, 8");
    }
    std::uint32_t count = 1;
    if (seen_count && (!internal::ParseWhole(counts[i], count) || count < 1 || count > kMaxFieldCount)) {
      throw Error(name + ": field '" + field + "' has COUNT " + internal::Printable(counts[i]) +
                  "; expected 1 to " + std::to_string(kMaxFieldCount));
    }
    internal::AddField(header.layout, std::string(fields[i]), *scalar, count);
    if (header.layout.record_size > kMaxRecordBytes) {
      throw Error(name + ": points of more than " + std::to_string(kMaxRecordBytes) + " bytes");
    }
  }
  constexpr std::uint64_t kMaxDimension = std::numeric_limits<std::uint32_t>::max();
  if (header.width > kMaxDimension || header.height > kMaxDimension) {
    throw Error(name + ": WIDTH " + std::to_string(header.width) + " × HEIGHT " +
                std::to_string(header.height) + " is beyond 32 bits");
  }
  if (!seen_height && header.width == 0) header.height = 1;
  const std::uint64_t grid = header.width * header.height;
  if (!seen_points) header.points = grid;
  if (header.points != grid) {
    throw Error(name + ": POINTS " + std::to_string(header.points) + " but WIDTH × HEIGHT = " +
                std::to_string(header.width) + " × " + std::to_string(header.height) + " = " + std::to_string(grid));
  }
  if (header.height == 0 && header.width != 0) throw Error(name + ": HEIGHT is 0");
  if (header.points > limits.max_points) {
    throw Error(name + ": header claims " + std::to_string(header.points) + " points; the limit is " +
                std::to_string(limits.max_points) + " (ReadLimits::max_points)");
  }
  internal::AssignSlots(header.layout, internal::Dialect::kPcd, name);
  return header;
}

// ASCII data into binary records: one point per line, the values of the fields in
// order. PCL's ASCII writer leaves '_' padding fields out while its reader expects
// them, so lines of either length are accepted when the cloud has padding.
std::vector<std::uint8_t> AsciiToRecords(std::string_view bytes, const PcdHeader& header, const std::string& name) {
  const RecordLayout& layout = header.layout;
  const std::size_t n = header.points;
  std::size_t values = 0, padding_values = 0;
  for (const FieldLayout& f : layout.fields) {
    values += f.count;
    if (f.slot == internal::Slot::kSkip) padding_values += f.count;
  }
  const std::size_t available = bytes.size() - header.data_offset;
  // Every value takes at least one character and a separator.
  if (n > 0 && (values - padding_values) * n * 2 > available + 1) {
    throw Error(name + ": data is truncated: " + std::to_string(available) + " bytes of text cannot hold POINTS " +
                std::to_string(n) + " with " + std::to_string(values) + " values each");
  }
  std::vector<std::uint8_t> records(n * layout.record_size, 0);
  const char* p = bytes.data() + header.data_offset;
  const char* const end = bytes.data() + bytes.size();
  std::size_t line = header.header_lines + 1;
  bool skip_padding = false;
  auto skip_blank_lines = [&] {
    for (;;) {
      while (p < end && internal::IsBlank(*p)) ++p;
      if (p < end && *p == '\n') {
        ++p;
        ++line;
        continue;
      }
      break;
    }
  };
  if (padding_values > 0) {
    skip_blank_lines();
    std::size_t tokens = 0;
    for (const char* q = p; q < end && *q != '\n';) {
      while (q < end && internal::IsBlank(*q)) ++q;
      if (q == end || *q == '\n') break;
      ++tokens;
      while (q < end && !internal::IsSpace(*q)) ++q;
    }
    skip_padding = tokens == values - padding_values;
  }
  const std::size_t expected = skip_padding ? values - padding_values : values;
  auto line_error = [&](const std::string& problem) {
    return Error(name + ": line " + std::to_string(line) + ": " + problem);
  };
  for (std::size_t i = 0; i < n; ++i) {
    skip_blank_lines();
    if (p == end) {
      throw Error(name + ": data is truncated: " + std::to_string(i) + " of POINTS " + std::to_string(n) +
                  " points present");
    }
    std::uint8_t* record = records.data() + i * layout.record_size;
    std::size_t got = 0;
    for (const FieldLayout& f : layout.fields) {
      if (skip_padding && f.slot == internal::Slot::kSkip) continue;
      const int size = internal::SizeOf(f.scalar);
      for (std::uint32_t k = 0; k < f.count; ++k) {
        while (p < end && internal::IsBlank(*p)) ++p;
        if (p == end || *p == '\n') {
          throw line_error(std::to_string(got) + " values; expected " + std::to_string(expected));
        }
        std::uint8_t* value = record + f.offset + k * size;
        const char* q = nullptr;
        if (f.slot == internal::Slot::kRgbPacked && f.scalar == Scalar::kF32) {
          // PCL writes a float rgb field in ASCII as the integer of its bits (the float
          // itself is often NaN: alpha 255 sets the exponent); take such integers as bits.
          q = internal::ParseScalar(p, end, Scalar::kU32, value);
          if (q != nullptr && q < end && !internal::IsSpace(*q)) q = nullptr;
        }
        if (q == nullptr) q = internal::ParseScalar(p, end, f.scalar, value);
        if (q == nullptr || (q < end && !internal::IsSpace(*q))) {
          const char* token_end = p;
          while (token_end < end && !internal::IsSpace(*token_end)) ++token_end;
          throw line_error("'" + internal::Printable(std::string_view(p, token_end - p), 24) +
                           "' is not a valid " + std::string(1, internal::PcdType(f.scalar)) +
                           std::to_string(size) + " value of field '" + internal::Printable(f.name) + "'");
        }
        p = q;
        ++got;
      }
    }
    while (p < end && internal::IsBlank(*p)) ++p;
    if (p < end && *p != '\n') throw line_error("more than " + std::to_string(expected) + " values");
    if (p < end) {
      ++p;
      ++line;
    }
  }
  skip_blank_lines();
  if (p != end) throw line_error("more data than POINTS " + std::to_string(n) + " claims");
  return records;
}

std::uint32_t LoadLe32(const char* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;  // the library builds for little-endian hosts only (see record_codec.cc)
}

}  // namespace

PointCloud ParsePcd(std::string_view bytes, const std::string& name, CloudFileInfo* info, const ReadLimits& limits) {
  const PcdHeader header = ParseHeader(bytes, name, limits);
  const RecordLayout& layout = header.layout;
  const std::uint64_t n = header.points;
  const std::uint64_t need = n * layout.record_size;  // <= 2^32 * 2^20: no overflow
  const std::size_t available = bytes.size() - header.data_offset;
  const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data() + header.data_offset);

  PointCloud cloud;
  switch (header.encoding) {
    case Encoding::kBinary: {
      if (available < need) {
        throw Error(name + ": data is truncated: " + std::to_string(available) + " bytes but POINTS " +
                    std::to_string(n) + " × " + std::to_string(layout.record_size) + " bytes per point = " +
                    std::to_string(need));
      }
      if (available - need >= layout.record_size) {
        throw Error(name + ": " + std::to_string(available - need) + " bytes of data beyond the POINTS " +
                    std::to_string(n) + " the header claims");
      }
      internal::DecodeRecords(data, n, layout, false, false, cloud);
      break;
    }
    case Encoding::kBinaryCompressed: {
      if (available < 8) {
        if (n == 0 && available == 0) {
          internal::DecodeRecords(data, 0, layout, true, false, cloud);
          break;
        }
        throw Error(name + ": data is truncated: no compressed and uncompressed sizes after DATA");
      }
      const std::uint32_t compressed = LoadLe32(bytes.data() + header.data_offset);
      const std::uint32_t uncompressed = LoadLe32(bytes.data() + header.data_offset + 4);
      if (uncompressed != need) {
        throw Error(name + ": binary_compressed data holds " + std::to_string(uncompressed) +
                    " bytes uncompressed but POINTS " + std::to_string(n) + " × " +
                    std::to_string(layout.record_size) + " bytes per point = " + std::to_string(need));
      }
      if (compressed > available - 8) {
        throw Error(name + ": data is truncated: " + std::to_string(available - 8) + " of " +
                    std::to_string(compressed) + " compressed bytes present");
      }
      if (std::uint64_t{compressed} * kLzfMaxRatio < uncompressed) {
        throw Error(name + ": compressed data is corrupt: " + std::to_string(compressed) +
                    " bytes cannot expand to " + std::to_string(uncompressed));
      }
      std::vector<std::uint8_t> records(uncompressed);
      if (!internal::LzfDecompress(data + 8, compressed, records.data(), records.size())) {
        throw Error(name + ": compressed data is corrupt (LZF stream does not decode to " +
                    std::to_string(uncompressed) + " bytes)");
      }
      internal::DecodeRecords(records.data(), n, layout, true, false, cloud);
      break;
    }
    default: {
      const std::vector<std::uint8_t> records = AsciiToRecords(bytes, header, name);
      internal::DecodeRecords(records.data(), n, layout, false, false, cloud);
      break;
    }
  }
  cloud.width = static_cast<std::uint32_t>(header.width);
  cloud.height = static_cast<std::uint32_t>(header.height);
  if (n == 0) cloud.height = std::max<std::uint32_t>(cloud.height, 1);
  cloud.viewpoint = header.viewpoint;
  if (info != nullptr) {
    info->format = CloudFormat::kPcd;
    info->encoding = header.encoding;
    info->fields.clear();
    for (const FieldLayout& f : layout.fields) {
      if (f.slot != internal::Slot::kSkip) info->fields.push_back(f.name);
    }
  }
  return cloud;
}

std::string FormatPcd(const PointCloud& cloud, Encoding encoding) {
  if (encoding == Encoding::kBinaryBigEndian) {
    throw Error("PCD has no big-endian encoding; use ascii, binary or binary_compressed");
  }
  const RecordLayout layout = internal::WriterLayout(cloud, internal::Dialect::kPcd);
  const std::size_t n = cloud.size();
  std::string out = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS";
  for (const FieldLayout& f : layout.fields) {
    out += ' ';
    out += f.name;
  }
  out += "\nSIZE";
  for (const FieldLayout& f : layout.fields) {
    out += ' ';
    out += std::to_string(internal::SizeOf(f.scalar));
  }
  out += "\nTYPE";
  for (const FieldLayout& f : layout.fields) {
    out += ' ';
    out += internal::PcdType(f.scalar);
  }
  out += "\nCOUNT";
  for (const FieldLayout& f : layout.fields) {
    out += ' ';
    out += std::to_string(f.count);
  }
  out += "\nWIDTH " + std::to_string(cloud.width) + "\nHEIGHT " + std::to_string(cloud.height) + "\nVIEWPOINT";
  for (double v : cloud.viewpoint) {
    out += ' ';
    internal::AppendScalar(out, Scalar::kF64, reinterpret_cast<const std::uint8_t*>(&v));
  }
  out += "\nPOINTS " + std::to_string(n) + "\nDATA " + ToString(encoding) + "\n";

  const std::size_t data_bytes = n * layout.record_size;
  if (encoding == Encoding::kBinary) {
    const std::size_t header_size = out.size();
    out.resize(header_size + data_bytes);
    internal::EncodeRecords(cloud, layout, false, false, reinterpret_cast<std::uint8_t*>(out.data() + header_size));
  } else if (encoding == Encoding::kBinaryCompressed) {
    if (data_bytes > std::numeric_limits<std::uint32_t>::max()) {
      throw Error("cloud: " + std::to_string(data_bytes) + " bytes are too many for PCD binary_compressed (4 GiB)");
    }
    std::vector<std::uint8_t> columns(data_bytes);
    internal::EncodeRecords(cloud, layout, true, false, columns.data());
    const std::size_t header_size = out.size();
    const std::size_t bound = internal::LzfCompressBound(data_bytes);
    out.resize(header_size + 8 + bound);
    const std::size_t compressed = internal::LzfCompress(
        columns.data(), columns.size(), reinterpret_cast<std::uint8_t*>(out.data() + header_size + 8), bound);
    TANGLED_CHECK(compressed > 0 || data_bytes == 0, "LZF output exceeded its bound");
    const std::uint32_t sizes[2] = {static_cast<std::uint32_t>(compressed), static_cast<std::uint32_t>(data_bytes)};
    std::memcpy(out.data() + header_size, sizes, 8);  // little-endian host
    out.resize(header_size + 8 + compressed);
  } else {
    internal::AppendAsciiRecords(cloud, layout, out);
  }
  return out;
}

void WritePcd(const std::filesystem::path& path, const PointCloud& cloud, Encoding encoding) {
  const std::string bytes = FormatPcd(cloud, encoding);
  WriteFileAtomically(path, bytes);
}

PointCloud ReadPcd(const std::filesystem::path& path, CloudFileInfo* info, const ReadLimits& limits) {
  const internal::MappedFile file(path);
  return ParsePcd(file.bytes(), path.string(), info, limits);
}

}  // namespace tangled::io
