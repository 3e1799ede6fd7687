// Small hand-made segment sets for the move tests: a straight rope cut into 1 cm pieces,
// plus optional outliers.
#pragma once

#include <cmath>

#include "tangled/inference/score.h"
#include "tangled/perception/segmentation.h"

namespace tangled::inference::testing {

// A straight segment from a to b, its heights all the centre's.
inline perception::Segment SegmentBetween(const Vec3& a, const Vec3& b) {
  perception::Segment s;
  s.a_W = a;
  s.b_W = b;
  s.center_W = (a + b) / 2;
  s.direction_W = (b - a).normalized();
  s.length_m = (b - a).norm();
  s.height_m = s.height_a_m = s.height_b_m = s.center_W.z();
  return s;
}

// `count` segments along the x axis: segment i spans [i cm, i cm + 8 mm], 2 mm gaps,
// rope diameter 6 mm. Outliers (if any) follow, far off the line.
inline perception::SegmentSet Line(int count, int outliers = 0) {
  perception::SegmentSet set;
  set.rope_diameter_m = 0.006;
  set.segment_length_m = 0.008;
  auto add = [&](const Vec3& a, const Vec3& b) { set.segments.push_back(SegmentBetween(a, b)); };
  for (int i = 0; i < count; ++i) add(Vec3(0.01 * i, 0, 0.006), Vec3(0.01 * i + 0.008, 0, 0.006));
  for (int k = 0; k < outliers; ++k)
    add(Vec3(0.02 * k, 0.15, 0.006), Vec3(0.02 * k + 0.005, 0.153, 0.006));
  return set;
}

// A line of `count` segments as Line(count), whose rope goes on beyond the last one in a
// curl: `curl` more segments of the same length and pitch, the first `gap_m` beyond the
// line's end and turned `turn_deg` from it, each next one turned `bend_deg` further.
inline perception::SegmentSet LineWithCurl(int count, int curl, double turn_deg, double bend_deg, double gap_m) {
  perception::SegmentSet set = Line(count);
  const double kPi = 3.14159265358979323846;
  double a = turn_deg * kPi / 180;
  Vec3 p(0.01 * (count - 1) + 0.008, 0, 0.006);
  p += Vec3(std::cos(a), std::sin(a), 0) * gap_m;
  for (int j = 0; j < curl; ++j) {
    const Vec3 d(std::cos(a), std::sin(a), 0);
    set.segments.push_back(SegmentBetween(p, p + d * 0.008));
    p += d * 0.01;
    a += bend_deg * kPi / 180;
  }
  return set;
}

inline Ordering Forward(std::initializer_list<int> ids) {
  Ordering o;
  for (int i : ids) o.push_back({i, false});
  return o;
}

inline Ordering Identity(int count) {
  Ordering o;
  for (int i = 0; i < count; ++i) o.push_back({i, false});
  return o;
}

// The ordering read backward (the same rope walked from the other end).
inline Ordering Reversed(const Ordering& o) {
  Ordering r;
  for (auto it = o.rbegin(); it != o.rend(); ++it) r.push_back({it->segment, !it->reversed});
  return r;
}

inline bool SameRope(const Ordering& a, const Ordering& b) { return a == b || a == Reversed(b); }

}  // namespace tangled::inference::testing
