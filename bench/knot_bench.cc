// Benchmarks of the knot module against the bar of Regina 7.3 measured on this machine:
// PD parsing + Jones for all 249 table knots in 8 ms total, 0.034 ms per 10-crossing
// diagram. Run with --benchmark_repetitions=5 --benchmark_report_aggregates_only=true and
// read the medians.
#include <benchmark/benchmark.h>

#include <random>

#include "tangled/knot/analysis.h"
#include "tangled/knot/invariants.h"
#include "tangled/knot/knot_table.h"
#include "tangled/knot/reidemeister.h"

namespace tangled::knot {
namespace {

const std::vector<std::string>& TablePds() {
  static const std::vector<std::string> pds = [] {
    std::vector<std::string> out;
    for (const auto& e : KnotTable::Builtin().entries()) out.push_back(e.pd_text);
    return out;
  }();
  return pds;
}

// PD parsing + Jones for all 249 knots (Regina: 8 ms).
void BM_TableParseAndJones(benchmark::State& state) {
  const auto& pds = TablePds();
  for (auto _ : state) {
    for (const std::string& pd : pds) {
      benchmark::DoNotOptimize(JonesPolynomial(GaussFromPd(ParsePdCode(pd))));
    }
  }
  state.counters["knots"] = static_cast<double>(pds.size());
}
BENCHMARK(BM_TableParseAndJones)->Unit(benchmark::kMillisecond);

// Parsing + Jones + Alexander + identification for all 249 knots.
void BM_TableParseInvariantsIdentify(benchmark::State& state) {
  const auto& pds = TablePds();
  const KnotTable& table = KnotTable::Builtin();
  for (auto _ : state) {
    for (const std::string& pd : pds) {
      const GaussCode g = GaussFromPd(ParsePdCode(pd));
      const Laurent j = JonesPolynomial(g), a = AlexanderPolynomial(g);
      benchmark::DoNotOptimize(table.Identify(j, a, g));
    }
  }
}
BENCHMARK(BM_TableParseInvariantsIdentify)->Unit(benchmark::kMillisecond);

// The full analysis of every table diagram (simplifier included).
void BM_TableAnalyzeClosedDiagram(benchmark::State& state) {
  const auto& pds = TablePds();
  for (auto _ : state) {
    for (const std::string& pd : pds)
      benchmark::DoNotOptimize(AnalyzeClosedDiagram(GaussFromPd(ParsePdCode(pd))));
  }
}
BENCHMARK(BM_TableAnalyzeClosedDiagram)->Unit(benchmark::kMillisecond);

// Per diagram: PD parsing + Jones of the 165 ten-crossing table knots (Regina: 0.034 ms).
void BM_TenCrossingParseAndJones(benchmark::State& state) {
  std::vector<std::string> pds;
  for (const auto& e : KnotTable::Builtin().entries())
    if (e.crossing_number == 10) pds.push_back(e.pd_text);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(JonesPolynomial(GaussFromPd(ParsePdCode(pds[i]))));
    i = (i + 1) % pds.size();
  }
}
BENCHMARK(BM_TenCrossingParseAndJones)->Unit(benchmark::kMicrosecond);

// Diagrams of exactly n crossings: table knots scrambled by RI/RII additions and RIII
// mixing (not reduced, not alternating: a fair stand-in for perceived ropes).
std::vector<GaussCode> DiagramsWithCrossings(int n) {
  std::vector<GaussCode> out;
  const auto& entries = KnotTable::Builtin().entries();
  std::mt19937_64 rng(static_cast<std::uint64_t>(n) * 7919);
  for (int attempt = 0; attempt < 64 && out.size() < 16; ++attempt) {
    const auto& e = entries[(attempt * 37) % entries.size()];
    if (e.crossing_number > n) continue;
    GaussCode g = GaussFromPd(ParsePdCode(e.pd_text));
    while (g.NumCrossings() < n) {
      if (n - g.NumCrossings() == 1) {
        std::uniform_int_distribution<int> edge(0, 2 * g.NumCrossings() - 1);
        g = AddReidemeisterI(g, edge(rng), rng() % 2 == 0, rng() % 2 == 0 ? 1 : -1);
      } else {
        g = RandomReidemeisterMove(g, rng, 1.0);
      }
    }
    for (int mix = 0; mix < 3 * n; ++mix) {  // RIII only: the count stays n
      const auto r3 = FindReidemeisterIII(g);
      if (r3.empty()) break;
      g = ApplyReidemeisterIII(g, r3[rng() % r3.size()]);
    }
    out.push_back(g);
  }
  return out;
}

void BM_JonesByCrossings(benchmark::State& state) {
  const std::vector<GaussCode> diagrams = DiagramsWithCrossings(static_cast<int>(state.range(0)));
  if (diagrams.empty()) {
    state.SkipWithError("no diagram of that size");
    return;
  }
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(JonesPolynomial(diagrams[i]));
    i = (i + 1) % diagrams.size();
  }
}
BENCHMARK(BM_JonesByCrossings)
    ->DenseRange(4, 30, 2)
    ->Arg(40)
    ->Arg(60)
    ->Unit(benchmark::kMicrosecond);

void BM_AlexanderByCrossings(benchmark::State& state) {
  const std::vector<GaussCode> diagrams = DiagramsWithCrossings(static_cast<int>(state.range(0)));
  if (diagrams.empty()) {
    state.SkipWithError("no diagram of that size");
    return;
  }
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(AlexanderPolynomial(diagrams[i]));
    i = (i + 1) % diagrams.size();
  }
}
BENCHMARK(BM_AlexanderByCrossings)->DenseRange(4, 30, 2)->Unit(benchmark::kMicrosecond);

// Simplification + invariants + identification of a perceived-size diagram.
void BM_AnalyzeByCrossings(benchmark::State& state) {
  const std::vector<GaussCode> diagrams = DiagramsWithCrossings(static_cast<int>(state.range(0)));
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(AnalyzeClosedDiagram(diagrams[i]));
    i = (i + 1) % diagrams.size();
  }
}
BENCHMARK(BM_AnalyzeByCrossings)->Arg(10)->Arg(20)->Arg(30)->Unit(benchmark::kMicrosecond);

// The optimal plan for open ropes cut from table knots with n crossings.
void BM_OptimalPlan(benchmark::State& state) {
  std::vector<GaussCode> ropes;
  for (const auto& e : KnotTable::Builtin().entries()) {
    if (e.crossing_number != state.range(0)) continue;
    GaussCode g = GaussFromPd(ParsePdCode(e.pd_text));
    g.closed = false;
    ropes.push_back(g);
  }
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(OptimalUntanglingPlan(ropes[i]));
    i = (i + 1) % ropes.size();
  }
}
BENCHMARK(BM_OptimalPlan)->Arg(3)->Arg(7)->Arg(10)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace tangled::knot
