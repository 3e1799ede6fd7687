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

bool Finite(const Eigen::Vector3f& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }

// Least-squares plane through the points with the given indices: the normal is the
// eigenvector of the smallest eigenvalue of their covariance.
bool FitLeastSquares(const std::vector<Eigen::Vector3f>& points, const std::vector<int>& indices,
                     Eigen::Vector3d* normal, Eigen::Vector3d* centroid) {
  if (indices.size() < 3) return false;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i : indices) mean += points[i].cast<double>();
  mean /= static_cast<double>(indices.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i : indices) {
    const Eigen::Vector3d d = points[i].cast<double>() - mean;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  if (solver.info() != Eigen::Success) return false;
  *normal = solver.eigenvectors().col(0).normalized();
  *centroid = mean;
  return normal->allFinite();
}

}  // namespace

TablePlane FitTablePlane(const std::vector<Eigen::Vector3f>& points_C, const TablePlaneOptions& options,
                         const Eigen::Vector3d& sensor_C) {
  Validate(options);
  TablePlane result;
  std::vector<int> finite;
  finite.reserve(points_C.size());
  for (int i = 0; i < static_cast<int>(points_C.size()); ++i)
    if (Finite(points_C[i])) finite.push_back(i);
  result.finite_count = static_cast<int>(finite.size());
  if (finite.size() < 3) {
    result.status = TableStatus::kEmptyCloud;
    return result;
  }

  // RANSAC on an even subsample: a table fills a large part of the view, so a few
  // thousand points decide between hypotheses as well as all of them.
  const int stride = std::max<int>(1, static_cast<int>(finite.size()) / options.max_sample_points);
  std::vector<Eigen::Vector3d> sample;
  for (std::size_t k = 0; k < finite.size(); k += stride) sample.push_back(points_C[finite[k]].cast<double>());
  std::mt19937 rng(options.seed);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(sample.size()) - 1);
  int best_count = 0;
  Eigen::Vector3d best_n = Eigen::Vector3d::UnitZ();
  double best_offset = 0;
  for (int it = 0; it < options.ransac_iterations; ++it) {
    const Eigen::Vector3d& p0 = sample[pick(rng)];
    const Eigen::Vector3d& p1 = sample[pick(rng)];
    const Eigen::Vector3d& p2 = sample[pick(rng)];
    Eigen::Vector3d n = (p1 - p0).cross(p2 - p0);
    const double norm = n.norm();
    // Nearly collinear triples (closer than 1 mm^2 of spanned area) define no plane.
    if (!(norm > 1e-6)) continue;
    n /= norm;
    const double offset = -n.dot(p0);
    int count = 0;
    for (const auto& p : sample)
      if (std::abs(n.dot(p) + offset) < options.inlier_distance_m) ++count;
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
  std::vector<int> inliers;
  // Refinement on 20000 evenly spread points: a plane from their inliers is as good as
  // from all of them, and each round then costs a fifteenth of a pass over a VGA cloud.
  std::vector<int> spread;
  {
    const std::size_t spread_stride = std::max<std::size_t>(1, finite.size() / 20000);
    for (std::size_t k = 0; k < finite.size(); k += spread_stride) spread.push_back(finite[k]);
  }
  for (int round = 0; round < options.refinement_rounds; ++round) {
    inliers.clear();
    for (int i : spread)
      if (std::abs(n.dot(points_C[i].cast<double>()) + offset) < options.inlier_distance_m) inliers.push_back(i);
    Eigen::Vector3d n_ls, c_ls;
    if (!FitLeastSquares(points_C, inliers, &n_ls, &c_ls)) break;
    n = n_ls;
    centroid = c_ls;
    offset = -n.dot(centroid);
  }
  // The inliers among all points, in single precision (their distances are compared with
  // millimetres, far above float's resolution at table distances).
  inliers.clear();
  {
    const Eigen::Vector3f nf = n.cast<float>();
    const float of = static_cast<float>(offset), tol = static_cast<float>(options.inlier_distance_m);
    for (int i : finite)
      if (std::abs(nf.dot(points_C[i]) + of) < tol) inliers.push_back(i);
  }
  if (options.refinement_rounds == 0 || centroid.isZero()) {
    centroid = Eigen::Vector3d::Zero();
    for (int i : inliers) centroid += points_C[i].cast<double>();
    if (!inliers.empty()) centroid /= static_cast<double>(inliers.size());
  }
  result.inlier_count = static_cast<int>(inliers.size());
  if (inliers.size() < 3 ||
      inliers.size() < options.min_inlier_fraction * static_cast<double>(finite.size())) {
    result.status = TableStatus::kNoTable;
    return result;
  }
  // The sensor looks at the table from above: orient the normal toward it.
  if (n.dot(sensor_C) + offset < 0) {
    n = -n;
    offset = -offset;
  }
  double sum_sq = 0;
  for (int i : inliers) {
    const double d = n.dot(points_C[i].cast<double>()) + offset;
    sum_sq += d * d;
  }
  result.rms_m = std::sqrt(sum_sq / static_cast<double>(inliers.size()));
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
