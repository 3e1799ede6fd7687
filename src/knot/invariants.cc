#include "tangled/knot/invariants.h"

#include <algorithm>
#include <unordered_map>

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
    const std::uint64_t lo = static_cast<std::uint64_t>(k), hi = static_cast<std::uint64_t>(k >> 64);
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
  if (__builtin_add_overflow(a, b, &r)) throw Error("Kauffman bracket coefficient overflows 64 bits");
  return r;
}

}  // namespace

Laurent KauffmanBracket(const GaussCode& closed_code) {
  TANGLED_CHECK(closed_code.closed, "the bracket needs a closed diagram");
  const int n = closed_code.NumCrossings();
  if (n == 0) return Laurent(1);
  const PdCode pd = PdFromGauss(closed_code);
  const int num_labels = 2 * n + 1;
  // Dense polynomials in A over a fixed exponent window [-span, span].
  const int span = 3 * n + 4;
  const int width = 2 * span + 1;

  // Crossing order: greedily the crossing with most labels already open.
  std::vector<int> order;
  {
    std::vector<char> used(n, 0), open(num_labels, 0);
    for (int step = 0; step < n; ++step) {
      int best = -1, best_score = -100;
      for (int c = 0; c < n; ++c) {
        if (used[c]) continue;
        int score = 0;
        for (int s = 0; s < 4; ++s) score += open[pd.crossings[c][s]] ? 1 : -1;
        if (score > best_score) {
          best_score = score;
          best = c;
        }
      }
      used[best] = 1;
      order.push_back(best);
      for (int s = 0; s < 4; ++s) open[pd.crossings[best][s]] ^= 1;
    }
  }

  std::vector<int> boundary;  // open labels
  std::vector<Key> keys{0};
  std::vector<std::int64_t> polys(width, 0);
  polys[span] = 1;
  std::vector<int> position(num_labels, -1);  // label -> index in boundary

  std::vector<int> partner, new_partner;
  for (int c : order) {
    const auto& x = pd.crossings[c];
    // New boundary: old labels not in this crossing, then new labels of this crossing.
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
    std::vector<int> new_position(num_labels, -1);
    for (std::size_t i = 0; i < new_boundary.size(); ++i) new_position[new_boundary[i]] = static_cast<int>(i);

    std::unordered_map<Key, int, KeyHash> index;
    std::vector<Key> next_keys;
    std::vector<std::int64_t> next_polys;
    // Node ids for the walk: old boundary positions 0..B-1, then crossing slots B..B+3.
    const int nb = static_cast<int>(boundary.size());
    std::vector<int> link_a(nb + 4), link_b(nb + 4);  // up to two neighbours per node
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
        // Walk: nodes of degree 1 are the new boundary ends.
        std::vector<char> seen(nb + 4, 0);
        new_partner.assign(new_boundary.size(), -1);
        auto label_of_end = [&](int node) {
          return node < nb ? boundary[node] : x[node - nb];
        };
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
        const Key key = Encode(new_partner);
        auto [it, inserted] = index.emplace(key, static_cast<int>(next_keys.size()));
        if (inserted) {
          next_keys.push_back(key);
          next_polys.resize(next_polys.size() + width, 0);
        }
        std::int64_t* dst = next_polys.data() + static_cast<std::size_t>(it->second) * width;
        // poly * A^(±1) * d^loops, d = -A^2 - A^-2, in a scratch buffer.
        std::vector<std::int64_t> cur(polys.begin() + st * width, polys.begin() + (st + 1) * width);
        std::vector<std::int64_t> tmp(width);
        for (int l = 0; l < loops; ++l) {
          std::fill(tmp.begin(), tmp.end(), 0);
          for (int e = 0; e < width; ++e) {
            if (cur[e] == 0) continue;
            TANGLED_CHECK(e >= 2 && e + 2 < width, "bracket exponent window exceeded");
            tmp[e + 2] = AddChecked(tmp[e + 2], -cur[e]);
            tmp[e - 2] = AddChecked(tmp[e - 2], -cur[e]);
          }
          cur.swap(tmp);
        }
        const int shift = smoothing == 0 ? 1 : -1;
        for (int e = 0; e < width; ++e) {
          if (cur[e] == 0) continue;
          TANGLED_CHECK(e + shift >= 0 && e + shift < width, "bracket exponent window exceeded");
          dst[e + shift] = AddChecked(dst[e + shift], cur[e]);
        }
      }
    }
    boundary = std::move(new_boundary);
    position = std::move(new_position);
    keys = std::move(next_keys);
    polys = std::move(next_polys);
  }
  TANGLED_CHECK(keys.size() == 1 && boundary.empty(), "bracket contraction left open ends");
  // The loops counted include the last one; <D> counts loops - 1: divide by d.
  Laurent total(-span, std::vector<std::int64_t>(polys.begin(), polys.begin() + width));
  Laurent q;
  const bool ok = total.DivideExactly(Laurent(-2, {-1, 0, 0, 0, -1}), &q);
  TANGLED_CHECK(ok, "bracket not divisible by the loop value");
  return q;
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
      if (!a[r][p].IsZero() && (pivot < 0 || a[r][p].Coefficients().size() < a[pivot][p].Coefficients().size())) pivot = r;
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
