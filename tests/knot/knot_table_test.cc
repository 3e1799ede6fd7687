// The whole KnotInfo table: invariants from each PD code equal the table's, and each
// diagram identifies as itself.
#include "tangled/knot/knot_table.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "tangled/knot/analysis.h"
#include "tangled/knot/invariants.h"

namespace tangled::knot {
namespace {

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(KnotTable, BuiltinTableIsTheShippedCsvWith249Knots) {
  const KnotTable& table = KnotTable::Builtin();
  EXPECT_EQ(table.entries().size(), 249u);
  const KnotTable shipped =
      KnotTable::Parse(ReadText(TANGLED_DATA_DIR "/knotinfo/knots.csv"), "knots.csv");
  ASSERT_EQ(shipped.entries().size(), table.entries().size());
  for (std::size_t i = 0; i < shipped.entries().size(); ++i) {
    EXPECT_EQ(shipped.entries()[i].name, table.entries()[i].name);
    EXPECT_EQ(shipped.entries()[i].jones, table.entries()[i].jones);
  }
}

TEST(KnotTable, ShippedTableMatchesTheSharedKnotInfoFile) {
  const std::string shared = ReadText(TANGLED_SHARED_DIR "/data/knotinfo/knotinfo.csv");
  if (shared.empty()) GTEST_SKIP() << "shared KnotInfo file not present";
  const KnotTable full = KnotTable::Parse(shared, "knotinfo.csv");
  const KnotTable& table = KnotTable::Builtin();
  ASSERT_EQ(full.entries().size(), table.entries().size());
  for (std::size_t i = 0; i < full.entries().size(); ++i) {
    EXPECT_EQ(full.entries()[i].pd_text, table.entries()[i].pd_text);
    EXPECT_EQ(full.entries()[i].alexander, table.entries()[i].alexander);
  }
}

TEST(KnotTable, EveryPdCodeGivesTheTablesJonesAndAlexander) {
  int jones_ok = 0, alexander_ok = 0;
  for (const KnotTableEntry& e : KnotTable::Builtin().entries()) {
    const GaussCode code = GaussFromPd(ParsePdCode(e.pd_text));
    EXPECT_EQ(code.NumCrossings(), e.crossing_number) << e.name;
    const Laurent jones = JonesPolynomial(code);
    const Laurent alexander = AlexanderPolynomial(code);
    EXPECT_EQ(jones, e.jones) << e.name << ": " << jones.ToString() << " vs " << e.jones.ToString();
    EXPECT_EQ(alexander, e.alexander)
        << e.name << ": " << alexander.ToString() << " vs " << e.alexander.ToString();
    jones_ok += jones == e.jones;
    alexander_ok += alexander == e.alexander;
  }
  EXPECT_EQ(jones_ok, 249);
  EXPECT_EQ(alexander_ok, 249);
}

TEST(KnotTable, EveryTableDiagramIdentifiesAsItself) {
  int ok = 0;
  for (const KnotTableEntry& e : KnotTable::Builtin().entries()) {
    const ClosedAnalysis a = AnalyzeClosedDiagram(GaussFromPd(ParsePdCode(e.pd_text)));
    EXPECT_EQ(a.knot, e.name);
    EXPECT_EQ(a.is_unknot, Verdict::kNo) << e.name;
    ok += a.knot == e.name;
  }
  EXPECT_EQ(ok, 249);
}

}  // namespace
}  // namespace tangled::knot
