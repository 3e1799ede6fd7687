// Hand-made ropes for the manipulation and closed-loop tests: a curl (RI), a bigon (RII),
// an overhand knot (node deletion) and one with an end laid across the other, in meters,
// table frame.
#pragma once

#include <cmath>
#include <numbers>

#include "tangled/core/geometry.h"

namespace tangled::test_ropes {

inline constexpr double kDiameter = 0.008;
inline constexpr double kLow = 0.004;   // centre height of a strand lying on the table
inline constexpr double kHigh = 0.012;  // centre height of a strand lying on another

// Appends the straight piece to `to` (excluded start, included end), `n` steps.
inline void LineTo(Polyline3* rope, const Vec3& to, int n = 20) {
  const Vec3 from = rope->back();
  for (int i = 1; i <= n; ++i) rope->push_back(from + (to - from) * (static_cast<double>(i) / n));
}

// A rope with one curl: a prolate cycloid (x = R t - D sin t, D = 2R) loops once around
// t = 0; the pass after the loop (t > 0) lies on the pass before it.
inline Polyline3 CurlRope() {
  Polyline3 rope = {{-0.3, 0.12, kLow}};
  const int n = 400;
  for (int i = 0; i <= n; ++i) {
    const double t = -std::numbers::pi + 2 * std::numbers::pi * i / n;
    rope.push_back({0.03 * t - 0.06 * std::sin(t), 0.06 * (1 - std::cos(t)), t > 0 ? kHigh : kLow});
  }
  LineTo(&rope, {0.3, 0.12, kLow});
  return rope;
}

// A strand along y = 0 with a second one dipping across it twice on top: an RII bigon.
inline Polyline3 BigonRope() {
  Polyline3 rope = {{-0.3, 0, kLow}};
  LineTo(&rope, {0.3, 0, kLow}, 60);
  LineTo(&rope, {0.3, 0.15, kLow});
  LineTo(&rope, {0.08, 0.15, kLow});
  LineTo(&rope, {0.0, -0.06, kHigh});
  LineTo(&rope, {-0.08, 0.15, kLow});
  LineTo(&rope, {-0.3, 0.15, kLow});
  return rope;
}

// An overhand knot: the standard trefoil (x = sin t + 2 sin 2t, y = cos t - 2 cos 2t,
// z = -sin 3t) cut open at the tip of a lobe (t = π/3, radius 3), both ends led straight
// out along that lobe's direction.
inline Polyline3 OverhandRope() {
  Polyline3 rope;
  const int n = 600;
  const double t0 = std::numbers::pi / 3 + 0.25, t1 = t0 + 2 * std::numbers::pi - 0.5;
  for (int i = 0; i <= n; ++i) {
    const double t = t0 + (t1 - t0) * i / n;
    const double x = std::sin(t) + 2 * std::sin(2 * t);
    const double y = std::cos(t) - 2 * std::cos(2 * t);
    rope.push_back({0.04 * x, 0.04 * y, kLow + 0.004 * (1 - std::sin(3 * t))});
  }
  const Vec3 out(0.866 * 0.12, 0.5 * 0.12, 0);
  rope.insert(rope.begin(), Vec3(rope.front() + out));
  rope.front().z() = kLow;
  LineTo(&rope, rope.back() + out);
  rope.back().z() = kLow;
  return rope;
}

// The overhand with end B led on past its tail and across the middle of end A's tail, on
// top of it (as an end threaded back lies across the knot): end A starts beneath it.
inline Polyline3 OverhandWithEndBAcrossEndA() {
  Polyline3 rope = OverhandRope();
  // End A's tail runs from rope[1] (on the knot) out to rope[0].
  const Vec3 mid = 0.5 * (rope[0] + rope[1]);
  const Vec3 along = (rope[0] - rope[1]).normalized();
  Vec3 side(-along.y(), along.x(), 0);
  if (side.dot(mid - rope.back()) < 0) side = -side;  // from B's side of A's tail to the other
  LineTo(&rope, Vec3(mid.x() - 0.03 * side.x(), mid.y() - 0.03 * side.y(), kLow));
  LineTo(&rope, Vec3(mid.x(), mid.y(), kHigh), 10);
  LineTo(&rope, Vec3(mid.x() + 0.06 * side.x(), mid.y() + 0.06 * side.y(), kLow), 20);
  return rope;
}

}  // namespace tangled::test_ropes
