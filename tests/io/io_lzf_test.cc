// LZF compression as PCD binary_compressed uses it.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "lzf.h"

namespace tangled::io::internal {
namespace {

std::vector<std::uint8_t> RoundTrip(const std::vector<std::uint8_t>& in, std::size_t* compressed_size = nullptr) {
  std::vector<std::uint8_t> compressed(LzfCompressBound(in.size()));
  const std::size_t c = LzfCompress(in.data(), in.size(), compressed.data(), compressed.size());
  EXPECT_TRUE(c > 0 || in.empty());
  if (compressed_size) *compressed_size = c;
  std::vector<std::uint8_t> out(in.size());
  EXPECT_TRUE(LzfDecompress(compressed.data(), c, out.data(), out.size()));
  return out;
}

TEST(Lzf, RoundTripsDataOfEveryCompressibilityOverManySeeds) {
  for (unsigned seed = 0; seed < 300; ++seed) {
    std::mt19937 rng(seed);
    const std::size_t n = rng() % 20000;
    const int alphabet = 1 + static_cast<int>(seed % 5) * 60;  // 1 symbol (runs) .. 241 (near random)
    std::vector<std::uint8_t> in(n);
    for (auto& b : in) b = static_cast<std::uint8_t>(rng() % alphabet);
    ASSERT_EQ(RoundTrip(in), in) << "seed " << seed;
  }
}

TEST(Lzf, CompressesRunsAndNeverExpandsBeyondItsBound) {
  std::size_t c = 0;
  const std::vector<std::uint8_t> zeros(100000, 0);
  RoundTrip(zeros, &c);
  EXPECT_LT(c, zeros.size() / 50);  // one 264-byte reference per 3 bytes
  std::mt19937 rng(1);
  std::vector<std::uint8_t> noise(100000);
  for (auto& b : noise) b = static_cast<std::uint8_t>(rng());
  RoundTrip(noise, &c);
  EXPECT_LE(c, LzfCompressBound(noise.size()));
}

TEST(Lzf, RejectsCorruptStreams) {
  std::vector<std::uint8_t> out(16);
  const std::uint8_t reference_before_start[] = {0x20, 0x05};  // copy 3 bytes from 6 back, at the start
  EXPECT_FALSE(LzfDecompress(reference_before_start, 2, out.data(), out.size()));
  const std::uint8_t truncated_literal[] = {0x05, 'a', 'b'};  // 6 literals announced, 2 present
  EXPECT_FALSE(LzfDecompress(truncated_literal, 3, out.data(), out.size()));
  const std::uint8_t too_short[] = {0x01, 'a', 'b'};  // decodes to 2 of the 16 bytes expected
  EXPECT_FALSE(LzfDecompress(too_short, 3, out.data(), out.size()));
  const std::uint8_t overflow[] = {0x00, 'a', 0xE0, 0xFF, 0x00};  // a 264-byte copy into 16 bytes
  EXPECT_FALSE(LzfDecompress(overflow, 5, out.data(), out.size()));
  const std::uint8_t missing_offset[] = {0x00, 'a', 0x20};
  EXPECT_FALSE(LzfDecompress(missing_offset, 3, out.data(), out.size()));
}

}  // namespace
}  // namespace tangled::io::internal
