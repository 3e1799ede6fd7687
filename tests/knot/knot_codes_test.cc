// Gauss and PD codes: parsing, printing, conversions and the errors malformed codes get.
#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "tangled/core/error.h"
#include "tangled/knot/gauss_code.h"
#include "tangled/knot/invariants.h"
#include "tangled/knot/laurent.h"

namespace tangled::knot {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(PdCode, BothSyntaxesParseToTheSameTrefoil) {
  const PdCode a = ParsePdCode("X[1,5,2,4] X[3,1,4,6] X[5,3,6,2]");
  const PdCode b = ParsePdCode("[[1,5,2,4],[3,1,4,6],[5,3,6,2]]");
  const PdCode c = ParsePdCode("[[1;5;2;4];[3;1;4;6];[5;3;6;2]]");
  EXPECT_EQ(a.crossings, b.crossings);
  EXPECT_EQ(a.crossings, c.crossings);
  EXPECT_EQ(ToString(a), "X[1,5,2,4] X[3,1,4,6] X[5,3,6,2]");
  EXPECT_EQ(JonesPolynomial(GaussFromPd(a)).ToString(), "t + t^3 - t^4");
}

TEST(PdCode, GaussRoundTripKeepsTheDiagram) {
  const GaussCode g = GaussFromPd(ParsePdCode("X[4,2,5,1] X[8,6,1,5] X[6,3,7,4] X[2,7,3,8]"));
  EXPECT_EQ(g.NumCrossings(), 4);
  const GaussCode back = GaussFromPd(PdFromGauss(g));
  EXPECT_EQ(Canonical(back), Canonical(g));
}

TEST(PdCode, EmptyCodeIsTheUnknot) {
  EXPECT_TRUE(ParsePdCode("").crossings.empty());
  EXPECT_TRUE(ParsePdCode("[]").crossings.empty());
  EXPECT_EQ(JonesPolynomial(GaussFromPd(ParsePdCode("[]"))), Laurent(1));
}

TEST(PdCode, OneCrossingCurlIsAccepted) {
  const GaussCode g = GaussFromPd(ParsePdCode("X[1,1,2,2]"));
  EXPECT_EQ(g.NumCrossings(), 1);
  EXPECT_EQ(JonesPolynomial(g), Laurent(1));
}

TEST(PdCode, MalformedCodesSayWhatIsWrong) {
  EXPECT_NE(ErrorOf([] { ParsePdCode("X[1,5,2] X[3,1,4,6]"); }).find("exactly 4 labels"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParsePdCode("X[1,5,2,4] X[3,1,4,6] X[5,3,6,7]"); }).find("exactly twice"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParsePdCode("X[1,5,2,4 X[3,1,4,6]"); }).find("PD code"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParsePdCode("hello"); }).find("expected"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParsePdCode("[[1,5,2,4],[3,1,4,6],[5,3,6,2]] junk"); }).find("unexpected"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParsePdCode("X[0,5,2,4]"); }).find("positive"), std::string::npos);
  // Two separate curls: a two-component link.
  EXPECT_NE(ErrorOf([] { ParsePdCode("X[1,1,2,2] X[3,3,4,4]"); }).find("more than one component"),
            std::string::npos);
  // Orientation: an under-strand that leaves through its own incoming position.
  EXPECT_NE(ErrorOf([] { ParsePdCode("X[2,5,1,4] X[3,1,4,6] X[5,3,6,2]"); }).find("orientation"),
            std::string::npos);
}

TEST(PdCode, NonPlanarCodesAreRejected) {
  // The virtual trefoil (Gauss code O1- O2- U1- U2-) as a PD code: one component, but its
  // rotation system is a torus, not a sphere.
  const std::string e = ErrorOf([] { ParsePdCode("X[3,1,4,2] X[4,2,1,3]"); });
  EXPECT_NE(e.find("planar"), std::string::npos) << e;
}

TEST(GaussCode, ParsesPrintsAndRenumbersByFirstVisit) {
  const GaussCode g = ParseGaussCode("O7+ U3+ O5+ U7+ O3+ U5+", false);
  EXPECT_EQ(ToString(g), "O1+ U2+ O3+ U1+ O2+ U3+");
  EXPECT_EQ(OverUnderChanges(g), 5);
  EXPECT_EQ(ToString(ParseGaussCode("", false)), "");
  EXPECT_EQ(ToString(ParseGaussCode("o1-, u1-", false)), "O1- U1-");
}

TEST(GaussCode, ReversalRelabelsFromTheOtherEnd) {
  const GaussCode g = ParseGaussCode("O1+ U2+ O3+ U1+ O2+ U3+", false);
  EXPECT_EQ(ToString(Reversed(g)), "U1+ O2+ U3+ O1+ U2+ O3+");
  EXPECT_EQ(Reversed(Reversed(g)), Canonical(g));
}

TEST(GaussCode, MalformedCodesSayWhatIsWrong) {
  EXPECT_NE(ErrorOf([] { ParseGaussCode("O1+ U1+ O2+", false); }).find("exactly twice"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseGaussCode("O1+ O1+", false); }).find("once over"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseGaussCode("O1+ U1-", false); }).find("different signs"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseGaussCode("O1 U1", false); }).find("sign"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseGaussCode("X1+ U1+", false); }).find("O or U"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseGaussCode("O+ U1+", false); }).find("label"), std::string::npos);
  // The virtual trefoil as a closed code: not planar; the same word is a planar open rope
  // with suitable signs only.
  EXPECT_NE(ErrorOf([] { ParseGaussCode("O1- O2- U1- U2-", true); }).find("planar"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseGaussCode("O1+ U2- U1+ O2-", false); }).find("planar"),
            std::string::npos);
  EXPECT_NO_THROW(ParseGaussCode("O1+ U2+ U1+ O2+", false));
}

TEST(Parsers, RandomTextIsRejectedCleanlyOrParsed) {
  // 20000 random strings over the codes' alphabets: each parses or throws tangled::Error,
  // never anything else (the sanitizer build checks for memory errors too).
  std::mt19937_64 rng(42);
  const std::string pd_chars = "X[],;0123456789 -x";
  const std::string gauss_chars = "OU0123456789+- ,ou";
  int parsed_pd = 0, parsed_gauss = 0;
  for (int i = 0; i < 10000; ++i) {
    std::string a, b;
    const int len = static_cast<int>(rng() % 40);
    for (int k = 0; k < len; ++k) a += pd_chars[rng() % pd_chars.size()];
    for (int k = 0; k < len; ++k) b += gauss_chars[rng() % gauss_chars.size()];
    try {
      const GaussCode g = GaussFromPd(ParsePdCode(a));
      JonesPolynomial(g);
      ++parsed_pd;
    } catch (const Error&) {
    }
    try {
      ParseGaussCode(b, false);
      ++parsed_gauss;
    } catch (const Error&) {
    }
  }
  EXPECT_GT(parsed_pd, 0);  // "" and "[]" at least
  EXPECT_GT(parsed_gauss, 0);
  // Mutated valid codes reach the deeper checks (orientation, components, planarity).
  const PdCode base =
      ParsePdCode("X[1,7,2,6] X[3,10,4,11] X[5,3,6,2] X[7,1,8,12] X[9,4,10,5] X[11,9,12,8]");
  int valid = 0, rejected = 0;
  for (int i = 0; i < 3000; ++i) {
    PdCode pd = base;
    auto& x = pd.crossings[rng() % pd.crossings.size()];
    if (rng() % 2) {
      std::swap(x[rng() % 4], x[rng() % 4]);
    } else {
      std::swap(x[rng() % 4], pd.crossings[rng() % pd.crossings.size()][rng() % 4]);
    }
    try {
      const GaussCode g = GaussFromPd(ParsePdCode(ToString(pd)));
      ValidateGaussCode(g);
      JonesPolynomial(g);
      AlexanderPolynomial(g);
      ++valid;
    } catch (const Error&) {
      ++rejected;
    }
  }
  EXPECT_GT(valid, 0);
  EXPECT_GT(rejected, 0);
}

TEST(Laurent, ParsesKnotInfoSyntaxAndPrints) {
  EXPECT_EQ(ParseLaurent("t^(-2)-t^(-1)+ 1-t+ t^2").ToString(), "t^-2 - t^-1 + 1 - t + t^2");
  EXPECT_EQ(ParseLaurent("2-3*t+2*t^2"), Laurent(0, {2, -3, 2}));
  EXPECT_EQ(ParseLaurent("-t^-3 + 2*t"), Laurent(-3, {-1, 0, 0, 0, 2}));
  EXPECT_THROW(ParseLaurent("t^"), Error);
  EXPECT_THROW(ParseLaurent("2t3"), Error);
}

TEST(Laurent, ExactDivisionAndNormalisation) {
  const Laurent a(0, {1, -1, 1}), b(0, {1, -3, 1});
  Laurent q;
  ASSERT_TRUE((a * b).DivideExactly(a, &q));
  EXPECT_EQ(q, b);
  EXPECT_FALSE(b.DivideExactly(a, &q));
  EXPECT_EQ((-a.Shifted(-3)).Normalised(), a);
}

}  // namespace
}  // namespace tangled::knot
