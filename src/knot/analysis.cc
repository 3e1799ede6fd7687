#include "tangled/knot/analysis.h"

#include <algorithm>
#include <deque>
#include <unordered_map>

#include "embedding.h"
#include "tangled/core/error.h"
#include "tangled/knot/invariants.h"
#include "tangled/knot/knot_table.h"
#include "tangled/knot/reidemeister.h"

namespace tangled::knot {

std::string ToString(Verdict v) {
  switch (v) {
    case Verdict::kYes:
      return "yes";
    case Verdict::kNo:
      return "no";
    case Verdict::kUndecided:
      return "undecided";
  }
  return "undecided";
}

namespace {

// A closed diagram is the unknot if, from some base point, every crossing is met first as
// over (descending) or first as under (ascending): it then lies on a monotone helix.
bool IsMonotone(const GaussCode& code, bool descending) {
  const int m = static_cast<int>(code.visits.size());
  if (m == 0) return true;
  const int n = code.NumCrossings();
  std::vector<int> over_pos(n), under_pos(n);
  for (int k = 0; k < m; ++k)
    (code.visits[k].over ? over_pos : under_pos)[code.visits[k].crossing] = k;
  // Base point r (just before visit r) works for crossing c iff r is in the cyclic range
  // (first-wrong, first-right]: (u, o] for descending.
  std::vector<int> diff(m + 1, 0);
  for (int c = 0; c < n; ++c) {
    const int from = ((descending ? under_pos[c] : over_pos[c]) + 1) % m;
    const int to = descending ? over_pos[c] : under_pos[c];  // inclusive
    if (from <= to) {
      diff[from]++;
      diff[to + 1]--;
    } else {
      diff[from]++;
      diff[m]--;
      diff[0]++;
      diff[to + 1]--;
    }
  }
  int run = 0;
  for (int r = 0; r < m; ++r) {
    run += diff[r];
    if (run == n) return true;
  }
  return false;
}

bool IsMonotone(const GaussCode& code) { return IsMonotone(code, true) || IsMonotone(code, false); }

}  // namespace

ClosedAnalysis AnalyzeClosedDiagram(const GaussCode& closed_code) {
  TANGLED_CHECK(closed_code.closed, "AnalyzeClosedDiagram needs a closed code");
  ClosedAnalysis a;
  a.crossings = closed_code.NumCrossings();
  // A light simplification first (RI/RII and a short RIII search), enough for the
  // crossing-number bound of the identification and for the invariants' speed.
  SimplifyOptions light;
  light.max_r3_states = 200;
  light.max_up_moves = 0;
  a.simplified = Simplify(closed_code, light);
  a.jones = JonesPolynomial(a.simplified);
  a.alexander = AlexanderPolynomial(a.simplified);
  const Laurent one(1);
  const bool trivial_invariants = a.jones == one && a.alexander == one;
  const bool monotone = IsMonotone(closed_code) || IsMonotone(a.simplified);
  if (trivial_invariants && a.simplified.NumCrossings() > 0 && !monotone) {
    // Possibly the unknot: try harder to prove it, with several seeded detours.
    for (std::uint64_t seed = 1; seed <= 3 && a.simplified.NumCrossings() > 0; ++seed) {
      SimplifyOptions heavy;
      heavy.seed = seed;
      GaussCode s = Simplify(a.simplified, heavy);
      if (s.NumCrossings() < a.simplified.NumCrossings()) a.simplified = std::move(s);
    }
  }
  a.simplified_crossings = a.simplified.NumCrossings();
  if (a.simplified_crossings == 0 || monotone) {
    a.is_unknot = Verdict::kYes;
  } else if (!trivial_invariants) {
    a.is_unknot = Verdict::kNo;
  } else {
    a.is_unknot = Verdict::kUndecided;
  }
  a.knot = a.is_unknot == Verdict::kYes
               ? "unknot"
               : KnotTable::Builtin().Identify(a.jones, a.alexander, a.simplified);
  return a;
}

namespace {

GaussCode Closure(const GaussCode& open, bool arc_over) {
  TANGLED_CHECK(!open.closed, "closures are of open codes");
  const int m = static_cast<int>(open.visits.size());
  GaussCode closed;
  closed.closed = true;
  if (m == 0) return closed;
  const internal::Embedding emb = internal::BuildEmbedding(open);
  const int face_a = emb.face_of[0], face_b = emb.face_of[2 * m];
  // Breadth-first through the faces from B's face to A's face.
  std::vector<int> via_edge(emb.num_faces, -1), parent(emb.num_faces, -1);
  std::vector<char> seen(emb.num_faces, 0);
  std::deque<int> queue{face_b};
  seen[face_b] = 1;
  while (!queue.empty() && !seen[face_a]) {
    const int f = queue.front();
    queue.pop_front();
    for (int d : emb.face_darts[f]) {
      const int e = d / 2;
      const int g = emb.face_of[d ^ 1];
      if (seen[g]) continue;
      seen[g] = 1;
      parent[g] = f;
      via_edge[g] = e;
      queue.push_back(g);
    }
  }
  TANGLED_CHECK(seen[face_a], "faces of a planar diagram are connected");
  std::vector<std::pair<int, int>> path;  // (edge crossed, face entered), from B to A
  for (int f = face_a; f != face_b; f = parent[f]) path.push_back({via_edge[f], f});
  std::reverse(path.begin(), path.end());
  const int n = open.NumCrossings();
  closed.signs = open.signs;
  std::vector<std::vector<Visit>> ins(m + 1);
  std::vector<Visit> arc;
  for (std::size_t i = 0; i < path.size(); ++i) {
    const auto [e, entered] = path[i];
    const int id = n + static_cast<int>(i);
    const bool to_left = emb.LeftFace(e) == entered;
    // Arc over, right -> left of the rope edge: negative (docs/KNOTS.md, "Closures").
    int sign = to_left ? -1 : 1;
    if (!arc_over) sign = -sign;
    closed.signs.push_back(sign);
    ins[e].push_back({id, !arc_over});
    arc.push_back({id, arc_over});
  }
  for (int k = 0; k <= m; ++k) {
    closed.visits.insert(closed.visits.end(), ins[k].begin(), ins[k].end());
    if (k < m) closed.visits.push_back(open.visits[k]);
  }
  closed.visits.insert(closed.visits.end(), arc.begin(), arc.end());
  return closed;
}

}  // namespace

GaussCode OverClosure(const GaussCode& open_code) { return Closure(open_code, true); }
GaussCode UnderClosure(const GaussCode& open_code) { return Closure(open_code, false); }

UntanglePlan OptimalUntanglingPlan(const GaussCode& open_code, const PlanOptions& options) {
  TANGLED_CHECK(!open_code.closed, "plans are for open ropes");
  if (options.max_states <= 0) {
    throw Error("PlanOptions::max_states = " + std::to_string(options.max_states) +
                "; must be > 0");
  }
  struct Node {
    GaussCode code;
    std::vector<int> label;  // original crossing label (1-based) of each crossing
    int parent;
    std::string step;
  };
  std::vector<Node> nodes;
  std::vector<int> label0(open_code.NumCrossings());
  {
    // Labels of the input: by first visit from A (Eq. 4).
    const GaussCode c = Canonical(open_code);
    std::vector<int> order(open_code.NumCrossings(), -1);
    int next = 1;
    for (const Visit& v : open_code.visits)
      if (order[v.crossing] < 0) order[v.crossing] = next++;
    label0 = order;
  }
  nodes.push_back({open_code, label0, -1, ""});
  std::unordered_map<std::string, int> seen;
  auto key_of = [](const GaussCode& c) { return ToString(c); };
  seen.emplace(key_of(open_code), 0);
  UntanglePlan plan;
  auto finish = [&](int idx) {
    std::vector<std::string> steps;
    for (int i = idx; nodes[i].parent >= 0; i = nodes[i].parent) steps.push_back(nodes[i].step);
    std::reverse(steps.begin(), steps.end());
    plan.moves = static_cast<int>(steps.size());
    plan.steps = std::move(steps);
  };
  if (OverUnderChanges(open_code) <= 1) {
    finish(0);
    return plan;
  }
  std::size_t head = 0;
  while (head < nodes.size()) {
    if (plan.states_expanded >= options.max_states) {
      plan.budget_exhausted = true;
      return plan;
    }
    ++plan.states_expanded;
    const int idx = static_cast<int>(head++);
    const GaussCode cur = nodes[idx].code;
    const std::vector<int> lab = nodes[idx].label;
    std::vector<std::pair<std::vector<int>, std::string>> moves;
    for (int c : FindReidemeisterI(cur))
      moves.push_back({{c}, "RI(" + std::to_string(lab[c]) + ")"});
    for (auto [x, y] : FindReidemeisterII(cur)) {
      const int lx = std::min(lab[x], lab[y]), ly = std::max(lab[x], lab[y]);
      moves.push_back({{x, y}, "RII(" + std::to_string(lx) + "," + std::to_string(ly) + ")"});
    }
    for (int end = 0; end < 2; ++end) {
      // Node deletion: pull the end out of its first under-crossing; the piece of rope
      // from the end to that crossing (over everything before it) leaves the diagram.
      const int k = NodeDeletionVisit(cur, end == 0);
      if (k < 0) continue;
      moves.push_back({NodeDeletionCrossings(cur, end == 0, k), std::string(end == 0 ? "delete@A(" : "delete@B(") +
                                 std::to_string(lab[cur.visits[k].crossing]) + ")"});
    }
    for (auto& [gone, step] : moves) {
      GaussCode next = RemoveCrossings(cur, gone);
      std::vector<int> next_label;
      for (int c = 0; c < cur.NumCrossings(); ++c)
        if (std::find(gone.begin(), gone.end(), c) == gone.end()) next_label.push_back(lab[c]);
      if (!seen.emplace(key_of(next), static_cast<int>(nodes.size())).second) continue;
      nodes.push_back({std::move(next), std::move(next_label), idx, step});
      if (OverUnderChanges(nodes.back().code) <= 1) {
        finish(static_cast<int>(nodes.size()) - 1);
        return plan;
      }
    }
  }
  return plan;  // unreachable in practice: node deletions alone always reach the goal
}

OpenRopeAnalysis AnalyzeOpenRope(const GaussCode& open_code, const GaussCode& closure_a,
                                 const GaussCode& closure_b, const PlanOptions& options) {
  OpenRopeAnalysis r;
  r.closure_a = AnalyzeClosedDiagram(closure_a);
  r.closure_b = AnalyzeClosedDiagram(closure_b);
  r.untangled_paper = OverUnderChanges(open_code) <= 1;
  if (r.closure_a.is_unknot == Verdict::kYes || r.closure_b.is_unknot == Verdict::kYes) {
    r.untangled_rigorous = Verdict::kYes;
  } else if (r.closure_a.is_unknot == Verdict::kNo && r.closure_b.is_unknot == Verdict::kNo) {
    r.untangled_rigorous = Verdict::kNo;
  } else {
    r.untangled_rigorous = Verdict::kUndecided;
  }
  r.plan = OptimalUntanglingPlan(open_code, options);
  return r;
}

OpenRopeAnalysis AnalyzeOpenRope(const GaussCode& open_code, const PlanOptions& options) {
  return AnalyzeOpenRope(open_code, OverClosure(open_code), UnderClosure(open_code), options);
}

}  // namespace tangled::knot
