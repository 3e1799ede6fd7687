#include "tangled/perception/perception.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "perception/synthetic_scene.h"
#include "tangled/core/error.h"

namespace tangled::perception {
namespace {

using synthetic::Render;
using synthetic::SceneOptions;
using synthetic::Stacking;

// Angle between the fitted table normal (in camera frame) and the truth.
double NormalErrorDeg(const TablePlane& table, const synthetic::Scene& scene) {
  const Eigen::Vector3d truth_C = scene.X_WC.linear().transpose() * Eigen::Vector3d::UnitZ();
  return std::acos(std::clamp(table.normal_C.dot(truth_C), -1.0, 1.0)) * 180 / M_PI;
}

// Share of segments whose points come from one stretch of rope: their arc lengths, sorted,
// have no gap wider than 2 diameters (two strands at a crossing are decimetres apart along
// the rope), allowing 10 % stray points.
double SegmentPurity(const PerceptionResult& r, const synthetic::Scene& scene) {
  int pure = 0, counted = 0;
  const double d = scene.rope_diameter_m;
  for (const auto& seg : r.segments.segments) {
    std::vector<double> s;
    for (int k : seg.point_indices) {
      const double a = scene.pixel_arclength[r.rope_cloud_index[k]];
      if (a >= 0) s.push_back(a);
    }
    if (s.size() < seg.point_indices.size() / 2) continue;  // mostly not rope: clutter
    ++counted;
    std::sort(s.begin(), s.end());
    std::size_t best = 0, run = 1;
    for (std::size_t k = 1; k < s.size(); ++k) {
      run = (s[k] - s[k - 1] > 2 * d) ? 1 : run + 1;
      best = std::max(best, run);
    }
    best = std::max(best, run);
    if (best >= 0.9 * s.size()) ++pure;
  }
  return counted ? static_cast<double>(pure) / counted : 0;
}

TEST(TablePlane, FindsTheTableUnderTiltedCamerasWithinHalfADegree) {
  for (double tilt : {0.0, 20.0, 40.0}) {
    SceneOptions o;
    o.camera_tilt_deg = tilt;
    o.seed = 7 + static_cast<int>(tilt);
    const auto scene = Render(synthetic::LayOnTable(synthetic::Trefoil(), o.rope_diameter_m, Stacking::kAlternating), o);
    const TablePlane table = FitTablePlane(scene.cloud.xyz);
    ASSERT_EQ(table.status, TableStatus::kFound) << tilt;
    EXPECT_LT(NormalErrorDeg(table, scene), 0.5) << tilt;
    // Camera height above the table: the plane's offset, as the sensor is the origin.
    EXPECT_NEAR(table.offset_m, 0.9, 0.005) << tilt;
  }
}

TEST(TablePlane, EmptyAndAllNanCloudsAreEmpty) {
  EXPECT_EQ(FitTablePlane({}).status, TableStatus::kEmptyCloud);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<Eigen::Vector3f> all_nan(1000, Eigen::Vector3f(nan, nan, nan));
  EXPECT_EQ(FitTablePlane(all_nan).status, TableStatus::kEmptyCloud);
}

TEST(TablePlane, RandomPointsHaveNoTable) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> uni(-1, 1);
  std::vector<Eigen::Vector3f> blob(20000);
  for (auto& p : blob) p = Eigen::Vector3f(uni(rng), uni(rng), 2 + uni(rng));
  EXPECT_EQ(FitTablePlane(blob).status, TableStatus::kNoTable);
}

TEST(TablePlane, RejectsInvalidOptions) {
  TablePlaneOptions o;
  o.inlier_distance_m = -1;
  EXPECT_THROW(FitTablePlane({}, o), Error);
}

TEST(Perceive, ReportsEmptyNoTableAndNoRope) {
  io::PointCloud empty;
  EXPECT_EQ(Perceive(empty).status, PerceptionStatus::kEmptyCloud);

  SceneOptions o;
  o.table_only = true;
  const auto table_only = Render({}, o);
  EXPECT_EQ(Perceive(table_only.cloud).status, PerceptionStatus::kNoRope);

  std::mt19937 rng(5);
  std::uniform_real_distribution<float> uni(-1, 1);
  io::PointCloud blob;
  blob.xyz.resize(20000);
  blob.width = 20000;
  for (auto& p : blob.xyz) p = Eigen::Vector3f(uni(rng), uni(rng), 2 + uni(rng));
  EXPECT_EQ(Perceive(blob).status, PerceptionStatus::kNoTable);
}

TEST(Perceive, MillimetreCloudsAreDetectedAndGiveTheSameRope) {
  SceneOptions o;
  o.seed = 11;
  const auto scene = Render(synthetic::LayOnTable(synthetic::Trefoil(), o.rope_diameter_m, Stacking::kAlternating), o);
  io::PointCloud mm = scene.cloud;
  for (auto& p : mm.xyz) p *= 1000.0f;
  const auto in_m = Perceive(scene.cloud);
  const auto in_mm = Perceive(mm);
  EXPECT_FALSE(in_m.input_in_millimetres);
  EXPECT_TRUE(in_mm.input_in_millimetres);
  ASSERT_EQ(in_mm.status, PerceptionStatus::kOk);
  // Float rounding of the scaled coordinates may move a point or two across a threshold.
  EXPECT_NEAR(static_cast<double>(in_mm.rope_points_W.size()), static_cast<double>(in_m.rope_points_W.size()),
              0.01 * in_m.rope_points_W.size());
}

// Rope points: nearly all pixels that see the rope, and almost nothing else, over seeded
// scenes with tilted cameras, dropout, more noise and a box of clutter near the table edge.
TEST(Perceive, RopePointsAreTheRopeUnderClutterTiltAndDropout) {
  int scenes = 0;
  for (std::uint32_t seed = 1; seed <= 6; ++seed) {
    SceneOptions o;
    o.seed = seed;
    o.camera_tilt_deg = 10.0 * (seed % 4);
    o.dropout = 0.02 + 0.03 * (seed % 3);
    o.noise_scale = 1.0 + 0.25 * (seed % 2);
    o.clutter_box = seed % 2 == 0;
    o.rope_diameter_m = 0.006 + 0.002 * (seed % 4);
    const auto scene = Render(synthetic::LayOnTable(synthetic::Trefoil(), o.rope_diameter_m, Stacking::kAlternating), o);
    const auto r = Perceive(scene.cloud);
    ASSERT_EQ(r.status, PerceptionStatus::kOk) << seed;
    int rope_pixels = 0;
    for (double s : scene.pixel_arclength) rope_pixels += s >= 0;
    int true_positive = 0;
    for (int i : r.rope_cloud_index) true_positive += scene.pixel_arclength[i] >= 0;
    const double recall = static_cast<double>(true_positive) / rope_pixels;
    const double precision = static_cast<double>(true_positive) / r.rope_points_W.size();
    // The rope's lowest visible rim (below min_height) is table-like; the 3x3 median lifts
    // a few table pixels beside the rope's silhouette: both bounded, not zero.
    EXPECT_GT(recall, 0.75) << seed;
    EXPECT_GT(precision, 0.95) << seed;
    EXPECT_NEAR(r.segments.rope_diameter_m, o.rope_diameter_m, 0.3 * o.rope_diameter_m) << seed;
    ++scenes;
  }
  EXPECT_EQ(scenes, 6);
}

// Segments: a few dozen to a few hundred, short, and pure (one strand each) at ≥ 95 %.
TEST(SegmentRope, SegmentsArePureAndShortOverSeededKnots) {
  double purity_sum = 0;
  int scenes = 0;
  for (std::uint32_t seed = 1; seed <= 10; ++seed) {
    SceneOptions o;
    o.seed = 100 + seed;
    o.camera_tilt_deg = 5.0 * (seed % 5);
    o.rope_diameter_m = 0.006 + 0.001 * (seed % 9);
    const auto curve = seed % 2 ? synthetic::Trefoil(0.04 + 0.002 * seed) : synthetic::Loop(0.1 + 0.005 * seed);
    const auto scene = Render(synthetic::LayOnTable(curve, o.rope_diameter_m, Stacking::kAlternating), o);
    const auto r = Perceive(scene.cloud);
    ASSERT_EQ(r.status, PerceptionStatus::kOk);
    const auto& segs = r.segments.segments;
    EXPECT_GE(segs.size(), 24u) << seed;
    EXPECT_LE(segs.size(), 400u) << seed;
    for (const auto& s : segs) EXPECT_LT(s.length_m, 3 * r.segments.segment_length_m) << seed;
    const double purity = SegmentPurity(r, scene);
    EXPECT_GT(purity, 0.9) << seed;
    purity_sum += purity;
    ++scenes;
  }
  EXPECT_GE(purity_sum / scenes, 0.95);
}

// Far from the sensor a Kinect's depth comes in steps of millimetres: on a thick rope
// the heights of neighbouring points then differ by 0 or a whole step, more than the
// height step allowed on a thin one. Segments must still span the rope's width (not
// split it into strips along its height levels, two tracks per strand) and stay pure.
TEST(SegmentRope, QuantisedDepthKeepsOneSegmentAcrossTheRope) {
  for (std::uint32_t seed = 1; seed <= 4; ++seed) {
    SceneOptions o;
    o.seed = 300 + seed;
    o.rope_diameter_m = 0.012 + 0.001 * seed;
    o.noise_scale = 0;  // the steps alone, as a far sensor's rounding leaves them
    const auto curve = seed % 2 ? synthetic::Trefoil(0.06) : synthetic::Loop(0.14);
    auto scene = Render(synthetic::LayOnTable(curve, o.rope_diameter_m, Stacking::kAlternating), o);
    const auto plain = Perceive(scene.cloud);
    ASSERT_EQ(plain.status, PerceptionStatus::kOk);
    // Depth rounded to steps of 3.5 mm (a Kinect's at ~1.9 m), more than 0.2 d, along
    // each pixel's ray.
    const float step = 0.0035f;
    for (auto& p : scene.cloud.xyz)
      if (std::isfinite(p.z())) p *= std::round(p.z() / step) * step / p.z();
    const auto r = Perceive(scene.cloud);
    ASSERT_EQ(r.status, PerceptionStatus::kOk);
    EXPECT_NEAR(r.segments.height_quantum_m, step, 0.6 * step) << seed;
    EXPECT_LE(r.segments.segments.size(), 1.3 * plain.segments.segments.size()) << seed;
    EXPECT_GT(SegmentPurity(r, scene), 0.9) << seed;
  }
}

TEST(SegmentRope, TooFewPointsGiveNoSegments) {
  std::vector<Vec3> p{Vec3(0, 0, 0.005), Vec3(0.001, 0, 0.005)};
  const auto r = SegmentRope(p);
  EXPECT_TRUE(r.segments.empty());
  EXPECT_EQ(r.dropped_points, 2);
}

TEST(SegmentRope, RejectsInvalidOptions) {
  SegmentationOptions o;
  o.max_width_diameters = 0;
  EXPECT_THROW(SegmentRope({}, o), Error);
}

// Where the rope lies on other rope (higher than pile_height_diameters), segments are
// grown shorter (pile_segment_length_diameters): a tube of 8 mm, 40 d long, half of it
// on the table and half lying 1.2 d higher (on another strand), points every 1 mm.
TEST(SegmentRope, SegmentsAreShorterWhereTheRopeLiesOnAPile) {
  const double d = 0.008;
  std::vector<Vec3> points;
  for (double x = 0; x < 40 * d; x += 0.001)
    for (double w = -0.45 * d; w <= 0.451 * d; w += 0.001) {
      const double top = 0.5 * d + std::sqrt(0.25 * d * d - w * w);
      points.emplace_back(x, w, top + (x > 20 * d ? 1.2 * d : 0.0));
    }
  auto mean_lengths = [&](const SegmentationOptions& o, double* table_m, double* pile_m) {
    const auto set = SegmentRope(points, o);
    double sum[2] = {0, 0};
    int count[2] = {0, 0};
    for (const auto& s : set.segments) {
      if (std::abs(s.center_W.x() - 20 * d) < 3 * d) continue;  // the step between the two
      const int k = s.center_W.x() > 20 * d ? 1 : 0;
      sum[k] += s.length_m;
      ++count[k];
    }
    ASSERT_GT(count[0], 3);
    ASSERT_GT(count[1], 3);
    *table_m = sum[0] / count[0];
    *pile_m = sum[1] / count[1];
  };
  SegmentationOptions o;
  o.rope_diameter_m = d;
  double table_m = 0, pile_m = 0;
  mean_lengths(o, &table_m, &pile_m);
  EXPECT_LT(pile_m, 0.7 * table_m);
  EXPECT_LT(pile_m, 1.5 * o.pile_segment_length_diameters * d);
  o.pile_segment_length_diameters = 0;  // off: the same length everywhere
  mean_lengths(o, &table_m, &pile_m);
  EXPECT_NEAR(pile_m, table_m, 0.15 * table_m);
  o.pile_height_diameters = 0;
  EXPECT_THROW(SegmentRope(points, o), Error);
}

}  // namespace
}  // namespace tangled::perception
