#include "tangled/perception/perception.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "tangled/core/error.h"

namespace tangled::perception {

void Validate(const RopePointOptions& o) {
  auto fail = [](const std::string& field, double value, const char* rule) {
    throw Error("RopePointOptions::" + field + " = " + std::to_string(value) + "; must be " + rule);
  };
  if (!(o.min_height_m > 0)) fail("min_height_m", o.min_height_m, "> 0");
  if (!(o.max_height_m > o.min_height_m)) fail("max_height_m", o.max_height_m, "> min_height_m");
  if (!(o.table_margin_m > 0)) fail("table_margin_m", o.table_margin_m, "> 0");
  if (o.min_rope_points < 1) fail("min_rope_points", o.min_rope_points, ">= 1");
}

std::string ToString(PerceptionStatus status) {
  switch (status) {
    case PerceptionStatus::kNotRun: return "not run";
    case PerceptionStatus::kOk: return "ok";
    case PerceptionStatus::kEmptyCloud: return "empty cloud";
    case PerceptionStatus::kNoTable: return "no table";
    case PerceptionStatus::kNoRope: return "no rope";
  }
  return "unknown";
}

namespace {

using Clock = std::chrono::steady_clock;
// Cell of the grid marking tall objects' footprints (meters): a rope point within one
// cell of one is left out.
constexpr double kTallCell_m = 0.01;
double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

bool Finite(const Eigen::Vector3f& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }

// Millimetre clouds: a depth camera sees at most ~10 m, so a median distance of more
// than 30 units from the sensor means the units are not meters.
bool LooksLikeMillimetres(const std::vector<Eigen::Vector3f>& xyz, const Eigen::Vector3d& sensor) {
  std::vector<double> r;
  const std::size_t step = std::max<std::size_t>(1, xyz.size() / 2000);
  for (std::size_t i = 0; i < xyz.size(); i += step)
    if (Finite(xyz[i])) r.push_back((xyz[i].cast<double>() - sensor).norm());
  if (r.empty()) return false;
  std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2), r.end());
  return r[r.size() / 2] > 30.0;
}

// Cells of the table plane (in W) that hold some of `points` (x, y), a dense grid over
// their bounding box: the table inliers, to keep clutter beyond the table's edges out of
// the rope, or tall objects' footprints.
class Footprint {
 public:
  Footprint(const std::vector<Vec2>& points, double cell_m) : cell_(cell_m) {
    if (points.empty()) return;
    Vec2 lo = points.front(), hi = points.front();
    for (const auto& p : points) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    origin_ = lo;
    // A cloud's extent in cells is bounded by its points; clamp against absurd spans.
    nx_ = static_cast<long>(std::min((hi.x() - lo.x()) / cell_, 4095.0)) + 1;
    ny_ = static_cast<long>(std::min((hi.y() - lo.y()) / cell_, 4095.0)) + 1;
    cells_.assign(static_cast<std::size_t>(nx_ * ny_), 0);
    for (const auto& p : points) {
      const long i = CellX(p.x()), j = CellY(p.y());
      if (i >= 0 && i < nx_ && j >= 0 && j < ny_) cells_[static_cast<std::size_t>(j * nx_ + i)] = 1;
    }
  }
  bool Near(double x, double y, int reach) const {
    if (cells_.empty()) return false;
    const long cx = CellX(x), cy = CellY(y);
    for (long j = std::max(0L, cy - reach); j <= std::min(ny_ - 1, cy + reach); ++j)
      for (long i = std::max(0L, cx - reach); i <= std::min(nx_ - 1, cx + reach); ++i)
        if (cells_[static_cast<std::size_t>(j * nx_ + i)]) return true;
    return false;
  }

 private:
  long CellX(double x) const { return static_cast<long>(std::floor((x - origin_.x()) / cell_)); }
  long CellY(double y) const { return static_cast<long>(std::floor((y - origin_.y()) / cell_)); }
  double cell_;
  Vec2 origin_ = Vec2::Zero();
  long nx_ = 0, ny_ = 0;
  std::vector<char> cells_;
};

}  // namespace

PerceptionResult Perceive(const io::PointCloud& cloud, const PerceptionOptions& options) {
  Validate(options.table);
  Validate(options.rope);
  Validate(options.segmentation);
  PerceptionResult result;
  auto t0 = Clock::now();

  Eigen::Vector3d sensor(cloud.viewpoint[0], cloud.viewpoint[1], cloud.viewpoint[2]);
  const std::vector<Eigen::Vector3f>* xyz = &cloud.xyz;
  std::vector<Eigen::Vector3f> scaled;
  if (LooksLikeMillimetres(cloud.xyz, sensor)) {
    result.input_in_millimetres = true;
    scaled.resize(cloud.xyz.size());
    for (std::size_t i = 0; i < scaled.size(); ++i) scaled[i] = cloud.xyz[i] * 0.001f;
    sensor *= 0.001;
    xyz = &scaled;
  }

  result.table = FitTablePlane(*xyz, options.table, sensor);
  result.table_ms = MsSince(t0);
  if (result.table.status == TableStatus::kEmptyCloud) {
    result.status = PerceptionStatus::kEmptyCloud;
    return result;
  }
  if (result.table.status != TableStatus::kFound) {
    result.status = PerceptionStatus::kNoTable;
    return result;
  }

  t0 = Clock::now();
  const std::size_t n = xyz->size();
  const Eigen::Vector3f normal = result.table.normal_C.cast<float>();
  const float offset = static_cast<float>(result.table.offset_m);
  // Non-finite points get a NaN height: x - x is 0 for finite x and NaN otherwise, so the
  // sum adds exactly 0 or NaN, without a branch (this runs over every pixel).
  std::vector<float> height(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = (*xyz)[i];
    height[i] = (normal.dot(p) + offset) + ((p.x() - p.x()) + (p.y() - p.y()) + (p.z() - p.z()));
  }

  const Eigen::Isometry3d& X_WC = result.table.X_WC;
  const double margin = options.rope.table_margin_m;
  const float inlier = static_cast<float>(options.table.inlier_distance_m);
  // Objects taller than any rope knot: their sides pass through rope heights, so points
  // near them (in the table plane) are clutter, not rope.
  const float too_high = static_cast<float>(options.rope.max_height_m);
  std::vector<Vec2> table_xy, tall_xy;
  for (std::size_t i = 0; i < n; ++i) {
    const bool table = std::abs(height[i]) < inlier;
    if (!table && !(height[i] > too_high)) continue;
    // Every 4th table point marks the 2 cm cells as well as all of them.
    if (table && i % 4 != 0) continue;
    const Eigen::Vector3d p = X_WC * (*xyz)[i].cast<double>();
    (table ? table_xy : tall_xy).emplace_back(p.x(), p.y());
  }
  const Footprint footprint(table_xy, margin / 2), tall(tall_xy, kTallCell_m);

  // Per-pixel depth noise of a Kinect is about independent between pixels; on an
  // organised cloud the 3x3 median of heights cuts its spread ~2.5x, which keeps table
  // speckle out of the rope without thickening the rope's silhouette.
  const float lo = static_cast<float>(options.rope.min_height_m);
  const float hi = static_cast<float>(options.rope.max_height_m);
  const bool organised = cloud.organized() && static_cast<std::size_t>(cloud.width) * cloud.height == n;
  const int w = static_cast<int>(cloud.width), h = static_cast<int>(cloud.height);
  float window[9];
  auto smoothed = [&](std::size_t i) {
    if (!organised) return height[i];
    const int v = static_cast<int>(i) / w, u = static_cast<int>(i) % w;
    int count = 0;
    for (int dv = -1; dv <= 1; ++dv)
      for (int du = -1; du <= 1; ++du) {
        const int vv = v + dv, uu = u + du;
        if (vv < 0 || vv >= h || uu < 0 || uu >= w) continue;
        const float x = height[static_cast<std::size_t>(vv) * w + uu];
        if (std::isfinite(x)) window[count++] = x;
      }
    std::nth_element(window, window + count / 2, window + count);
    return window[count / 2];
  };
  {
    // The sensor's noise after smoothing, from a sample of table points.
    double sum_sq = 0;
    int count = 0;
    const std::size_t step = std::max<std::size_t>(1, n / 5000);
    for (std::size_t i = 0; i < n; i += step) {
      if (!(std::abs(height[i]) < inlier)) continue;
      const double hs = smoothed(i);
      sum_sq += hs * hs;
      ++count;
    }
    result.height_noise_m = count > 0 ? std::sqrt(sum_sq / count) : 0;
  }
  // The median of a window reaches `lo` only if at most half of its values are below it:
  // counting them rejects most table pixels without sorting their windows. One gathering
  // serves the count and the median (the same values in the same order as `smoothed`,
  // so the same median), without bounds checks inside the image.
  auto window_median = [&](std::size_t i, float* median) {
    const int v = static_cast<int>(i / w), u = static_cast<int>(i % w);
    int count = 0, below = 0;
    if (v > 0 && v + 1 < h && u > 0 && u + 1 < w) {
      const float* row = height.data() + i - w - 1;
      for (int dv = 0; dv < 3; ++dv, row += w)
        for (int du = 0; du < 3; ++du) {
          const float x = row[du];
          if (!std::isfinite(x)) continue;
          window[count++] = x;
          below += x < lo;
        }
    } else {
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          const int vv = v + dv, uu = u + du;
          if (vv < 0 || vv >= h || uu < 0 || uu >= w) continue;
          const float x = height[static_cast<std::size_t>(vv) * w + uu];
          if (!std::isfinite(x)) continue;
          window[count++] = x;
          below += x < lo;
        }
    }
    if (below > count / 2) return false;
    std::nth_element(window, window + count / 2, window + count);
    *median = window[count / 2];
    return true;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const float hr = height[i];
    // Smoothing lowers a height by a few noise sigmas at most; skip what cannot pass.
    if (!(hr > 0.5f * lo && hr < 2 * hi)) continue;
    float hs = hr;
    if (organised && !window_median(i, &hs)) continue;
    if (!(hs >= lo && hs <= hi)) continue;
    const Eigen::Vector3d p = X_WC * (*xyz)[i].cast<double>();
    if (!footprint.Near(p.x(), p.y(), 2) || tall.Near(p.x(), p.y(), 1)) continue;
    result.rope_points_W.emplace_back(p.x(), p.y(), hs);
    result.rope_cloud_index.push_back(static_cast<int>(i));
  }
  result.rope_points_ms = MsSince(t0);
  if (static_cast<int>(result.rope_points_W.size()) < options.rope.min_rope_points) {
    result.status = PerceptionStatus::kNoRope;
    return result;
  }

  t0 = Clock::now();
  SegmentationOptions segmentation = options.segmentation;
  if (segmentation.height_noise_m == 0) segmentation.height_noise_m = result.height_noise_m;
  result.segments = SegmentRope(result.rope_points_W, segmentation);
  result.segmentation_ms = MsSince(t0);
  result.status = result.segments.segments.size() < 2 ? PerceptionStatus::kNoRope : PerceptionStatus::kOk;
  return result;
}

}  // namespace tangled::perception
