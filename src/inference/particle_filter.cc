#include "tangled/inference/particle_filter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <sstream>
#include <unordered_set>

#include "tangled/core/error.h"

namespace tangled::inference {

void Validate(const ParticleFilterOptions& o) {
  auto fail = [](const std::string& field, double value, const char* rule) {
    throw Error("ParticleFilterOptions::" + field + " = " + std::to_string(value) + "; must be " + rule);
  };
  if (o.particles < 1) fail("particles", o.particles, ">= 1");
  if (o.max_iterations < 0) fail("max_iterations", o.max_iterations, ">= 0");
  if (!(o.max_time_ms >= 0)) fail("max_time_ms", o.max_time_ms, ">= 0");
  if (o.patience < 1) fail("patience", o.patience, ">= 1");
  if (!(o.tolerance >= 0)) fail("tolerance", o.tolerance, ">= 0");
  if (o.tries_per_move < 1) fail("tries_per_move", o.tries_per_move, ">= 1");
  if (!(o.greedy_max_gap_diameters > 0)) fail("greedy_max_gap_diameters", o.greedy_max_gap_diameters, "> 0");
  if (!(o.junction_radius_diameters > 0)) fail("junction_radius_diameters", o.junction_radius_diameters, "> 0");
  if (o.max_polish_steps < 0) fail("max_polish_steps", o.max_polish_steps, ">= 0");
}

std::string ToString(StopReason reason) {
  switch (reason) {
    case StopReason::kNotRun: return "not run";
    case StopReason::kConverged: return "converged";
    case StopReason::kMaxIterations: return "max iterations";
    case StopReason::kTimeBudget: return "time budget";
    case StopReason::kNothingToOrder: return "nothing to order";
  }
  return "unknown";
}

std::string ParticleFilterSummary::Describe() const {
  std::ostringstream out;
  out << "stopped: " << ToString(stop_reason) << " after " << iterations << " iterations (" << time_ms
      << " ms); score " << initial_score << " -> " << final_score;
  if (polish_steps > 0) out << " (" << polish_steps << " polish steps)";
  return out.str();
}

namespace {

using Piece = Scorer::Piece;

// Ends j of a reversed run base[i, j) worth trying: those that bring a neighbour next to
// base[i - 1] (base[j - 1] is one) or next to the flipped base[i] (base[j] is one), and
// the end of the ordering; sorted, without repeats. `pos` is each segment's position.
void ReversalEnds(const Scorer& scorer, const Ordering& base, const std::vector<int>& pos, int i,
                  std::vector<int>* ends) {
  const int n = static_cast<int>(base.size());
  ends->assign(1, n);
  if (i > 0)
    for (int nb : scorer.Neighbours(base[i - 1].segment))
      if (pos[nb] >= i) ends->push_back(pos[nb] + 1);
  for (int nb : scorer.Neighbours(base[i].segment))
    if (pos[nb] > i) ends->push_back(pos[nb]);
  std::sort(ends->begin(), ends->end());
  ends->erase(std::unique(ends->begin(), ends->end()), ends->end());
}

// Appends a run to `pieces` unless it is empty.
void AddRun(std::vector<Piece>* pieces, int begin, int end, bool reversed = false) {
  if (end > begin) pieces->push_back(Piece::Run(begin, end, reversed));
}

struct Best {
  double score = -std::numeric_limits<double>::infinity();
  std::vector<Piece> pieces;
  FeatureSums sums;
  bool found = false;
};

// `phi4` holds the turns of `base` (Scorer::Phi4Cache), computed once per move.
void Consider(const Scorer& scorer, const Ordering& base, const FeatureSums& sums, const std::vector<double>& phi4,
              const std::vector<Piece>& pieces, Best* best) {
  const FeatureSums after = scorer.SumsAfter(base, sums, pieces, &phi4);
  const double score = scorer.Score(after);
  if (score > best->score) {
    best->score = score;
    best->pieces = pieces;
    best->sums = after;
    best->found = true;
  }
}

bool Finish(const Scorer&, const Ordering& base, const Best& best, Candidate* out) {
  if (!best.found) return false;
  out->ordering = Scorer::Assemble(base, best.pieces);
  out->sums = best.sums;
  out->score = best.score;
  return true;
}

int UniformInt(std::mt19937& rng, int lo, int hi) {  // inclusive
  return std::uniform_int_distribution<int>(lo, hi)(rng);
}

// Block lengths: mostly short runs (a crossing's worth), sometimes long ones.
int BlockLength(std::mt19937& rng, int max_len) {
  if (max_len <= 1) return 1;
  if (rng() % 2) return UniformInt(rng, 1, std::min(max_len, 6));
  return UniformInt(rng, 1, max_len);
}

// Gap (3D, in meters) of each link base[k] -> base[k + 1].
void LinkGaps(const Scorer& scorer, const Ordering& base, std::vector<double>* gaps) {
  gaps->resize(base.empty() ? 0 : base.size() - 1);
  for (std::size_t k = 0; k + 1 < base.size(); ++k)
    (*gaps)[k] = (scorer.Entry(base[k + 1]) - scorer.Exit(base[k])).norm();
}

// Indices 0..n-1 with the `count` largest `badness`, largest first.
std::vector<int> Worst(const std::vector<double>& badness, int count) {
  std::vector<int> idx(badness.size());
  for (std::size_t k = 0; k < idx.size(); ++k) idx[k] = static_cast<int>(k);
  const std::size_t m = std::min<std::size_t>(static_cast<std::size_t>(count), idx.size());
  std::partial_sort(idx.begin(), idx.begin() + static_cast<std::ptrdiff_t>(m), idx.end(),
                    [&](int a, int b) { return badness[a] > badness[b] || (badness[a] == badness[b] && a < b); });
  idx.resize(m);
  return idx;
}

// m1 and m4 score only this many candidates exactly: those whose removal (of a segment,
// or of a link by rotation) drops the most gap and turn, a local estimate of the gain.
// The exact score of the rest is within the estimate's error of these, and scoring all
// n of them dominated the filter's time.
constexpr int kLocalCandidates = 16;

// Position of each segment in `o`, -1 when excluded.
std::vector<int> Positions(const Ordering& o, int num_segments) {
  std::vector<int> pos(num_segments, -1);
  for (int k = 0; k < static_cast<int>(o.size()); ++k) pos[o[k].segment] = k;
  return pos;
}

// What every move of one particle needs: the turns of the ordering and the position of
// each segment in it, computed once per particle and iteration rather than once per move.
struct Prepared {
  std::vector<double> phi4;  // Scorer::Phi4Cache
  std::vector<int> pos;      // Positions
  Prepared(const Scorer& scorer, const Ordering& o)
      : phi4(scorer.Phi4Cache(o)), pos(Positions(o, scorer.num_segments())) {}
};

bool RemoveWorst(const Scorer& scorer, const Ordering& base, const FeatureSums& sums,
                 const Prepared& prep, Candidate* out) {
  const int n = static_cast<int>(base.size());
  if (n < 2) return false;
  Best best;
  const std::vector<double>& phi4 = prep.phi4;
  std::vector<double> gaps, badness(n);
  LinkGaps(scorer, base, &gaps);
  // What leaving a segment out saves: its two links and its turn, less the link that
  // replaces them (between its neighbours).
  for (int k = 0; k < n; ++k) {
    double b = (1 - phi4[k]) * scorer.diameter_m();
    if (k > 0) b += gaps[k - 1];
    if (k + 1 < n) b += gaps[k];
    if (k > 0 && k + 1 < n) b -= (scorer.Entry(base[k + 1]) - scorer.Exit(base[k - 1])).norm();
    badness[k] = b;
  }
  std::vector<Piece> pieces;
  for (int k : Worst(badness, kLocalCandidates)) {
    pieces.clear();
    AddRun(&pieces, 0, k);
    AddRun(&pieces, k + 1, n);
    Consider(scorer, base, sums, phi4, pieces, &best);
  }
  return Finish(scorer, base, best, out);
}

// Places worth inserting `segment` at in an ordering of size n (place q = before item q):
// beside each of its included neighbours, and at both ends. `pos` maps segments to their
// places; `shift` maps a place to the coordinates of the ordering inserted into.
template <class Shift>
void PlacesNear(const Scorer& scorer, int segment, const std::vector<int>& pos, int n, Shift shift,
                std::vector<int>* places) {
  places->clear();
  places->push_back(0);
  places->push_back(n);
  for (int nb : scorer.Neighbours(segment)) {
    const int p = pos[nb] >= 0 ? shift(pos[nb]) : -1;
    if (p < 0) continue;
    places->push_back(p);
    places->push_back(p + 1);
  }
  std::sort(places->begin(), places->end());
  places->erase(std::unique(places->begin(), places->end()), places->end());
}

bool AddExcluded(const Scorer& scorer, const Ordering& base, const FeatureSums& sums,
                 const Prepared& prep, int tries, std::mt19937& rng, Candidate* out) {
  const int n = static_cast<int>(base.size());
  const std::vector<int>& pos = prep.pos;
  std::vector<int> excluded;
  for (int i = 0; i < scorer.num_segments(); ++i)
    if (pos[i] < 0) excluded.push_back(i);
  if (excluded.empty()) return false;
  const std::vector<double>& phi4 = prep.phi4;
  std::vector<int> places;
  double best_score = -std::numeric_limits<double>::infinity();
  FeatureSums best_sums;
  int best_place = -1;
  OrderedSegment best_segment;
  for (int t = 0; t < tries; ++t) {
    const int e = excluded[UniformInt(rng, 0, static_cast<int>(excluded.size()) - 1)];
    PlacesNear(scorer, e, pos, n, [](int p) { return p; }, &places);
    for (int q : places)
      for (int rev = 0; rev < 2; ++rev) {
        const OrderedSegment segment{e, rev == 1};
        const FeatureSums after = scorer.SumsAfterInsert(base, sums, phi4, q, segment);
        const double score = scorer.Score(after);
        if (score > best_score) {
          best_score = score;
          best_sums = after;
          best_place = q;
          best_segment = segment;
        }
      }
  }
  if (best_place < 0) return false;
  out->ordering.reserve(base.size() + 1);
  out->ordering.assign(base.begin(), base.begin() + best_place);
  out->ordering.push_back(best_segment);
  out->ordering.insert(out->ordering.end(), base.begin() + best_place, base.end());
  out->sums = best_sums;
  out->score = best_score;
  return true;
}

bool Rotate(const Scorer& scorer, const Ordering& base, const FeatureSums& sums, const Prepared& prep, Candidate* out) {
  const int n = static_cast<int>(base.size());
  if (n < 3) return false;
  Best best;
  const std::vector<double>& phi4 = prep.phi4;
  // Rotating to start at k cuts the link k-1 -> k and closes the cycle with the link from
  // the last segment to the first: worth it only where a long link is cut.
  std::vector<double> gaps;
  LinkGaps(scorer, base, &gaps);
  for (int link : Worst(gaps, kLocalCandidates)) {
    const int k = link + 1;
    Consider(scorer, base, sums, phi4, {Piece::Run(k, n), Piece::Run(0, k)}, &best);
  }
  return Finish(scorer, base, best, out);
}

bool RelocateBlock(const Scorer& scorer, const Ordering& base, const FeatureSums& sums,
                   const Prepared& prep, int tries, std::mt19937& rng, Candidate* out) {
  const int n = static_cast<int>(base.size());
  if (n < 3) return false;
  const std::vector<int>& pos = prep.pos;
  const std::vector<double>& phi4 = prep.phi4;
  std::vector<int> places, more;
  Ordering rest;
  std::vector<double> rest_phi4;
  double best_score = -std::numeric_limits<double>::infinity();
  FeatureSums best_sums;
  int best_i = -1, best_len = 0, best_q = 0;
  bool best_rev = false;
  for (int t = 0; t < tries; ++t) {
    const int len = BlockLength(rng, n - 1);
    const int i = UniformInt(rng, 0, n - len);
    // The rest of the ordering (block removed), its turns (changed only beside the cut)
    // and sums; each candidate puts the block back into it at one place.
    rest.assign(base.begin(), base.begin() + i);
    rest.insert(rest.end(), base.begin() + i + len, base.end());
    rest_phi4.assign(phi4.begin(), phi4.begin() + i);
    rest_phi4.insert(rest_phi4.end(), phi4.begin() + i + len, phi4.end());
    for (int k = std::max(0, i - 1); k <= std::min(n - len - 1, i); ++k) rest_phi4[k] = scorer.Phi4At(rest, k);
    const FeatureSums rest_sums = scorer.SumsAfter(base, sums, {Piece::Run(0, i), Piece::Run(i + len, n)}, &phi4);
    // Places in the rest beside the neighbours of the block's two end segments.
    auto shift = [&](int p) { return p < i ? p : (p >= i + len ? p - len : -1); };
    PlacesNear(scorer, base[i].segment, pos, n - len, shift, &places);
    PlacesNear(scorer, base[i + len - 1].segment, pos, n - len, shift, &more);
    places.insert(places.end(), more.begin(), more.end());
    std::sort(places.begin(), places.end());
    places.erase(std::unique(places.begin(), places.end()), places.end());
    const Scorer::Run runs[2] = {scorer.MakeRun(base, phi4, i, i + len, false),
                                 scorer.MakeRun(base, phi4, i, i + len, true)};
    for (int q : places)
      for (int rev = 0; rev < 2; ++rev) {
        if (q == i && !rev) continue;  // the ordering itself
        const FeatureSums after = scorer.SumsAfterInsertRun(rest, rest_sums, rest_phi4, q, runs[rev]);
        const double score = scorer.Score(after);
        if (score > best_score) {
          best_score = score;
          best_sums = after;
          best_i = i;
          best_len = len;
          best_q = q;
          best_rev = rev == 1;
        }
      }
  }
  if (best_i < 0) return false;
  std::vector<Piece> pieces;
  const Piece block = Piece::Run(best_i, best_i + best_len, best_rev);
  if (best_q <= best_i) {
    AddRun(&pieces, 0, best_q);
    pieces.push_back(block);
    AddRun(&pieces, best_q, best_i);
    AddRun(&pieces, best_i + best_len, n);
  } else {
    AddRun(&pieces, 0, best_i);
    AddRun(&pieces, best_i + best_len, best_q + best_len);
    pieces.push_back(block);
    AddRun(&pieces, best_q + best_len, n);
  }
  out->ordering = Scorer::Assemble(base, pieces);
  out->sums = best_sums;
  out->score = best_score;
  return true;
}

bool SwapBlocks(const Scorer& scorer, const Ordering& base, const FeatureSums& sums,
                const Prepared& prep, int tries, std::mt19937& rng, Candidate* out) {
  const int n = static_cast<int>(base.size());
  if (n < 2) return false;
  Best best;
  const std::vector<double>& phi4 = prep.phi4;
  std::vector<Piece> pieces;
  for (int t = 0; t < 4 * tries; ++t) {
    const int l1 = BlockLength(rng, n / 2), l2 = BlockLength(rng, n / 2);
    if (l1 + l2 > n) continue;
    const int i = UniformInt(rng, 0, n - l1 - l2);
    const int j = UniformInt(rng, i + l1, n - l2);
    pieces.clear();
    AddRun(&pieces, 0, i);
    AddRun(&pieces, j, j + l2);
    AddRun(&pieces, i + l1, j);
    AddRun(&pieces, i, i + l1);
    AddRun(&pieces, j + l2, n);
    Consider(scorer, base, sums, phi4, pieces, &best);
  }
  return Finish(scorer, base, best, out);
}

bool ReverseBlock(const Scorer& scorer, const Ordering& base, const FeatureSums& sums,
                  const Prepared& prep, int tries, std::mt19937& rng, Candidate* out) {
  const int n = static_cast<int>(base.size());
  if (n < 1) return false;
  const std::vector<int>& pos = prep.pos;
  Best best;
  const std::vector<double>& phi4 = prep.phi4;
  std::vector<Piece> pieces;
  std::vector<int> ends;
  for (int t = 0; t < tries; ++t) {
    const int i = UniformInt(rng, 0, n - 1);
    ReversalEnds(scorer, base, pos, i, &ends);
    for (int j : ends) {
      pieces.clear();
      AddRun(&pieces, 0, i);
      AddRun(&pieces, i, j, true);
      AddRun(&pieces, j, n);
      Consider(scorer, base, sums, phi4, pieces, &best);
    }
  }
  return Finish(scorer, base, best, out);
}

// m8 re-inserts at most this many segments: the tail holding the second end of the rope.
constexpr int kMaxTail = 24;

// The cut of m8: a random place among the last kMaxTail of an ordering of n >= 2 items.
int TailCut(std::mt19937& rng, int n) { return UniformInt(rng, std::max(1, n - kMaxTail), n - 1); }

// m8 with a given cut (1 <= cut < size): deterministic.
bool RelocateTailAt(const Scorer& scorer, const Ordering& base, const FeatureSums& sums, int cut, Candidate* out) {
  const int n = static_cast<int>(base.size());
  Ordering current(base.begin(), base.begin() + cut);
  FeatureSums current_sums = scorer.SumsAfter(base, sums, {Piece::Run(0, cut)});
  std::vector<int> places;
  // Positions and turns of `current`, updated after each insertion: one changes the turns
  // of the inserted segment and its two neighbours only.
  std::vector<int> pos = Positions(current, scorer.num_segments());
  std::vector<double> phi4 = scorer.Phi4Cache(current);
  for (int k = cut; k < n; ++k) {
    const int m = static_cast<int>(current.size());
    PlacesNear(scorer, base[k].segment, pos, m, [](int p) { return p; }, &places);
    double best_score = -std::numeric_limits<double>::infinity();
    FeatureSums best_sums;
    int best_q = -1;
    bool best_rev = false;
    for (int q : places)
      for (int rev = 0; rev < 2; ++rev) {
        const bool reversed = rev ? !base[k].reversed : base[k].reversed;
        const FeatureSums after =
            scorer.SumsAfterInsert(current, current_sums, phi4, q, OrderedSegment{base[k].segment, reversed});
        const double score = scorer.Score(after);
        if (score > best_score) {
          best_score = score;
          best_sums = after;
          best_q = q;
          best_rev = reversed;
        }
      }
    if (best_q < 0) return false;  // no finite score (non-finite weights): no move
    current.insert(current.begin() + best_q, OrderedSegment{base[k].segment, best_rev});
    current_sums = best_sums;
    for (int i = best_q; i <= m; ++i) pos[current[i].segment] = i;
    phi4.insert(phi4.begin() + best_q, 0.0);
    for (int i = std::max(0, best_q - 1); i <= std::min(m, best_q + 1); ++i) phi4[i] = scorer.Phi4At(current, i);
  }
  out->ordering = std::move(current);
  out->sums = current_sums;
  out->score = scorer.Score(current_sums);
  return true;
}

bool RelocateTail(const Scorer& scorer, const Ordering& base, const FeatureSums& sums, std::mt19937& rng,
                  Candidate* out) {
  const int n = static_cast<int>(base.size());
  if (n < 2) return false;
  return RelocateTailAt(scorer, base, sums, TailCut(rng, n), out);
}

// One step of the final local search: the best reversal of a run base[i, j) over every
// start i and every end j that brings a neighbour next to either end of the run (as m7,
// but all starts rather than a few random ones). A reversal reconnects two links: at a
// crossing where the ordering comes in on one strand and leaves on the other, it is the
// change that makes it pass through (both wrong links are replaced at once, which no
// one-segment move can do without first losing score).
bool BestReversal(const Scorer& scorer, const Ordering& base, const FeatureSums& sums, const Prepared& prep,
                  Candidate* out) {
  const int n = static_cast<int>(base.size());
  if (n < 2) return false;
  const std::vector<int>& pos = prep.pos;
  Best best;
  best.score = scorer.Score(sums);
  const double base_score = best.score;
  std::vector<Piece> pieces;
  std::vector<int> ends;
  for (int i = 0; i < n; ++i) {
    ReversalEnds(scorer, base, pos, i, &ends);
    for (int j : ends) {
      if (j - i < 1 || (i == 0 && j == n)) continue;
      pieces.clear();
      AddRun(&pieces, 0, i);
      AddRun(&pieces, i, j, true);
      AddRun(&pieces, j, n);
      Consider(scorer, base, sums, prep.phi4, pieces, &best);
    }
  }
  if (!(best.score > base_score + 1e-12)) return false;
  return Finish(scorer, base, best, out);
}

// The double bridges of the polish scored exactly per step: those whose links gain most.
constexpr std::size_t kBridgeCandidates = 64;

// Links of the ordering that meet at one place, as the two strands of a crossing do: x < y
// with y >= x + 2 such that the exit of base[x] lies near the entry of base[y + 1] and
// the exit of base[y] near the entry of base[x + 1] (both within `radius_m`): the
// links x and y could swap their ends.
std::vector<std::pair<int, int>> Junctions(const Scorer& scorer, const Ordering& base, double radius_m) {
  const int n = static_cast<int>(base.size());
  std::vector<std::pair<int, int>> out;
  const double r2 = radius_m * radius_m;
  for (int x = 0; x + 1 < n; ++x) {
    const Vec3& exit_x = scorer.Exit(base[x]);
    const Vec3& entry_x1 = scorer.Entry(base[x + 1]);
    for (int y = x + 2; y + 1 < n; ++y)
      if ((scorer.Entry(base[y + 1]) - exit_x).squaredNorm() < r2 &&
          (scorer.Exit(base[y]) - entry_x1).squaredNorm() < r2)
        out.emplace_back(x, y);
  }
  return out;
}

// The best double bridge: for two junctions x1 < x2 < y1 < y2 (Junctions), the links
// x1 and y1 swap their ends and so do x2 and y2, which moves the run between the
// links x1 and x2 to after the run that ends at link y1 (both kept in their direction).
// At a pair of crossings where the ordering comes in on one strand and leaves on the
// other at both, this is the change that makes it pass through both: swapping the ends
// at one crossing alone would close a loop.
bool BestDoubleBridge(const Scorer& scorer, const Ordering& base, const FeatureSums& sums, const Prepared& prep,
                      double radius_m, Candidate* out) {
  const int n = static_cast<int>(base.size());
  if (n < 5) return false;
  const auto junctions = Junctions(scorer, base, radius_m);
  // The links' part of the score (gap, its square, the height step), by which swapping
  // the ends at a junction changes the four links' terms; a double bridge changes the
  // links of its two junctions and no other, so the sum of the two changes is exactly its
  // change of those terms (the turns beside them change too). Only the pairs with the
  // best sums are scored exactly (as m1 and m4 do): there can be hundreds of thousands
  // of pairs where strands run side by side.
  const auto& w = scorer.model().w;
  const double inv_d = 1.0 / scorer.diameter_m();
  auto link_terms = [&](const OrderedSegment& from, const OrderedSegment& to) {
    const Vec3 link = (scorer.Entry(to) - scorer.Exit(from)) * inv_d;
    const double gap = link.norm();
    return w[1] * gap + w[2] * gap * gap + w[8] * link.z() * link.z();
  };
  std::vector<double> gain(junctions.size());
  for (std::size_t k = 0; k < junctions.size(); ++k) {
    const auto [x, y] = junctions[k];
    gain[k] = link_terms(base[x], base[y + 1]) + link_terms(base[y], base[x + 1]) - link_terms(base[x], base[x + 1]) -
              link_terms(base[y], base[y + 1]);
  }
  struct Pair {
    double gain;
    int a, b;
  };
  std::vector<Pair> pairs;
  for (std::size_t a = 0; a < junctions.size(); ++a)
    for (std::size_t b = 0; b < junctions.size(); ++b) {
      const auto [x1, y1] = junctions[a];
      const auto [x2, y2] = junctions[b];
      if (x1 < x2 && x2 < y1 && y1 < y2)
        pairs.push_back({gain[a] + gain[b], static_cast<int>(a), static_cast<int>(b)});
    }
  const std::size_t keep = std::min<std::size_t>(pairs.size(), kBridgeCandidates);
  std::partial_sort(pairs.begin(), pairs.begin() + static_cast<std::ptrdiff_t>(keep), pairs.end(),
                    [](const Pair& p, const Pair& q) { return p.gain > q.gain; });
  Best best;
  best.score = scorer.Score(sums);
  const double base_score = best.score;
  std::vector<Piece> pieces;
  for (std::size_t k = 0; k < keep; ++k) {
    const auto [x1, y1] = junctions[pairs[k].a];
    const auto [x2, y2] = junctions[pairs[k].b];
    pieces.clear();
    AddRun(&pieces, 0, x1 + 1);
    AddRun(&pieces, y1 + 1, y2 + 1);
    AddRun(&pieces, x2 + 1, y1 + 1);
    AddRun(&pieces, x1 + 1, x2 + 1);
    AddRun(&pieces, y2 + 1, n);
    Consider(scorer, base, sums, prep.phi4, pieces, &best);
  }
  if (!(best.score > base_score + 1e-12)) return false;
  return Finish(scorer, base, best, out);
}

// The free segment (and direction) among `from`'s neighbours whose entry is nearest to the
// exit of `from`, closer than max_gap_m: stored in *next; false when there is none.
bool NearestFreeAfter(const Scorer& scorer, const std::vector<char>& free, const OrderedSegment& from,
                      double max_gap_m, OrderedSegment* next) {
  double best = max_gap_m;
  bool found = false;
  for (int j : scorer.Neighbours(from.segment)) {
    if (!free[j]) continue;
    for (int rev = 0; rev < 2; ++rev) {
      const OrderedSegment t{j, rev == 1};
      const double gap = (scorer.Entry(t) - scorer.Exit(from)).norm();
      if (gap < best) {
        best = gap;
        *next = t;
        found = true;
      }
    }
  }
  return found;
}

// Chains of the excluded segments: each excluded segment once, linked end to end to the
// nearest excluded segment end within `max_gap_m` (exit to entry, 3D), grown from the
// lowest-numbered free segment in both directions.
std::vector<Ordering> ExcludedChains(const Scorer& scorer, const std::vector<int>& pos, double max_gap_m) {
  const int n = scorer.num_segments();
  std::vector<char> free(n, 0);
  for (int i = 0; i < n; ++i) free[i] = pos[i] < 0;
  std::vector<Ordering> chains;
  auto next_after = [&](const OrderedSegment& from, OrderedSegment* next) {
    return NearestFreeAfter(scorer, free, from, max_gap_m, next);
  };
  for (int start = 0; start < n; ++start) {
    if (!free[start]) continue;
    std::deque<OrderedSegment> chain{{start, false}};
    free[start] = 0;
    OrderedSegment next;
    while (next_after(chain.back(), &next)) {
      free[next.segment] = 0;
      chain.push_back(next);
    }
    while (next_after({chain.front().segment, !chain.front().reversed}, &next)) {
      free[next.segment] = 0;
      chain.push_front({next.segment, !next.reversed});
    }
    chains.emplace_back(chain.begin(), chain.end());
  }
  return chains;
}

// The best insertion of a whole chain of excluded segments (ExcludedChains), either way
// round, at a place beside the neighbours of the chain's two end segments. A stretch of
// rope the ordering left out (a loop between two crossings) comes back only as a whole:
// each of its segments alone (m2) costs a detour out and back that its inclusion does
// not pay for.
bool BestChainInsertion(const Scorer& scorer, const Ordering& base, const FeatureSums& sums, const Prepared& prep,
                        double max_gap_m, Candidate* out) {
  const int n = static_cast<int>(base.size());
  Best best;
  best.score = scorer.Score(sums);
  const double base_score = best.score;
  std::vector<Piece> pieces;
  std::vector<int> places, more;
  for (const Ordering& chain : ExcludedChains(scorer, prep.pos, max_gap_m)) {
    PlacesNear(scorer, chain.front().segment, prep.pos, n, [](int p) { return p; }, &places);
    PlacesNear(scorer, chain.back().segment, prep.pos, n, [](int p) { return p; }, &more);
    places.insert(places.end(), more.begin(), more.end());
    std::sort(places.begin(), places.end());
    places.erase(std::unique(places.begin(), places.end()), places.end());
    for (int q : places)
      for (int rev = 0; rev < 2; ++rev) {
        pieces.clear();
        AddRun(&pieces, 0, q);
        const int m = static_cast<int>(chain.size());
        for (int k = 0; k < m; ++k) {
          const OrderedSegment& c = rev ? chain[m - 1 - k] : chain[k];
          pieces.push_back(Piece::Single(c.segment, rev ? !c.reversed : c.reversed));
        }
        AddRun(&pieces, q, n);
        Consider(scorer, base, sums, prep.phi4, pieces, &best);
      }
  }
  if (!(best.score > base_score + 1e-12)) return false;
  return Finish(scorer, base, best, out);
}

// The same rope walked from the other end.
Ordering ReversedOrdering(const Ordering& o) {
  Ordering r;
  r.reserve(o.size());
  for (auto it = o.rbegin(); it != o.rend(); ++it) r.push_back({it->segment, !it->reversed});
  return r;
}

// m9 (ParticleFilterOptions::extend_ends): the candidate segment ends tried beyond each
// end of the ordering, and the places tried for the other end of the stretch each heads.
constexpr int kEndCandidates = 3;
constexpr int kEndRuns = 4;

// m9 at the last end of `base` (the first end: the same on the reversed ordering). The
// segment ends nearest to the exit of base[n - 1] (kEndCandidates of its neighbours' ends
// within `max_gap_m`), each taken as the entry of the segment that would follow:
//  - an excluded segment follows alone, or heading the chain of excluded segments linked
//    end to end from it (as ExcludedChains grows them);
//  - an included segment at position p brings the stretch it heads: the run from p away
//    from that end (forward when the end is its entry in `base`, backward when it is its
//    exit), cut at the kEndRuns places q where cutting and closing the gap saves the most
//    gap, moved behind base[n - 1] (reversed if it ran backward), the gap it leaves
//    closed. An end already linked in `base` by a link shorter than the one to
//    base[n - 1] is not free and is skipped.
// Keeps the best-scoring candidate in `best` (pieces of `base`). Cost: O(n) for the gap
// estimates, then at most kEndCandidates * kEndRuns candidates' sums, each O(1)
// (SumsAfter of at most three runs; an excluded segment's chain: its length).
void ExtendLastEnd(const Scorer& scorer, const Ordering& base, const FeatureSums& sums, const Prepared& prep,
                   double max_gap_m, Best* best) {
  const int n = static_cast<int>(base.size());
  if (n < 1) return;
  const OrderedSegment& last = base[n - 1];
  const Vec3& x = scorer.Exit(last);
  const std::vector<int>& pos = prep.pos;
  auto gap = [&](int k) { return (scorer.Entry(base[k + 1]) - scorer.Exit(base[k])).norm(); };  // link k -> k+1
  // Candidate followers: segment ends near x, nearest first.
  struct End {
    double g;
    OrderedSegment t;  // oriented so that its entry is the end near x
  };
  std::vector<End> ends;
  for (int nb : scorer.Neighbours(last.segment)) {
    for (int rev = 0; rev < 2; ++rev) {
      const OrderedSegment t{nb, rev == 1};
      const double g = (scorer.Entry(t) - x).norm();
      if (!(g <= max_gap_m)) continue;
      const int p = pos[nb];
      if (p >= 0) {
        // The end is free unless `base` links it by a shorter link already.
        const bool entry_side = base[p].reversed == t.reversed;  // the end is base[p]'s entry
        if (entry_side && p > 0 && gap(p - 1) <= g) continue;
        if (!entry_side && p + 1 < n && gap(p) <= g) continue;
      }
      ends.push_back({g, t});
    }
  }
  std::sort(ends.begin(), ends.end(), [](const End& a, const End& b) { return a.g < b.g; });
  if (ends.size() > static_cast<std::size_t>(kEndCandidates)) ends.resize(kEndCandidates);
  std::vector<Piece> pieces;
  std::vector<double> badness;
  std::vector<char> free;
  for (const End& end : ends) {
    const int p = pos[end.t.segment];
    if (p < 0) {
      // An excluded segment, alone and heading its chain of excluded segments.
      pieces.assign(1, Piece::Run(0, n));
      pieces.push_back(Piece::Single(end.t.segment, end.t.reversed));
      Consider(scorer, base, sums, prep.phi4, pieces, best);
      free.assign(scorer.num_segments(), 0);
      for (int i = 0; i < scorer.num_segments(); ++i) free[i] = pos[i] < 0;
      free[end.t.segment] = 0;
      OrderedSegment from = end.t;
      bool grown = false;
      OrderedSegment next;
      while (NearestFreeAfter(scorer, free, from, max_gap_m, &next)) {
        free[next.segment] = 0;
        pieces.push_back(Piece::Single(next.segment, next.reversed));
        from = next;
        grown = true;
      }
      if (grown) Consider(scorer, base, sums, prep.phi4, pieces, best);
      continue;
    }
    const bool forward = base[p].reversed == end.t.reversed;
    // Places q for the stretch's other end, by the gap that cutting there and closing
    // the hole saves (the links at p and the new link to base[n - 1] are the same for all).
    std::vector<int> qs;
    if (forward) {
      // The run base[p, q), p < q <= n - 1; the rest is [0, p) + [q, n).
      for (int q = p + 1; q <= n - 1; ++q) qs.push_back(q);
      badness.assign(qs.size(), 0);
      for (std::size_t k = 0; k < qs.size(); ++k) {
        const int q = qs[k];
        badness[k] = gap(q - 1) - (p > 0 ? (scorer.Entry(base[q]) - scorer.Exit(base[p - 1])).norm() : 0.0);
      }
    } else {
      // The run base[q, p + 1) reversed, 0 <= q <= p (p < n - 1: base[p] is not the end
      // segment); the rest is [0, q) + [p + 1, n).
      for (int q = 0; q <= p; ++q) qs.push_back(q);
      badness.assign(qs.size(), 0);
      for (std::size_t k = 0; k < qs.size(); ++k) {
        const int q = qs[k];
        badness[k] = q > 0 ? gap(q - 1) - (scorer.Entry(base[p + 1]) - scorer.Exit(base[q - 1])).norm() : 0.0;
      }
    }
    for (int k : Worst(badness, kEndRuns)) {
      const int q = qs[k];
      pieces.clear();
      if (forward) {
        AddRun(&pieces, 0, p);
        AddRun(&pieces, q, n);
        AddRun(&pieces, p, q);
      } else {
        AddRun(&pieces, 0, q);
        AddRun(&pieces, p + 1, n);
        AddRun(&pieces, q, p + 1, true);
      }
      Consider(scorer, base, sums, prep.phi4, pieces, best);
    }
  }
}

// m9: the best of ExtendLastEnd at both ends of the ordering (the first end as the last
// end of the reversed ordering; the result is turned back). Deterministic.
bool ExtendEnds(const Scorer& scorer, const Ordering& base, const FeatureSums& sums, const Prepared& prep,
                double max_gap_m, Candidate* out) {
  const int n = static_cast<int>(base.size());
  if (n < 1) return false;
  Best at_last;
  ExtendLastEnd(scorer, base, sums, prep, max_gap_m, &at_last);
  const Ordering reversed = ReversedOrdering(base);
  Best at_first;
  {
    Prepared rprep = prep;
    std::reverse(rprep.phi4.begin(), rprep.phi4.end());
    for (int& p : rprep.pos)
      if (p >= 0) p = n - 1 - p;
    ExtendLastEnd(scorer, reversed, sums, rprep, max_gap_m, &at_first);
  }
  if (!at_last.found && !at_first.found) return false;
  if (at_last.found && (!at_first.found || at_last.score >= at_first.score)) return Finish(scorer, base, at_last, out);
  Finish(scorer, reversed, at_first, out);
  out->ordering = ReversedOrdering(out->ordering);
  return true;
}

std::uint64_t Hash(const Ordering& o) {
  std::uint64_t h = 1469598103934665603ull;
  for (const auto& s : o) {
    h ^= static_cast<std::uint64_t>(s.segment) * 2 + s.reversed;
    h *= 1099511628211ull;
  }
  return h;
}

bool ApplyPrepared(const Scorer& scorer, Move move, const Ordering& ordering, const FeatureSums& sums,
                   const Prepared& prep, const ParticleFilterOptions& options, std::mt19937& rng, Candidate* out) {
  const int tries = options.tries_per_move;
  switch (move) {
    case Move::kRemoveWorst: return RemoveWorst(scorer, ordering, sums, prep, out);
    case Move::kAddExcluded: return AddExcluded(scorer, ordering, sums, prep, tries, rng, out);
    case Move::kReplace: {
      Candidate removed;
      if (!RemoveWorst(scorer, ordering, sums, prep, &removed)) return false;
      return AddExcluded(scorer, removed.ordering, removed.sums, Prepared(scorer, removed.ordering), tries, rng, out);
    }
    case Move::kRotate: return Rotate(scorer, ordering, sums, prep, out);
    case Move::kRelocateBlock: return RelocateBlock(scorer, ordering, sums, prep, tries, rng, out);
    case Move::kSwapBlocks: return SwapBlocks(scorer, ordering, sums, prep, tries, rng, out);
    case Move::kReverseBlock: return ReverseBlock(scorer, ordering, sums, prep, tries, rng, out);
    case Move::kRelocateTail: return RelocateTail(scorer, ordering, sums, rng, out);
    case Move::kExtendEnds:
      return ExtendEnds(scorer, ordering, sums, prep, options.greedy_max_gap_diameters * scorer.diameter_m(), out);
  }
  return false;
}

}  // namespace

bool ApplyMove(const Scorer& scorer, Move move, const Ordering& ordering, const FeatureSums& sums,
               const ParticleFilterOptions& options, std::mt19937& rng, Candidate* out) {
  return ApplyPrepared(scorer, move, ordering, sums, Prepared(scorer, ordering), options, rng, out);
}

Candidate PolishOrdering(const Scorer& scorer, const Ordering& ordering, const ParticleFilterOptions& options,
                         int* steps) {
  Validate(options);
  Candidate current;
  current.ordering = ordering;
  current.sums = scorer.Sums(ordering);
  current.score = scorer.Score(current.sums);
  const double radius_m = options.junction_radius_diameters * scorer.diameter_m();
  const double chain_gap_m = options.greedy_max_gap_diameters * scorer.diameter_m();
  int done = 0;
  for (; done < options.max_polish_steps; ++done) {
    // The best of the three kinds of step (four with polish_extend_ends).
    Candidate tried[4];
    const Prepared prep(scorer, current.ordering);
    const bool found[4] = {
        BestReversal(scorer, current.ordering, current.sums, prep, &tried[0]),
        BestDoubleBridge(scorer, current.ordering, current.sums, prep, radius_m, &tried[1]),
        BestChainInsertion(scorer, current.ordering, current.sums, prep, chain_gap_m, &tried[2]),
        options.polish_extend_ends && ExtendEnds(scorer, current.ordering, current.sums, prep, chain_gap_m, &tried[3]) &&
            tried[3].score > current.score + 1e-12};
    int pick = -1;
    for (int k = 0; k < 4; ++k)
      if (found[k] && (pick < 0 || tried[k].score > tried[pick].score)) pick = k;
    if (pick < 0) break;
    current = std::move(tried[pick]);
  }
  if (steps) *steps = done;
  return current;
}

std::vector<Ordering> GreedyOrderings(const Scorer& scorer, const perception::SegmentSet& segments, int count,
                                      const ParticleFilterOptions& options, std::mt19937& rng) {
  const int n = static_cast<int>(segments.segments.size());
  std::vector<Ordering> chains;
  if (n == 0) return chains;
  const double inv_d = 1.0 / segments.rope_diameter_m;
  // Cost of walking from the exit of `s` into `t`: the gap (in diameters) plus penalties
  // for turning, both of the segments' axes and of the way from one centre to the next.
  auto cost = [&](const OrderedSegment& s, const OrderedSegment& t) {
    const double gap = (scorer.Entry(t) - scorer.Exit(s)).norm() * inv_d;
    if (gap > options.greedy_max_gap_diameters) return std::numeric_limits<double>::infinity();
    const Vec2 ds = scorer.Direction(s), dt = scorer.Direction(t);
    const Vec2 step = scorer.Center(t.segment) - scorer.Center(s.segment);
    const double turn = 1 - ds.dot(dt);
    const double heading = step.norm() > 1e-9 ? 1 - ds.dot(step.normalized()) : 0;
    return gap + 3.0 * turn + 1.5 * heading;
  };
  // Segments that can follow each segment end (an end of theirs within the gap limit):
  // the others cost infinity, so scanning only these gives the same chains.
  std::vector<std::vector<int>> reachable(2 * n);
  {
    const double limit = options.greedy_max_gap_diameters * segments.rope_diameter_m;
    const double limit_sq = limit * limit * (1 + 1e-9);
    for (int i = 0; i < n; ++i)
      for (int e = 0; e < 2; ++e) {
        const Vec3& p = scorer.Exit({i, e == 1});
        for (int j = 0; j < n; ++j) {
          if (j == i) continue;
          if ((scorer.Entry({j, false}) - p).squaredNorm() <= limit_sq ||
              (scorer.Entry({j, true}) - p).squaredNorm() <= limit_sq)
            reachable[2 * i + e].push_back(j);
        }
      }
  }
  std::vector<int> starts(n);
  for (int i = 0; i < n; ++i) starts[i] = i;
  std::shuffle(starts.begin(), starts.end(), rng);
  std::unordered_set<std::uint64_t> seen;
  std::vector<char> used(n);
  for (int start : starts) {
    if (static_cast<int>(chains.size()) >= count) break;
    std::fill(used.begin(), used.end(), 0);
    std::deque<OrderedSegment> chain{{start, false}};
    used[start] = 1;
    for (int direction = 0; direction < 2; ++direction) {
      while (true) {
        // Forward from the back; backward = forward from the flipped front.
        OrderedSegment from = direction == 0
                                  ? chain.back()
                                  : OrderedSegment{chain.front().segment, !chain.front().reversed};
        double best = std::numeric_limits<double>::infinity();
        OrderedSegment next{-1, false};
        for (int j : reachable[2 * from.segment + from.reversed]) {
          if (used[j]) continue;
          for (int rev = 0; rev < 2; ++rev) {
            const double c = cost(from, {j, static_cast<bool>(rev)});
            if (c < best) {
              best = c;
              next = {j, static_cast<bool>(rev)};
            }
          }
        }
        if (next.segment < 0) break;
        used[next.segment] = 1;
        if (direction == 0) {
          chain.push_back(next);
        } else {
          chain.push_front({next.segment, !next.reversed});
        }
      }
    }
    Ordering o(chain.begin(), chain.end());
    if (seen.insert(Hash(o)).second) chains.push_back(std::move(o));
  }
  return chains;
}

ParticleFilterResult RunParticleFilter(const Scorer& scorer, const perception::SegmentSet& segments,
                                       const ParticleFilterOptions& options) {
  Validate(options);
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  auto elapsed_ms = [&] { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); };
  ParticleFilterResult result;
  std::mt19937 rng(options.seed);
  if (segments.segments.empty()) {
    result.summary.stop_reason = StopReason::kNothingToOrder;
    return result;
  }
  struct Particle {
    Candidate c;
    int move = 0;  // 0 = kept from the previous iteration
    // Work that need not be redone when a particle survives an iteration unchanged: m1
    // and m4 are deterministic, and so is m8 for a given cut; their results were in the
    // pool of an earlier iteration and lost to the particles, and since the particles
    // only get better they would lose again. Skipping them changes nothing.
    bool expanded = false;        // its moves ran in an earlier iteration
    bool removed_valid = false;   // m1 applied; `removed` is its result, where m3 continues
    Candidate removed;
    std::uint32_t tail_cuts_tried = 0;  // bit k: m8 with the cut size - 1 - k ran
  };
  static_assert(kMaxTail <= 32, "tail_cuts_tried has a bit per cut");
  std::vector<Particle> particles;
  const auto t_initial = Clock::now();
  for (auto& o : GreedyOrderings(scorer, segments, options.particles, options, rng)) {
    Particle p;
    p.c.sums = scorer.Sums(o);
    p.c.score = scorer.Score(p.c.sums);
    if (options.score_bonus) p.c.score += options.score_bonus(o);
    p.c.ordering = std::move(o);
    particles.push_back(std::move(p));
  }
  result.summary.initial_ms = std::chrono::duration<double, std::milli>(Clock::now() - t_initial).count();
  auto by_score = [](const Particle& a, const Particle& b) { return a.c.score > b.c.score; };
  std::sort(particles.begin(), particles.end(), by_score);
  double best = particles.front().c.score;
  result.summary.initial_score = best;
  int stall = 0;
  StopReason reason = StopReason::kMaxIterations;
  std::vector<Particle> pool;
  std::unordered_set<std::uint64_t> seen;
  int iteration = 0;
  for (;; ++iteration) {
    if (iteration >= options.max_iterations) {
      reason = StopReason::kMaxIterations;
      break;
    }
    if (options.max_time_ms > 0 && elapsed_ms() >= options.max_time_ms) {
      reason = StopReason::kTimeBudget;
      break;
    }
    pool.clear();
    for (auto& p : particles) {
      p.move = 0;
      pool.push_back(p);
    }
    for (std::size_t k = 0; k < particles.size(); ++k) {
      Particle& p = particles[k];
      const Prepared prep(scorer, p.c.ordering);
      const int n = static_cast<int>(p.c.ordering.size());
      for (int m = 1; m <= kNumMoves; ++m) {
        const Move move = static_cast<Move>(m);
        if (move == Move::kExtendEnds && !options.extend_ends) continue;
        Particle c;
        c.move = m;
        const auto t_move = Clock::now();
        bool applied = false;
        if (move == Move::kRemoveWorst) {
          if (!p.expanded) {
            applied = RemoveWorst(scorer, p.c.ordering, p.c.sums, prep, &c.c);
            if (applied) p.removed = c.c;
            p.removed_valid = applied;
          }
        } else if (move == Move::kReplace) {
          applied = p.removed_valid && AddExcluded(scorer, p.removed.ordering, p.removed.sums,
                                                   Prepared(scorer, p.removed.ordering), options.tries_per_move, rng,
                                                   &c.c);
        } else if (move == Move::kRotate) {
          if (!p.expanded) applied = Rotate(scorer, p.c.ordering, p.c.sums, prep, &c.c);
        } else if (move == Move::kExtendEnds) {
          if (!p.expanded)
            applied = ExtendEnds(scorer, p.c.ordering, p.c.sums, prep,
                                 options.greedy_max_gap_diameters * scorer.diameter_m(), &c.c);
        } else if (move == Move::kRelocateTail) {
          if (n >= 2) {
            const int cut = TailCut(rng, n);
            const std::uint32_t bit = 1u << (n - 1 - cut);
            if (!(p.tail_cuts_tried & bit)) {
              p.tail_cuts_tried |= bit;
              applied = RelocateTailAt(scorer, p.c.ordering, p.c.sums, cut, &c.c);
            }
          }
        } else {
          applied = ApplyPrepared(scorer, move, p.c.ordering, p.c.sums, prep, options, rng, &c.c);
        }
        result.summary.move_ms[m - 1] += std::chrono::duration<double, std::milli>(Clock::now() - t_move).count();
        if (!applied) continue;
        if (options.score_bonus) c.c.score += options.score_bonus(c.c.ordering);
        pool.push_back(std::move(c));
      }
      p.expanded = true;
      Particle& kept = pool[k];  // the copy of p carried into the pool
      kept.expanded = true;
      kept.removed_valid = p.removed_valid;
      kept.removed = p.removed;
      kept.tail_cuts_tried = p.tail_cuts_tried;
    }
    std::stable_sort(pool.begin(), pool.end(), by_score);
    particles.clear();
    seen.clear();
    for (auto& c : pool) {
      if (static_cast<int>(particles.size()) >= options.particles) break;
      if (!seen.insert(Hash(c.c.ordering)).second) continue;
      particles.push_back(std::move(c));
    }
    if (particles.front().move > 0) ++result.summary.best_move_counts[particles.front().move - 1];
    if (particles.front().c.score > best + options.tolerance) {
      best = particles.front().c.score;
      stall = 0;
    } else if (++stall >= options.patience) {
      ++iteration;
      reason = StopReason::kConverged;
      break;
    }
  }
  // The final local search (see PolishOrdering). With a score bonus (loss-augmented
  // search in training) it is left out: its candidates are ranked by the plain score.
  if (options.polish && !options.score_bonus) {
    const auto t_polish = Clock::now();
    Particle& top = particles.front();
    int steps = 0;
    top.c = PolishOrdering(scorer, top.c.ordering, options, &steps);
    result.summary.polish_steps = steps;
    result.summary.polish_ms = std::chrono::duration<double, std::milli>(Clock::now() - t_polish).count();
  }
  result.best = particles.front().c.ordering;
  result.best_score = particles.front().c.score;
  result.summary.stop_reason = reason;
  result.summary.iterations = iteration;
  result.summary.final_score = result.best_score;
  result.summary.time_ms = elapsed_ms();
  return result;
}

}  // namespace tangled::inference
