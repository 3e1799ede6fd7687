#include "curve_util.h"

#include <algorithm>
#include <cmath>

namespace tangled::sim::internal {

double PolylineLength(const Polyline3& curve) {
  double total = 0;
  for (std::size_t i = 1; i < curve.size(); ++i) total += (curve[i] - curve[i - 1]).norm();
  return total;
}

Polyline3 ResampleByChord(const Polyline3& curve, double chord_m, std::vector<double>* where) {
  Polyline3 out;
  if (where) where->clear();
  if (curve.empty()) return out;
  out.push_back(curve.front());
  if (where) where->push_back(0.0);
  std::size_t seg = 0;  // the next point is searched on segments seg, seg+1, ...
  double t_start = 0;   // ... beginning at this parameter of segment seg
  const double r2 = chord_m * chord_m;
  while (seg + 1 < curve.size()) {
    const Vec3& c = out.back();
    bool found = false;
    for (; seg + 1 < curve.size(); ++seg, t_start = 0) {
      const Vec3 a = curve[seg], d = curve[seg + 1] - curve[seg];
      // |a + t d - c|^2 = r^2, smallest root t >= t_start.
      const Vec3 f = a - c;
      const double qa = d.squaredNorm(), qb = 2 * f.dot(d), qc = f.squaredNorm() - r2;
      if (qa <= 0) continue;
      const double disc = qb * qb - 4 * qa * qc;
      if (disc < 0) continue;
      const double sq = std::sqrt(disc);
      for (double t : {(-qb - sq) / (2 * qa), (-qb + sq) / (2 * qa)}) {
        if (t >= t_start - 1e-12 && t <= 1.0) {
          out.push_back(a + t * d);
          if (where) where->push_back(static_cast<double>(seg) + t);
          t_start = t;
          found = true;
          break;
        }
      }
      if (found) break;
    }
    if (!found) break;
  }
  return out;
}

namespace {
double PointSegment2(const Vec2& p, const Vec2& a, const Vec2& b, double* t) {
  const Vec2 d = b - a;
  const double len2 = d.squaredNorm();
  double u = len2 > 0 ? (p - a).dot(d) / len2 : 0;
  u = std::clamp(u, 0.0, 1.0);
  *t = u;
  return (a + u * d - p).squaredNorm();
}
}  // namespace

double SegmentDistanceXY(const Vec3& a0, const Vec3& a1, const Vec3& b0, const Vec3& b1,
                         double* ta, double* tb) {
  const Vec2 p0 = a0.head<2>(), p1 = a1.head<2>(), q0 = b0.head<2>(), q1 = b1.head<2>();
  // Proper intersection: distance 0 at the crossing point.
  const Vec2 r = p1 - p0, s = q1 - q0;
  const double denom = r.x() * s.y() - r.y() * s.x();
  if (std::abs(denom) > 1e-18) {
    const Vec2 w = q0 - p0;
    const double t = (w.x() * s.y() - w.y() * s.x()) / denom;
    const double u = (w.x() * r.y() - w.y() * r.x()) / denom;
    if (t >= 0 && t <= 1 && u >= 0 && u <= 1) {
      *ta = t;
      *tb = u;
      return 0;
    }
  }
  double best = 1e300, t;
  double d;
  if ((d = PointSegment2(p0, q0, q1, &t)) < best) { best = d; *ta = 0; *tb = t; }
  if ((d = PointSegment2(p1, q0, q1, &t)) < best) { best = d; *ta = 1; *tb = t; }
  if ((d = PointSegment2(q0, p0, p1, &t)) < best) { best = d; *ta = t; *tb = 0; }
  if ((d = PointSegment2(q1, p0, p1, &t)) < best) { best = d; *ta = t; *tb = 1; }
  return std::sqrt(best);
}

}  // namespace tangled::sim::internal
