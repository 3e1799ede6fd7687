#include "tangled/knot/knot_table.h"

#include <algorithm>
#include <cstdlib>
#include <map>
#include <set>
#include <sstream>

#include "tangled/core/error.h"
#include "tangled/knot/invariants.h"
#include "tangled/knot/reidemeister.h"

namespace tangled::knot {

namespace internal {
extern const char* const kKnotTableCsv;
}

namespace {

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : line) {
    if (ch == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (ch != '\r') {
      cur += ch;
    }
  }
  out.push_back(cur);
  return out;
}

std::int64_t AtMinusOne(const Laurent& p) {
  std::int64_t v = 0;
  for (int e = p.LowestPower(); e <= p.HighestPower(); ++e) {
    const std::int64_t c = p.Coefficient(e);
    v += (e % 2 == 0) ? c : -c;
  }
  return v;
}

std::string Key(const Laurent& jones, const Laurent& alexander) {
  return jones.ToString() + "|" + alexander.ToString();
}

}  // namespace

KnotTable KnotTable::Parse(const std::string& csv_text, const std::string& source) {
  KnotTable table;
  std::istringstream in(csv_text);
  std::string line;
  if (!std::getline(in, line)) throw Error(source + ": empty knot table");
  const std::vector<std::string> header = SplitCsvLine(line);
  int col_name = -1, col_pd = -1, col_alex = -1, col_jones = -1;
  for (int i = 0; i < static_cast<int>(header.size()); ++i) {
    if (header[i] == "Name") col_name = i;
    if (header[i] == "PD Notation") col_pd = i;
    if (header[i] == "Alexander") col_alex = i;
    if (header[i] == "Jones") col_jones = i;
  }
  if (col_name < 0 || col_pd < 0 || col_alex < 0 || col_jones < 0) {
    throw Error(source + ": header must have Name, PD Notation, Alexander and Jones columns");
  }
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> f = SplitCsvLine(line);
    const int need = std::max({col_name, col_pd, col_alex, col_jones}) + 1;
    if (static_cast<int>(f.size()) < need) {
      throw Error(source + ": row " + std::to_string(row) + " has " + std::to_string(f.size()) +
                  " fields, need " + std::to_string(need));
    }
    KnotTableEntry e;
    e.name = f[col_name];
    const auto underscore = e.name.find('_');
    try {
      e.crossing_number = std::stoi(e.name.substr(0, underscore));
      e.pd_text = f[col_pd];
      e.jones = ParseLaurent(f[col_jones]);
      e.alexander = ParseLaurent(f[col_alex]).Normalised();
    } catch (const std::exception& ex) {
      throw Error(source + ": row " + std::to_string(row) + " (" + e.name + "): " + ex.what());
    }
    table.entries_.push_back(std::move(e));
  }
  table.BuildIndex();
  return table;
}

void KnotTable::BuildIndex() {
  dets_.clear();
  for (const auto& e : entries_)
    dets_.push_back(std::max<std::int64_t>(1, std::llabs(AtMinusOne(e.alexander))));
  variants_.clear();
  by_key_.clear();
  for (int i = 0; i < static_cast<int>(entries_.size()); ++i) {
    const auto& e = entries_[i];
    const Laurent mirror = e.jones.InverseVariable();
    variants_.push_back({i, false, e.name, e.jones});
    if (!(mirror == e.jones)) variants_.push_back({i, true, e.name + "*", mirror});
  }
  for (int v = 0; v < static_cast<int>(variants_.size()); ++v) {
    by_key_.emplace(Key(variants_[v].jones, entries_[variants_[v].index].alexander), v);
  }
}

const KnotTable& KnotTable::Builtin() {
  static const KnotTable table = Parse(internal::kKnotTableCsv, "built-in knot table");
  return table;
}

const KnotTableEntry* KnotTable::Find(const std::string& name) const {
  for (const auto& e : entries_)
    if (e.name == name) return &e;
  return nullptr;
}

std::vector<KnotTable::Candidate> KnotTable::Candidates(const Laurent& jones,
                                                        const Laurent& alexander,
                                                        int diagram_crossings) const {
  std::vector<Candidate> primes, composites;
  auto range = by_key_.equal_range(Key(jones, alexander));
  for (auto it = range.first; it != range.second; ++it) {
    const Variant& v = variants_[it->second];
    if (entries_[v.index].crossing_number <= diagram_crossings) {
      primes.push_back({v.name, {{v.index, v.star}}});
    }
  }
  // Composites too: a sum can share both polynomials with a prime (4_1#5_2 and 9_12).
  std::set<std::string> names;
  // Cheap necessary conditions first: the determinant |Δ(-1)| and the degree of Δ
  // are multiplicative / additive under connected sum.
  const std::int64_t det = std::llabs(AtMinusOne(alexander));
  const int degree = alexander.HighestPower();
  for (int v1 = 0; v1 < static_cast<int>(variants_.size()); ++v1) {
    const Variant& a = variants_[v1];
    const KnotTableEntry& ea = entries_[a.index];
    if (ea.alexander.HighestPower() > degree || det % dets_[a.index] != 0) continue;
    Laurent alex_rest, jones_rest;
    if (!alexander.DivideExactly(entries_[a.index].alexander, &alex_rest)) continue;
    if (!jones.DivideExactly(a.jones, &jones_rest)) continue;
    auto r = by_key_.equal_range(Key(jones_rest, alex_rest.Normalised()));
    for (auto it = r.first; it != r.second; ++it) {
      const Variant& b = variants_[it->second];
      const bool a_first = std::tie(a.index, a.star) <= std::tie(b.index, b.star);
      const Variant& first = a_first ? a : b;
      const Variant& second = a_first ? b : a;
      const std::string name = first.name + "#" + second.name;
      if (names.insert(name).second) {
        composites.push_back({name, {{first.index, first.star}, {second.index, second.star}}});
      }
    }
  }
  primes.insert(primes.end(), composites.begin(), composites.end());
  return primes;
}

std::string KnotTable::Join(const std::vector<Candidate>& candidates) {
  std::vector<std::string> names;
  for (const auto& c : candidates) names.push_back(c.name);
  std::sort(names.begin(), names.end());
  names.erase(std::unique(names.begin(), names.end()), names.end());
  std::string out;
  for (const auto& n : names) {
    if (!out.empty()) out += "|";
    out += n;
  }
  return out;
}

std::string KnotTable::Identify(const Laurent& jones, const Laurent& alexander,
                                int diagram_crossings) const {
  if (jones == Laurent(1) && alexander == Laurent(1)) return "unknot";
  const std::vector<Candidate> found = Candidates(jones, alexander, diagram_crossings);
  return found.empty() ? "unknown" : Join(found);
}

const Laurent& KnotTable::TableCable(int index) const {
  std::lock_guard<std::mutex> lock(*cable_mutex_);
  if (cables_.size() != entries_.size()) cables_.resize(entries_.size());
  if (!cables_[index]) {
    cables_[index] =
        std::make_unique<Laurent>(TwoCableJones(GaussFromPd(ParsePdCode(entries_[index].pd_text))));
  }
  return *cables_[index];
}

std::string KnotTable::Identify(const Laurent& jones, const Laurent& alexander,
                                const GaussCode& diagram) const {
  if (jones == Laurent(1) && alexander == Laurent(1)) return "unknot";
  std::vector<Candidate> found = Candidates(jones, alexander, diagram.NumCrossings());
  if (found.empty()) return "unknown";
  if (found.size() > 1) {
    const Laurent cable = TwoCableJones(diagram);
    std::vector<Candidate> kept;
    for (const Candidate& c : found) {
      Laurent value;
      if (c.factors.size() == 1) {
        value = TableCable(c.factors[0].first);
        if (c.factors[0].second) value = value.InverseVariable();
      } else {
        GaussCode sum;
        for (std::size_t i = 0; i < c.factors.size(); ++i) {
          GaussCode g = GaussFromPd(ParsePdCode(entries_[c.factors[i].first].pd_text));
          if (c.factors[i].second) g = Mirror(g);
          sum = i == 0 ? g : ConnectedSum(sum, g);
        }
        std::lock_guard<std::mutex> lock(*cable_mutex_);
        auto it = sum_cables_.find(c.name);
        if (it == sum_cables_.end()) it = sum_cables_.emplace(c.name, TwoCableJones(sum)).first;
        value = it->second;
      }
      if (value == cable) kept.push_back(c);
    }
    if (!kept.empty()) found = std::move(kept);
  }
  return Join(found);
}

namespace {

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : s) {
    if (ch == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  out.push_back(cur);
  return out;
}

}  // namespace

std::string KnotTable::MirrorName(const std::string& name) const {
  if (name == "unknot" || name == "unknown") return name;
  std::vector<std::string> alternatives;
  for (const std::string& alt : Split(name, '|')) {
    std::vector<std::pair<int, bool>> factors;
    for (std::string f : Split(alt, '#')) {
      bool star = !f.empty() && f.back() == '*';
      if (star) f.pop_back();
      int index = -1;
      for (int i = 0; i < static_cast<int>(entries_.size()); ++i)
        if (entries_[i].name == f) index = i;
      if (index < 0) throw Error("knot name '" + name + "': '" + f + "' is not in the table");
      const bool symmetric = entries_[index].jones == entries_[index].jones.InverseVariable();
      factors.push_back({index, symmetric ? false : !star});
    }
    std::sort(factors.begin(), factors.end());
    std::string out;
    for (const auto& [index, star] : factors) {
      if (!out.empty()) out += "#";
      out += entries_[index].name + (star ? "*" : "");
    }
    alternatives.push_back(out);
  }
  std::sort(alternatives.begin(), alternatives.end());
  std::string out;
  for (const auto& a : alternatives) out += (out.empty() ? "" : "|") + a;
  return out;
}

int PrimeFactorCount(const std::string& name) {
  int fewest = -1;
  for (const std::string& alt : Split(name, '|')) {
    const auto factors = PrimeFactors(alt);
    if (!factors) continue;
    const int n = static_cast<int>(factors->size());
    if (fewest < 0 || n < fewest) fewest = n;
  }
  return fewest;
}

std::optional<std::vector<std::string>> PrimeFactors(const std::string& name) {
  if (name.empty() || name == "unknown" || name.find('|') != std::string::npos) return std::nullopt;
  std::vector<std::string> factors;
  if (name == "unknot") return factors;
  for (std::string f : Split(name, '#')) {
    if (!f.empty() && f.back() == '*') f.pop_back();
    factors.push_back(f);
  }
  std::sort(factors.begin(), factors.end());
  return factors;
}

bool KnotTable::SameUpToMirror(const std::string& a, const std::string& b) const {
  return a == b || MirrorName(a) == b;
}

}  // namespace tangled::knot
