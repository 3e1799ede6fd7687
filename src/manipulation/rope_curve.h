// A rope polyline with arc-length look-ups and the 2D (top view) queries the action
// features need. Private to the manipulation module.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "tangled/core/geometry.h"

namespace tangled::manipulation {

inline double DistanceToSegment(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double length2 = ab.squaredNorm();
  const double t = length2 > 0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Whether segments pq and ab cross properly (touching ends do not count).
inline bool SegmentsCross(const Vec2& p, const Vec2& q, const Vec2& a, const Vec2& b) {
  auto cross = [](const Vec2& u, const Vec2& v) { return u.x() * v.y() - u.y() * v.x(); };
  const double d1 = cross(q - p, a - p), d2 = cross(q - p, b - p);
  const double d3 = cross(b - a, p - a), d4 = cross(b - a, q - a);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)) && d1 != 0 && d2 != 0 && d3 != 0 && d4 != 0;
}

class RopeCurve {
 public:
  explicit RopeCurve(const Polyline3& points) : points_(points), s_(points.size(), 0.0) {
    for (std::size_t i = 1; i < points_.size(); ++i) s_[i] = s_[i - 1] + (points_[i] - points_[i - 1]).norm();
  }

  double length() const { return s_.back(); }

  Vec3 PointAt(double s) const {
    const std::size_t i = SegmentAt(s);
    const double span = s_[i + 1] - s_[i];
    const double t = span > 0 ? std::clamp((s - s_[i]) / span, 0.0, 1.0) : 0.0;
    return points_[i] + t * (points_[i + 1] - points_[i]);
  }

  // Unit direction of the top view towards end B at arc length s (averaged over about
  // `window_m` so that one kinked vertex does not decide it).
  Vec2 TangentAt(double s, double window_m = 0.01) const {
    const Vec2 a = PointAt(std::max(s - window_m, 0.0)).head<2>();
    const Vec2 b = PointAt(std::min(s + window_m, length())).head<2>();
    const Vec2 d = b - a;
    return d.norm() > 0 ? Vec2(d.normalized()) : Vec2::UnitX();
  }

  // Distance in the top view from p to the rope outside the arc-length interval [b, e].
  double DistanceOutside(const Vec2& p, double b, double e) const {
    double best = std::numeric_limits<double>::infinity();
    ForEachSegmentOutside(b, e, [&](const Vec2& u, const Vec2& v) {
      best = std::min(best, DistanceToSegment(p, u, v));
    });
    return best;
  }

  // How many rope segments outside [b, e] the top-view segment pq crosses.
  int CrossingsOutside(const Vec2& p, const Vec2& q, double b, double e) const {
    int count = 0;
    ForEachSegmentOutside(b, e, [&](const Vec2& u, const Vec2& v) { count += SegmentsCross(p, q, u, v); });
    return count;
  }

 private:
  std::size_t SegmentAt(double s) const {
    const auto it = std::upper_bound(s_.begin(), s_.end(), s);
    const std::size_t i = it == s_.begin() ? 0 : static_cast<std::size_t>(it - s_.begin()) - 1;
    return std::min(i, points_.size() - 2);
  }

  template <class F>
  void ForEachSegmentOutside(double b, double e, F&& f) const {
    for (std::size_t i = 0; i + 1 < points_.size(); ++i) {
      if (s_[i + 1] > b && s_[i] < e) continue;  // overlaps the manipulated interval
      f(points_[i].head<2>(), points_[i + 1].head<2>());
    }
  }

  Polyline3 points_;
  std::vector<double> s_;
};

}  // namespace tangled::manipulation
