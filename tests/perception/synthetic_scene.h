// Synthetic RGB-D views of a rope on a table, for the perception and inference tests and
// the benchmark until (and besides) the simulator: a pinhole camera (Kinect v1
// intrinsics) looks at a table plane and a tube of given diameter around a 3D
// centreline; depth gets Kinect-like axial noise (sigma = 1.425e-3 z^2, Khoshelham &
// Elberink 2012) and random dropout. Ground truth: the centreline and, for every pixel
// that sees the rope, the arc length of the centreline point it sees.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "tangled/core/geometry.h"
#include "tangled/io/point_cloud.h"

namespace tangled::synthetic {

struct Curve2 {
  std::vector<Vec2> points;  // the rope's projection, end A to end B (meters)
};

// How the strands are stacked at the crossings of a curve laid on the table.
enum class Stacking { kAlternating, kRandom, kFirstVisitOver };

struct SceneOptions {
  double rope_diameter_m = 0.008;
  double camera_height_m = 0.9;  // optical centre above the table
  double camera_tilt_deg = 0;    // optical axis from the vertical, tilted toward +y
  double noise_scale = 1.0;      // multiplies the Kinect axial noise sigma
  double dropout = 0.02;         // share of pixels without a reading
  bool clutter_box = false;      // a 8x8x12 cm box near a corner of the table
  bool table_only = false;       // no rope at all
  double table_half_x_m = 0.5, table_half_y_m = 0.38;  // table extent around the origin
  double floor_z_m = -0.75;      // the floor beyond the table's edges
  std::uint32_t seed = 1;
};

struct Scene {
  io::PointCloud cloud;                      // organised 640x480, camera frame, NaN = none
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();  // camera -> table frame
  Polyline3 centerline_W;                    // end A to end B
  std::vector<double> centerline_s;          // arc length of each centreline point
  std::vector<double> pixel_arclength;       // per pixel; -1 where not rope
  double rope_diameter_m = 0;
};

// Resamples a polyline to points `spacing` apart along its length.
inline std::vector<Vec2> Resample(const std::vector<Vec2>& in, double spacing) {
  std::vector<Vec2> out;
  if (in.empty()) return out;
  out.push_back(in.front());
  double carry = 0;
  for (std::size_t i = 1; i < in.size(); ++i) {
    Vec2 a = in[i - 1];
    const Vec2 b = in[i];
    double len = (b - a).norm();
    while (carry + len >= spacing) {
      const double t = (spacing - carry) / len;
      a = a + t * (b - a);
      out.push_back(a);
      len = (b - a).norm();
      carry = 0;
    }
    carry += len;
  }
  if ((out.back() - in.back()).norm() > 0.3 * spacing) out.push_back(in.back());
  return out;
}

inline Curve2 Straight(double length_m = 0.6) {
  return {Resample({Vec2(-length_m / 2, 0), Vec2(length_m / 2, 0)}, 0.002)};
}

inline Curve2 SCurve(double length_m = 0.6, double amplitude_m = 0.08) {
  std::vector<Vec2> p;
  for (int i = 0; i <= 400; ++i) {
    const double x = -length_m / 2 + length_m * i / 400.0;
    p.emplace_back(x, amplitude_m * std::sin(2 * M_PI * (x / length_m) * 1.5));
  }
  return {Resample(p, 0.002)};
}

// An "alpha" curve with one crossing at the origin.
inline Curve2 Loop(double scale_m = 0.12) {
  std::vector<Vec2> p;
  for (int i = 0; i <= 600; ++i) {
    const double t = -1.7 + 3.4 * i / 600.0;
    p.emplace_back(scale_m * (t * t - 1), scale_m * 0.8 * t * (t * t - 1));
  }
  return {Resample(p, 0.002)};
}

// The standard trefoil projection (three crossings), cut open at a lobe tip with
// straight tails; alternating stacking makes it an open overhand knot.
inline Curve2 Trefoil(double scale_m = 0.045, double tail_m = 0.12) {
  std::vector<Vec2> p;
  const double t0 = M_PI + 0.18, t1 = 3 * M_PI - 0.18;  // the lobe tip at t = pi
  auto at = [&](double t) -> Vec2 { return Vec2(std::sin(t) + 2 * std::sin(2 * t), std::cos(t) - 2 * std::cos(2 * t)) * scale_m; };
  const Vec2 ta = (at(t0 + 1e-4) - at(t0)).normalized(), tb = (at(t1) - at(t1 - 1e-4)).normalized();
  p.push_back(at(t0) - tail_m * ta);
  for (int i = 0; i <= 1200; ++i) p.push_back(at(t0 + (t1 - t0) * i / 1200.0));
  p.push_back(at(t1) + tail_m * tb);
  return {Resample(p, 0.002)};
}

// A random smooth curve: the heading integrates a random smooth curvature.
inline Curve2 RandomCurve(std::uint32_t seed, double length_m = 0.9) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0, 1);
  const int terms = 4;
  double amp[terms], freq[terms], phase[terms];
  for (int k = 0; k < terms; ++k) {
    amp[k] = (uni(rng) * 2 - 1) * 14.0;  // 1/m
    freq[k] = 0.5 + uni(rng) * 2.5;      // cycles per rope length
    phase[k] = uni(rng) * 2 * M_PI;
  }
  std::vector<Vec2> p{Vec2::Zero()};
  double heading = uni(rng) * 2 * M_PI;
  const double ds = 0.002;
  for (double s = 0; s < length_m; s += ds) {
    double kappa = 0;
    for (int k = 0; k < terms; ++k) kappa += amp[k] * std::sin(2 * M_PI * freq[k] * s / length_m + phase[k]);
    heading += kappa * ds;
    p.push_back(p.back() + ds * Vec2(std::cos(heading), std::sin(heading)));
  }
  Vec2 mean = Vec2::Zero();
  for (const auto& q : p) mean += q;
  mean /= static_cast<double>(p.size());
  for (auto& q : p) q -= mean;
  return {p};
}

struct Crossing2 {
  int i = 0, j = 0;          // segment indices, i < j
  double si = 0, sj = 0;     // arc lengths
  Vec2 p = Vec2::Zero();
  double angle_rad = 0;      // between the strands, in (0, pi/2]
};

inline std::vector<double> ArcLength(const std::vector<Vec2>& p) {
  std::vector<double> s(p.size(), 0);
  for (std::size_t i = 1; i < p.size(); ++i) s[i] = s[i - 1] + (p[i] - p[i - 1]).norm();
  return s;
}

inline std::vector<Crossing2> SelfCrossings(const std::vector<Vec2>& p) {
  const auto s = ArcLength(p);
  std::vector<Crossing2> out;
  const int n = static_cast<int>(p.size()) - 1;
  for (int i = 0; i < n; ++i)
    for (int j = i + 2; j < n; ++j) {
      const Vec2 r = p[i + 1] - p[i], q = p[j + 1] - p[j];
      const double den = r.x() * q.y() - r.y() * q.x();
      if (std::abs(den) < 1e-15) continue;
      const Vec2 w = p[j] - p[i];
      const double t = (w.x() * q.y() - w.y() * q.x()) / den, u = (w.x() * r.y() - w.y() * r.x()) / den;
      if (t < 0 || t >= 1 || u < 0 || u >= 1) continue;
      Crossing2 c;
      c.i = i;
      c.j = j;
      c.si = s[i] + t * r.norm();
      c.sj = s[j] + u * q.norm();
      c.p = p[i] + t * r;
      c.angle_rad = std::acos(std::min(1.0, std::abs(r.normalized().dot(q.normalized()))));
      out.push_back(c);
    }
  return out;
}

// Whether a curve makes a clean scene for a rope of diameter d: crossings at more than
// 35 degrees, 5 d apart along the rope and from the ends, and strands that do not touch
// away from crossings.
inline bool WellSeparated(const std::vector<Vec2>& p, double d) {
  const auto s = ArcLength(p);
  const auto crossings = SelfCrossings(p);
  std::vector<double> events;
  for (const auto& c : crossings) {
    if (c.angle_rad < 35 * M_PI / 180) return false;
    events.push_back(c.si);
    events.push_back(c.sj);
  }
  std::sort(events.begin(), events.end());
  for (std::size_t k = 0; k < events.size(); ++k) {
    if (k > 0 && events[k] - events[k - 1] < 5 * d) return false;
    if (events[k] < 5 * d || s.back() - events[k] < 5 * d) return false;
  }
  auto near_crossing = [&](double si) {
    for (double e : events)
      if (std::abs(si - e) < 3.5 * d) return true;
    return false;
  };
  for (std::size_t i = 0; i < p.size(); i += 2)
    for (std::size_t j = i + 2; j < p.size(); j += 2) {
      if (s[j] - s[i] < 6 * d) continue;
      if ((p[i] - p[j]).norm() < 1.6 * d && !(near_crossing(s[i]) && near_crossing(s[j]))) return false;
    }
  return true;
}

// The 3D centreline of a curve laid on the table: the tube rests on the table
// (centre at d/2) except where it is the over strand of a crossing, where it rises
// smoothly to rest on the under strand (centre at 3d/2).
inline Polyline3 LayOnTable(const Curve2& curve, double d, Stacking stacking, std::uint32_t seed = 1) {
  const auto& p = curve.points;
  const auto s = ArcLength(p);
  auto crossings = SelfCrossings(p);
  std::mt19937 rng(seed);
  std::vector<double> over_s;
  if (stacking == Stacking::kAlternating) {
    std::vector<std::pair<double, int>> events;
    for (int k = 0; k < static_cast<int>(crossings.size()); ++k) {
      events.emplace_back(crossings[k].si, k);
      events.emplace_back(crossings[k].sj, k);
    }
    std::sort(events.begin(), events.end());
    std::vector<int> seen(crossings.size(), 0);
    for (std::size_t e = 0; e < events.size(); ++e) {
      const int k = events[e].second;
      if (seen[k]++) continue;
      // First visit at an even event index: over there (alternating O/U along the rope).
      over_s.push_back(e % 2 == 0 ? crossings[k].si : crossings[k].sj);
    }
  } else {
    for (const auto& c : crossings) {
      const bool first = stacking == Stacking::kFirstVisitOver || (rng() & 1u);
      over_s.push_back(first ? c.si : c.sj);
    }
  }
  const double sigma = 1.3 * d;
  Polyline3 out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    double lift = 0;
    for (double so : over_s) lift = std::max(lift, std::exp(-0.5 * std::pow((s[i] - so) / sigma, 2)));
    out.emplace_back(p[i].x(), p[i].y(), d / 2 + d * lift);
  }
  return out;
}

namespace internal {
// Ray o + t v (v not unit) against the capsule [a, b] of radius r; returns the smallest
// t > 0 and the parameter along [a, b] of the closest axis point, or t = inf.
inline double RayCapsule(const Vec3& o, const Vec3& v, const Vec3& a, const Vec3& b, double r, double* along) {
  const Vec3 ba = b - a, oa = o - a;
  const double baba = ba.dot(ba), bav = ba.dot(v), baoa = ba.dot(oa), voa = v.dot(oa), oaoa = oa.dot(oa),
               vv = v.dot(v);
  const double qa = baba * vv - bav * bav, qb = baba * voa - baoa * bav, qc = baba * oaoa - baoa * baoa - r * r * baba;
  const double inf = std::numeric_limits<double>::infinity();
  if (qa > 1e-18) {
    const double h = qb * qb - qa * qc;
    if (h >= 0) {
      const double t = (-qb - std::sqrt(h)) / qa;
      const double y = baoa + t * bav;
      if (y > 0 && y < baba && t > 0) {
        *along = y / baba;
        return t;
      }
    }
  }
  double best = inf;
  for (int end = 0; end < 2; ++end) {
    const Vec3 oc = end == 0 ? oa : Vec3(o - b);
    const double hb = v.dot(oc), hc = oc.dot(oc) - r * r, h = hb * hb - vv * hc;
    if (h < 0) continue;
    const double t = (-hb - std::sqrt(h)) / vv;
    if (t > 0 && t < best) {
      best = t;
      *along = end;
    }
  }
  return best;
}
}  // namespace internal

// Renders the view of `centerline_W` (ignored when options.table_only).
inline Scene Render(const Polyline3& centerline_W, const SceneOptions& o) {
  Scene scene;
  scene.rope_diameter_m = o.rope_diameter_m;
  if (!o.table_only) scene.centerline_W = centerline_W;
  const int width = 640, height = 480;
  const double fx = 525, fy = 525, cx = 319.5, cy = 239.5;
  const double tilt = o.camera_tilt_deg * M_PI / 180;
  Eigen::Matrix3d R_WC;  // columns: camera axes in W
  R_WC.col(0) = Vec3(1, 0, 0);
  R_WC.col(2) = Vec3(0, std::sin(tilt), -std::cos(tilt));
  R_WC.col(1) = R_WC.col(2).cross(R_WC.col(0));
  const Vec3 origin_W(0, -o.camera_height_m * std::tan(tilt), o.camera_height_m);
  scene.X_WC.linear() = R_WC;
  scene.X_WC.translation() = origin_W;

  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> depth(width * height, inf);  // camera z of the first hit
  scene.pixel_arclength.assign(width * height, -1);
  auto ray_W = [&](int u, int v) { return Vec3(R_WC * Vec3((u - cx) / fx, (v - cy) / fy, 1)); };
  const Vec3 box_lo(0.30, 0.20, 0), box_hi(0.38, 0.28, 0.12);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const Vec3 dir = ray_W(u, v);  // t along it is the camera-frame depth
      if (dir.z() >= 0) continue;
      double t = -origin_W.z() / dir.z();
      const Vec3 hit = origin_W + t * dir;
      if (std::abs(hit.x()) > o.table_half_x_m || std::abs(hit.y()) > o.table_half_y_m)
        t = (o.floor_z_m - origin_W.z()) / dir.z();
      if (o.clutter_box) {
        double t0 = 0, t1 = inf;
        for (int k = 0; k < 3; ++k) {
          if (std::abs(dir[k]) < 1e-12) {
            if (origin_W[k] < box_lo[k] || origin_W[k] > box_hi[k]) t1 = -1;
            continue;
          }
          double ta = (box_lo[k] - origin_W[k]) / dir[k], tb = (box_hi[k] - origin_W[k]) / dir[k];
          if (ta > tb) std::swap(ta, tb);
          t0 = std::max(t0, ta);
          t1 = std::min(t1, tb);
        }
        if (t0 <= t1 && t0 > 0) t = std::min(t, t0);
      }
      depth[v * width + u] = t;
    }
  if (!o.table_only && centerline_W.size() >= 2) {
    std::vector<double> s(centerline_W.size(), 0);
    for (std::size_t i = 1; i < s.size(); ++i) s[i] = s[i - 1] + (centerline_W[i] - centerline_W[i - 1]).norm();
    scene.centerline_s = s;
    const double r = o.rope_diameter_m / 2;
    const Eigen::Matrix3d R_CW = R_WC.transpose();
    for (std::size_t k = 0; k + 1 < centerline_W.size(); ++k) {
      const Vec3& a = centerline_W[k];
      const Vec3& b = centerline_W[k + 1];
      int u0 = width, u1 = -1, v0 = height, v1 = -1;
      for (int corner = 0; corner < 16; ++corner) {
        const Vec3 p_W = ((corner & 1) ? b : a) + r * Vec3((corner & 2) ? 1 : -1, (corner & 4) ? 1 : -1, (corner & 8) ? 1 : -1);
        const Vec3 p_C = R_CW * (p_W - origin_W);
        if (p_C.z() <= 0) continue;
        const double pu = fx * p_C.x() / p_C.z() + cx, pv = fy * p_C.y() / p_C.z() + cy;
        u0 = std::min(u0, static_cast<int>(std::floor(pu)));
        u1 = std::max(u1, static_cast<int>(std::ceil(pu)));
        v0 = std::min(v0, static_cast<int>(std::floor(pv)));
        v1 = std::max(v1, static_cast<int>(std::ceil(pv)));
      }
      u0 = std::max(u0, 0);
      v0 = std::max(v0, 0);
      u1 = std::min(u1, width - 1);
      v1 = std::min(v1, height - 1);
      for (int v = v0; v <= v1; ++v)
        for (int u = u0; u <= u1; ++u) {
          double along = 0;
          const double t = internal::RayCapsule(origin_W, ray_W(u, v), a, b, r, &along);
          if (t < depth[v * width + u]) {
            depth[v * width + u] = t;
            scene.pixel_arclength[v * width + u] = s[k] + along * (s[k + 1] - s[k]);
          }
        }
    }
  }

  std::mt19937 rng(o.seed);
  std::normal_distribution<double> gauss(0, 1);
  std::uniform_real_distribution<double> uni(0, 1);
  auto& cloud = scene.cloud;
  cloud.width = width;
  cloud.height = height;
  cloud.xyz.resize(width * height);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const int i = v * width + u;
      const double z = depth[i];
      if (!std::isfinite(z) || uni(rng) < o.dropout) {
        cloud.xyz[i] = Eigen::Vector3f(nan, nan, nan);
        scene.pixel_arclength[i] = -1;
        continue;
      }
      const double zn = z + o.noise_scale * 1.425e-3 * z * z * gauss(rng);
      cloud.xyz[i] = Eigen::Vector3f(static_cast<float>((u - cx) / fx * zn), static_cast<float>((v - cy) / fy * zn),
                                     static_cast<float>(zn));
    }
  return scene;
}

}  // namespace tangled::synthetic
