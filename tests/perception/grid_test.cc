// The segmentation's uniform grid (src/perception/grid_2d.h) against brute force: the same
// neighbours within a radius (as a set) and the same nearest-other distance, on random
// clouds of several densities and spreads, including duplicates and queries off the grid.
#include "grid_2d.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace tangled::perception::internal {
namespace {

std::vector<Vec3> RandomPoints(int n, double spread_m, std::mt19937& rng) {
  std::uniform_real_distribution<double> uni(-spread_m, spread_m);
  std::vector<Vec3> points;
  for (int i = 0; i < n; ++i) points.emplace_back(uni(rng), uni(rng), 0.0);
  // A few exact duplicates: their nearest other point is at distance 0.
  for (int k = 0; k < n / 50; ++k) points.push_back(points[rng() % points.size()]);
  return points;
}

TEST(XYGrid, RadiusQueriesMatchBruteForce) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const double spread = trial % 2 ? 0.05 : 0.5;
    const auto points = RandomPoints(300 + 100 * (trial % 5), spread, rng);
    const double cell = 0.004 * (1 + trial % 3);
    const XYGrid grid(points, cell);
    std::uniform_real_distribution<double> uni(-1.2 * spread, 1.2 * spread);
    std::vector<std::pair<std::uint32_t, double>> found;
    for (int q = 0; q < 100; ++q) {
      const double x = uni(rng), y = uni(rng);
      // Radii up to twice the cell: the grid scans more cells then.
      const double r = cell * (0.3 + 1.7 * (q % 10) / 9.0);
      grid.Radius(x, y, r, &found);
      std::vector<std::uint32_t> got, want;
      for (const auto& [i, d2] : found) {
        got.push_back(i);
        const double dx = points[i].x() - x, dy = points[i].y() - y;
        EXPECT_NEAR(d2, dx * dx + dy * dy, 1e-15);
      }
      for (std::uint32_t i = 0; i < points.size(); ++i) {
        const double dx = points[i].x() - x, dy = points[i].y() - y;
        if (dx * dx + dy * dy < r * r) want.push_back(i);
      }
      std::sort(got.begin(), got.end());
      EXPECT_EQ(got, want) << "trial " << trial << " query " << q;
    }
  }
}

TEST(XYGrid, NearestOtherDistanceMatchesBruteForce) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const auto points = RandomPoints(200 + 50 * trial, trial % 2 ? 0.02 : 0.3, rng);
    const XYGrid grid(points, 0.003);
    for (std::uint32_t i = 0; i < points.size(); i += 7) {
      double best = std::numeric_limits<double>::infinity();
      for (std::uint32_t j = 0; j < points.size(); ++j)
        if (j != i) best = std::min(best, (points[j] - points[i]).head<2>().norm());
      EXPECT_DOUBLE_EQ(grid.NearestOtherDistance(i, points[i].x(), points[i].y()), best) << "trial " << trial;
    }
  }
}

TEST(XYGrid, EmptyAndSinglePoint) {
  const std::vector<Vec3> none, one{Vec3(0.1, 0.2, 0)};
  std::vector<std::pair<std::uint32_t, double>> found;
  XYGrid(none, 0.01).Radius(0, 0, 1, &found);
  EXPECT_TRUE(found.empty());
  const XYGrid grid(one, 0.01);
  grid.Radius(0.1, 0.2, 0.001, &found);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(grid.NearestOtherDistance(0, 0.1, 0.2), 0.0);  // alone: no other point
}

}  // namespace
}  // namespace tangled::perception::internal
