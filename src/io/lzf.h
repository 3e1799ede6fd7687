// LZF, the byte-oriented LZ77 variant that PCD's DATA binary_compressed uses. Written
// from the format's description (liblzf's lzf.h / lzf_d.c documentation):
//   control byte c < 32:  a run of c + 1 literal bytes follows;
//   otherwise:            a back reference of length (c >> 5) + 2 bytes, where a length
//                         field of 7 continues in the next byte (+ that byte); the
//                         distance is ((c & 0x1f) << 8) + next byte + 1 bytes back.
#pragma once

#include <cstddef>
#include <cstdint>

namespace tangled::io::internal {

// The largest output LzfCompress can produce for `size` input bytes (all literals).
constexpr std::size_t LzfCompressBound(std::size_t size) { return size + size / 32 + 1; }

// Compresses `in` into `out` (capacity `out_capacity`); returns the compressed size, or
// 0 when it would not fit (never for out_capacity >= LzfCompressBound(in_size)).
std::size_t LzfCompress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out,
                        std::size_t out_capacity);

// Decompresses `in` into exactly `out_size` bytes of `out`. Returns false when the input
// is corrupt: a reference before the start, output that would overflow `out_size`, a
// truncated token, or fewer than `out_size` bytes produced.
bool LzfDecompress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out,
                   std::size_t out_size);

}  // namespace tangled::io::internal
