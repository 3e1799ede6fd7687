// The over/under judgement of a crossing (JudgeCrossings) on hand-made rope points: the
// heights beside the crossing decide where they differ, the top points at the crossing
// (which strand's segments hold them) where both strands beside it lie on a pile, as in
// the tight knots the moves leave.
#include <gtest/gtest.h>

#include "tangled/core/error.h"
#include "tangled/inference/infer.h"

namespace tangled::inference {
namespace {

constexpr double kD = 0.006;  // rope diameter (meters)

// Strand A along x (over at the origin, lying on a pile: 2 d high everywhere), then
// strand B along y, which dips under A (hidden within 0.5 d of A's axis, 1 d high up to
// `dip_end_d` diameters from the crossing) and beyond lies at `beside_height_d` diameters:
// on the table (0.9) or on a pile as high as A (2). Each strand is 4 segments of 3 d; the
// rope is A then B (one crossing, at the origin, A met first).
struct Scene {
  perception::SegmentSet segments;
  std::vector<Vec3> points;
  Ordering ordering;
};

Scene MakeCrossing(double beside_height_d, double dip_end_d = 1.2) {
  Scene s;
  s.segments.rope_diameter_m = kD;
  s.segments.segment_length_m = 3 * kD;
  for (int strand = 0; strand < 2; ++strand) {
    for (int k = 0; k < 4; ++k) {
      perception::Segment seg;
      const double lo = (-6 + 3 * k) * kD, hi = lo + 3 * kD;
      for (double u = lo + 0.1 * kD; u < hi; u += 0.2 * kD) {
        for (double w = -0.4 * kD; w <= 0.41 * kD; w += 0.2 * kD) {
          double z = 2 * kD;
          if (strand == 1) {
            if (std::abs(u) < 0.5 * kD) continue;  // hidden under A
            z = std::abs(u) < dip_end_d * kD ? 1.0 * kD : beside_height_d * kD;
          }
          const Vec3 p = strand == 0 ? Vec3(u, w, z) : Vec3(w, u, z);
          seg.point_indices.push_back(static_cast<int>(s.points.size()));
          s.points.push_back(p);
        }
      }
      const Vec3 a = strand == 0 ? Vec3(lo, 0, 0) : Vec3(0, lo, 0), b = strand == 0 ? Vec3(hi, 0, 0) : Vec3(0, hi, 0);
      double top = 0;
      for (int i : seg.point_indices) top = std::max(top, s.points[i].z());
      seg.a_W = a + Vec3(0, 0, top);
      seg.b_W = b + Vec3(0, 0, top);
      seg.center_W = (seg.a_W + seg.b_W) / 2;
      seg.direction_W = (b - a).normalized();
      seg.length_m = (b - a).norm();
      seg.height_m = seg.height_a_m = seg.height_b_m = top;
      s.segments.segments.push_back(seg);
      s.ordering.push_back({static_cast<int>(s.segments.segments.size()) - 1, false});
    }
  }
  return s;
}

knot::RopeKnotSummary Judge(const Scene& s, bool with_segments, std::vector<CrossingEvidence>* evidence) {
  Polyline3 rope = RopePolyline(s.segments, s.ordering);
  const CrossingJudgementOptions options;
  return with_segments ? JudgeCrossings(&rope, s.points, s.segments, s.ordering, options, evidence)
                       : JudgeCrossings(&rope, s.points, kD, options, evidence);
}

TEST(JudgeCrossings, BesideHeightsDecideWhereTheUnderStrandLiesOnTheTable) {
  const Scene s = MakeCrossing(0.9);
  for (bool with_segments : {false, true}) {
    std::vector<CrossingEvidence> ev;
    const auto k = Judge(s, with_segments, &ev);
    ASSERT_EQ(k.crossings.size(), 1u);
    EXPECT_LT(k.crossings[0].s_over_m, k.crossings[0].s_under_m) << "A (met first) is over";
    EXPECT_TRUE(ev[0].from_points);
    EXPECT_FALSE(ev[0].from_top) << "clear heights beside the crossing need no vote";
  }
}

TEST(JudgeCrossings, TopPointsAtTheCrossingDecideWhereBothStrandsLieOnAPile) {
  const Scene s = MakeCrossing(2.0);
  std::vector<CrossingEvidence> ev;
  // Beside the crossing both strands read ~2 d: the heights there cannot tell.
  Judge(s, false, &ev);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_LT(std::abs(ev[0].height_first_m - ev[0].height_second_m), 0.3 * kD);
  // The top points at the crossing are A's segments': A is over.
  const auto k = Judge(s, true, &ev);
  ASSERT_EQ(k.crossings.size(), 1u);
  EXPECT_LT(k.crossings[0].s_over_m, k.crossings[0].s_under_m);
  EXPECT_TRUE(ev[0].from_top);
  EXPECT_GT(ev[0].top_votes_first, 3 * ev[0].top_votes_second);
}

TEST(JudgeCrossings, RejectsBadVoteOptions) {
  const Scene s = MakeCrossing(2.0);
  Polyline3 rope = RopePolyline(s.segments, s.ordering);
  std::vector<CrossingEvidence> ev;
  CrossingJudgementOptions o;
  o.top_vote_share = 0.4;
  EXPECT_THROW(JudgeCrossings(&rope, s.points, s.segments, s.ordering, o, &ev), Error);
  o = {};
  o.top_radius_diameters = -1;
  EXPECT_THROW(JudgeCrossings(&rope, s.points, s.segments, s.ordering, o, &ev), Error);
}

}  // namespace
}  // namespace tangled::inference
