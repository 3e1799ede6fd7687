#include "tangled/inference/score.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "inference/hand_segments.h"
#include "tangled/core/error.h"
#include "tangled/inference/particle_filter.h"

namespace tangled::inference {
namespace {

using testing::Forward;
using testing::Identity;
using testing::Line;

void ExpectSumsNear(const FeatureSums& a, const FeatureSums& b, const std::string& what) {
  // Sums of a few hundred terms of order 1..100 accumulated in different orders.
  const double tol = 1e-9;
  EXPECT_EQ(a.included, b.included) << what;
  EXPECT_NEAR(a.phi2, b.phi2, tol * (1 + std::abs(b.phi2))) << what;
  EXPECT_NEAR(a.phi3, b.phi3, tol * (1 + std::abs(b.phi3))) << what;
  EXPECT_NEAR(a.phi4, b.phi4, tol * (1 + std::abs(b.phi4))) << what;
  EXPECT_NEAR(a.phi5, b.phi5, tol * (1 + std::abs(b.phi5))) << what;
  EXPECT_NEAR(a.phi6, b.phi6, tol * (1 + std::abs(b.phi6))) << what;
  EXPECT_NEAR(a.phi7, b.phi7, tol * (1 + std::abs(b.phi7))) << what;
  EXPECT_NEAR(a.phi9, b.phi9, tol * (1 + std::abs(b.phi9))) << what;
  EXPECT_NEAR(a.phi10, b.phi10, tol * (1 + std::abs(b.phi10))) << what;
  EXPECT_NEAR(a.phi11, b.phi11, tol * (1 + std::abs(b.phi11))) << what;
}

// A random segment set: scattered short segments, so that every feature takes varied values.
perception::SegmentSet RandomSegments(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> uni(-0.1, 0.1), h(0.003, 0.015);
  perception::SegmentSet set;
  set.rope_diameter_m = 0.008;
  for (int i = 0; i < n; ++i) {
    perception::Segment s;
    s.a_W = Vec3(uni(rng), uni(rng), h(rng));
    s.b_W = s.a_W + Vec3(uni(rng) * 0.1, uni(rng) * 0.1, 0);
    s.center_W = (s.a_W + s.b_W) / 2;
    s.direction_W = Vec3(s.b_W - s.a_W).normalized();
    set.segments.push_back(s);
  }
  return set;
}

Ordering RandomOrdering(int n, std::mt19937& rng) {
  std::vector<int> ids(n);
  for (int i = 0; i < n; ++i) ids[i] = i;
  std::shuffle(ids.begin(), ids.end(), rng);
  const int keep = std::uniform_int_distribution<int>(1, n)(rng);
  Ordering o;
  for (int k = 0; k < keep; ++k) o.push_back({ids[k], static_cast<bool>(rng() & 1u)});
  return o;
}

TEST(Model, DefaultFileMatchesTheCompiledInDefault) {
  const Model file = ReadModel(std::string(TANGLED_DATA_DIR) + "/models/default.json");
  EXPECT_EQ(file.w, DefaultModel().w);
  const Model round_trip = ParseModel(ModelToJson(file), "round trip");
  EXPECT_EQ(round_trip.w, file.w);
  EXPECT_EQ(round_trip.description, file.description);
}

TEST(Model, BadFilesAreRefusedWithTheirProblem) {
  const std::string good = ModelToJson(DefaultModel());
  auto message = [](const std::string& text) {
    try {
      ParseModel(text, "m.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("{").find("not valid JSON"), std::string::npos);
  EXPECT_NE(message("[]").find("object"), std::string::npos);
  std::string missing = good;
  missing.replace(missing.find("\"phi3\""), 6, "\"phi12\"");
  EXPECT_NE(message(missing).find("phi12"), std::string::npos);
  std::string wrong_format = good;
  wrong_format.replace(wrong_format.find("tangled-inference-model"), 7, "another");
  EXPECT_NE(message(wrong_format).find("format"), std::string::npos);
  EXPECT_NE(message(R"({"format":"tangled-inference-model","version":1,"weights":{},"extra":1})").find("extra"),
            std::string::npos);
  EXPECT_THROW(ReadModel("/nonexistent/model.json"), Error);
}

// phi9, phi10 and phi11 came after the first model files: one without them scores as
// before (their weights 0), and so does one from before phi10 and phi11.
TEST(Model, FilesWithoutPhi9ToPhi11ReadWithTheirWeightsZero) {
  const Model m = ParseModel(R"({"format":"tangled-inference-model","version":1,"weights":
      {"phi1":4,"phi2":-0.8,"phi3":-0.08,"phi4":1,"phi5":0.5,"phi6":-0.5,"phi7":-0.5,"phi8":0}})",
                             "old.json");
  EXPECT_EQ(m.w[8], 0.0);
  EXPECT_EQ(m.w[9], 0.0);
  EXPECT_EQ(m.w[10], 0.0);
  EXPECT_EQ(m.w[0], 4.0);
  const Model nine = ParseModel(R"({"format":"tangled-inference-model","version":1,"weights":
      {"phi1":4,"phi2":-0.8,"phi3":-0.08,"phi4":1,"phi5":0.5,"phi6":-0.5,"phi7":-0.5,"phi8":0,"phi9":-2}})",
                                "phi9.json");
  EXPECT_EQ(nine.w, DefaultModel().w);  // the shipped weights, from before phi10 and phi11
  Model with = m;
  with.w[8] = -2.5;
  with.w[9] = -0.7;
  with.w[10] = -1.5;
  EXPECT_EQ(ParseModel(ModelToJson(with), "new.json").w, with.w);
}

// The names model files and --weight-scale use, and their lookup, agree both ways.
TEST(Model, FeatureNamesAndIndicesAgree) {
  for (int k = 0; k < kNumFeatures; ++k) {
    EXPECT_EQ(std::string(FeatureName(k)), "phi" + std::to_string(k + 1));
    EXPECT_EQ(FeatureIndex(FeatureName(k)), k);
  }
  for (const char* name : {"phi0", "phi12", "Phi1", "phi", "", "w1", "phi1 "}) EXPECT_EQ(FeatureIndex(name), -1) << name;
}

// phi10 counts the ends of an ordering that stop beside a segment that continues them:
// the whole line ends at the line's ends (0); stopping inside it, beside the next segment
// (2 mm = 1/3 d away), costs 1 - (1/3)/3 per such end.
TEST(Scorer, Phi10CountsEndsThatStopInsideTheRope) {
  const auto set = Line(10, 2);
  const Scorer scorer(set, DefaultModel());
  const double inner = 1.0 - (0.002 / 0.006) / 3.0;
  EXPECT_NEAR(scorer.JointFeatures(Identity(10))[9], 0.0, 1e-12);
  EXPECT_NEAR(scorer.JointFeatures(testing::Reversed(Identity(10)))[9], 0.0, 1e-12);
  EXPECT_NEAR(scorer.JointFeatures(Forward({0, 1, 2, 3, 4, 5, 6, 7, 8}))[9], inner, 1e-12);
  EXPECT_NEAR(scorer.JointFeatures(Forward({3, 4, 5, 6}))[9], 2 * inner, 1e-12);
  // The first segment walked backwards: its free end is now its b end, beside segment 1.
  Ordering flipped = Identity(10);
  flipped[0].reversed = true;
  EXPECT_NEAR(scorer.JointFeatures(flipped)[9], inner, 1e-12);
  // The outliers, 15 cm from the line, end free.
  EXPECT_NEAR(scorer.JointFeatures(Forward({10, 11}))[9], 0.0, 1e-12);
  // A strand alongside the last segment (8 mm = 1.3 d off its axis, its centre behind the
  // line's end) is not a continuation of it.
  auto alongside = Line(10);
  perception::Segment side = alongside.segments[9];
  for (Vec3* p : {&side.a_W, &side.b_W, &side.center_W}) p->y() += 0.008;
  alongside.segments.push_back(side);
  EXPECT_NEAR(Scorer(alongside, DefaultModel()).JointFeatures(Identity(10))[9], 0.0, 1e-12);
  // The filter, which now may score ends, still finds the whole line with a penalty on them.
  Model ends = DefaultModel();
  ends.w[9] = -1.0;
  const Scorer penalised(set, ends);
  EXPECT_GT(penalised.Score(Identity(10)), penalised.Score(Forward({0, 1, 2, 3, 4, 5, 6, 7, 8})));
}

// phi11 is the mean over the links of (1 - cos) / 2 of the angle between the two segments'
// axes as walked: 0 along the line, 1 for a link into a segment walked backwards.
TEST(Scorer, Phi11IsTheMeanAxisReversalOfTheLinks) {
  const auto set = Line(5);
  const Scorer scorer(set, DefaultModel());
  EXPECT_NEAR(scorer.JointFeatures(Identity(5))[10], 0.0, 1e-12);
  Ordering flipped = Identity(5);
  flipped[2].reversed = true;  // links 1->2 and 2->3 go against its axis: (0 + 1 + 1 + 0) / 4
  EXPECT_NEAR(scorer.JointFeatures(flipped)[10], 0.5, 1e-12);
  // A turn by a right angle: segment 5 goes up the y axis from the end of the line.
  auto corner = Line(5);
  perception::Segment up = corner.segments[4];
  up.a_W = Vec3(0.05, 0.002, 0.006);
  up.b_W = Vec3(0.05, 0.010, 0.006);
  up.center_W = (up.a_W + up.b_W) / 2;
  up.direction_W = Vec3(0, 1, 0);
  corner.segments.push_back(up);
  EXPECT_NEAR(Scorer(corner, DefaultModel()).JointFeatures(Identity(6))[10], 0.5 / 5, 1e-12);
}

// phi9 is the mean squared height step of the links, in diameters: a rope that climbs
// onto a strand gradually pays little, one that jumps up at a link pays the square.
TEST(Scorer, Phi9IsTheMeanSquaredHeightStepOfTheLinks) {
  auto set = Line(4);
  const double d = set.rope_diameter_m;
  // Segment 2 lies one diameter higher (on another strand), ends and all.
  for (Vec3* p : {&set.segments[2].a_W, &set.segments[2].b_W, &set.segments[2].center_W}) p->z() += d;
  const Scorer scorer(set, DefaultModel());
  const auto phi = scorer.JointFeatures(Identity(4));
  // Links 0->1 (flat), 1->2 (up by d), 2->3 (down by d): (0 + 1 + 1) / 3.
  EXPECT_NEAR(phi[8], 2.0 / 3.0, 1e-12);
  // Raised gradually (half a diameter per link), the squares are a quarter each.
  auto ramp = Line(4);
  for (int i = 1; i < 4; ++i)
    for (Vec3* p : {&ramp.segments[i].a_W, &ramp.segments[i].b_W, &ramp.segments[i].center_W}) p->z() += 0.5 * d * i;
  EXPECT_NEAR(Scorer(ramp, DefaultModel()).JointFeatures(Identity(4))[8], 0.25, 1e-12);
  EXPECT_LT(DefaultModel().w[8], 0.0);  // the default model penalises steps
}

TEST(Scorer, TheTrueLineOutscoresShuffledAndPartialOrderings) {
  const auto set = Line(10);
  const Scorer scorer(set, DefaultModel());
  const double truth = scorer.Score(Identity(10));
  EXPECT_DOUBLE_EQ(truth, scorer.Score(testing::Reversed(Identity(10))));
  EXPECT_GT(truth, scorer.Score(Forward({0, 1, 2, 3, 4, 5, 6, 7, 8})));
  EXPECT_GT(truth, scorer.Score(Forward({0, 1, 2, 4, 3, 5, 6, 7, 8, 9})));
  Ordering flipped = Identity(10);
  flipped[4].reversed = true;
  EXPECT_GT(truth, scorer.Score(flipped));
}

TEST(Scorer, JointFeaturesDotWeightsIsTheScore) {
  std::mt19937 rng(4);
  const auto set = RandomSegments(30, rng);
  const Scorer scorer(set, DefaultModel());
  for (int t = 0; t < 20; ++t) {
    const Ordering o = RandomOrdering(30, rng);
    const auto phi = scorer.JointFeatures(o);
    double psi = 0;
    for (int k = 0; k < kNumFeatures; ++k) psi += DefaultModel().w[k] * phi[k];
    EXPECT_NEAR(psi, scorer.Score(o), 1e-12);
    EXPECT_DOUBLE_EQ(phi[0], static_cast<double>(o.size()) / 30);
    EXPECT_EQ(phi[7], 1.0);
  }
}

// Random splices of random orderings: the incremental sums equal the sums from scratch.
TEST(Scorer, IncrementalSumsEqualFullRescoringForRandomPieces) {
  std::mt19937 rng(17);
  const auto set = RandomSegments(40, rng);
  const Scorer scorer(set, DefaultModel());
  for (int t = 0; t < 2000; ++t) {
    const Ordering base = RandomOrdering(40, rng);
    const int n = static_cast<int>(base.size());
    // Cut base at random points into runs, drop some, reverse some, shuffle, add singles
    // of segments not in base.
    std::vector<int> cuts{0, n};
    const int extra_cuts = std::uniform_int_distribution<int>(0, 4)(rng);
    for (int c = 0; c < extra_cuts; ++c) cuts.push_back(std::uniform_int_distribution<int>(0, n)(rng));
    std::sort(cuts.begin(), cuts.end());
    std::vector<Scorer::Piece> pieces;
    for (std::size_t c = 0; c + 1 < cuts.size(); ++c) {
      if (cuts[c + 1] == cuts[c] || rng() % 5 == 0) continue;
      pieces.push_back(Scorer::Piece::Run(cuts[c], cuts[c + 1], rng() % 3 == 0));
    }
    std::vector<char> used(40, 0);
    for (const auto& s : base) used[s.segment] = 1;
    for (int s = 0; s < 40; ++s)
      if (!used[s] && rng() % 6 == 0) pieces.push_back(Scorer::Piece::Single(s, rng() & 1u));
    std::shuffle(pieces.begin(), pieces.end(), rng);
    const FeatureSums incremental = scorer.SumsAfter(base, scorer.Sums(base), pieces);
    const Ordering after = Scorer::Assemble(base, pieces);
    ExpectSumsNear(incremental, scorer.Sums(after), "trial " + std::to_string(t));
    // The same with the base's turns cached, as the moves use it.
    const std::vector<double> phi4 = scorer.Phi4Cache(base);
    ExpectSumsNear(scorer.SumsAfter(base, scorer.Sums(base), pieces, &phi4), scorer.Sums(after),
                   "cached trial " + std::to_string(t));
  }
}

// Insertions of an excluded segment at every place of random orderings (the fast path of
// m2, m3 and m8), including into an empty ordering and at both ends: the sums equal the
// sums from scratch.
TEST(Scorer, InsertionSumsEqualFullRescoring) {
  std::mt19937 rng(29);
  const auto set = RandomSegments(30, rng);
  const Scorer scorer(set, DefaultModel());
  int checked = 0;
  for (int t = 0; t < 400; ++t) {
    Ordering base = RandomOrdering(30, rng);
    // Keep 0..29 of the segments: small orderings (0-3 items) exercise the ends.
    base.resize(std::uniform_int_distribution<std::size_t>(0, t % 4 == 0 ? 3 : base.size())(rng));
    std::vector<char> used(30, 0);
    for (const auto& s : base) used[s.segment] = 1;
    int e = 0;
    while (used[e]) ++e;
    const FeatureSums sums = scorer.Sums(base);
    const std::vector<double> phi4 = scorer.Phi4Cache(base);
    for (int q = 0; q <= static_cast<int>(base.size()); ++q)
      for (int rev = 0; rev < 2; ++rev) {
        const OrderedSegment s{e, rev == 1};
        Ordering after = base;
        after.insert(after.begin() + q, s);
        ExpectSumsNear(scorer.SumsAfterInsert(base, sums, phi4, q, s), scorer.Sums(after),
                       "trial " + std::to_string(t) + " place " + std::to_string(q));
        ++checked;
      }
  }
  EXPECT_GT(checked, 4000);
}

// A run cut out of a random ordering and put back at every place of the rest, forward and
// reversed (the fast path of m5): the sums equal the sums from scratch.
TEST(Scorer, RunInsertionSumsEqualFullRescoring) {
  std::mt19937 rng(31);
  const auto set = RandomSegments(30, rng);
  const Scorer scorer(set, DefaultModel());
  int checked = 0;
  for (int t = 0; t < 300; ++t) {
    const Ordering base = RandomOrdering(30, rng);
    const int n = static_cast<int>(base.size());
    const int len = std::uniform_int_distribution<int>(1, t % 3 == 0 ? std::min(n, 4) : n)(rng);
    const int i = std::uniform_int_distribution<int>(0, n - len)(rng);
    Ordering rest(base.begin(), base.begin() + i);
    rest.insert(rest.end(), base.begin() + i + len, base.end());
    const std::vector<double> base_phi4 = scorer.Phi4Cache(base), rest_phi4 = scorer.Phi4Cache(rest);
    const FeatureSums rest_sums = scorer.Sums(rest);
    for (int rev = 0; rev < 2; ++rev) {
      const Scorer::Run run = scorer.MakeRun(base, base_phi4, i, i + len, rev == 1);
      Ordering block(base.begin() + i, base.begin() + i + len);
      if (rev) block = testing::Reversed(block);
      for (int q = 0; q <= static_cast<int>(rest.size()); ++q) {
        Ordering after = rest;
        after.insert(after.begin() + q, block.begin(), block.end());
        ExpectSumsNear(scorer.SumsAfterInsertRun(rest, rest_sums, rest_phi4, q, run), scorer.Sums(after),
                       "trial " + std::to_string(t) + " len " + std::to_string(len) + " place " + std::to_string(q));
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 2000);
}

// Every move m1-m9, many times from random orderings: the sums it reports equal the sums
// of the ordering it returns, rescored from scratch.
TEST(Scorer, IncrementalScoreEqualsFullScoreOverManyRandomMoves) {
  std::mt19937 rng(23);
  const auto set = RandomSegments(35, rng);
  Model model = DefaultModel();  // with weights on phi10 and phi11, so that they steer the moves
  model.w[9] = -0.5;
  model.w[10] = -1.0;
  const Scorer scorer(set, model);
  ParticleFilterOptions options;
  int applied = 0;
  for (int t = 0; t < 300; ++t) {
    const Ordering base = RandomOrdering(35, rng);
    const FeatureSums sums = scorer.Sums(base);
    for (int m = 1; m <= kNumMoves; ++m) {
      Candidate c;
      if (!ApplyMove(scorer, static_cast<Move>(m), base, sums, options, rng, &c)) continue;
      ++applied;
      ExpectSumsNear(c.sums, scorer.Sums(c.ordering), "move m" + std::to_string(m));
      EXPECT_NEAR(c.score, scorer.Score(c.ordering), 1e-9);
      // A valid ordering: every segment at most once.
      std::vector<int> seen(35, 0);
      for (const auto& s : c.ordering) EXPECT_EQ(seen[s.segment]++, 0) << "m" << m;
    }
  }
  EXPECT_GT(applied, 300 * 6);
}

}  // namespace
}  // namespace tangled::inference
