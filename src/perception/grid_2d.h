// A uniform grid over the x, y coordinates of table-frame points, for the many fixed-radius
// queries of the segmentation (one per rope point): with cells as large as the radius a
// query scans at most 3 x 3 cells of contiguous coordinates, several times faster than a
// kd-tree descent for the tens of neighbours a rope point has.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "tangled/core/geometry.h"

namespace tangled::perception::internal {

class XYGrid {
 public:
  // `cell_m` > 0: the largest radius queried should not exceed it much (a query scans the
  // cells its disc touches). The grid never has more than ~4 cells per point: over a wide
  // spread of points the cells grow.
  XYGrid(const std::vector<Vec3>& points, double cell_m) {
    const std::size_t n = points.size();
    if (n == 0) return;
    double x0 = points[0].x(), y0 = points[0].y(), x1 = x0, y1 = y0;
    for (const auto& p : points) {
      x0 = std::min(x0, p.x());
      y0 = std::min(y0, p.y());
      x1 = std::max(x1, p.x());
      y1 = std::max(y1, p.y());
    }
    cell_ = cell_m;
    const double max_cells = 4.0 * static_cast<double>(n) + 16;
    while (((x1 - x0) / cell_ + 1) * ((y1 - y0) / cell_ + 1) > max_cells) cell_ *= 2;
    inv_cell_ = 1.0 / cell_;
    x0_ = x0;
    y0_ = y0;
    nx_ = static_cast<long>((x1 - x0) * inv_cell_) + 1;
    ny_ = static_cast<long>((y1 - y0) * inv_cell_) + 1;
    start_.assign(static_cast<std::size_t>(nx_ * ny_ + 1), 0);
    std::vector<std::uint32_t> cell_of(n);
    for (std::size_t i = 0; i < n; ++i) {
      cell_of[i] = static_cast<std::uint32_t>(CellY(points[i].y()) * nx_ + CellX(points[i].x()));
      ++start_[cell_of[i] + 1];
    }
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    index_.resize(n);
    x_.resize(n);
    y_.resize(n);
    std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t k = fill[cell_of[i]]++;
      index_[k] = static_cast<std::uint32_t>(i);
      x_[k] = points[i].x();
      y_[k] = points[i].y();
    }
  }

  // The points closer than `radius_m` to (x, y) (strictly, as nanoflann's radius search),
  // with their squared distances, in grid order.
  void Radius(double x, double y, double radius_m, std::vector<std::pair<std::uint32_t, double>>* out) const {
    out->clear();
    if (index_.empty()) return;
    const double r2 = radius_m * radius_m;
    const long i0 = std::max(0L, CellX(x - radius_m)), i1 = std::min(nx_ - 1, CellX(x + radius_m));
    const long j0 = std::max(0L, CellY(y - radius_m)), j1 = std::min(ny_ - 1, CellY(y + radius_m));
    for (long j = j0; j <= j1; ++j) {
      // The cells i0..i1 of a row are contiguous in the arrays.
      const std::uint32_t from = start_[static_cast<std::size_t>(j * nx_ + i0)];
      const std::uint32_t to = start_[static_cast<std::size_t>(j * nx_ + i1 + 1)];
      for (std::uint32_t k = from; k < to; ++k) {
        const double dx = x_[k] - x, dy = y_[k] - y;
        const double d2 = dx * dx + dy * dy;
        if (d2 < r2) out->emplace_back(index_[k], d2);
      }
    }
  }

  // Distance to the nearest point other than point `i` (0 for a duplicate; 0 when it is
  // alone): rings of cells searched outward until the nearest found is surely nearest.
  double NearestOtherDistance(std::uint32_t i, double x, double y) const {
    double best2 = std::numeric_limits<double>::infinity();
    const long ci = CellX(x), cj = CellY(y);
    for (long ring = 0;; ++ring) {
      // Every point outside rings 0..ring-1 is at least (ring - 1) cells away.
      const double reach = static_cast<double>(ring - 1) * cell_;
      if (ring > 0 && reach > 0 && reach * reach >= best2) break;
      if (ring > std::max(nx_, ny_) + 1) break;
      for (long j = cj - ring; j <= cj + ring; ++j) {
        if (j < 0 || j >= ny_) continue;
        const bool edge_row = j == cj - ring || j == cj + ring;
        for (long c = ci - ring; c <= ci + ring; c += (edge_row || ring == 0) ? 1 : 2 * ring) {
          if (c < 0 || c >= nx_) continue;
          const std::size_t cell = static_cast<std::size_t>(j * nx_ + c);
          for (std::uint32_t k = start_[cell]; k < start_[cell + 1]; ++k) {
            if (index_[k] == i) continue;
            const double dx = x_[k] - x, dy = y_[k] - y;
            best2 = std::min(best2, dx * dx + dy * dy);
          }
        }
      }
    }
    return std::isfinite(best2) ? std::sqrt(best2) : 0.0;
  }

 private:
  long CellX(double x) const {
    return std::clamp(static_cast<long>(std::floor((x - x0_) * inv_cell_)), -1L, nx_);
  }
  long CellY(double y) const {
    return std::clamp(static_cast<long>(std::floor((y - y0_) * inv_cell_)), -1L, ny_);
  }

  double cell_ = 1, inv_cell_ = 1, x0_ = 0, y0_ = 0;
  long nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> start_;  // CSR over cells, row-major
  std::vector<std::uint32_t> index_;  // point index per slot
  std::vector<double> x_, y_;         // coordinates per slot
};

}  // namespace tangled::perception::internal
