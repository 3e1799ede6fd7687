// Orderings of segments, the features of Table I and the score of §IV of the Tangled
// paper: Psi = (1/|V|) sum_v w_v . phi_v + (1/|E|) sum_e w_e . phi_e (+ w8 phi8 + w10 phi10),
// with node features phi_v = (phi1, phi4, phi5) and edge features phi_e = (phi2, phi3, phi6,
// phi7, phi9, phi11); phi9, phi10 and phi11 are ours, not the paper's.
//
// The features, made precise (docs/PERCEPTION.md, "Features"):
//  - V is the set of all segments (|V| = N, included or not); E the links between
//    consecutive included segments (|E| = n - 1 for n included segments).
//  - phi1(v) = 1 for an included segment, 0 otherwise.
//  - phi4(v) = cosine of the turn at v between the chords joining the centres of its
//    neighbours to its own centre (seen from above); at an end of the ordering, the
//    cosine between the segment's traversal direction and its one chord; 1 for a lone
//    segment. phi5 = phi4^2.
//  - phi2(e) = length of the link from the exit of one segment to the entry of the next,
//    in rope diameters (3D distance); phi3 = phi2^2.
//  - phi6(e) = |phi4(v) - phi4(v')| for the link's two segments; phi7 = phi6^2.
//  - phi8 = 1, the constant term.
//  - phi9(e) = (dz / d)^2, dz the height step of the link (entry height of the next
//    segment less the exit height of the previous one, each read near that end). The
//    rope's height is continuous along it, also where it climbs over another strand; a
//    link from a strand on the table to one lying on top (~1 d higher) is an ordering
//    that turns from one strand of a crossing onto the other instead of passing through
//    (docs/PERCEPTION.md, "bounce"), which the gap alone (phi2, phi3) does not tell from
//    the under strand's hidden gap of 2-5 d.
//  - phi10 = sum over the ordering's two free ends (the entry of its first segment, the
//    exit of its last) of max(0, 1 - g / (3 d)), g the distance from that end to the
//    nearest end point of another segment lying beyond it (its centre on the outer side
//    of the end, along the end segment's axis): 0 at a true rope end, where no rope lies
//    beyond, and near 1 where the ordering stops in the middle of the rope, beside the
//    segment that continues it. Not divided by |V| or |E| (an ordering has two ends).
//    In 16 of the hand-set weights' 26 wrong graphs over 500 dev scenes an end of the
//    ordering was such a false end (g = 0.3-1.9 d), against g >= 4.6 d at every end of
//    the true orderings of those scenes (docs/LEARNING.md, "phi10 and phi11").
//  - phi11(e) = (1 - u . u') / 2, u and u' the axes of the link's two segments as
//    traversed (seen from above): 0 when the rope goes on in the direction it came, 1
//    when the next segment is walked against it (a piece walked backwards, a turn onto
//    the other strand of a crossing), which the turn at the centres (phi4) does not see.
//    Higher in the wrong ordering than in the true one in 22 of those 26 scenes.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "tangled/perception/segmentation.h"

namespace tangled::inference {

// One included segment of an ordering, traversed from a_W to b_W, or from b_W to a_W
// when `reversed`.
struct OrderedSegment {
  int segment = 0;
  bool reversed = false;
  bool operator==(const OrderedSegment&) const = default;
};

// The rope from end A to end B as a sequence of distinct segments (a label y of §IV-B).
using Ordering = std::vector<OrderedSegment>;

inline constexpr int kNumFeatures = 11;

// The feature's name in model files and on the command line: "phi1".."phi11" for k in
// 0..kNumFeatures-1.
const char* FeatureName(int k);
// The k of a feature's name, or -1 if `name` names no feature.
int FeatureIndex(std::string_view name);

// Weights w1..w11 of the features phi1..phi11 (w[0] is w1).
struct Model {
  std::array<double, kNumFeatures> w = {};
  std::string description;
};

// The model file (JSON, docs/PERCEPTION.md "Model file"):
//   {"format": "tangled-inference-model", "version": 1, "description": "...",
//    "weights": {"phi1": 4.0, "phi2": -0.6, ..., "phi8": 0.0, "phi9": -2.0, "phi10": 0.0, "phi11": 0.0}}
// phi1..phi8 are required, phi9..phi11 are optional (0 when absent: model files from before
// them, trained without them, score as they were trained); all finite; unknown keys are
// refused. Throws tangled::Error naming `name` and the problem.
Model ParseModel(std::string_view json_text, const std::string& name);
Model ReadModel(const std::filesystem::path& path);
std::string ModelToJson(const Model& model);
// The model shipped in data/models/default.json, compiled in (for callers without the file).
Model DefaultModel();

// Sums over an ordering of the node and edge features, from which Psi follows in O(1).
struct FeatureSums {
  int included = 0;          // n, also the sum of phi1
  double phi2 = 0, phi3 = 0, phi4 = 0, phi5 = 0, phi6 = 0, phi7 = 0, phi9 = 0, phi11 = 0;
  // phi10 of the ordering's two ends (not a sum over nodes or edges: each function that
  // makes sums sets it from the new ordering's first and last segments; += and -= leave it).
  double phi10 = 0;
  FeatureSums& operator+=(const FeatureSums& o);
  FeatureSums& operator-=(const FeatureSums& o);
};

// Scores orderings of one segment set. Holds a pointer to `segments`, which must outlive it.
class Scorer {
 public:
  // Throws tangled::Error when the set's rope diameter is not positive.
  Scorer(const perception::SegmentSet& segments, const Model& model);

  int num_segments() const { return static_cast<int>(entry_.size()) / 2; }
  double diameter_m() const { return 1.0 / inverse_diameter_; }
  const Model& model() const { return model_; }

  // phi(G) of the whole ordering, already divided by |V| and |E| as in Psi, so that
  // Psi = w . JointFeatures (the vector a structural SVM learns on).
  std::array<double, kNumFeatures> JointFeatures(const Ordering& ordering) const;
  std::array<double, kNumFeatures> JointFeatures(const FeatureSums& sums) const;
  // Feature sums of a whole ordering, from scratch (O(n)).
  FeatureSums Sums(const Ordering& ordering) const;
  // Psi from the sums.
  // (Inline: the moves call it for every candidate. The same operations in the same order
  // as w . JointFeatures(sums), so the same value.)
  double Score(const FeatureSums& sums) const {
    const double inv_v = 1.0 / (num_segments() > 1 ? num_segments() : 1);
    const double inv_e = sums.included > 1 ? 1.0 / (sums.included - 1) : 0.0;
    double psi = 0;
    psi += model_.w[0] * (sums.included * inv_v);
    psi += model_.w[1] * (sums.phi2 * inv_e);
    psi += model_.w[2] * (sums.phi3 * inv_e);
    psi += model_.w[3] * (sums.phi4 * inv_v);
    psi += model_.w[4] * (sums.phi5 * inv_v);
    psi += model_.w[5] * (sums.phi6 * inv_e);
    psi += model_.w[6] * (sums.phi7 * inv_e);
    psi += model_.w[7] * 1.0;
    psi += model_.w[8] * (sums.phi9 * inv_e);
    psi += model_.w[9] * sums.phi10;
    psi += model_.w[10] * (sums.phi11 * inv_e);
    return psi;
  }
  double Score(const Ordering& ordering) const { return Score(Sums(ordering)); }

  // One piece of a candidate ordering built from an existing ordering `base`: either the
  // run base[begin, end) (traversed backward, each segment flipped, when `reversed`) or,
  // when segment >= 0, that one segment alone.
  struct Piece {
    int begin = 0, end = 0;
    bool reversed = false;
    int segment = -1;
    bool segment_reversed = false;
    static Piece Run(int b, int e, bool rev = false) { return {b, e, rev, -1, false}; }
    static Piece Single(int s, bool rev) { return {0, 0, false, s, rev}; }
    int size() const { return segment >= 0 ? 1 : end - begin; }
  };

  // Feature sums of the ordering made of `pieces` (in order) of `base`, from the sums of
  // `base`, in time proportional to the number of pieces plus the base items dropped:
  // only features near the pieces' boundaries are recomputed. Each base item may appear
  // in at most one run.
  // `phi4_cache`, if given, holds Phi4Cache(base): moves that score many candidates of one
  // base pass it to skip recomputing the turns inside runs.
  FeatureSums SumsAfter(const Ordering& base, const FeatureSums& base_sums, const std::vector<Piece>& pieces,
                        const std::vector<double>* phi4_cache = nullptr) const;
  // Feature sums of `base` with segment `s` inserted before position `place` (0 <= place
  // <= size; size = after the last), in constant time: only the turns of the inserted
  // segment and its two neighbours change, and the edges that touch them. `phi4` is
  // Phi4Cache(base). The same result as SumsAfter with the pieces [0, place), s,
  // [place, size) (up to rounding), for the moves that try many insertions (m2, m3, m8).
  FeatureSums SumsAfterInsert(const Ordering& base, const FeatureSums& base_sums, const std::vector<double>& phi4,
                              int place, const OrderedSegment& s) const;
  // A run source[begin, end) of an ordering (read backward, each segment flipped, when
  // `reversed`), to be inserted elsewhere: m5 moves runs. `core` holds the features that
  // stay the same wherever the run goes: the turns of its interior segments and the edges
  // between them. Made by MakeRun; `source` and `source_phi4` must outlive it.
  struct Run {
    const Ordering* source = nullptr;
    const std::vector<double>* source_phi4 = nullptr;
    int begin = 0, end = 0;
    bool reversed = false;
    FeatureSums core;
    int size() const { return end - begin; }
  };
  // `source_phi4` is Phi4Cache(source); 0 <= begin < end <= size.
  Run MakeRun(const Ordering& source, const std::vector<double>& source_phi4, int begin, int end,
              bool reversed) const;
  // Feature sums of `rest` with `run` inserted before position `place` (0 <= place <=
  // size), in constant time (only the features near the run's two ends change). `phi4` is
  // Phi4Cache(rest); the run's segments must not be in `rest`. Equals the sums from scratch
  // (up to rounding).
  FeatureSums SumsAfterInsertRun(const Ordering& rest, const FeatureSums& rest_sums, const std::vector<double>& phi4,
                                 int place, const Run& run) const;
  // phi4 at every position of `ordering`.
  std::vector<double> Phi4Cache(const Ordering& ordering) const;
  // phi4 at position k of `ordering` (0 <= k < size).
  double Phi4At(const Ordering& ordering, int k) const;
  // The ordering made of `pieces` of `base`.
  static Ordering Assemble(const Ordering& base, const std::vector<Piece>& pieces);

  // Geometry of a segment as traversed (table frame, meters).
  const Vec3& Entry(const OrderedSegment& s) const { return entry_[2 * s.segment + s.reversed]; }
  const Vec3& Exit(const OrderedSegment& s) const { return entry_[2 * s.segment + !s.reversed]; }
  const Vec2& Center(int segment) const { return center_[segment]; }
  // phi10's term of the free end point `end` (0: a_W, 1: b_W) of `segment`.
  double FreeEnd(int segment, int end) const { return free_end_[2 * segment + end]; }
  // phi10 of an ordering whose first and last segments are `first` and `last`.
  double EndsFeature(const OrderedSegment& first, const OrderedSegment& last) const {
    return free_end_[2 * first.segment + first.reversed] + free_end_[2 * last.segment + !last.reversed];
  }
  Vec2 Direction(const OrderedSegment& s) const { return s.reversed ? Vec2(-dir_[s.segment]) : dir_[s.segment]; }
  // The segments nearest to `segment` (by the closest pair of their end points), nearest
  // first: where a move looks for places to put it.
  const std::vector<int>& Neighbours(int segment) const { return neighbours_[segment]; }
  // How many neighbours each segment keeps.
  static constexpr int kNeighbours = 8;

 private:
  template <class View>
  double Phi4(const View& view, int k) const;
  template <class View>
  void AddNode(const View& view, int k, double sign, FeatureSums* sums) const;
  template <class View>
  void AddEdge(const View& view, int k, double sign, FeatureSums* sums) const;
  // The edge from `from` to `to` whose nodes turn by turn_from and turn_to, added (sign
  // +1) to or taken away (-1) from `sums`.
  void AddLink(const OrderedSegment& from, const OrderedSegment& to, double turn_from, double turn_to,
               double sign, FeatureSums* sums) const;
  // Takes the nodes place - 1 and place of `base` (cached turns `phi4`) and the edges that
  // touch them out of `sums`: what an insertion between them changes. [*lo, *hi] are the
  // items of `base` whose edges were taken out.
  void TakeOutAround(const Ordering& base, const std::vector<double>& phi4, int place, FeatureSums* sums,
                     int* lo, int* hi) const;

  // phi4 of segment `s` between `prev` and `next` (nullptr at an end of the ordering).
  double Turn(const OrderedSegment* prev, const OrderedSegment& s, const OrderedSegment* next) const;

  Model model_;
  double inverse_diameter_ = 1;
  std::vector<Vec3> entry_;  // a_W, b_W of each segment, interleaved
  std::vector<double> free_end_;  // phi10's term of each end point, interleaved as entry_
  std::vector<Vec2> center_, dir_;
  std::vector<std::vector<int>> neighbours_;
};

}  // namespace tangled::inference
