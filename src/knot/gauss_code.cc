#include "tangled/knot/gauss_code.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <sstream>

#include "embedding.h"
#include "tangled/core/error.h"

namespace tangled::knot {

namespace {

std::string Shorten(const std::string& s) { return s.size() <= 40 ? s : s.substr(0, 37) + "..."; }

}  // namespace

bool IsPlanar(const GaussCode& code) {
  if (code.closed && code.NumCrossings() == 0) return true;
  const internal::Embedding emb = internal::BuildEmbedding(code);
  return internal::EulerIsSphere(code, emb);
}

void ValidateGaussCode(const GaussCode& code) {
  const std::string problem = internal::StructureProblem(code);
  if (!problem.empty()) throw Error("Gauss code " + problem);
  if (!IsPlanar(code)) {
    throw Error(
        "Gauss code is not planar: no diagram in the plane has these crossings "
        "with these signs in this order");
  }
}

GaussCode ParseGaussCode(const std::string& text, bool closed) {
  // Tokens: [OU] label [+-], separated by white space or commas.
  struct Token {
    int label;
    bool over;
    int sign;
  };
  std::vector<Token> tokens;
  std::size_t i = 0;
  auto skip = [&] {
    while (i < text.size() && (std::isspace(static_cast<unsigned char>(text[i])) || text[i] == ','))
      ++i;
  };
  skip();
  while (i < text.size()) {
    const std::size_t start = i;
    const char ou = static_cast<char>(std::toupper(static_cast<unsigned char>(text[i])));
    if (ou != 'O' && ou != 'U') {
      throw Error("Gauss code: expected O or U at character " + std::to_string(i + 1) + " in '" +
                  Shorten(text.substr(start)) + "' (tokens look like O1+ U2-)");
    }
    ++i;
    long label = 0;
    const std::size_t digits = i;
    while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i]))) {
      label = label * 10 + (text[i] - '0');
      if (label > 1000000)
        throw Error("Gauss code: crossing label too large at character " +
                    std::to_string(digits + 1));
      ++i;
    }
    if (i == digits || label <= 0) {
      throw Error("Gauss code: expected a positive crossing label after '" +
                  std::string(1, text[start]) + "' at character " + std::to_string(digits + 1));
    }
    if (i >= text.size() || (text[i] != '+' && text[i] != '-')) {
      throw Error("Gauss code: token '" + Shorten(text.substr(start, i - start + 1)) +
                  "' lacks its sign (+ or -) at character " + std::to_string(i + 1));
    }
    tokens.push_back({static_cast<int>(label), ou == 'O', text[i] == '+' ? 1 : -1});
    ++i;
    if (i < text.size() && !std::isspace(static_cast<unsigned char>(text[i])) && text[i] != ',') {
      throw Error("Gauss code: unexpected character '" + std::string(1, text[i]) +
                  "' at character " + std::to_string(i + 1));
    }
    skip();
  }
  std::map<int, int> index;  // label -> crossing id by first appearance
  std::map<int, int> count, overs, sign;
  GaussCode code;
  code.closed = closed;
  for (const Token& t : tokens) {
    auto [it, inserted] = index.emplace(t.label, static_cast<int>(index.size()));
    if (inserted) code.signs.push_back(t.sign);
    if (code.signs[it->second] != t.sign) {
      throw Error("Gauss code: crossing " + std::to_string(t.label) +
                  " has different signs at its two visits");
    }
    ++count[t.label];
    if (t.over) ++overs[t.label];
    code.visits.push_back({it->second, t.over});
  }
  for (const auto& [label, c] : count) {
    if (c != 2) {
      throw Error("Gauss code: crossing " + std::to_string(label) + " appears " +
                  std::to_string(c) + " time(s); every label must appear exactly twice");
    }
    if (overs[label] != 1) {
      throw Error("Gauss code: crossing " + std::to_string(label) +
                  " must be visited once over (O) and once under (U)");
    }
  }
  ValidateGaussCode(code);
  return code;
}

GaussCode Canonical(const GaussCode& code) {
  std::vector<int> relabel(code.NumCrossings(), -1);
  GaussCode out;
  out.closed = code.closed;
  out.signs.resize(code.NumCrossings());
  int next = 0;
  for (const Visit& v : code.visits) {
    if (relabel[v.crossing] < 0) {
      relabel[v.crossing] = next;
      out.signs[next] = code.signs[v.crossing];
      ++next;
    }
    out.visits.push_back({relabel[v.crossing], v.over});
  }
  return out;
}

GaussCode Reversed(const GaussCode& code) {
  GaussCode out = code;
  std::reverse(out.visits.begin(), out.visits.end());
  return Canonical(out);
}

GaussCode Mirror(const GaussCode& code) {
  GaussCode out = code;
  for (Visit& v : out.visits) v.over = !v.over;
  for (int& s : out.signs) s = -s;
  return out;
}

std::string ToString(const GaussCode& code) {
  const GaussCode c = Canonical(code);
  std::string out;
  for (const Visit& v : c.visits) {
    if (!out.empty()) out += ' ';
    out += v.over ? 'O' : 'U';
    out += std::to_string(v.crossing + 1);
    out += c.signs[v.crossing] > 0 ? '+' : '-';
  }
  return out;
}

int OverUnderChanges(const GaussCode& open_code) {
  int changes = 0;
  for (std::size_t k = 1; k < open_code.visits.size(); ++k) {
    if (open_code.visits[k].over != open_code.visits[k - 1].over) ++changes;
  }
  return changes;
}

// ---------------------------------------------------------------- PD codes

namespace {

// Reads one integer at text[i]; advances i.
bool ReadInt(const std::string& text, std::size_t& i, long& value) {
  std::size_t j = i;
  bool negative = false;
  if (j < text.size() && (text[j] == '-' || text[j] == '+')) negative = text[j++] == '-';
  const std::size_t digits = j;
  long v = 0;
  while (j < text.size() && std::isdigit(static_cast<unsigned char>(text[j]))) {
    v = v * 10 + (text[j] - '0');
    if (v > 100000000) return false;
    ++j;
  }
  if (j == digits) return false;
  value = negative ? -v : v;
  i = j;
  return true;
}

}  // namespace

PdCode ParsePdCode(const std::string& text) {
  PdCode pd;
  std::size_t i = 0;
  auto skip_space = [&] {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
  };
  auto fail = [&](const std::string& what) -> Error {
    return Error("PD code: " + what + " at character " + std::to_string(i + 1) + " ('" +
                 Shorten(text.substr(std::min(i, text.size()))) + "')");
  };
  auto is_sep = [](char ch) { return ch == ',' || ch == ';'; };
  // One [a,b,c,d] group; i at '['.
  auto read_group = [&] {
    if (i >= text.size() || text[i] != '[') throw fail("expected '['");
    ++i;
    std::array<int, 4> x{};
    for (int k = 0; k < 4; ++k) {
      skip_space();
      long v;
      if (!ReadInt(text, i, v)) throw fail("expected an integer edge label");
      if (v <= 0) throw fail("edge labels must be positive");
      x[k] = static_cast<int>(v);
      skip_space();
      if (k < 3) {
        if (i >= text.size() || !is_sep(text[i])) {
          throw fail(i < text.size() && text[i] == ']' ? "a crossing needs exactly 4 labels"
                                                       : "expected ',' between labels");
        }
        ++i;
      }
    }
    if (i >= text.size() || text[i] != ']') throw fail("a crossing needs exactly 4 labels");
    ++i;
    pd.crossings.push_back(x);
  };
  skip_space();
  if (i < text.size() && (text[i] == 'X' || text[i] == 'x')) {
    while (true) {
      skip_space();
      if (i < text.size() && is_sep(text[i])) {
        ++i;
        continue;
      }
      if (i >= text.size()) break;
      if (text[i] != 'X' && text[i] != 'x') throw fail("expected X[a,b,c,d]");
      ++i;
      skip_space();
      read_group();
    }
  } else if (i < text.size()) {
    if (text[i] != '[') throw fail("expected 'X[' or '[['");
    ++i;
    skip_space();
    bool first = true;
    while (i < text.size() && text[i] != ']') {
      if (!first) {
        if (!is_sep(text[i])) throw fail("expected ',' between crossings");
        ++i;
        skip_space();
      }
      read_group();
      skip_space();
      first = false;
    }
    if (i >= text.size()) throw fail("missing closing ']'");
    ++i;
    skip_space();
    if (i != text.size()) throw fail("unexpected text after the code");
  }
  GaussFromPd(pd);  // validates
  return pd;
}

std::string ToString(const PdCode& pd) {
  std::string out;
  for (const auto& x : pd.crossings) {
    if (!out.empty()) out += ' ';
    out += "X[" + std::to_string(x[0]) + "," + std::to_string(x[1]) + "," + std::to_string(x[2]) +
           "," + std::to_string(x[3]) + "]";
  }
  return out;
}

GaussCode GaussFromPd(const PdCode& pd) {
  const int n = static_cast<int>(pd.crossings.size());
  GaussCode code;
  code.closed = true;
  if (n == 0) return code;
  // label -> its (crossing, slot) occurrences; labels are positive (ParsePdCode).
  int max_label = 0;
  for (const auto& x : pd.crossings)
    for (int l : x) {
      if (l <= 0) throw Error("PD code: edge labels must be positive");
      max_label = std::max(max_label, l);
    }
  if (max_label > 8 * n + 64) {
    // Sparse labels: renumber densely first (labels keep their identity).
    std::map<int, int> dense;
    for (const auto& x : pd.crossings)
      for (int l : x) dense.emplace(l, 0);
    int next = 0;
    for (auto& [l, d] : dense) d = ++next;
    PdCode renumbered = pd;
    for (auto& x : renumbered.crossings)
      for (int& l : x) l = dense[l];
    return GaussFromPd(renumbered);
  }
  std::vector<std::array<std::pair<int, int>, 2>> where(max_label + 1);
  std::vector<int> count(max_label + 1, 0);
  for (int c = 0; c < n; ++c) {
    for (int s = 0; s < 4; ++s) {
      const int l = pd.crossings[c][s];
      if (count[l] < 2) where[l][count[l]] = {c, s};
      ++count[l];
    }
  }
  int distinct = 0;
  for (int l = 1; l <= max_label; ++l) {
    if (count[l] == 0) continue;
    ++distinct;
    if (count[l] != 2) {
      throw Error("PD code: edge label " + std::to_string(l) + " appears " +
                  std::to_string(count[l]) + " time(s); every label must appear exactly twice");
    }
  }
  if (distinct != 2 * n) {
    throw Error("PD code: " + std::to_string(n) + " crossings need " + std::to_string(2 * n) +
                " distinct edge labels, found " + std::to_string(distinct));
  }
  code.signs.assign(n, 0);
  std::vector<int> id(n, -1);  // PD crossing -> Gauss crossing id (order of first visit)
  std::vector<int> visited(n, 0);
  int next_id = 0;
  int cx = 0, slot = 0;  // entering crossing 0 through its incoming under-strand
  for (int step = 0; step < 2 * n; ++step) {
    if (id[cx] < 0) id[cx] = next_id++;
    if (++visited[cx] > 2) break;
    const bool over = slot % 2 == 1;
    if (over) {
      const int sign = slot == 3 ? +1 : -1;  // entering at d: over runs d -> b
      code.signs[id[cx]] = sign;
    }
    code.visits.push_back({id[cx], over});
    const int out_slot = (slot + 2) % 4;
    const int label = pd.crossings[cx][out_slot];
    const auto& occ = where[label];
    const auto other = (occ[0] == std::make_pair(cx, out_slot)) ? occ[1] : occ[0];
    if (other.second == 2) {
      throw Error("PD code: inconsistent orientation: edge " + std::to_string(label) +
                  " leaves crossing " + std::to_string(cx + 1) + " and also leaves crossing " +
                  std::to_string(other.first + 1) + " as its outgoing under-strand");
    }
    if (out_slot == 0) {
      throw Error("PD code: inconsistent orientation at crossing " + std::to_string(cx + 1) +
                  ": the curve leaves through the incoming under-strand position");
    }
    cx = other.first;
    slot = other.second;
    if (cx == 0 && slot == 0) {
      if (step + 1 != 2 * n) {
        throw Error(
            "PD code: describes a link of more than one component (only knots are "
            "supported)");
      }
      break;
    }
  }
  if (static_cast<int>(code.visits.size()) != 2 * n || !(cx == 0 && slot == 0)) {
    throw Error("PD code: the strands do not form one closed curve through every crossing");
  }
  const std::string problem = internal::StructureProblem(code);
  if (!problem.empty()) throw Error("PD code " + problem);
  if (!IsPlanar(code)) throw Error("PD code is not planar (not a diagram on the sphere)");
  return code;
}

PdCode PdFromGauss(const GaussCode& closed_code) {
  TANGLED_CHECK(closed_code.closed, "PD codes are for closed diagrams");
  const int n = closed_code.NumCrossings();
  const int m = 2 * n;
  PdCode pd;
  pd.crossings.assign(n, {0, 0, 0, 0});
  std::vector<int> under_visit(n, -1), over_visit(n, -1);
  for (int k = 0; k < m; ++k) {
    (closed_code.visits[k].over ? over_visit : under_visit)[closed_code.visits[k].crossing] = k;
  }
  auto in_label = [&](int k) { return k + 1; };
  auto out_label = [&](int k) { return (k + 1) % m + 1; };
  for (int c = 0; c < n; ++c) {
    const int u = under_visit[c], o = over_visit[c];
    auto& x = pd.crossings[c];
    x[0] = in_label(u);
    x[2] = out_label(u);
    if (closed_code.signs[c] > 0) {
      x[3] = in_label(o);
      x[1] = out_label(o);
    } else {
      x[1] = in_label(o);
      x[3] = out_label(o);
    }
  }
  return pd;
}

}  // namespace tangled::knot
