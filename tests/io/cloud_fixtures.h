// Clouds for the io tests: every channel filled, organised with NaN holes, and a
// bit-for-bit comparison.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "tangled/io/point_cloud.h"

namespace tangled::io::testing {

// A width × height cloud with every optional channel and two extra fields (a uint16
// "ring" and a 3-float "descriptor"); every 7th point is NaN (a hole without reading).
inline PointCloud FullCloud(std::uint32_t width, std::uint32_t height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coordinate(-2.0f, 2.0f);
  std::uniform_int_distribution<std::uint32_t> word;
  PointCloud cloud;
  cloud.width = width;
  cloud.height = height;
  const std::size_t n = std::size_t{width} * height;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  ExtraField ring{"ring", 'U', 2, 1, {}};
  ExtraField descriptor{"descriptor", 'F', 4, 3, {}};
  for (std::size_t i = 0; i < n; ++i) {
    const bool hole = i % 7 == 3;
    cloud.xyz.push_back(hole ? Eigen::Vector3f::Constant(nan)
                             : Eigen::Vector3f(coordinate(rng), coordinate(rng), coordinate(rng)));
    cloud.rgba.push_back(0xFF000000u | (word(rng) & 0xFFFFFF));
    cloud.intensity.push_back(coordinate(rng));
    cloud.normals.push_back(Eigen::Vector3f(coordinate(rng), coordinate(rng), coordinate(rng)).normalized());
    cloud.curvature.push_back(std::abs(coordinate(rng)));
    cloud.label.push_back(word(rng) % 1000);
    const std::uint16_t r = static_cast<std::uint16_t>(i % 64);
    ring.data.push_back(static_cast<std::uint8_t>(r & 0xFF));
    ring.data.push_back(static_cast<std::uint8_t>(r >> 8));
    for (int k = 0; k < 3; ++k) {
      const float v = coordinate(rng);
      std::uint8_t bytes[4];
      std::memcpy(bytes, &v, 4);
      descriptor.data.insert(descriptor.data.end(), bytes, bytes + 4);
    }
  }
  cloud.extra = {ring, descriptor};
  cloud.viewpoint = {0.1, -0.2, 1.5, 0.5, 0.5, -0.5, 0.5};
  return cloud;
}

// Float vectors compared by their bits, so that NaN holes compare equal.
template <typename T>
bool SameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

inline void ExpectIdentical(const PointCloud& expected, const PointCloud& actual, bool compare_extra = true) {
  EXPECT_EQ(actual.width, expected.width);
  EXPECT_EQ(actual.height, expected.height);
  EXPECT_TRUE(SameBits(actual.xyz, expected.xyz)) << "xyz differs";
  EXPECT_EQ(actual.rgba, expected.rgba);
  EXPECT_TRUE(SameBits(actual.intensity, expected.intensity)) << "intensity differs";
  EXPECT_TRUE(SameBits(actual.normals, expected.normals)) << "normals differ";
  EXPECT_TRUE(SameBits(actual.curvature, expected.curvature)) << "curvature differs";
  EXPECT_EQ(actual.label, expected.label);
  if (!compare_extra) return;
  ASSERT_EQ(actual.extra.size(), expected.extra.size());
  for (std::size_t k = 0; k < expected.extra.size(); ++k) {
    EXPECT_EQ(actual.extra[k].name, expected.extra[k].name);
    EXPECT_EQ(actual.extra[k].type, expected.extra[k].type);
    EXPECT_EQ(actual.extra[k].size, expected.extra[k].size);
    EXPECT_EQ(actual.extra[k].count, expected.extra[k].count);
    EXPECT_EQ(actual.extra[k].data, expected.extra[k].data) << expected.extra[k].name;
  }
}

}  // namespace tangled::io::testing
