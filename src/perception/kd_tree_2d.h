// A 2D kd-tree (nanoflann) over the x, y coordinates of table-frame points.
#pragma once

#include <nanoflann.hpp>
#include <utility>
#include <vector>

#include "tangled/core/geometry.h"

namespace tangled::perception::internal {

// nanoflann's dataset interface over a vector of table-frame points, seen from above.
struct PointsXY {
  const std::vector<Vec3>* points;
  std::size_t kdtree_get_point_count() const { return points->size(); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const { return (*points)[i][static_cast<int>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};

using KdTree2 = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointsXY>, PointsXY, 2,
                                                    std::uint32_t>;

// Owns the adaptor and the index; `points` must outlive it.
class XYIndex {
 public:
  explicit XYIndex(const std::vector<Vec3>& points)
      : data_{&points}, tree_(2, data_, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {}
  // Indices of the points within `radius_m` of (x, y), unsorted.
  void Radius(double x, double y, double radius_m, std::vector<std::pair<std::uint32_t, double>>* out) const {
    const double q[2] = {x, y};
    out->clear();
    tree_.radiusSearch(q, radius_m * radius_m, *out, nanoflann::SearchParams(32, 0, false));
  }
  // Distance to the nearest other point (the query point itself excluded).
  double NearestOtherDistance(std::size_t i) const {
    const double q[2] = {(*data_.points)[i].x(), (*data_.points)[i].y()};
    std::uint32_t idx[2];
    double d2[2];
    const std::size_t n = tree_.knnSearch(q, 2, idx, d2);
    return n < 2 ? 0.0 : std::sqrt(d2[1]);
  }

 private:
  PointsXY data_;
  KdTree2 tree_;
};

}  // namespace tangled::perception::internal
