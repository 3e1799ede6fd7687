#include "tangled/core/polyline.h"

#include <algorithm>
#include <limits>
#include <utility>

#include "tangled/core/error.h"

namespace tangled {
namespace {

// The point of segment a-b nearest to p: its parameter t in [0, 1] (0 on a segment of no
// length) and its distance from p.
template <typename Point>
std::pair<double, double> NearestOnSegment(const Point& a, const Point& b, const Point& p) {
  const double len = (b - a).norm();
  const double t = len > 0 ? std::clamp((p - a).dot(b - a) / (len * len), 0.0, 1.0) : 0.0;
  return {t, (a + t * (b - a) - p).norm()};
}

// Arc length of the nearest point of `line` to p, for points of any dimension taken
// from the polyline's vertices by `project`.
template <typename Project, typename Point>
double Nearest(const Polyline3& line, const Point& p, Project project) {
  TANGLED_CHECK(!line.empty(), "NearestArcLength of an empty polyline");
  double best = std::numeric_limits<double>::infinity(), best_s = 0, s = 0;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const Point a = project(line[i]), b = project(line[i + 1]);
    const double len = (b - a).norm();
    const auto [t, dist] = NearestOnSegment(a, b, p);
    if (dist < best) {
      best = dist;
      best_s = s + t * len;
    }
    s += (line[i + 1] - line[i]).norm();
  }
  return best_s;
}

}  // namespace

double PolylineLength(const Polyline3& line) {
  double s = 0;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) s += (line[i + 1] - line[i]).norm();
  return s;
}

Vec3 PointAtArcLength(const Polyline3& line, double s) {
  TANGLED_CHECK(!line.empty(), "PointAtArcLength of an empty polyline");
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const double len = (line[i + 1] - line[i]).norm();
    if (s <= len || i + 2 == line.size())
      return line[i] + std::clamp(s / std::max(len, 1e-12), 0.0, 1.0) * (line[i + 1] - line[i]);
    s -= len;
  }
  return line.back();
}

double NearestArcLength(const Polyline3& line, const Vec3& p) {
  return Nearest(line, p, [](const Vec3& q) { return q; });
}

double NearestArcLength(const Polyline3& line, const Vec2& p) {
  return Nearest(line, p, [](const Vec3& q) -> Vec2 { return q.head<2>(); });
}

std::vector<double> ArcLengthsWithin(const Polyline3& line, const Vec2& p, double radius) {
  std::vector<double> out;
  double best = 0, s = 0;
  bool in_stretch = false;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const auto [t, dist] = NearestOnSegment(Vec2(line[i].head<2>()), Vec2(line[i + 1].head<2>()), p);
    const double len = (line[i + 1] - line[i]).norm();
    if (dist <= radius) {
      if (!in_stretch || dist < best) {
        if (!in_stretch) out.push_back(0);
        best = dist;
        out.back() = s + t * len;
      }
      in_stretch = true;
    } else {
      in_stretch = false;
    }
    s += len;
  }
  if (line.size() == 1 && (line[0].head<2>() - p).norm() <= radius) out.push_back(0);
  return out;
}

}  // namespace tangled
