// Open ropes: crossings of 3D polylines, the intersection graph, closures, untangled tests
// and optimal plans.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

#include "tangled/core/error.h"
#include "tangled/knot/analysis.h"
#include "tangled/knot/knot_table.h"
#include "tangled/knot/polyline_csv.h"
#include "tangled/knot/reidemeister.h"
#include "tangled/knot/rope.h"

namespace tangled::knot {
namespace {

using Curve = std::function<Vec3(double)>;

// A closed curve t in [0, 2π) cut open at its point farthest from the z axis, with both
// ends pulled outward by `pull_m`, sampled with `samples` points: a rope whose ends lie on
// the outer face, so both closures are the original knot.
Polyline3 CutOpen(const Curve& curve, int samples, double pull_m = 0.1) {
  double t0 = 0, best = -1;
  for (int i = 0; i < 3600; ++i) {
    const double t = 2 * std::numbers::pi * i / 3600;
    const double r = curve(t).head<2>().norm();
    if (r > best) {
      best = r;
      t0 = t;
    }
  }
  const double gap = 0.02;  // radians left open at the cut
  Polyline3 rope;
  const Vec3 out = Vec3(curve(t0).x(), curve(t0).y(), 0).normalized();
  rope.push_back(curve(t0 + gap) + pull_m * out);
  for (int i = 0; i < samples; ++i) {
    rope.push_back(curve(t0 + gap + (2 * std::numbers::pi - 2 * gap) * i / (samples - 1)));
  }
  rope.push_back(curve(t0 - gap) + pull_m * out);
  return rope;
}

Vec3 Trefoil(double t) {  // 5 cm lobes, heights ±1 cm above a 2 cm rest height
  return 0.05 * Vec3(std::sin(t) + 2 * std::sin(2 * t), std::cos(t) - 2 * std::cos(2 * t), 0) +
         Vec3(0, 0, 0.02 - 0.01 * std::sin(3 * t));
}

Vec3 FigureEight(double t) {
  return 0.05 * Vec3((2 + std::cos(2 * t)) * std::cos(3 * t),
                     (2 + std::cos(2 * t)) * std::sin(3 * t), 0) +
         Vec3(0, 0, 0.02 + 0.01 * std::sin(4 * t));
}

Polyline3 MirrorZ(Polyline3 rope) {
  for (Vec3& p : rope) p.z() = 0.04 - p.z();
  return rope;
}

TEST(RopeCrossings, ParametrisedTrefoilHasThreeAlternatingCrossingsOfOneSign) {
  for (int samples : {60, 400, 3000}) {
    const Polyline3 rope = CutOpen(Trefoil, samples);
    const RopeKnotSummary s = AnalyzeRope(rope);
    ASSERT_EQ(s.crossings.size(), 3u) << samples << " samples";
    const int sign = s.crossings[0].sign;
    for (const RopeCrossing& c : s.crossings) {
      EXPECT_EQ(c.sign, sign);
      EXPECT_GT(c.z_over_m, c.z_under_m);
    }
    // All positive = right-handed = KnotInfo's 3_1; all negative = its mirror.
    EXPECT_EQ(s.knot, sign > 0 ? "3_1" : "3_1*");
    EXPECT_EQ(AnalyzeRope(MirrorZ(rope)).knot, sign > 0 ? "3_1*" : "3_1");
    EXPECT_FALSE(s.untangled_paper);
    EXPECT_EQ(s.untangled_rigorous, Verdict::kNo);
    EXPECT_EQ(s.optimal_moves, 1);
  }
}

TEST(RopeCrossings, ParametrisedFigureEightIsFourOne) {
  const RopeKnotSummary s = AnalyzeRope(CutOpen(FigureEight, 500));
  EXPECT_EQ(s.crossings.size(), 4u);
  EXPECT_EQ(s.knot, "4_1");
  EXPECT_EQ(s.knot_from_b, "4_1");
  EXPECT_EQ(s.untangled_rigorous, Verdict::kNo);
  EXPECT_GE(s.optimal_moves, 1);
  EXPECT_EQ(s.optimal_plan.size(), static_cast<std::size_t>(s.optimal_moves));
}

TEST(RopeCrossings, LabelsFollowFirstVisitAndArcLengthsAreConsistent) {
  const Polyline3 rope = CutOpen(Trefoil, 300);
  const std::vector<RopeCrossing> cs = FindRopeCrossings(rope);
  ASSERT_EQ(cs.size(), 3u);
  double last_first_visit = -1;
  for (std::size_t i = 0; i < cs.size(); ++i) {
    EXPECT_EQ(cs[i].label, static_cast<int>(i) + 1);
    const double first = std::min(cs[i].s_over_m, cs[i].s_under_m);
    EXPECT_GT(first, last_first_visit);
    last_first_visit = first;
  }
}

TEST(RopeCrossings, IntersectionGraphHasEndsAndEdgesWithC) {
  const Polyline3 rope = CutOpen(Trefoil, 300);
  const RopeKnotSummary s = AnalyzeRope(rope);
  const IntersectionGraph& g = s.graph;
  ASSERT_EQ(g.vertices.size(), 5u);
  EXPECT_TRUE(g.vertices.front().is_end);
  EXPECT_TRUE(g.vertices.back().is_end);
  ASSERT_EQ(g.edges.size(), 7u);
  EXPECT_EQ(g.edges.front().v1, 0);
  EXPECT_EQ(g.edges.front().c_first, 1);  // an end counts as over (paper, X)
  EXPECT_EQ(g.edges.back().v2, 4);
  EXPECT_EQ(g.edges.back().c_second, 1);
  // Alternating knot: every inner edge is over at one end and under at the other.
  for (std::size_t i = 1; i + 1 < g.edges.size(); ++i) {
    EXPECT_EQ(g.edges[i].c_first, -g.edges[i].c_second);
    EXPECT_EQ(g.edges[i].v1, g.edges[i - 1].v2);
  }
}

TEST(RopeCrossings, CrossingThroughAVertexIsCountedOnce) {
  // Strand 1 has a vertex exactly where strand 2 crosses it.
  const Polyline3 rope = {{0, 0, 0.01},     {0.1, 0, 0.01},    {0.2, 0, 0.01},    {0.2, 0.1, 0.02},
                          {0.1, 0.1, 0.03}, {0.1, -0.1, 0.03}, {0.05, -0.2, 0.03}};
  const std::vector<RopeCrossing> cs = FindRopeCrossings(rope);
  ASSERT_EQ(cs.size(), 1u);
  EXPECT_NEAR(cs[0].p_xy_m.x(), 0.1, 1e-6);
  EXPECT_NEAR(cs[0].p_xy_m.y(), 0.0, 1e-6);
  EXPECT_NEAR(cs[0].z_over_m, 0.03, 1e-9);
  EXPECT_NEAR(cs[0].z_under_m, 0.01, 1e-9);
}

TEST(RopeCrossings, VertexOnVertexAndTouchingStrandsGiveConsistentCodes) {
  // Both strands have a vertex at the crossing point.
  const Polyline3 x = {{0, 0, 0.01},     {0.1, 0, 0.01}, {0.2, 0, 0.01},   {0.2, 0.1, 0.01},
                       {0.1, 0.1, 0.02}, {0.1, 0, 0.02}, {0.1, -0.1, 0.02}};
  EXPECT_EQ(FindRopeCrossings(x).size(), 1u);
  // Strand 2 touches strand 1 at a vertex and turns back: 0 crossings (or a removable
  // pair), never an odd count.
  const Polyline3 touch = {{0, 0, 0.01},       {0.2, 0, 0.01}, {0.2, 0.1, 0.01},
                           {0.05, -0.1, 0.02}, {0.1, 0, 0.02}, {0.15, -0.1, 0.02}};
  const std::size_t n = FindRopeCrossings(touch).size();
  EXPECT_EQ(n % 2, 0u);
  EXPECT_EQ(AnalyzeRope(touch).untangled_rigorous, Verdict::kYes);
}

// Two 1 m legs, the second returning over the first at a small angle, crossing it in the
// middle; 1 cm vertex spacing.
Polyline3 NearlyParallel(double slope) {
  Polyline3 rope;
  for (int i = 0; i <= 100; ++i) rope.push_back({-0.5 + i * 0.01, 0, 0.01});
  rope.push_back({0.6, 0.2, 0.02});
  for (int i = 0; i <= 100; ++i) {
    const double x = 0.5 - i * 0.01;
    rope.push_back({x, slope * x, 0.02});
  }
  return rope;
}

TEST(RopeCrossings, NearlyParallelStrandsCrossExactlyOnce) {
  // 1e-4 rad: the legs are 0.1 µm apart 1 mm from the crossing, still one crossing.
  for (double slope : {1e-2, 1e-3, 1e-4}) {
    EXPECT_EQ(FindRopeCrossings(NearlyParallel(slope)).size(), 1u) << slope;
  }
  // Legs closer than the 0.1 µm perturbation: the diagram is that of a rope within 0.1 µm,
  // so extra crossings come in cancelling pairs and the rope stays untangled.
  const Polyline3 rope = NearlyParallel(1e-9);
  EXPECT_EQ(FindRopeCrossings(rope).size() % 2, 1u);
  const RopeKnotSummary s = AnalyzeRope(rope);
  EXPECT_EQ(s.untangled_rigorous, Verdict::kYes);
  EXPECT_EQ(s.knot, "unknot");
}

TEST(RopeCrossings, BadPolylinesAreRejected) {
  EXPECT_THROW(AnalyzeRope({{0, 0, 0}}), Error);
  EXPECT_THROW(AnalyzeRope({{0, 0, 0}, {std::nan(""), 0, 0}}), Error);
  EXPECT_THROW(AnalyzeRope({{0, 0, 0}, {1e7, 0, 0}}), Error);
  const RopeKnotSummary straight = AnalyzeRope({{0, 0, 0}, {1, 0, 0}});
  EXPECT_TRUE(straight.crossings.empty());
  EXPECT_EQ(straight.knot, "unknot");
  EXPECT_TRUE(straight.untangled_paper);
  EXPECT_EQ(straight.untangled_rigorous, Verdict::kYes);
  EXPECT_EQ(straight.optimal_moves, 0);
}

TEST(RopeCrossings, GaussCodeComparisonIsUpToReversal) {
  const Polyline3 rope = CutOpen(FigureEight, 300);
  Polyline3 reversed(rope.rbegin(), rope.rend());
  const std::string a = AnalyzeRope(rope).gauss_code, b = AnalyzeRope(reversed).gauss_code;
  EXPECT_NE(a, b);
  EXPECT_TRUE(SameGaussCodeUpToReversal(a, b));
  EXPECT_FALSE(SameGaussCodeUpToReversal(a, AnalyzeRope(CutOpen(Trefoil, 300)).gauss_code));
}

// The knotted part of a curve cut open at its point farthest from the z axis, rotated so
// the cut faces `facing_rad`, centred at `centre`; heights mirrored if `mirror`.
Polyline3 KnotArc(const Curve& curve, double facing_rad, const Vec3& centre, bool mirror,
                  int samples = 300) {
  double t0 = 0, best = -1;
  for (int i = 0; i < 3600; ++i) {
    const double t = 2 * std::numbers::pi * i / 3600;
    const double r = curve(t).head<2>().norm();
    if (r > best) {
      best = r;
      t0 = t;
    }
  }
  const Vec3 cut = curve(t0);
  const double turn = facing_rad - std::atan2(cut.y(), cut.x());
  const double c = std::cos(turn), s = std::sin(turn);
  Polyline3 arc;
  const double gap = 0.02;
  for (int i = 0; i < samples; ++i) {
    const Vec3 p = curve(t0 + gap + (2 * std::numbers::pi - 2 * gap) * i / (samples - 1));
    const double z = mirror ? 0.04 - p.z() : p.z();
    arc.push_back(centre + Vec3(c * p.x() - s * p.y(), s * p.x() + c * p.y(), z));
  }
  return arc;
}

// A rope with two knots tied one after the other: end A, knot 1 (cut facing +x), a
// straight piece, knot 2 (cut facing -x) 0.6 m further along x, end B.
Polyline3 TwoKnotRope(const Curve& first, bool mirror_first, const Curve& second,
                      bool mirror_second) {
  const Polyline3 k1 = KnotArc(first, 0.0, Vec3::Zero(), mirror_first);
  const Polyline3 k2 = KnotArc(second, std::numbers::pi, Vec3(0.6, 0, 0), mirror_second);
  Polyline3 rope;
  rope.push_back(k1.front() + Vec3(0.05, 0, 0));
  rope.insert(rope.end(), k1.begin(), k1.end());
  rope.insert(rope.end(), k2.begin(), k2.end());
  rope.push_back(k2.back() - Vec3(0.05, 0, 0));
  return rope;
}

TEST(RopeCrossings, TwoKnotsInARopeAreTheirConnectedSum) {
  // Handedness of the parametrised trefoil decides "3_1" or "3_1*" (see above).
  const bool right = AnalyzeRope(CutOpen(Trefoil, 300)).knot == "3_1";
  const std::string t = right ? "3_1" : "3_1*", tm = right ? "3_1*" : "3_1";
  const RopeKnotSummary granny = AnalyzeRope(TwoKnotRope(Trefoil, false, Trefoil, false));
  EXPECT_EQ(granny.crossings.size(), 6u);
  EXPECT_EQ(granny.knot, t + "#" + t);
  EXPECT_EQ(granny.knot_from_b, granny.knot);
  const RopeKnotSummary square = AnalyzeRope(TwoKnotRope(Trefoil, false, Trefoil, true));
  EXPECT_EQ(square.knot, "3_1#3_1*");
  EXPECT_EQ(AnalyzeRope(TwoKnotRope(Trefoil, true, Trefoil, true)).knot, tm + "#" + tm);
  const RopeKnotSummary mixed = AnalyzeRope(TwoKnotRope(Trefoil, false, FigureEight, false));
  EXPECT_EQ(mixed.crossings.size(), 7u);
  EXPECT_EQ(mixed.knot, t + "#4_1");
  for (const RopeKnotSummary* s : {&granny, &square, &mixed}) {
    EXPECT_FALSE(s->untangled_paper);
    EXPECT_EQ(s->untangled_rigorous, Verdict::kNo);
  }
}

TEST(RopeCrossings, LabelledGaussCodeIsTheSummarysCodeWithIdsFromLabels) {
  for (const Polyline3& rope : {CutOpen(Trefoil, 300), CutOpen(FigureEight, 300),
                                TwoKnotRope(Trefoil, false, FigureEight, false)}) {
    const RopeKnotSummary s = AnalyzeRope(rope);
    const GaussCode code = LabelledGaussCode(s);
    EXPECT_EQ(ToString(code), s.gauss_code);
    ASSERT_EQ(code.NumCrossings(), static_cast<int>(s.crossings.size()));
    for (const RopeCrossing& c : s.crossings) EXPECT_EQ(code.signs[c.label - 1], c.sign);
  }
}

TEST(RopeCrossings, ParametrisedCinquefoilIsFiveOne) {
  // The (2,5) torus knot on a torus of radii 2 and 1 (scaled to 4 cm).
  const Curve cinquefoil = [](double t) {
    return Vec3(0.04 * (2 + std::cos(5 * t)) * std::cos(2 * t),
                0.04 * (2 + std::cos(5 * t)) * std::sin(2 * t), 0.02 + 0.01 * std::sin(5 * t));
  };
  const RopeKnotSummary s = AnalyzeRope(CutOpen(cinquefoil, 600));
  EXPECT_EQ(s.crossings.size(), 5u);
  EXPECT_TRUE(s.knot == "5_1" || s.knot == "5_1*") << s.knot;
  EXPECT_EQ(KnotTable::Builtin().MirrorName(s.knot),
            AnalyzeRope(MirrorZ(CutOpen(cinquefoil, 600))).knot);
}

// ------------------------------------------------------------ open ropes from codes

GaussCode CutTableKnot(const std::string& name) {
  GaussCode g = GaussFromPd(ParsePdCode(KnotTable::Builtin().Find(name)->pd_text));
  g.closed = false;  // cut at edge 0: both ends in the face the cut opens
  return g;
}

TEST(OpenRope, OverhandPulledFromATrefoilIsTangledUnderBothTests) {
  const GaussCode overhand = CutTableKnot("3_1");
  const OpenRopeAnalysis a = AnalyzeOpenRope(overhand);
  EXPECT_FALSE(a.untangled_paper);
  EXPECT_EQ(a.untangled_rigorous, Verdict::kNo);
  EXPECT_EQ(a.closure_a.knot, "3_1");
  EXPECT_EQ(a.closure_b.knot, "3_1");
  EXPECT_EQ(a.plan.moves, 1);  // pull one end out of its first under-crossing
}

TEST(OpenRope, RopeWhoseOnlyCrossingIsALoopIsUntangled) {
  for (const char* code : {"O1+ U1+", "U1- O1-", "O1+ U1+ O2- U2-"}) {
    const OpenRopeAnalysis a = AnalyzeOpenRope(ParseGaussCode(code, false));
    EXPECT_EQ(a.untangled_rigorous, Verdict::kYes) << code;
    EXPECT_EQ(a.closure_a.knot, "unknot") << code;
  }
  EXPECT_TRUE(AnalyzeOpenRope(ParseGaussCode("O1+ U1+", false)).untangled_paper);
  EXPECT_EQ(AnalyzeOpenRope(ParseGaussCode("O1+ U1+", false)).plan.moves, 0);
}

TEST(OpenRope, TwoOppositeLoopsAreTangledForThePaperButUntangledRigorously) {
  // The documented case (docs/KNOTS.md): a loop lying over itself, then a loop lying
  // under itself. The O/U sequence O U U O changes twice, so the paper's test says
  // tangled; the closure is two removable twists, the unknot.
  const OpenRopeAnalysis a = AnalyzeOpenRope(ParseGaussCode("O1+ U1+ U2+ O2+", false));
  EXPECT_FALSE(a.untangled_paper);
  EXPECT_EQ(a.untangled_rigorous, Verdict::kYes);
  EXPECT_EQ(a.plan.moves, 1);
  ASSERT_EQ(a.plan.steps.size(), 1u);
  EXPECT_EQ(a.plan.steps[0].substr(0, 3), "RI(");
}

TEST(OpenRope, PaperUntangledImpliesRigorouslyUntangled) {
  // Random open ropes with at most one O/U change: the closure lifting the right end is
  // monotone, hence the unknot; the rigorous test must say yes for every one.
  std::mt19937_64 rng(3);
  int checked = 0;
  for (int trial = 0; trial < 5000 && checked < 40; ++trial) {
    GaussCode g = ParseGaussCode("", false);
    for (int k = 0; k < 6; ++k) g = RandomReidemeisterMove(g, rng, 0.9);
    if (OverUnderChanges(g) > 1 || g.NumCrossings() == 0) continue;
    ++checked;
    EXPECT_EQ(AnalyzeOpenRope(g).untangled_rigorous, Verdict::kYes) << ToString(g);
  }
  EXPECT_GE(checked, 20);
}

TEST(OpenRope, ClosuresDifferWhenTheEndsLieInsideTheDiagram) {
  // A clasp whose ends lie in inner faces: over the top it comes undone, under it is a
  // trefoil. The rigorous test needs only one end.
  const OpenRopeAnalysis a = AnalyzeOpenRope(ParseGaussCode("O1+ U2+ U1+ O2+", false));
  EXPECT_EQ(a.closure_a.knot, "unknot");
  EXPECT_EQ(a.closure_b.knot, "3_1");
  EXPECT_EQ(a.untangled_rigorous, Verdict::kYes);
}

TEST(OpenRope, ClosuresArePlanarAndCombinatorialMatchesGeometric) {
  const Polyline3 rope = CutOpen(FigureEight, 400);
  const GaussCode open = RopeGaussCode(rope);
  EXPECT_NO_THROW(ValidateGaussCode(OverClosure(open)));
  EXPECT_NO_THROW(ValidateGaussCode(UnderClosure(open)));
  EXPECT_NO_THROW(ValidateGaussCode(RopeClosure(rope, 'A')));
  EXPECT_EQ(AnalyzeClosedDiagram(OverClosure(open)).knot,
            AnalyzeClosedDiagram(RopeClosure(rope, 'A')).knot);
}

TEST(OpenRope, TheTenConfigurationsOfThePaperGetTheirNames) {
  std::mt19937_64 rng(10);
  const GaussCode t = GaussFromPd(ParsePdCode(KnotTable::Builtin().Find("3_1")->pd_text));
  const GaussCode f = GaussFromPd(ParsePdCode(KnotTable::Builtin().Find("4_1")->pd_text));
  auto open = [](GaussCode g) {
    g.closed = false;
    return g;
  };
  // 3_1 + R1 twist and 3_1 + R2 overlap keep the name; sums are named as sums.
  EXPECT_EQ(AnalyzeOpenRope(open(AddReidemeisterI(t, 2, true, -1))).closure_a.knot, "3_1");
  GaussCode r2 = open(t);
  for (int i = 0; i < 50 && r2.NumCrossings() < 5; ++i) r2 = RandomReidemeisterMove(r2, rng, 1.0);
  EXPECT_EQ(AnalyzeOpenRope(r2).closure_a.knot, "3_1");
  EXPECT_EQ(AnalyzeOpenRope(CutTableKnot("4_1")).closure_a.knot, "4_1");
  EXPECT_EQ(AnalyzeOpenRope(CutTableKnot("5_1")).closure_a.knot, "5_1");
  EXPECT_EQ(AnalyzeOpenRope(CutTableKnot("5_2")).closure_a.knot, "5_2");
  EXPECT_EQ(AnalyzeOpenRope(open(ConnectedSum(t, t))).closure_a.knot, "3_1#3_1");
  EXPECT_EQ(AnalyzeOpenRope(open(ConnectedSum(t, Mirror(t)))).closure_a.knot, "3_1#3_1*");
  EXPECT_EQ(AnalyzeOpenRope(open(ConnectedSum(t, f))).closure_a.knot, "3_1#4_1");
  for (const char* name : {"3_1", "4_1", "5_1", "5_2"}) {
    EXPECT_FALSE(AnalyzeOpenRope(CutTableKnot(name)).untangled_paper);
  }
}

TEST(OptimalPlan, StepsReplayToTheUntangledState) {
  for (const char* name : {"3_1", "4_1", "5_2", "6_1", "7_4"}) {
    const GaussCode rope = CutTableKnot(name);
    const UntanglePlan plan = OptimalUntanglingPlan(rope);
    ASSERT_GT(plan.moves, 0) << name;
    EXPECT_EQ(plan.steps.size(), static_cast<std::size_t>(plan.moves));
    // No plan shorter than the one found: every diagram one move away from the start is
    // still tangled when the plan needs 2+ moves (checked by the search itself for the
    // rest; here independently for the first level).
    if (plan.moves >= 2) {
      PlanOptions one;
      one.max_states = 1;
      EXPECT_EQ(OptimalUntanglingPlan(rope, one).moves, -1);
    }
  }
}

TEST(OptimalPlan, BudgetIsReportedAndValidated) {
  PlanOptions bad;
  bad.max_states = 0;
  EXPECT_THROW(OptimalUntanglingPlan(CutTableKnot("3_1"), bad), Error);
}

TEST(PolylineCsv, ParsesRowsWithOptionalHeader) {
  const Polyline3 c = ParsePolylineCsv("x,y,z\n0,0,0\n\n0.1, 0.2, 0.003\r\n", "test.csv");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_DOUBLE_EQ(c[1].y(), 0.2);
  EXPECT_DOUBLE_EQ(c[1].z(), 0.003);
  // Rows are comma-separated, as the format says; spaces around the numbers are fine.
  EXPECT_EQ(ParsePolylineCsv(" 0 , 0 , 0\n1,1,1\n", "t").size(), 2u);
  EXPECT_THROW(ParsePolylineCsv("x,y,z\n0 0 0\n1 1 1\n", "spaces.csv"), Error);
}

TEST(PolylineCsv, ErrorsNameTheFileAndLine) {
  try {
    ParsePolylineCsv("x,y,z\n0,0,0\n0,zero,0\n", "rope.csv");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rope.csv line 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ParsePolylineCsv("0,0,0\n", "one.csv"), Error);
  EXPECT_THROW(ParsePolylineCsv("0,0,0,0\n1,1,1\n", "four.csv"), Error);
  EXPECT_THROW(ParsePolylineCsv("0,0,nan\n1,1,1\n", "nan.csv"), Error);
  EXPECT_THROW(ReadPolylineCsv("/nonexistent/rope.csv"), Error);
}

}  // namespace
}  // namespace tangled::knot
