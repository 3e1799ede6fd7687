#include "tangled/knot/reidemeister.h"

#include <algorithm>
#include <deque>
#include <optional>
#include <string>
#include <unordered_set>

#include "embedding.h"
#include "tangled/core/error.h"

namespace tangled::knot {

namespace {

int NumVisits(const GaussCode& c) { return static_cast<int>(c.visits.size()); }

// Edge k joins visit Prev(k) to visit k; for open codes edges 0 and 2n touch the ends.
bool EdgeBetweenCrossings(const GaussCode& c, int k) {
  return c.closed || (k >= 1 && k <= NumVisits(c) - 1);
}
int PrevVisit(const GaussCode& c, int k) { return (k - 1 + NumVisits(c)) % NumVisits(c); }

// Inserts `ins[k]` before visit k (k = 0..m-1) and, for open codes, `ins[m]` at the end.
GaussCode InsertOnEdges(const GaussCode& code, const std::vector<std::vector<Visit>>& ins,
                        const std::vector<int>& new_signs) {
  GaussCode out;
  out.closed = code.closed;
  out.signs = code.signs;
  out.signs.insert(out.signs.end(), new_signs.begin(), new_signs.end());
  const int m = NumVisits(code);
  for (int k = 0; k < m; ++k) {
    out.visits.insert(out.visits.end(), ins[k].begin(), ins[k].end());
    out.visits.push_back(code.visits[k]);
  }
  if (!code.closed) out.visits.insert(out.visits.end(), ins[m].begin(), ins[m].end());
  return out;
}

}  // namespace

std::vector<int> FindReidemeisterI(const GaussCode& code) {
  std::vector<int> out;
  const int m = NumVisits(code);
  for (int k = 0; k < internal::NumEdges(code); ++k) {
    if (m == 0 || !EdgeBetweenCrossings(code, k)) continue;
    const int a = code.visits[PrevVisit(code, k)].crossing, b = code.visits[k].crossing;
    if (a == b && std::find(out.begin(), out.end(), a) == out.end()) out.push_back(a);
  }
  return out;
}

std::vector<std::pair<int, int>> FindReidemeisterII(const GaussCode& code) {
  std::vector<std::pair<int, int>> out;
  if (code.NumCrossings() < 2) return out;
  const internal::Embedding emb = internal::BuildEmbedding(code);
  for (const auto& face : emb.face_darts) {
    if (face.size() != 2) continue;
    const int e1 = face[0] / 2, e2 = face[1] / 2;
    if (e1 == e2 || !EdgeBetweenCrossings(code, e1) || !EdgeBetweenCrossings(code, e2)) continue;
    const Visit &p = code.visits[PrevVisit(code, e1)], &q = code.visits[e1];
    if (p.crossing == q.crossing || p.over != q.over) continue;
    std::pair<int, int> pr{std::min(p.crossing, q.crossing), std::max(p.crossing, q.crossing)};
    if (std::find(out.begin(), out.end(), pr) == out.end()) out.push_back(pr);
  }
  return out;
}

std::vector<std::array<int, 3>> FindReidemeisterIII(const GaussCode& code) {
  std::vector<std::array<int, 3>> out;
  if (code.NumCrossings() < 3) return out;
  const internal::Embedding emb = internal::BuildEmbedding(code);
  for (const auto& face : emb.face_darts) {
    if (face.size() != 3) continue;
    std::array<int, 3> edges{face[0] / 2, face[1] / 2, face[2] / 2};
    bool ok = true, has_top = false;
    std::vector<int> crossings;
    for (int e : edges) {
      if (!EdgeBetweenCrossings(code, e)) ok = false;
      if (!ok) break;
      const Visit &p = code.visits[PrevVisit(code, e)], &q = code.visits[e];
      if (p.crossing == q.crossing) ok = false;
      if (p.over && q.over) has_top = true;
      crossings.push_back(p.crossing);
      crossings.push_back(q.crossing);
    }
    if (!ok || !has_top || edges[0] == edges[1] || edges[1] == edges[2] || edges[0] == edges[2])
      continue;
    std::sort(crossings.begin(), crossings.end());
    crossings.erase(std::unique(crossings.begin(), crossings.end()), crossings.end());
    if (crossings.size() != 3) continue;
    std::sort(edges.begin(), edges.end());
    out.push_back(edges);
  }
  return out;
}

int NodeDeletionVisit(const GaussCode& code, bool at_a, bool past_laid_end) {
  const int m = static_cast<int>(code.visits.size());
  // The i-th visit from end A or end B.
  const auto index = [m](int i, bool from_a) { return from_a ? i : m - 1 - i; };
  std::vector<bool> laid(code.NumCrossings(), false);  // the other end's leading over passages
  if (past_laid_end)
    for (int i = 0; i < m && code.visits[index(i, !at_a)].over; ++i) laid[code.visits[index(i, !at_a)].crossing] = true;
  int first_under = -1;
  for (int i = 0; i < m; ++i) {
    const int at = index(i, at_a);
    if (code.visits[at].over) continue;
    if (first_under < 0) first_under = at;
    if (!laid[code.visits[at].crossing]) return at;
  }
  return first_under;
}

std::vector<int> NodeDeletionCrossings(const GaussCode& code, bool at_a, int visit) {
  const int m = static_cast<int>(code.visits.size());
  std::vector<int> out;
  for (int i = at_a ? 0 : visit; i <= (at_a ? visit : m - 1); ++i) out.push_back(code.visits[i].crossing);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

GaussCode RemoveCrossings(const GaussCode& code, const std::vector<int>& crossings) {
  std::vector<int> relabel(code.NumCrossings(), 0);
  for (int c : crossings) relabel[c] = -1;
  GaussCode out;
  out.closed = code.closed;
  for (int c = 0; c < code.NumCrossings(); ++c) {
    if (relabel[c] < 0) continue;
    relabel[c] = static_cast<int>(out.signs.size());
    out.signs.push_back(code.signs[c]);
  }
  for (const Visit& v : code.visits)
    if (relabel[v.crossing] >= 0) out.visits.push_back({relabel[v.crossing], v.over});
  return out;
}

GaussCode ApplyReidemeisterIII(const GaussCode& code, const std::array<int, 3>& triangle_edges) {
  GaussCode out = code;
  for (int e : triangle_edges) std::swap(out.visits[PrevVisit(code, e)], out.visits[e]);
  return out;
}

GaussCode AddReidemeisterI(const GaussCode& code, int edge, bool over_first, int sign) {
  const int n = code.NumCrossings();
  if (code.closed && n == 0) {
    GaussCode out;
    out.closed = true;
    out.signs = {sign};
    out.visits = {{0, over_first}, {0, !over_first}};
    return out;
  }
  std::vector<std::vector<Visit>> ins(NumVisits(code) + 1);
  TANGLED_CHECK(edge >= 0 && edge < internal::NumEdges(code), "RI edge out of range");
  ins[edge] = {{n, over_first}, {n, !over_first}};
  return InsertOnEdges(code, ins, {sign});
}

GaussCode AddReidemeisterII(const GaussCode& code, int dart1, int dart2, bool first_over) {
  const int n = code.NumCrossings();
  const int e1 = dart1 / 2, e2 = dart2 / 2;
  TANGLED_CHECK(e1 != e2, "RII needs two different edges");
  const int s1 = dart1 % 2 == 0 ? 1 : -1, s2 = dart2 % 2 == 0 ? 1 : -1;
  // Along dart1 the finger meets x then y; along dart2 it meets y then x (docs/KNOTS.md).
  const int x = n, y = n + 1;
  const int sx = first_over ? s1 * s2 : -s1 * s2;
  std::vector<std::vector<Visit>> ins(NumVisits(code) + 1);
  std::vector<Visit> along1{{x, first_over}, {y, first_over}};
  std::vector<Visit> along2{{y, !first_over}, {x, !first_over}};
  if (s1 < 0) std::reverse(along1.begin(), along1.end());
  if (s2 < 0) std::reverse(along2.begin(), along2.end());
  ins[e1] = along1;
  ins[e2] = along2;
  return InsertOnEdges(code, ins, {sx, -sx});
}

GaussCode RandomReidemeisterMove(const GaussCode& code, std::mt19937_64& rng, double grow) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const int n = code.NumCrossings();
  for (int attempt = 0; attempt < 20; ++attempt) {
    const double r = u01(rng);
    if (r < grow) {
      // An addition: RI (1/3) or RII (2/3).
      if (n == 0 && code.closed) {
        return AddReidemeisterI(code, 0, u01(rng) < 0.5, u01(rng) < 0.5 ? 1 : -1);
      }
      if (u01(rng) < 1.0 / 3) {
        std::uniform_int_distribution<int> pick(0, internal::NumEdges(code) - 1);
        return AddReidemeisterI(code, pick(rng), u01(rng) < 0.5, u01(rng) < 0.5 ? 1 : -1);
      }
      const internal::Embedding emb = internal::BuildEmbedding(code);
      std::uniform_int_distribution<int> pick_face(0, emb.num_faces - 1);
      const auto& face = emb.face_darts[pick_face(rng)];
      if (face.size() < 2) continue;
      std::uniform_int_distribution<int> pick(0, static_cast<int>(face.size()) - 1);
      const int d1 = face[pick(rng)], d2 = face[pick(rng)];
      if (d1 / 2 == d2 / 2) continue;
      return AddReidemeisterII(code, d1, d2, u01(rng) < 0.5);
    }
    // RIII preferred; removals otherwise.
    if (u01(rng) < 0.7) {
      const auto r3 = FindReidemeisterIII(code);
      if (!r3.empty()) {
        std::uniform_int_distribution<int> pick(0, static_cast<int>(r3.size()) - 1);
        return ApplyReidemeisterIII(code, r3[pick(rng)]);
      }
    } else {
      const auto r2 = FindReidemeisterII(code);
      if (!r2.empty()) {
        std::uniform_int_distribution<int> pick(0, static_cast<int>(r2.size()) - 1);
        const auto pr = r2[pick(rng)];
        return RemoveCrossings(code, {pr.first, pr.second});
      }
      const auto r1 = FindReidemeisterI(code);
      if (!r1.empty()) {
        std::uniform_int_distribution<int> pick(0, static_cast<int>(r1.size()) - 1);
        return RemoveCrossings(code, {r1[pick(rng)]});
      }
    }
  }
  return code;
}

GaussCode Scramble(const GaussCode& code, int min_crossings, int min_moves, std::mt19937_64& rng) {
  // Grow with RI/RII additions, then mix: RIII moves hide the additions, with an RII
  // addition now and then (never removals, which would only undo the scramble).
  GaussCode cur = code;
  int moves = 0;
  while (cur.NumCrossings() < min_crossings && moves < 100000) {
    cur = RandomReidemeisterMove(cur, rng, 1.0);
    ++moves;
  }
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int mix = 0; mix < min_moves; ++mix) {
    const auto r3 = FindReidemeisterIII(cur);
    if (!r3.empty() && u01(rng) < 0.85) {
      std::uniform_int_distribution<int> pick(0, static_cast<int>(r3.size()) - 1);
      cur = ApplyReidemeisterIII(cur, r3[pick(rng)]);
    } else {
      cur = RandomReidemeisterMove(cur, rng, 1.0);
    }
  }
  return cur;
}

namespace {

std::string EncodeCanonical(const GaussCode& c) {
  std::string s;
  s.reserve(c.visits.size() + c.signs.size());
  for (const Visit& v : c.visits) s += static_cast<char>(v.crossing * 2 + (v.over ? 1 : 0));
  s += '|';
  for (int sign : c.signs) s += sign > 0 ? '+' : '-';
  return s;
}

// The least canonical code over all starting visits of a closed code.
std::string ClosedKey(const GaussCode& code) {
  if (!code.closed) return EncodeCanonical(Canonical(code));
  const int m = NumVisits(code);
  std::string best;
  GaussCode rot = code;
  for (int r = 0; r < std::max(m, 1); ++r) {
    for (int k = 0; k < m; ++k) rot.visits[k] = code.visits[(k + r) % m];
    std::string key = EncodeCanonical(Canonical(rot));
    if (r == 0 || key < best) best = std::move(key);
  }
  return best;
}

bool HasRemoval(const GaussCode& c) {
  return !FindReidemeisterI(c).empty() || !FindReidemeisterII(c).empty();
}

// Breadth-first over RIII moves from `code` to a diagram with an RI or RII removal.
std::optional<GaussCode> SearchRIII(const GaussCode& code, int max_states, long* total) {
  std::unordered_set<std::string> seen{ClosedKey(code)};
  std::deque<GaussCode> queue{code};
  int expanded = 0;
  while (!queue.empty() && expanded < max_states) {
    GaussCode cur = std::move(queue.front());
    queue.pop_front();
    ++expanded;
    ++*total;
    for (const auto& tri : FindReidemeisterIII(cur)) {
      GaussCode next = ApplyReidemeisterIII(cur, tri);
      if (!seen.insert(ClosedKey(next)).second) continue;
      if (HasRemoval(next)) return next;
      queue.push_back(std::move(next));
    }
  }
  return std::nullopt;
}

GaussCode ReduceLocal(GaussCode cur, int max_r3_states, long* total) {
  while (true) {
    if (const auto r1 = FindReidemeisterI(cur); !r1.empty()) {
      cur = RemoveCrossings(cur, {r1[0]});
      continue;
    }
    if (const auto r2 = FindReidemeisterII(cur); !r2.empty()) {
      cur = RemoveCrossings(cur, {r2[0].first, r2[0].second});
      continue;
    }
    if (max_r3_states > 0 && cur.NumCrossings() >= 3) {
      if (auto next = SearchRIII(cur, max_r3_states, total)) {
        cur = std::move(*next);
        continue;
      }
    }
    return cur;
  }
}

}  // namespace

GaussCode Simplify(const GaussCode& closed_code, const SimplifyOptions& options) {
  TANGLED_CHECK(closed_code.closed, "Simplify takes closed codes");
  long total = 0;  // diagrams expanded by all RIII searches together
  GaussCode cur = ReduceLocal(closed_code, options.max_r3_states, &total);
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int budget = options.max_up_moves;
  while (budget > 0 && cur.NumCrossings() > 0 && total < options.max_total_states) {
    // A detour: one RII addition between two edges of a face, then reduce again.
    --budget;
    const internal::Embedding emb = internal::BuildEmbedding(cur);
    std::uniform_int_distribution<int> pick_face(0, emb.num_faces - 1);
    const auto& face = emb.face_darts[pick_face(rng)];
    if (face.size() < 2) continue;
    std::uniform_int_distribution<int> pick(0, static_cast<int>(face.size()) - 1);
    const int d1 = face[pick(rng)], d2 = face[pick(rng)];
    if (d1 / 2 == d2 / 2) continue;
    GaussCode trial = AddReidemeisterII(cur, d1, d2, u01(rng) < 0.5);
    // The new bigon is removable at once; reduce with RIII first so it is not undone.
    bool improved = false;
    for (const auto& tri : FindReidemeisterIII(trial)) {
      GaussCode moved =
          ReduceLocal(ApplyReidemeisterIII(trial, tri), options.max_r3_states / 4, &total);
      if (moved.NumCrossings() < cur.NumCrossings()) {
        cur = std::move(moved);
        improved = true;
        break;
      }
    }
    if (improved) budget = options.max_up_moves;
  }
  return cur;
}

GaussCode ConnectedSum(const GaussCode& a, const GaussCode& b) {
  TANGLED_CHECK(a.closed && b.closed, "connected sums of closed codes");
  GaussCode out = a;
  const int n = a.NumCrossings();
  for (const Visit& v : b.visits) out.visits.push_back({v.crossing + n, v.over});
  out.signs.insert(out.signs.end(), b.signs.begin(), b.signs.end());
  return out;
}

}  // namespace tangled::knot
