#include "tangled/perception/segmentation.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numeric>

#include "grid_2d.h"
#include "tangled/core/error.h"

namespace tangled::perception {

void Validate(const SegmentationOptions& o) {
  auto fail = [](const std::string& field, double value, const char* rule) {
    throw Error("SegmentationOptions::" + field + " = " + std::to_string(value) + "; must be " + rule);
  };
  if (!(o.rope_diameter_m >= 0 && o.rope_diameter_m < 0.2)) fail("rope_diameter_m", o.rope_diameter_m, "in [0, 0.2)");
  if (!(o.segment_length_diameters > 0)) fail("segment_length_diameters", o.segment_length_diameters, "> 0");
  if (!(o.min_segment_length_m > 0)) fail("min_segment_length_m", o.min_segment_length_m, "> 0");
  if (!(o.max_height_step_diameters > 0)) fail("max_height_step_diameters", o.max_height_step_diameters, "> 0");
  if (!(o.max_width_diameters > 0)) fail("max_width_diameters", o.max_width_diameters, "> 0");
  if (!(o.shadow_drop_diameters >= 0)) fail("shadow_drop_diameters", o.shadow_drop_diameters, ">= 0");
  if (!(o.shadow_radius_diameters > 0)) fail("shadow_radius_diameters", o.shadow_radius_diameters, "> 0");
  if (!(o.min_component_extent_diameters >= 0))
    fail("min_component_extent_diameters", o.min_component_extent_diameters, ">= 0");
  if (!(o.height_noise_m >= 0 && o.height_noise_m < 0.05)) fail("height_noise_m", o.height_noise_m, "in [0, 0.05)");
  if (o.min_points < 2) fail("min_points", o.min_points, ">= 2");
  if (!(o.pile_segment_length_diameters >= 0)) fail("pile_segment_length_diameters", o.pile_segment_length_diameters, ">= 0");
  if (!(o.pile_height_diameters > 0)) fail("pile_height_diameters", o.pile_height_diameters, "> 0");
}

namespace {

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

struct Axes {
  Vec2 mean = Vec2::Zero();
  Vec2 major = Vec2::UnitX();
  Vec2 minor = Vec2::UnitY();
};

Axes PrincipalAxes(const std::vector<Vec3>& points, const std::vector<int>& idx) {
  Axes axes;
  for (int i : idx) axes.mean += points[i].head<2>();
  axes.mean /= static_cast<double>(idx.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (int i : idx) {
    const Vec2 d = points[i].head<2>() - axes.mean;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(cov);
  axes.major = solver.eigenvectors().col(1).normalized();
  axes.minor = Vec2(-axes.major.y(), axes.major.x());
  return axes;
}

// Splits `idx` in two along coordinate values `u` (one per index) where the within-part
// variance is least (Otsu's criterion in 1D).
void SplitAlong(const std::vector<int>& idx, const std::vector<double>& u, std::vector<int>* left,
                std::vector<int>* right) {
  std::vector<int> order(idx.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return u[a] < u[b]; });
  const int n = static_cast<int>(order.size());
  std::vector<double> prefix(n + 1, 0), prefix_sq(n + 1, 0);
  for (int k = 0; k < n; ++k) {
    prefix[k + 1] = prefix[k] + u[order[k]];
    prefix_sq[k + 1] = prefix_sq[k] + u[order[k]] * u[order[k]];
  }
  int best_k = n / 2;
  double best_cost = 1e300;
  for (int k = 1; k < n; ++k) {
    const double sl = prefix[k], sr = prefix[n] - prefix[k];
    const double cost = (prefix_sq[k] - sl * sl / k) + (prefix_sq[n] - prefix_sq[k] - sr * sr / (n - k));
    if (cost < best_cost) {
      best_cost = cost;
      best_k = k;
    }
  }
  left->clear();
  right->clear();
  for (int k = 0; k < n; ++k) (k < best_k ? left : right)->push_back(idx[order[k]]);
}

}  // namespace

SegmentSet SegmentRope(const std::vector<Vec3>& points, const SegmentationOptions& options) {
  Validate(options);
  SegmentSet result;
  const int n = static_cast<int>(points.size());
  if (n < options.min_points) {
    result.dropped_points = n;
    result.rope_diameter_m = options.rope_diameter_m;
    return result;
  }

  if (options.rope_diameter_m > 0) {
    result.rope_diameter_m = options.rope_diameter_m;
  } else {
    std::vector<double> heights(n);
    for (int i = 0; i < n; ++i) heights[i] = points[i].z();
    // Median visible height of a tube on a table ~ 0.93 d; clamp to ropes we can see.
    result.rope_diameter_m = std::clamp(Quantile(heights, 0.5) / 0.93, 0.003, 0.04);
  }
  const double d = result.rope_diameter_m;
  {
    // The spacing of the points (the median distance to the nearest other point), on a
    // grid of 0.3 d cells (the smallest query radius below; several points per cell).
    const internal::XYGrid coarse(points, 0.3 * d);
    std::vector<double> nearest;
    const int step = std::max(1, n / 500);
    for (int i = 0; i < n; i += step)
      nearest.push_back(coarse.NearestOtherDistance(static_cast<std::uint32_t>(i), points[i].x(), points[i].y()));
    result.point_spacing_m = Quantile(nearest, 0.5);
  }
  const double length = std::max(options.segment_length_diameters * d, options.min_segment_length_m);
  result.segment_length_m = length;
  // Join points across holes of a pixel or two (missing depth), never across a strand.
  const double radius = std::min(std::max(2.5 * result.point_spacing_m, 0.25 * d), 0.6 * d);
  // Depth cameras quantise depth (Kinect disparity steps grow with the square of the
  // distance): far from the sensor, neighbouring heights differ by 0 or by a whole step
  // of several millimetres, more than the allowed step on a thin rope, and region growing
  // would cut the rope into strips along its height levels (two tracks per strand). The
  // step is the lower quartile of the non-zero height differences between neighbours (a
  // tube's slopes make continuous differences small there). Levels rounded to whole
  // millimetres alternate between steps of q and 1.5 q (2 and 3 mm), so 1.55 q is allowed,
  // though never beyond 0.45 d, below the 0.5 d by which an over strand stands above the
  // under strand.
  const bool shadows = options.shadow_drop_diameters > 0;
  const double query = shadows ? std::max(radius, options.shadow_radius_diameters * d) : radius;
  // The fixed-radius queries (one per point below) go to a grid with cells of the query
  // radius: a few times faster than the kd-tree for them.
  const internal::XYGrid grid(points, query);
  {
    std::vector<double> steps;
    std::vector<std::pair<std::uint32_t, double>> found;
    const int stride = std::max(1, n / 1000);
    for (int i = 0; i < n; i += stride) {
      grid.Radius(points[i].x(), points[i].y(), radius, &found);
      for (const auto& [j, d2] : found) {
        const double dz = std::abs(points[j].z() - points[i].z());
        if (dz > 1e-5) steps.push_back(dz);
      }
    }
    result.height_quantum_m = Quantile(steps, 0.25);
  }
  const double max_step = std::max({options.max_height_step_diameters * d, 3.5 * options.height_noise_m,
                                    std::min(1.55 * result.height_quantum_m, 0.45 * d)});

  // Neighbour lists (CSR), only between points of similar height, and the shadowed points.
  std::vector<int> start(n + 1, 0), neighbours;
  std::vector<char> shadowed(n, 0);
  neighbours.reserve(static_cast<std::size_t>(n) * 12);
  // Union-find over all close pairs (whatever their heights): the connected groups.
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  {
    const double radius_sq = radius * radius, drop = options.shadow_drop_diameters * d;
    std::vector<std::pair<std::uint32_t, double>> found;
    std::vector<std::pair<double, int>> near;
    for (int i = 0; i < n; ++i) {
      grid.Radius(points[i].x(), points[i].y(), query, &found);
      double highest = points[i].z();
      // Each close pair is met from both ends: joining from the lower index suffices, and
      // hanging the other group under i's root keeps that root for the whole list.
      const int ri = root(i);
      for (const auto& [j, d2] : found) {
        highest = std::max(highest, points[j].z());
        if (d2 <= radius_sq && static_cast<int>(j) > i) {
          const int rj = root(static_cast<int>(j));
          if (rj != ri) parent[rj] = ri;
        }
        if (d2 <= radius_sq && static_cast<int>(j) != i && std::abs(points[j].z() - points[i].z()) <= max_step)
          near.emplace_back(d2, static_cast<int>(j));
      }
      // Nearest first (ties by index): region growing then visits a point's neighbours in
      // an order of the geometry alone, not of the search structure's internals.
      std::sort(near.begin(), near.end());
      for (const auto& [d2, j] : near) neighbours.push_back(j);
      near.clear();
      shadowed[i] = shadows && highest - points[i].z() > drop;
      start[i + 1] = static_cast<int>(neighbours.size());
    }
  }

  // Region growing, seeded along the rope: each new segment starts at a point on the
  // boundary of the previous ones, so segments follow each other like beads.
  std::vector<int> label(n, -1);
  // Shadowed points join no segment: a label that no segment has.
  const int kShadow = std::numeric_limits<int>::max();
  {
    std::vector<Eigen::Vector4d> box(n, Eigen::Vector4d(1e300, 1e300, -1e300, -1e300));
    for (int i = 0; i < n; ++i) {
      auto& b = box[root(i)];
      b = Eigen::Vector4d(std::min(b[0], points[i].x()), std::min(b[1], points[i].y()), std::max(b[2], points[i].x()),
                          std::max(b[3], points[i].y()));
    }
    const double min_extent = options.min_component_extent_diameters * d;
    for (int i = 0; i < n; ++i) {
      const auto& b = box[root(i)];
      const bool speck = std::hypot(b[2] - b[0], b[3] - b[1]) < min_extent;
      if (shadowed[i] || speck) {
        label[i] = kShadow;
        ++result.dropped_points;
      }
    }
  }
  std::vector<std::vector<int>> raw;
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return points[a].x() + points[a].y() < points[b].x() + points[b].y();
  });
  std::deque<int> seeds;
  std::vector<int> queue;
  std::size_t next_unvisited = 0;
  const double length_sq = length * length;
  const double pile_length =
      options.pile_segment_length_diameters > 0
          ? std::min(length, std::max(options.pile_segment_length_diameters * d, 4 * result.point_spacing_m))
          : length;
  const double pile_length_sq = pile_length * pile_length, pile_height = options.pile_height_diameters * d;
  while (true) {
    int seed = -1;
    while (!seeds.empty() && seed < 0) {
      if (label[seeds.front()] < 0) seed = seeds.front();
      seeds.pop_front();
    }
    while (seed < 0 && next_unvisited < order.size()) {
      if (label[order[next_unvisited]] < 0) seed = order[next_unvisited];
      ++next_unvisited;
    }
    if (seed < 0) break;
    const int id = static_cast<int>(raw.size());
    raw.emplace_back();
    queue.assign(1, seed);
    label[seed] = id;
    const double grow_sq = points[seed].z() > pile_height ? pile_length_sq : length_sq;
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const int i = queue[q];
      raw.back().push_back(i);
      for (int k = start[i]; k < start[i + 1]; ++k) {
        const int j = neighbours[k];
        if (label[j] >= 0) continue;
        if ((points[j].head<2>() - points[seed].head<2>()).squaredNorm() > grow_sq) {
          seeds.push_back(j);
          continue;
        }
        label[j] = id;
        queue.push_back(j);
      }
    }
  }

  // Split pieces holding two strands side by side, or longer than a segment.
  std::vector<std::vector<int>> pieces;
  std::vector<std::pair<std::vector<int>, int>> work;
  for (auto& r : raw) work.emplace_back(std::move(r), 0);
  std::vector<double> u;
  while (!work.empty()) {
    auto [idx, depth] = std::move(work.back());
    work.pop_back();
    if (static_cast<int>(idx.size()) < 2 * options.min_points || depth >= 6) {
      pieces.push_back(std::move(idx));
      continue;
    }
    const Axes axes = PrincipalAxes(points, idx);
    std::vector<double> along(idx.size()), across(idx.size());
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const Vec2 p = points[idx[k]].head<2>() - axes.mean;
      along[k] = p.dot(axes.major);
      across[k] = p.dot(axes.minor);
    }
    const double width = Quantile(across, 0.97) - Quantile(across, 0.03);
    const double extent = Quantile(along, 0.97) - Quantile(along, 0.03);
    std::vector<int> left, right;
    if (width > options.max_width_diameters * d) {
      SplitAlong(idx, across, &left, &right);
    } else if (extent > 1.6 * length) {
      SplitAlong(idx, along, &left, &right);
    } else {
      pieces.push_back(std::move(idx));
      continue;
    }
    work.emplace_back(std::move(left), depth + 1);
    work.emplace_back(std::move(right), depth + 1);
  }

  for (auto& idx : pieces) {
    if (static_cast<int>(idx.size()) < options.min_points) {
      result.dropped_points += static_cast<int>(idx.size());
      continue;
    }
    const Axes axes = PrincipalAxes(points, idx);
    std::vector<double> along(idx.size()), heights(idx.size());
    for (std::size_t k = 0; k < idx.size(); ++k) {
      along[k] = (points[idx[k]].head<2>() - axes.mean).dot(axes.major);
      heights[k] = points[idx[k]].z();
    }
    const double t_lo = Quantile(along, 0.03), t_hi = Quantile(along, 0.97);
    std::vector<double> h_a, h_b;
    const double third = (t_hi - t_lo) / 3;
    for (std::size_t k = 0; k < idx.size(); ++k) {
      if (along[k] <= t_lo + third) h_a.push_back(heights[k]);
      if (along[k] >= t_hi - third) h_b.push_back(heights[k]);
    }
    Segment s;
    s.height_m = Quantile(heights, 0.9);
    s.height_a_m = h_a.empty() ? s.height_m : Quantile(h_a, 0.9);
    s.height_b_m = h_b.empty() ? s.height_m : Quantile(h_b, 0.9);
    const Vec2 a = axes.mean + t_lo * axes.major, b = axes.mean + t_hi * axes.major;
    s.a_W = Vec3(a.x(), a.y(), s.height_a_m);
    s.b_W = Vec3(b.x(), b.y(), s.height_b_m);
    s.center_W = Vec3(axes.mean.x(), axes.mean.y(), s.height_m);
    s.direction_W = Vec3(axes.major.x(), axes.major.y(), 0);
    s.length_m = (b - a).norm();
    std::sort(idx.begin(), idx.end());
    s.point_indices = std::move(idx);
    result.segments.push_back(std::move(s));
  }
  // A stable order independent of the growing's internals: by the first point.
  std::sort(result.segments.begin(), result.segments.end(), [](const Segment& x, const Segment& y) {
    return x.point_indices.front() < y.point_indices.front();
  });
  return result;
}

}  // namespace tangled::perception
