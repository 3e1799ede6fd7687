// Reidemeister moves: scrambles keep the knot type, mirrors and connected sums transform
// the invariants as they must, scrambled unknots are recognised.
#include <gtest/gtest.h>

#include <random>

#include "tangled/core/error.h"
#include "tangled/knot/analysis.h"
#include "tangled/knot/invariants.h"
#include "tangled/knot/knot_table.h"
#include "tangled/knot/reidemeister.h"

namespace tangled::knot {
namespace {

GaussCode TableDiagram(const std::string& name) {
  const KnotTableEntry* e = KnotTable::Builtin().Find(name);
  EXPECT_NE(e, nullptr) << name;
  return GaussFromPd(ParsePdCode(e->pd_text));
}

// A sample of the table spread over crossing numbers (every 7th knot).
std::vector<std::string> SampleNames() {
  std::vector<std::string> names;
  const auto& entries = KnotTable::Builtin().entries();
  for (std::size_t i = 0; i < entries.size(); i += 7) names.push_back(entries[i].name);
  return names;
}

// The node deletion's under-crossing at either end, and past the other end's piece lying
// on top: an overhand (O1 U2 O3 U1 O2 U3) with end B laid over end A's tail (crossing 4).
TEST(Reidemeister, NodeDeletionStopsAtTheEndsFirstUnderCrossingOrPastTheLaidEnd) {
  const GaussCode overhand = ParseGaussCode("O1+ U2+ O3+ U1+ O2+ U3+", false);
  EXPECT_EQ(NodeDeletionVisit(overhand, true), 1);
  EXPECT_EQ(NodeDeletionVisit(overhand, false), 5);
  EXPECT_EQ(NodeDeletionVisit(overhand, true, true), 1);  // nothing laid on top
  const GaussCode laid = ParseGaussCode("U1+ O2+ U3+ O4+ U2+ O3+ U4+ O1+", false);
  EXPECT_EQ(NodeDeletionVisit(laid, true), 0);        // beneath B's piece
  EXPECT_EQ(NodeDeletionVisit(laid, true, true), 2);  // on to A's first crossing in the knot
  EXPECT_EQ(NodeDeletionVisit(laid, false), 6);
  EXPECT_EQ(NodeDeletionVisit(laid, false, true), 6);  // A's piece starts beneath: none laid
  // Every under-crossing of A beneath B's piece: the first after all.
  EXPECT_EQ(NodeDeletionVisit(ParseGaussCode("U1+ O1+", false), true, true), 0);
  EXPECT_EQ(NodeDeletionVisit(GaussCode{}, true), -1);  // no crossing, no deletion
}

TEST(Reidemeister, MovesKeepCodesPlanarAndValid) {
  std::mt19937_64 rng(11);
  GaussCode code = TableDiagram("5_2");
  for (int step = 0; step < 300; ++step) {
    code = RandomReidemeisterMove(code, rng, 0.5);
    ASSERT_NO_THROW(ValidateGaussCode(code)) << "step " << step << ": " << ToString(code);
  }
}

TEST(Reidemeister, OpenRopeMovesKeepCodesPlanar) {
  std::mt19937_64 rng(12);
  GaussCode code = ParseGaussCode("O1+ U2+ O3+ U1+ O2+ U3+", false);
  for (int step = 0; step < 300; ++step) {
    code = RandomReidemeisterMove(code, rng, 0.55);
    ASSERT_NO_THROW(ValidateGaussCode(code)) << "step " << step << ": " << ToString(code);
  }
}

TEST(Reidemeister, ScramblesKeepInvariantsAndIdentification) {
  // 36 knots x 2 seeds; every scrambled diagram must keep Jones, Alexander and its name.
  int total = 0, identified = 0;
  for (const std::string& name : SampleNames()) {
    const GaussCode original = TableDiagram(name);
    const Laurent jones = JonesPolynomial(original), alexander = AlexanderPolynomial(original);
    for (std::uint64_t seed = 1; seed <= 2; ++seed) {
      std::mt19937_64 rng(seed * 1000 + total);
      const GaussCode scrambled = Scramble(original, original.NumCrossings() + 6, 40, rng);
      ASSERT_NO_THROW(ValidateGaussCode(scrambled));
      EXPECT_EQ(JonesPolynomial(scrambled), jones) << name << " seed " << seed;
      EXPECT_EQ(AlexanderPolynomial(scrambled), alexander) << name << " seed " << seed;
      const ClosedAnalysis a = AnalyzeClosedDiagram(scrambled);
      ++total;
      identified += a.knot == name;
      EXPECT_EQ(a.knot, name) << "scrambled (" << scrambled.NumCrossings() << " crossings, "
                              << a.simplified_crossings << " after simplifying)";
    }
  }
  EXPECT_EQ(identified, total);
}

TEST(Reidemeister, MirrorsInvertJonesAndKeepAlexander) {
  int chiral = 0;
  for (const std::string& name : SampleNames()) {
    const GaussCode g = TableDiagram(name);
    const GaussCode m = Mirror(g);
    ASSERT_NO_THROW(ValidateGaussCode(m));
    EXPECT_EQ(JonesPolynomial(m), JonesPolynomial(g).InverseVariable()) << name;
    EXPECT_EQ(AlexanderPolynomial(m), AlexanderPolynomial(g)) << name;
    const Laurent j = JonesPolynomial(g);
    const std::string expected = j == j.InverseVariable() ? name : name + "*";
    chiral += expected != name;
    EXPECT_EQ(AnalyzeClosedDiagram(m).knot, expected);
  }
  EXPECT_GT(chiral, 20);  // most knots are told from their mirrors
}

TEST(Reidemeister, ConnectedSumsMultiplyInvariantsAndIdentifyAsSums) {
  const std::vector<std::pair<std::string, std::string>> pairs = {{"3_1", "3_1"}, {"3_1", "4_1"},
                                                                  {"4_1", "5_2"}, {"5_1", "6_2"},
                                                                  {"3_1", "7_4"}, {"4_1", "4_1"}};
  for (const auto& [x, y] : pairs) {
    for (int star = 0; star < 2; ++star) {
      const GaussCode a = TableDiagram(x);
      const GaussCode b = star ? Mirror(TableDiagram(y)) : TableDiagram(y);
      const GaussCode sum = ConnectedSum(a, b);
      ASSERT_NO_THROW(ValidateGaussCode(sum));
      EXPECT_EQ(JonesPolynomial(sum), JonesPolynomial(a) * JonesPolynomial(b));
      EXPECT_EQ(AlexanderPolynomial(sum), AlexanderPolynomial(a) * AlexanderPolynomial(b));
      std::mt19937_64 rng(77 + star);
      const GaussCode scrambled = Scramble(sum, sum.NumCrossings() + 4, 30, rng);
      const std::string yname =
          star && !(JonesPolynomial(b) == JonesPolynomial(TableDiagram(y))) ? y + "*" : y;
      EXPECT_EQ(AnalyzeClosedDiagram(scrambled).knot, x + "#" + yname)
          << x << " # " << y << " star " << star;
    }
  }
}

TEST(Reidemeister, GrannyAndSquareKnotsAreToldApart) {
  const GaussCode t = TableDiagram("3_1");
  EXPECT_EQ(AnalyzeClosedDiagram(ConnectedSum(t, t)).knot, "3_1#3_1");
  EXPECT_EQ(AnalyzeClosedDiagram(ConnectedSum(Mirror(t), Mirror(t))).knot, "3_1*#3_1*");
  EXPECT_EQ(AnalyzeClosedDiagram(ConnectedSum(t, Mirror(t))).knot, "3_1#3_1*");
  EXPECT_EQ(AnalyzeClosedDiagram(ConnectedSum(Mirror(t), t)).knot, "3_1#3_1*");
}

TEST(KnotNames, MirrorNameMatchesTheIdentifiedMirror) {
  const KnotTable& table = KnotTable::Builtin();
  const GaussCode t = TableDiagram("3_1"), f = TableDiagram("4_1"), c = TableDiagram("5_2");
  for (const GaussCode& g : {t, f, c, ConnectedSum(t, t), ConnectedSum(t, Mirror(t)),
                             ConnectedSum(c, Mirror(t)), ConnectedSum(f, t)}) {
    const std::string name = AnalyzeClosedDiagram(g).knot;
    EXPECT_EQ(table.MirrorName(name), AnalyzeClosedDiagram(Mirror(g)).knot) << name;
    EXPECT_TRUE(table.SameUpToMirror(name, AnalyzeClosedDiagram(Mirror(g)).knot));
  }
  EXPECT_FALSE(table.SameUpToMirror("3_1#3_1", "3_1#3_1*"));  // granny is not square
  EXPECT_EQ(table.MirrorName("unknot"), "unknot");
  EXPECT_THROW(table.MirrorName("11_1"), Error);
}

// The knots of a name as identification writes it: a connected sum counts its factors.
TEST(KnotNames, PrimeFactorCountCountsTheSummandsOfIdentifiedKnots) {
  const GaussCode t = TableDiagram("3_1"), f = TableDiagram("4_1");
  EXPECT_EQ(PrimeFactorCount(AnalyzeClosedDiagram(ConnectedSum(t, Mirror(t))).knot), 2);
  EXPECT_EQ(PrimeFactorCount(AnalyzeClosedDiagram(ConnectedSum(f, t)).knot), 2);
  EXPECT_EQ(PrimeFactorCount(AnalyzeClosedDiagram(TableDiagram("5_1")).knot), 1);
  EXPECT_EQ(PrimeFactorCount("unknot"), 0);
  EXPECT_EQ(PrimeFactorCount("3_1#4_1|8_20"), 1);  // alternatives: the fewest
  EXPECT_EQ(PrimeFactors("4_1*#3_1"), (std::vector<std::string>{"3_1", "4_1"}));  // mirrors alike, sorted
  EXPECT_EQ(PrimeFactors("unknot"), std::vector<std::string>{});
  EXPECT_FALSE(PrimeFactors("unknown").has_value());
  EXPECT_FALSE(PrimeFactors("3_1|4_1").has_value());
  EXPECT_EQ(PrimeFactorCount("unknown"), -1);
  EXPECT_EQ(PrimeFactorCount(""), -1);
}

TEST(Reidemeister, ScrambledUnknotsOfTenOrMoreCrossingsAreProvenUnknots) {
  // 40 seeded scrambles of the 0-crossing diagram, 10 to ~16 crossings each.
  int proven = 0;
  const int trials = 40;
  for (int seed = 0; seed < trials; ++seed) {
    std::mt19937_64 rng(5000 + seed);
    GaussCode unknot;
    unknot.closed = true;
    const GaussCode scrambled = Scramble(unknot, 10, 40, rng);
    ASSERT_GE(scrambled.NumCrossings(), 10);
    const ClosedAnalysis a = AnalyzeClosedDiagram(scrambled);
    EXPECT_EQ(a.knot, "unknot") << ToString(scrambled);
    EXPECT_NE(a.is_unknot, Verdict::kNo);
    proven += a.is_unknot == Verdict::kYes;
  }
  EXPECT_EQ(proven, trials);
}

TEST(Reidemeister, UnknotsStuckForRIAndRIIAreStillProvenUnknots) {
  // Scrambles reduced greedily by RI/RII until none applies: what is left (10+ crossings,
  // no monogon or removable bigon) needs RIII moves and detours to come undone.
  SimplifyOptions greedy;
  greedy.max_r3_states = 0;
  greedy.max_up_moves = 0;
  int stuck = 0, proven = 0;
  for (int seed = 0; seed < 400 && stuck < 20; ++seed) {
    std::mt19937_64 rng(9000 + seed);
    GaussCode unknot;
    unknot.closed = true;
    const GaussCode s = Simplify(Scramble(unknot, 20, 300, rng), greedy);
    if (s.NumCrossings() < 10) continue;
    ASSERT_TRUE(FindReidemeisterI(s).empty() && FindReidemeisterII(s).empty());
    ++stuck;
    const ClosedAnalysis a = AnalyzeClosedDiagram(s);
    EXPECT_EQ(a.knot, "unknot");
    proven += a.is_unknot == Verdict::kYes;
  }
  EXPECT_EQ(stuck, 20);
  EXPECT_EQ(proven, stuck);
}

TEST(Reidemeister, BothKindsOfRIIAreFoundAndKeepTheKnot) {
  // Bigons whose strands run the same way and the opposite way both occur in random
  // diagrams; removing either keeps Jones.
  int same = 0, opposite = 0;
  for (int seed = 0; seed < 40; ++seed) {
    std::mt19937_64 rng(300 + seed);
    GaussCode g = Scramble(TableDiagram("3_1"), 9, 10, rng);
    const Laurent jones = JonesPolynomial(g);
    for (const auto& [x, y] : FindReidemeisterII(g)) {
      // Positions of x and y on each strand: same kind if both strands meet x first.
      std::vector<int> order;
      for (const Visit& v : g.visits)
        if (v.crossing == x || v.crossing == y) order.push_back(v.crossing);
      const bool same_direction = order[0] == order[2] || order[1] == order[3];
      (same_direction ? same : opposite)++;
      EXPECT_EQ(JonesPolynomial(RemoveCrossings(g, {x, y})), jones);
    }
  }
  EXPECT_GE(same, 5);
  EXPECT_GE(opposite, 5);
}

TEST(Reidemeister, SimplifierUndoesTwistsAndBigons) {
  GaussCode code = TableDiagram("4_1");
  code = AddReidemeisterI(code, 3, true, 1);
  code = AddReidemeisterI(code, 0, false, -1);
  EXPECT_EQ(code.NumCrossings(), 6);
  EXPECT_EQ(FindReidemeisterI(code).size(), 2u);
  EXPECT_EQ(Simplify(code).NumCrossings(), 4);
}

}  // namespace
}  // namespace tangled::knot
