// The table of prime knots up to 10 crossings (KnotInfo, via data/knotinfo/knots.csv,
// compiled into the library) and identification of a knot from its invariants.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "tangled/knot/gauss_code.h"
#include "tangled/knot/laurent.h"

namespace tangled::knot {

struct KnotTableEntry {
  std::string name;         // "3_1", "10_165"
  int crossing_number = 0;  // from the name
  std::string pd_text;      // the table's PD code, as written there
  Laurent jones;            // V(t) of the table's diagram
  Laurent alexander;        // Δ(t), normalised
};

class KnotTable {
 public:
  // The built-in copy of data/knotinfo/knots.csv (249 knots).
  static const KnotTable& Builtin();
  // Parses CSV text with the header "Name,PD Notation,Alexander,Jones" (extra columns are
  // ignored). Throws tangled::Error naming `source` and the row on bad input.
  static KnotTable Parse(const std::string& csv_text, const std::string& source);

  const std::vector<KnotTableEntry>& entries() const { return entries_; }
  const KnotTableEntry* Find(const std::string& name) const;

  // Names the knot with these invariants (docs/KNOTS.md, "Identification"):
  //  "unknot" if both are 1;
  //  a table knot "K" (same Jones), its mirror "K*" (Jones with t -> 1/t; a knot whose
  //  Jones is symmetric gets no star); knots of crossing number above
  //  `diagram_crossings` are excluded (a diagram with c crossings has crossing number <= c);
  //  else a connected sum "K1#K2" of two table knots (products of both invariants);
  //  several candidates are all listed, sorted, joined by '|';
  //  "unknown" if nothing matches.
  std::string Identify(const Laurent& jones, const Laurent& alexander, int diagram_crossings) const;
  // Same, for a closed diagram whose invariants these are; where several table knots (or
  // sums) share both polynomials, the Jones polynomial of the 0-framed 2-cable
  // (invariants.h, TwoCableJones) of the diagram and of each candidate's table diagram
  // decides among them. Ties it cannot break stay listed with '|'.
  std::string Identify(const Laurent& jones, const Laurent& alexander,
                       const GaussCode& diagram) const;

  // The name Identify gives the mirror image: stars toggled on every factor whose Jones
  // is not symmetric, factors re-sorted ("3_1" -> "3_1*", "3_1#3_1" -> "3_1*#3_1*",
  // "3_1#3_1*" -> itself, "4_1" -> itself); "unknot"/"unknown" unchanged; ties a|b mapped
  // elementwise. Throws tangled::Error for a name with a factor not in the table.
  std::string MirrorName(const std::string& name) const;
  // True if the names are equal or mirror images (e.g. a simulated overhand tied with
  // either handedness against the configuration name "3_1").
  bool SameUpToMirror(const std::string& a, const std::string& b) const;

 private:
  void BuildIndex();
  struct Candidate {
    std::string name;
    std::vector<std::pair<int, bool>> factors;  // (entry index, mirrored)
  };
  std::vector<Candidate> Candidates(const Laurent& jones, const Laurent& alexander,
                                    int diagram_crossings) const;
  static std::string Join(const std::vector<Candidate>& candidates);
  const Laurent& TableCable(int index) const;  // cached 2-cable Jones of an entry
  // Each table knot and (when its Jones is not symmetric) its mirror.
  struct Variant {
    int index = 0;
    bool star = false;
    std::string name;
    Laurent jones;
  };
  std::vector<KnotTableEntry> entries_;
  std::vector<Variant> variants_;
  std::multimap<std::string, int> by_key_;  // "jones|alexander" -> variant
  // Lazily computed 2-cable invariants of the entries (tie-breaking only).
  mutable std::shared_ptr<std::mutex> cable_mutex_ = std::make_shared<std::mutex>();
  mutable std::vector<std::unique_ptr<Laurent>> cables_;
  mutable std::map<std::string, Laurent> sum_cables_;
  std::vector<std::int64_t> dets_;  // |Δ(-1)| of each entry
};

// The prime factors of a knot named as the table names it ("3_1#4_1*": 2, "5_1": 1,
// "unknot": 0); for alternatives ("a|b") the fewest of any; -1 for "unknown" or "".
int PrimeFactorCount(const std::string& name);
// The prime factors themselves, mirror images alike ("3_1#4_1*": {"3_1", "4_1"}), sorted;
// {} for "unknot", and std::nullopt where the name does not say them ("unknown", "",
// alternatives "a|b").
std::optional<std::vector<std::string>> PrimeFactors(const std::string& name);

}  // namespace tangled::knot
