#include "tangled/knot/invariants.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>

#include "tangled/core/error.h"

namespace tangled::knot {

int Writhe(const GaussCode& code) {
  int w = 0;
  for (int s : code.signs) w += s;
  return w;
}

namespace {

__extension__ typedef unsigned __int128 Key;
constexpr int kMaxBoundary = 25;  // 5 bits per position in a 128-bit key

struct KeyHash {
  std::size_t operator()(Key k) const {
    const std::uint64_t lo = static_cast<std::uint64_t>(k),
                        hi = static_cast<std::uint64_t>(k >> 64);
    return std::hash<std::uint64_t>()(lo ^ (hi * 0x9E3779B97F4A7C15ull));
  }
};

Key Encode(const std::vector<int>& partner) {
  Key k = 0;
  for (std::size_t i = 0; i < partner.size(); ++i) k |= static_cast<Key>(partner[i]) << (5 * i);
  return k;
}

void Decode(Key k, int size, std::vector<int>* partner) {
  partner->resize(size);
  for (int i = 0; i < size; ++i) (*partner)[i] = static_cast<int>((k >> (5 * i)) & 31);
}

std::int64_t AddChecked(std::int64_t a, std::int64_t b) {
  std::int64_t r;
  if (__builtin_add_overflow(a, b, &r))
    throw Error("Kauffman bracket coefficient overflows 64 bits");
  return r;
}

}  // namespace

namespace {

// An order of the crossings for the contraction. Greedy: next the crossing with most
// labels already open, ties broken toward the oldest (or, second variant, newest) open
// label; tried from several starting crossings, keeping the order whose boundary sizes
// cost least (Σ 2^width, the size of the matching maps).
std::vector<int> ContractionOrder(const PdCode& pd) {
  const int n = static_cast<int>(pd.crossings.size());
  const int num_labels = 2 * n + 1;
  std::vector<int> best_order;
  double best_cost = 0;
  // Small diagrams contract fast in any reasonable order: one greedy pass per variant.
  const int starts = n <= 16 ? 1 : std::min(n, 8);
  std::vector<char> used(n), open(num_labels);
  std::vector<int> opened_at(num_labels);
  for (int variant = 0; variant < 2; ++variant) {
    for (int si = 0; si < starts; ++si) {
      const int start = static_cast<int>(static_cast<long>(si) * n / starts);
      std::fill(used.begin(), used.end(), 0);
      std::fill(open.begin(), open.end(), 0);
      std::fill(opened_at.begin(), opened_at.end(), 0);
      std::vector<int> order;
      double cost = 0;
      int width = 0;
      for (int step = 0; step < n; ++step) {
        int best = -1, best_score = -100, best_age = 0;
        if (step == 0) {
          best = start;
        } else {
          for (int c = 0; c < n; ++c) {
            if (used[c]) continue;
            int score = 0, age = variant == 0 ? n + 1 : -1;
            for (int s = 0; s < 4; ++s) {
              const int l = pd.crossings[c][s];
              score += open[l] ? 1 : -1;
              if (open[l])
                age = variant == 0 ? std::min(age, opened_at[l]) : std::max(age, opened_at[l]);
            }
            const bool better_age = variant == 0 ? age < best_age : age > best_age;
            if (score > best_score || (score == best_score && better_age)) {
              best_score = score;
              best_age = age;
              best = c;
            }
          }
        }
        used[best] = 1;
        order.push_back(best);
        for (int s = 0; s < 4; ++s) {
          const int l = pd.crossings[best][s];
          width += open[l] ? -1 : 1;
          open[l] ^= 1;
          opened_at[l] = step;
        }
        cost += std::ldexp(1.0, width);
      }
      if (best_order.empty() || cost < best_cost) {
        best_cost = cost;
        best_order = std::move(order);
      }
    }
  }
  return best_order;
}

// The bracket of a PD code of a knot or link with labels 1..2n.
Laurent BracketOfPd(const PdCode& pd) {
  const int n = static_cast<int>(pd.crossings.size());
  if (n == 0) return Laurent(1);
  const int num_labels = 2 * n + 1;
  // Dense polynomials in A over a fixed exponent window [-span, span]; only the part
  // [lo, hi] that can be non-zero is touched.
  const int span = 5 * n + 6;
  const int width = 2 * span + 1;

  const std::vector<int> order = ContractionOrder(pd);

  std::vector<int> boundary;  // open labels
  std::vector<Key> keys{0};
  std::vector<std::int64_t> polys(width, 0), next_polys;
  polys[span] = 1;
  int lo = span, hi = span;  // window of possibly non-zero exponents (indices)
  std::vector<int> position(num_labels, -1), new_position(num_labels, -1);  // label -> index

  std::vector<int> partner, new_partner, link_a, link_b;
  std::vector<char> seen;
  std::vector<Key> next_keys;
  // Open-addressing map key -> index into next_keys (slots hold index + 1).
  std::vector<int> slots;
  std::size_t slot_mask = 0;
  struct Transition {
    int src, dst, loops, shift;
  };
  std::vector<Transition> transitions;
  for (int c : order) {
    const auto& x = pd.crossings[c];
    int count_here[4];
    for (int s = 0; s < 4; ++s) {
      count_here[s] = 0;
      for (int r = 0; r < 4; ++r) count_here[s] += x[r] == x[s];
    }
    std::vector<int> new_boundary;
    for (int label : boundary) {
      if (std::find(x.begin(), x.end(), label) == x.end()) new_boundary.push_back(label);
    }
    for (int s = 0; s < 4; ++s) {
      if (position[x[s]] < 0 && count_here[s] == 1) new_boundary.push_back(x[s]);
    }
    if (static_cast<int>(new_boundary.size()) > kMaxBoundary) {
      throw Error("diagram too wide for the Jones contraction (more than 25 open ends)");
    }
    for (int label : boundary) new_position[label] = -1;
    for (int s = 0; s < 4; ++s) new_position[x[s]] = -1;
    for (std::size_t i = 0; i < new_boundary.size(); ++i)
      new_position[new_boundary[i]] = static_cast<int>(i);

    {
      std::size_t cap = 16;
      while (cap < 4 * keys.size() + 8) cap <<= 1;
      slots.assign(cap, 0);
      slot_mask = cap - 1;
    }
    next_keys.clear();
    transitions.clear();
    // Node ids for the walk: old boundary positions 0..B-1, then crossing slots B..B+3.
    const int nb = static_cast<int>(boundary.size());
    link_a.resize(nb + 4);
    link_b.resize(nb + 4);
    seen.resize(nb + 4);
    for (std::size_t st = 0; st < keys.size(); ++st) {
      Decode(keys[st], nb, &partner);
      for (int smoothing = 0; smoothing < 2; ++smoothing) {
        // A: (0,1)(2,3); B: (0,3)(1,2).
        const int pairs[2][2] = {{0, smoothing == 0 ? 1 : 3}, {2, smoothing == 0 ? 3 : 1}};
        std::fill(link_a.begin(), link_a.end(), -1);
        std::fill(link_b.begin(), link_b.end(), -1);
        auto connect = [&](int u, int v) {
          (link_a[u] < 0 ? link_a[u] : link_b[u]) = v;
          (link_a[v] < 0 ? link_a[v] : link_b[v]) = u;
        };
        for (int i = 0; i < nb; ++i)
          if (partner[i] > i) connect(i, partner[i]);
        for (const auto& pr : pairs) connect(nb + pr[0], nb + pr[1]);
        // A label in the old boundary joins its node to the slot; a label twice in the
        // crossing joins its two slots.
        for (int s = 0; s < 4; ++s) {
          if (position[x[s]] >= 0) {
            connect(position[x[s]], nb + s);
          } else if (count_here[s] == 2) {
            for (int r = s + 1; r < 4; ++r)
              if (x[r] == x[s]) connect(nb + s, nb + r);
          }
        }
        std::fill(seen.begin(), seen.end(), 0);
        new_partner.assign(new_boundary.size(), -1);
        auto label_of_end = [&](int node) { return node < nb ? boundary[node] : x[node - nb]; };
        auto degree = [&](int node) { return (link_a[node] >= 0) + (link_b[node] >= 0); };
        for (int start = 0; start < nb + 4; ++start) {
          if (seen[start] || degree(start) != 1) continue;
          int prev = -1, cur = start;
          seen[cur] = 1;
          do {
            const int nxt = link_a[cur] != prev ? link_a[cur] : link_b[cur];
            prev = cur;
            cur = nxt;
            seen[cur] = 1;
          } while (degree(cur) == 2);
          const int p = new_position[label_of_end(start)], q = new_position[label_of_end(cur)];
          TANGLED_CHECK(p >= 0 && q >= 0, "bracket walk ended off the boundary");
          new_partner[p] = q;
          new_partner[q] = p;
        }
        int loops = 0;
        for (int node = 0; node < nb + 4; ++node) {
          if (seen[node] || degree(node) == 0) continue;
          ++loops;  // a closed cycle
          int prev = -1, cur = node;
          do {
            seen[cur] = 1;
            const int nxt = link_a[cur] != prev ? link_a[cur] : link_b[cur];
            prev = cur;
            cur = nxt;
          } while (cur != node);
        }
        TANGLED_CHECK(loops <= 2, "a crossing closes at most two loops");
        const Key key = Encode(new_partner);
        std::size_t h = KeyHash()(key) & slot_mask;
        while (slots[h] != 0 && next_keys[slots[h] - 1] != key) h = (h + 1) & slot_mask;
        if (slots[h] == 0) {
          next_keys.push_back(key);
          slots[h] = static_cast<int>(next_keys.size());
        }
        transitions.push_back({static_cast<int>(st), slots[h] - 1, loops, smoothing == 0 ? 1 : -1});
      }
    }
    // poly * A^(±1) * d^loops, d = -A^2 - A^-2.
    int max_loops = 0;
    for (const Transition& t : transitions) max_loops = std::max(max_loops, t.loops);
    const int new_lo = lo - 1 - 2 * max_loops, new_hi = hi + 1 + 2 * max_loops;
    TANGLED_CHECK(new_lo >= 0 && new_hi < width, "bracket exponent window exceeded");
    next_polys.assign(next_keys.size() * static_cast<std::size_t>(width), 0);
    for (const Transition& t : transitions) {
      const std::int64_t* src = polys.data() + static_cast<std::size_t>(t.src) * width;
      std::int64_t* dst = next_polys.data() + static_cast<std::size_t>(t.dst) * width;
      for (int e = lo; e <= hi; ++e) {
        const std::int64_t v = src[e];
        if (v == 0) continue;
        const int f = e + t.shift;
        if (t.loops == 0) {
          dst[f] = AddChecked(dst[f], v);
        } else if (t.loops == 1) {
          dst[f + 2] = AddChecked(dst[f + 2], -v);
          dst[f - 2] = AddChecked(dst[f - 2], -v);
        } else {
          dst[f + 4] = AddChecked(dst[f + 4], v);
          dst[f] = AddChecked(AddChecked(dst[f], v), v);
          dst[f - 4] = AddChecked(dst[f - 4], v);
        }
      }
    }
    lo = new_lo;
    hi = new_hi;
    boundary = std::move(new_boundary);
    std::swap(position, new_position);
    keys.swap(next_keys);
    polys.swap(next_polys);
  }
  TANGLED_CHECK(keys.size() == 1 && boundary.empty(), "bracket contraction left open ends");
  // The loops counted include the last one; <D> counts loops - 1: divide by d.
  Laurent total(-span, std::vector<std::int64_t>(polys.begin(), polys.begin() + width));
  Laurent q;
  const bool ok = total.DivideExactly(Laurent(-2, {-1, 0, 0, 0, -1}), &q);
  TANGLED_CHECK(ok, "bracket not divisible by the loop value");
  return q;
}

}  // namespace

Laurent KauffmanBracket(const GaussCode& closed_code) {
  TANGLED_CHECK(closed_code.closed, "the bracket needs a closed diagram");
  if (closed_code.NumCrossings() == 0) return Laurent(1);
  return BracketOfPd(PdFromGauss(closed_code));
}

Laurent TwoCableJones(const GaussCode& closed_code) {
  TANGLED_CHECK(closed_code.closed, "the cable needs a closed diagram");
  const int n = closed_code.NumCrossings();
  if (n == 0) return KauffmanBracket(closed_code) * Laurent(-2, {-1, 0, 0, 0, -1});  // two circles
  const PdCode pd = PdFromGauss(closed_code);
  const int w = Writhe(closed_code);
  // Labels: long copies of edge e (1..2n) on side L (0) / R (1): 2(e-1)+side+1; edge 1's
  // copies where they enter their head crossing (after the framing twists): 4n + 1 + side;
  // crossing c's inner pieces: 4n + 3 + 4c + (strand * 2 + side); twist pieces after.
  auto long_label = [](int e, int side) { return 2 * (e - 1) + side + 1; };
  auto head1 = [&](int side) { return w == 0 ? long_label(1, side) : 4 * n + 1 + side; };
  auto mid = [&](int c, int strand, int side) { return 4 * n + 3 + 4 * c + strand * 2 + side; };
  int next_label = 8 * n + 3;
  PdCode cable;
  for (int c = 0; c < n; ++c) {
    const auto& x = pd.crossings[c];
    const bool positive = closed_code.signs[c] > 0;
    const int u_in = x[0], u_out = x[2];
    const int o_in = positive ? x[3] : x[1], o_out = positive ? x[1] : x[3];
    auto in_label = [&](int e, int side) { return e == 1 ? head1(side) : long_label(e, side); };
    // Grid: under copies u_L (x<0), u_R (x>0) run north; over copies run east (positive:
    // o_L at y>0) or west (negative: o_L at y<0).
    for (int us = 0; us < 2; ++us) {
      for (int os = 0; os < 2; ++os) {
        // Is this the under copy's first crossing? It meets y<0 first: o_R if positive.
        const bool under_first = positive ? os == 1 : os == 0;
        // Is it the over copy's first? Positive runs east: meets u_L first; negative u_R.
        const bool over_first = positive ? us == 0 : us == 1;
        const int a = under_first ? in_label(u_in, us) : mid(c, 0, us);
        const int cc = under_first ? mid(c, 0, us) : long_label(u_out, us);
        const int oi = over_first ? in_label(o_in, os) : mid(c, 1, os);
        const int oo = over_first ? mid(c, 1, os) : long_label(o_out, os);
        cable.crossings.push_back(positive ? std::array<int, 4>{a, oo, cc, oi}
                                           : std::array<int, 4>{a, oi, cc, oo});
      }
    }
  }
  // Framing: 2|w| half twists of sign -sign(w) between edge 1's copies bring the linking
  // number of the two components from w to 0.
  const int twists = 2 * std::abs(w);
  int left = long_label(1, 0), right = long_label(1, 1);
  for (int i = 0; i < twists; ++i) {
    const bool last = i + 1 == twists;
    const int left_strand_out = last ? head1(1) : next_label++;
    const int right_strand_out = last ? head1(0) : next_label++;
    if (w < 0) {  // positive half twist: the strand from the left is over
      cable.crossings.push_back({right, left_strand_out, right_strand_out, left});
    } else {
      cable.crossings.push_back({left, right, left_strand_out, right_strand_out});
    }
    left = right_strand_out;
    right = left_strand_out;
  }
  // Relabel to 1..2N.
  std::vector<int> relabel(next_label + 1, 0);
  int used = 0;
  for (auto& x : cable.crossings)
    for (int& l : x) {
      if (relabel[l] == 0) relabel[l] = ++used;
      l = relabel[l];
    }
  TANGLED_CHECK(used == 2 * static_cast<int>(cable.crossings.size()), "cable labels");
  // Writhe of the cable: 4w + 2|w|(-sign w) = 2w; (-A^3)^(-2w) = A^(-6w).
  return BracketOfPd(cable).Shifted(-6 * w);
}

Laurent JonesPolynomial(const GaussCode& closed_code) {
  const Laurent bracket = KauffmanBracket(closed_code);
  const int w = Writhe(closed_code);
  // (-A^3)^(-w) = (-1)^w A^(-3w).
  Laurent f = bracket.Shifted(-3 * w);
  if (w % 2 != 0) f = -f;
  // A^e -> t^(-e/4).
  std::vector<std::int64_t> c;
  const int lo = f.LowestPower(), hi = f.HighestPower();
  TANGLED_CHECK(lo % 4 == 0 || f.IsZero(), "Jones exponent not a multiple of 4");
  for (int e = hi; e >= lo; e -= 4) c.push_back(f.Coefficient(e));
  for (int e = lo; e <= hi; ++e)
    TANGLED_CHECK(f.Coefficient(e) == 0 || (e - lo) % 4 == 0, "Jones exponent not a multiple of 4");
  return Laurent(-hi / 4, std::move(c));
}

Laurent AlexanderPolynomial(const GaussCode& closed_code) {
  TANGLED_CHECK(closed_code.closed, "Alexander needs a closed diagram");
  const int n = closed_code.NumCrossings();
  if (n <= 1) return Laurent(1);
  const int m = 2 * n;
  // Arcs: maximal over-strands, numbered from the one after the first under-passage.
  int u0 = 0;
  while (closed_code.visits[u0].over) ++u0;
  std::vector<int> over_arc(n, -1), in_arc(n, -1), out_arc(n, -1);
  int arc = 0;
  for (int step = 1; step <= m; ++step) {
    const Visit& v = closed_code.visits[(u0 + step) % m];
    if (v.over) {
      over_arc[v.crossing] = arc;
    } else {
      in_arc[v.crossing] = arc;
      arc = (arc + 1) % n;
      out_arc[v.crossing] = arc;
    }
  }
  // Rows: crossings; columns: arcs. Polynomials in t (powers >= 0).
  const Laurent one_minus_t(0, {1, -1}), t = Laurent::Monomial(1, 1), minus_one(-1);
  std::vector<std::vector<Laurent>> a(n, std::vector<Laurent>(n));
  for (int c = 0; c < n; ++c) {
    a[c][over_arc[c]] = a[c][over_arc[c]] + one_minus_t;
    if (closed_code.signs[c] > 0) {
      a[c][in_arc[c]] = a[c][in_arc[c]] + t;
      a[c][out_arc[c]] = a[c][out_arc[c]] + minus_one;
    } else {
      a[c][in_arc[c]] = a[c][in_arc[c]] + minus_one;
      a[c][out_arc[c]] = a[c][out_arc[c]] + t;
    }
  }
  // Drop the last row and column; Bareiss.
  const int k = n - 1;
  a.resize(k);
  for (auto& row : a) row.resize(k);
  Laurent prev(1);
  int sign = 1;
  for (int p = 0; p < k; ++p) {
    int pivot = -1;
    for (int r = p; r < k; ++r) {
      if (!a[r][p].IsZero() &&
          (pivot < 0 || a[r][p].Coefficients().size() < a[pivot][p].Coefficients().size()))
        pivot = r;
    }
    if (pivot < 0) return Laurent();  // determinant 0 (not a knot diagram)
    if (pivot != p) {
      std::swap(a[p], a[pivot]);
      sign = -sign;
    }
    for (int r = p + 1; r < k; ++r) {
      for (int col = p + 1; col < k; ++col) {
        const Laurent num = a[r][col] * a[p][p] - a[r][p] * a[p][col];
        Laurent q;
        const bool ok = num.DivideExactly(prev, &q);
        TANGLED_CHECK(ok, "Bareiss division not exact");
        a[r][col] = q;
      }
      a[r][p] = Laurent();
    }
    prev = a[p][p];
  }
  Laurent det = a[k - 1][k - 1];
  if (sign < 0) det = -det;
  return det.Normalised();
}

}  // namespace tangled::knot
