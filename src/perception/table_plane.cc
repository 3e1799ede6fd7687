#include "tangled/perception/table_plane.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>

#include "tangled/core/error.h"

namespace tangled::perception {

void Validate(const TablePlaneOptions& o) {
  auto fail = [](const std::string& field, double value, const char* rule) {
    throw Error("TablePlaneOptions::" + field + " = " + std::to_string(value) + "; must be " + rule);
  };
  if (!(o.inlier_distance_m > 0)) fail("inlier_distance_m", o.inlier_distance_m, "> 0");
  if (o.ransac_iterations < 1) fail("ransac_iterations", o.ransac_iterations, ">= 1");
  if (o.max_sample_points < 3) fail("max_sample_points", o.max_sample_points, ">= 3");
  if (!(o.min_inlier_fraction > 0 && o.min_inlier_fraction <= 1))
    fail("min_inlier_fraction", o.min_inlier_fraction, "in (0, 1]");
  if (o.refinement_rounds < 0) fail("refinement_rounds", o.refinement_rounds, ">= 0");
}

std::string ToString(TableStatus status) {
  switch (status) {
    case TableStatus::kNotRun: return "not run";
    case TableStatus::kFound: return "found";
    case TableStatus::kEmptyCloud: return "empty cloud";
    case TableStatus::kNoTable: return "no table";
  }
  return "unknown";
}

namespace {

// x - x is 0 for finite x and NaN for infinities and NaN: one branch-free test per point
// (this runs over every pixel).
bool Finite(const Eigen::Vector3f& p) { return (p.x() - p.x()) + (p.y() - p.y()) + (p.z() - p.z()) == 0.0f; }

// Least-squares plane through the points within `tolerance` of the plane n . p + offset
// = 0: the normal is the eigenvector of the smallest eigenvalue of their covariance. One
// pass; the moments are taken about the first point, which keeps their differences exact
// enough at table distances.
bool FitLeastSquares(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& n, double offset,
                     double tolerance, Eigen::Vector3d* normal, Eigen::Vector3d* centroid) {
  if (points.empty()) return false;
  const Eigen::Vector3d ref = points.front();
  double count = 0, sx = 0, sy = 0, sz = 0, sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, szz = 0;
  for (const auto& p : points) {
    if (!(std::abs(n.dot(p) + offset) < tolerance)) continue;
    const double x = p.x() - ref.x(), y = p.y() - ref.y(), z = p.z() - ref.z();
    count += 1;
    sx += x;
    sy += y;
    sz += z;
    sxx += x * x;
    sxy += x * y;
    sxz += x * z;
    syy += y * y;
    syz += y * z;
    szz += z * z;
  }
  if (count < 3) return false;
  const Eigen::Vector3d mean(sx / count, sy / count, sz / count);
  Eigen::Matrix3d cov;
  cov << sxx / count, sxy / count, sxz / count, sxy / count, syy / count, syz / count, sxz / count, syz / count,
      szz / count;
  cov -= mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  if (solver.info() != Eigen::Success) return false;
  *normal = solver.eigenvectors().col(0).normalized();
  *centroid = mean + ref;
  return normal->allFinite();
}

}  // namespace

TablePlane FitTablePlane(const std::vector<Eigen::Vector3f>& points_C, const TablePlaneOptions& options,
                         const Eigen::Vector3d& sensor_C) {
  Validate(options);
  TablePlane result;
  int finite_count = 0;
  for (const auto& p : points_C) finite_count += Finite(p);
  result.finite_count = finite_count;
  if (finite_count < 3) {
    result.status = TableStatus::kEmptyCloud;
    return result;
  }

  // RANSAC on an even subsample of the finite points, and the least-squares refinement
  // on another (20000 points): a table fills a large part of the view, so a few thousand
  // points decide between hypotheses as well as all of them, and a plane from the
  // inliers of 20000 is as good as from all. Both are copied out in one pass, contiguous,
  // the RANSAC sample in single precision (distances are compared with millimetres, far
  // above float's resolution at table distances) so that counting vectorises.
  const int stride = std::max(1, finite_count / options.max_sample_points);
  const int spread_stride = std::max(1, finite_count / 20000);
  std::vector<float> sx, sy, sz;
  std::vector<Eigen::Vector3d> spread;
  sx.reserve(finite_count / stride + 1);
  sy.reserve(finite_count / stride + 1);
  sz.reserve(finite_count / stride + 1);
  spread.reserve(finite_count / spread_stride + 1);
  {
    // Countdowns rather than rank % stride: a division per point cost more than the rest.
    int to_sample = 0, to_spread = 0;
    for (const auto& p : points_C) {
      if (!Finite(p)) continue;
      if (to_sample-- == 0) {
        sx.push_back(p.x());
        sy.push_back(p.y());
        sz.push_back(p.z());
        to_sample = stride - 1;
      }
      if (to_spread-- == 0) {
        spread.push_back(p.cast<double>());
        to_spread = spread_stride - 1;
      }
    }
  }
  const int sample_size = static_cast<int>(sx.size());
  std::mt19937 rng(options.seed);
  std::uniform_int_distribution<int> pick(0, sample_size - 1);
  auto sample_point = [&](int k) { return Eigen::Vector3d(sx[k], sy[k], sz[k]); };
  int best_count = 0;
  Eigen::Vector3d best_n = Eigen::Vector3d::UnitZ();
  double best_offset = 0;
  const float tol = static_cast<float>(options.inlier_distance_m);
  for (int it = 0; it < options.ransac_iterations; ++it) {
    const Eigen::Vector3d p0 = sample_point(pick(rng));
    const Eigen::Vector3d p1 = sample_point(pick(rng));
    const Eigen::Vector3d p2 = sample_point(pick(rng));
    Eigen::Vector3d n = (p1 - p0).cross(p2 - p0);
    const double norm = n.norm();
    // Nearly collinear triples (closer than 1 mm^2 of spanned area) define no plane.
    if (!(norm > 1e-6)) continue;
    n /= norm;
    const double offset = -n.dot(p0);
    const float nx = static_cast<float>(n.x()), ny = static_cast<float>(n.y()), nz = static_cast<float>(n.z());
    const float of = static_cast<float>(offset);
    int count = 0;
    for (int k = 0; k < sample_size; ++k) count += std::abs(nx * sx[k] + ny * sy[k] + nz * sz[k] + of) < tol;
    if (count > best_count) {
      best_count = count;
      best_n = n;
      best_offset = offset;
    }
  }
  if (best_count < 3) {
    result.status = TableStatus::kNoTable;
    return result;
  }

  Eigen::Vector3d n = best_n, centroid = Eigen::Vector3d::Zero();
  double offset = best_offset;
  for (int round = 0; round < options.refinement_rounds; ++round) {
    Eigen::Vector3d n_ls, c_ls;
    if (!FitLeastSquares(spread, n, offset, options.inlier_distance_m, &n_ls, &c_ls)) break;
    n = n_ls;
    centroid = c_ls;
    offset = -n.dot(centroid);
  }
  // The inliers among all points, their centroid and distances (non-finite points fail
  // the comparison), in single precision like RANSAC's.
  int inlier_count = 0;
  double sum_sq = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  const bool need_centroid = options.refinement_rounds == 0 || centroid.isZero();
  {
    const Eigen::Vector3f nf = n.cast<float>();
    const float of = static_cast<float>(offset);
    for (const auto& p : points_C) {
      const float d = nf.dot(p) + of;
      if (!(std::abs(d) < tol)) continue;
      ++inlier_count;
      sum_sq += static_cast<double>(d) * d;
      if (need_centroid) sum += p.cast<double>();
    }
  }
  if (need_centroid) {
    centroid = inlier_count > 0 ? Eigen::Vector3d(sum / inlier_count) : Eigen::Vector3d::Zero();
  }
  result.inlier_count = inlier_count;
  if (inlier_count < 3 || inlier_count < options.min_inlier_fraction * static_cast<double>(finite_count)) {
    result.status = TableStatus::kNoTable;
    return result;
  }
  // The sensor looks at the table from above: orient the normal toward it.
  if (n.dot(sensor_C) + offset < 0) {
    n = -n;
    offset = -offset;
  }
  result.rms_m = std::sqrt(sum_sq / inlier_count);
  result.normal_C = n;
  result.offset_m = offset;

  Eigen::Vector3d x_axis = Eigen::Vector3d::UnitX() - n.x() * n;
  if (x_axis.norm() < 1e-3) x_axis = Eigen::Vector3d::UnitY() - n.y() * n;
  x_axis.normalize();
  const Eigen::Vector3d y_axis = n.cross(x_axis);
  Eigen::Matrix3d R_WC;
  R_WC.row(0) = x_axis.transpose();
  R_WC.row(1) = y_axis.transpose();
  R_WC.row(2) = n.transpose();
  const Eigen::Vector3d origin_C = centroid - (n.dot(centroid) + offset) * n;
  result.X_WC.linear() = R_WC;
  result.X_WC.translation() = -R_WC * origin_C;
  result.status = TableStatus::kFound;
  return result;
}

}  // namespace tangled::perception
