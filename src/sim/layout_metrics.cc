#include "tangled/sim/layout_metrics.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "tangled/core/error.h"

namespace tangled::sim {
namespace {

// Point of the polyline at arc length s (clamped), with cumulative lengths `s_of`.
Vec3 PointAtArc(const Polyline3& p, const std::vector<double>& s_of, double s) {
  s = std::clamp(s, 0.0, s_of.back());
  const auto it = std::upper_bound(s_of.begin(), s_of.end(), s);
  const std::size_t i = std::min<std::size_t>(std::max<std::ptrdiff_t>(it - s_of.begin(), 1), p.size() - 1);
  const double len = s_of[i] - s_of[i - 1];
  const double t = len > 0 ? (s - s_of[i - 1]) / len : 0.0;
  return (1 - t) * p[i - 1] + t * p[i];
}

}  // namespace

double LayoutMetrics::min_crossing_spacing_d() const {
  double m = std::numeric_limits<double>::infinity();
  for (double v : nearest_crossing_d) m = std::min(m, v);
  return m;
}

double LayoutMetrics::min_crossing_angle_deg() const {
  double m = std::numeric_limits<double>::infinity();
  for (double v : crossing_angle_deg) m = std::min(m, v);
  return m;
}

LayoutMetrics MeasureLayout(const Polyline3& rope_W, const std::vector<knot::RopeCrossing>& crossings,
                            double diameter_m, const LayoutMetricsOptions& options) {
  if (!(diameter_m > 0)) throw Error("MeasureLayout: diameter_m = " + std::to_string(diameter_m) + "; must be > 0");
  if (rope_W.size() < 2) throw Error("MeasureLayout: the rope has fewer than 2 points");
  if (!(options.step_diameters > 0 && options.step_diameters <= 2)) {
    throw Error("LayoutMetricsOptions::step_diameters = " + std::to_string(options.step_diameters) +
                "; must be in (0, 2]");
  }
  if (!(options.same_piece_arc_diameters >= 0) || !(options.crossing_arc_diameters >= 0)) {
    throw Error("LayoutMetricsOptions: same_piece_arc_diameters and crossing_arc_diameters must be >= 0");
  }
  const double d = diameter_m;
  std::vector<double> s_of(rope_W.size(), 0.0);
  for (std::size_t i = 1; i < rope_W.size(); ++i) s_of[i] = s_of[i - 1] + (rope_W[i] - rope_W[i - 1]).norm();
  const double length = s_of.back();

  LayoutMetrics m;
  const std::size_t n = crossings.size();
  for (std::size_t a = 0; a < n; ++a) {
    double nearest = std::numeric_limits<double>::infinity();
    for (std::size_t b = 0; b < n; ++b) {
      if (b != a) nearest = std::min(nearest, (crossings[a].p_xy_m - crossings[b].p_xy_m).norm() / d);
    }
    m.nearest_crossing_d.push_back(nearest);
    // Tangents over one diameter either side, in the table plane.
    auto tangent = [&](double s) -> Vec2 {
      const Vec2 t = (PointAtArc(rope_W, s_of, s + d) - PointAtArc(rope_W, s_of, s - d)).head<2>();
      return t.norm() > 0 ? Vec2(t.normalized()) : Vec2(1, 0);
    };
    const double c = std::min(1.0, std::abs(tangent(crossings[a].s_over_m).dot(tangent(crossings[a].s_under_m))));
    m.crossing_angle_deg.push_back(std::acos(c) * 180.0 / M_PI);
  }

  // Resample the centreline evenly, then every pair of samples far enough apart along the
  // rope and not the two strands near one of their crossings.
  const double step = options.step_diameters * d;
  const int samples = std::max(2, static_cast<int>(std::ceil(length / step)) + 1);
  std::vector<Vec2> p(samples);
  std::vector<double> s(samples);
  for (int i = 0; i < samples; ++i) {
    s[i] = length * i / (samples - 1);
    p[i] = PointAtArc(rope_W, s_of, s[i]).head<2>();
  }
  const double same_piece = options.same_piece_arc_diameters * d;
  const double near_crossing = options.crossing_arc_diameters * d;
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < samples; ++i) {
    for (int j = i + 1; j < samples; ++j) {
      if (s[j] - s[i] < same_piece) continue;
      const double dist = (p[i] - p[j]).norm();
      if (dist - d >= best * d) continue;
      bool crossing_pair = false;
      for (const auto& c : crossings) {
        const bool io = std::abs(s[i] - c.s_over_m) <= near_crossing, iu = std::abs(s[i] - c.s_under_m) <= near_crossing;
        const bool jo = std::abs(s[j] - c.s_over_m) <= near_crossing, ju = std::abs(s[j] - c.s_under_m) <= near_crossing;
        if ((io && ju) || (iu && jo)) {
          crossing_pair = true;
          break;
        }
      }
      if (!crossing_pair) {
        best = (dist - d) / d;
        m.closest_gap_s_m[0] = s[i];
        m.closest_gap_s_m[1] = s[j];
      }
    }
  }
  m.closest_gap_d = best;
  return m;
}

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double rank = std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  return values[static_cast<std::size_t>(std::floor(rank))];
}

}  // namespace tangled::sim
