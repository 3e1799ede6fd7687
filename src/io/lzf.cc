#include "lzf.h"

#include <algorithm>
#include <cstring>
#include <vector>

namespace tangled::io::internal {
namespace {

constexpr int kHashBits = 14;
constexpr std::size_t kMaxLiteralRun = 32;
constexpr std::size_t kMaxDistance = 1u << 13;  // 13 bits of distance - 1
constexpr std::size_t kMinMatch = 3;
constexpr std::size_t kMaxMatch = 7 + 255 + 2;  // length field 7 + extension byte, + 2

inline std::uint32_t Hash3(const std::uint8_t* p) {
  const std::uint32_t v = (std::uint32_t{p[0]} << 16) | (std::uint32_t{p[1]} << 8) | p[2];
  return (v * 2654435761u) >> (32 - kHashBits);
}

}  // namespace

std::size_t LzfCompress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out,
                        std::size_t out_capacity) {
  // Positions + 1 of the last occurrence of each 3-byte hash (0 = none).
  std::vector<std::uint32_t> table(std::size_t{1} << kHashBits, 0);
  std::size_t op = 0;
  std::size_t literal_start = 0;

  auto flush_literals = [&](std::size_t end) -> bool {
    while (literal_start < end) {
      const std::size_t run = std::min(kMaxLiteralRun, end - literal_start);
      if (op + 1 + run > out_capacity) return false;
      out[op++] = static_cast<std::uint8_t>(run - 1);
      std::memcpy(out + op, in + literal_start, run);
      op += run;
      literal_start += run;
    }
    return true;
  };

  std::size_t ip = 0;
  // Positions are stored as uint32 + 1; beyond 4 GiB the table would alias, so only
  // inputs below that are matched (PCD data sizes are uint32 anyway).
  const bool can_match = in_size < 0xFFFFFFF0u;
  while (can_match && ip + kMinMatch <= in_size) {
    const std::uint32_t h = Hash3(in + ip);
    const std::uint32_t entry = table[h];
    table[h] = static_cast<std::uint32_t>(ip + 1);
    if (entry != 0) {
      const std::size_t ref = entry - 1;
      const std::size_t distance = ip - ref;  // >= 1
      if (distance <= kMaxDistance && in[ref] == in[ip] && in[ref + 1] == in[ip + 1] &&
          in[ref + 2] == in[ip + 2]) {
        const std::size_t max_len = std::min(kMaxMatch, in_size - ip);
        std::size_t len = kMinMatch;
        while (len < max_len && in[ref + len] == in[ip + len]) ++len;
        if (!flush_literals(ip)) return 0;
        const std::size_t off = distance - 1;
        const std::size_t l = len - 2;
        if (l < 7) {
          if (op + 2 > out_capacity) return 0;
          out[op++] = static_cast<std::uint8_t>((l << 5) | (off >> 8));
        } else {
          if (op + 3 > out_capacity) return 0;
          out[op++] = static_cast<std::uint8_t>((7 << 5) | (off >> 8));
          out[op++] = static_cast<std::uint8_t>(l - 7);
        }
        out[op++] = static_cast<std::uint8_t>(off & 0xff);
        // Remember the two last positions of the match, so that runs keep matching.
        const std::size_t end = ip + len;
        for (std::size_t k = end >= 2 ? end - 2 : 0; k < end && k + kMinMatch <= in_size; ++k) {
          if (k > ip) table[Hash3(in + k)] = static_cast<std::uint32_t>(k + 1);
        }
        ip = end;
        literal_start = ip;
        continue;
      }
    }
    ++ip;
  }
  if (!flush_literals(in_size)) return 0;
  return op;
}

bool LzfDecompress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out,
                   std::size_t out_size) {
  // Fast paths copy fixed-size blocks (which compile to a few vector moves) when both
  // buffers have room to spare, instead of a variable-length memcpy per token.
  constexpr std::size_t kSlack = 32;
  std::size_t ip = 0;
  std::size_t op = 0;
  while (ip < in_size) {
    const std::size_t ctrl = in[ip++];
    if (ctrl < 32) {
      const std::size_t run = ctrl + 1;
      if (run > in_size - ip || run > out_size - op) return false;
      if (in_size - ip >= kSlack && out_size - op >= kSlack) {
        std::memcpy(out + op, in + ip, kSlack);
      } else {
        std::memcpy(out + op, in + ip, run);
      }
      ip += run;
      op += run;
      continue;
    }
    std::size_t len = ctrl >> 5;
    if (len == 7) {
      if (ip >= in_size) return false;
      len += in[ip++];
    }
    len += 2;
    if (ip >= in_size) return false;
    const std::size_t distance = ((ctrl & 0x1f) << 8) + in[ip++] + 1;
    if (distance > op || len > out_size - op) return false;
    std::uint8_t* dst = out + op;
    const std::uint8_t* ref = dst - distance;
    if (distance >= 8 && out_size - op >= len + 8) {
      // 8-byte steps: each step reads bytes at least 8 behind, all already written.
      for (std::size_t k = 0; k < len; k += 8) std::memcpy(dst + k, ref + k, 8);
    } else if (distance >= len) {
      std::memcpy(dst, ref, len);
    } else {
      // Overlapping copy: a run repeating the last `distance` bytes.
      for (std::size_t k = 0; k < len; ++k) dst[k] = ref[k];
    }
    op += len;
  }
  return op == out_size;
}

}  // namespace tangled::io::internal
