#include "tangled/inference/score.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "tangled/core/atomic_file.h"
#include "tangled/core/error.h"

namespace tangled::inference {

namespace {

const char* const kFeatureNames[kNumFeatures] = {"phi1", "phi2", "phi3", "phi4", "phi5", "phi6",
                                                 "phi7", "phi8", "phi9", "phi10", "phi11"};
// Weights a model file may leave out, and their value then (0): phi9..phi11 came after the
// first model files (trained on phi1..phi8), which keep scoring as they were trained.
bool Optional(int k) { return k >= 8; }
// phi10: an end point whose nearest continuation lies this far (rope diameters) or farther
// counts 0. Consecutive segments of the true rope are 0.1-0.5 d apart, up to 3 d where the
// under strand hides at a crossing; the true rope ends of the dev failures had none closer
// than 4.6 d.
constexpr double kFreeEndRadiusDiameters = 3.0;

// A node's part of the sums (its turn, phi4), added (sign +1) or taken away (-1).
inline void AccumulateNode(double turn, double sign, FeatureSums* sums) {
  sums->included += sign > 0 ? 1 : -1;
  sums->phi4 += sign * turn;
  sums->phi5 += sign * turn * turn;
}

// An edge's part: its gap (`link`: exit of one segment to the entry of the next, in rope
// diameters), the height step along it and the change of turn.
inline void AccumulateEdge(const Vec3& link, double change, double against, double sign, FeatureSums* sums) {
  const double gap = link.norm(), step = link.z() * link.z();
  sums->phi11 += sign * against;
  sums->phi9 += sign * step;
  sums->phi2 += sign * gap;
  sums->phi3 += sign * gap * gap;
  sums->phi6 += sign * change;
  sums->phi7 += sign * change * change;
}

// Plain view of an ordering, with its phi4 values when known.
struct VectorView {
  const Ordering& items;
  const std::vector<double>* phi4 = nullptr;
  int size() const { return static_cast<int>(items.size()); }
  const OrderedSegment& at(int k) const { return items[k]; }
  bool Cached(int k, double* v) const {
    if (!phi4) return false;
    *v = (*phi4)[k];
    return true;
  }
  void Remember(int, double) const {}
};

// A vector that keeps up to 16 elements inline: moves evaluate thousands of candidates of
// a few pieces each, and heap allocations would dominate their cost.
template <class T, std::size_t kInline = 16>
class SmallVector {
 public:
  void push_back(const T& v) {
    if (size_ < kInline) {
      inline_[size_++] = v;
      return;
    }
    if (size_ == kInline) heap_.assign(inline_.begin(), inline_.end());
    heap_.push_back(v);
    ++size_;
  }
  std::size_t size() const { return size_; }
  T* begin() { return size_ <= kInline ? inline_.data() : heap_.data(); }
  T* end() { return begin() + size_; }
  const T& operator[](std::size_t i) const { return size_ <= kInline ? inline_[i] : heap_[i]; }
  T& operator[](std::size_t i) { return size_ <= kInline ? inline_[i] : heap_[i]; }
  const T& back() const { return (*this)[size_ - 1]; }

 private:
  std::array<T, kInline> inline_{};
  std::vector<T> heap_;
  std::size_t size_ = 0;
};

double Cosine(const Vec2& u, const Vec2& v) {
  const double nn = u.norm() * v.norm();
  // Coincident centres give no direction: count them as straight.
  if (!(nn > 1e-12)) return 1.0;
  return std::clamp(u.dot(v) / nn, -1.0, 1.0);
}

}  // namespace

FeatureSums& FeatureSums::operator+=(const FeatureSums& o) {
  included += o.included;
  phi2 += o.phi2;
  phi3 += o.phi3;
  phi4 += o.phi4;
  phi5 += o.phi5;
  phi6 += o.phi6;
  phi7 += o.phi7;
  phi9 += o.phi9;
  phi11 += o.phi11;
  return *this;
}
FeatureSums& FeatureSums::operator-=(const FeatureSums& o) {
  included -= o.included;
  phi2 -= o.phi2;
  phi3 -= o.phi3;
  phi4 -= o.phi4;
  phi5 -= o.phi5;
  phi6 -= o.phi6;
  phi7 -= o.phi7;
  phi9 -= o.phi9;
  phi11 -= o.phi11;
  return *this;
}

Model ParseModel(std::string_view text, const std::string& name) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(name + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  if (!j.is_object()) throw Error(name + ": a model file must hold a JSON object");
  // "actions" holds the manipulation weights ω, read by manipulation::ReadActionModel.
  for (const auto& [key, value] : j.items())
    if (key != "format" && key != "version" && key != "description" && key != "weights" && key != "actions")
      throw Error(name + ": unknown key \"" + key + "\"");
  if (j.value("format", std::string()) != "tangled-inference-model")
    throw Error(name + ": \"format\" must be \"tangled-inference-model\"");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != 1)
    throw Error(name + ": \"version\" must be 1");
  if (!j.contains("weights") || !j["weights"].is_object()) throw Error(name + ": \"weights\" must be an object");
  Model model;
  if (j.contains("description")) {
    if (!j["description"].is_string()) throw Error(name + ": \"description\" must be a string");
    model.description = j["description"].get<std::string>();
  }
  const auto& w = j["weights"];
  for (const auto& [key, value] : w.items())
    if (FeatureIndex(key) < 0)
      throw Error(name + ": unknown weight \"" + key + "\" (expected phi1..phi11)");
  for (int k = 0; k < kNumFeatures; ++k) {
    if (Optional(k) && !w.contains(kFeatureNames[k])) {
      model.w[k] = 0;
      continue;
    }
    if (!w.contains(kFeatureNames[k]) || !w[kFeatureNames[k]].is_number())
      throw Error(name + ": weight \"" + kFeatureNames[k] + "\" missing or not a number");
    model.w[k] = w[kFeatureNames[k]].get<double>();
    if (!std::isfinite(model.w[k])) throw Error(name + ": weight \"" + kFeatureNames[k] + "\" is not finite");
  }
  return model;
}

Model ReadModel(const std::filesystem::path& path) {
  return ParseModel(ReadFile(path, 1 << 20), path.string());
}

const char* FeatureName(int k) { return kFeatureNames[k]; }

int FeatureIndex(std::string_view name) {
  const auto it = std::find(std::begin(kFeatureNames), std::end(kFeatureNames), name);
  return it == std::end(kFeatureNames) ? -1 : static_cast<int>(it - std::begin(kFeatureNames));
}

std::string ModelToJson(const Model& model) {
  nlohmann::ordered_json j;
  j["format"] = "tangled-inference-model";
  j["version"] = 1;
  j["description"] = model.description;
  nlohmann::ordered_json w;
  for (int k = 0; k < kNumFeatures; ++k) w[kFeatureNames[k]] = model.w[k];
  j["weights"] = w;
  return j.dump(2) + "\n";
}

Model DefaultModel() {
  Model m;
  // Keep in step with data/models/default.json (a test compares them).
  m.w = {4.0, -0.8, -0.08, 1.0, 0.5, -0.5, -0.5, 0.0, -2.0, 0.0, 0.0};
  m.description = "hand-set weights (tangled default)";
  return m;
}

Scorer::Scorer(const perception::SegmentSet& segments, const Model& model) : model_(model) {
  if (!(segments.rope_diameter_m > 0))
    throw Error("Scorer: the segment set's rope_diameter_m = " + std::to_string(segments.rope_diameter_m) +
                "; must be > 0");
  inverse_diameter_ = 1.0 / segments.rope_diameter_m;
  const int n = static_cast<int>(segments.segments.size());
  entry_.resize(2 * n);
  center_.resize(n);
  dir_.resize(n);
  for (int i = 0; i < n; ++i) {
    const auto& s = segments.segments[i];
    entry_[2 * i] = s.a_W;
    entry_[2 * i + 1] = s.b_W;
    center_[i] = s.center_W.head<2>();
    dir_[i] = s.direction_W.head<2>();
  }
  neighbours_.resize(n);
  std::vector<std::pair<double, int>> by_distance;
  for (int i = 0; i < n; ++i) {
    by_distance.clear();
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      double best = 1e300;
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) best = std::min(best, (entry_[2 * i + a] - entry_[2 * j + b]).squaredNorm());
      by_distance.emplace_back(best, j);
    }
    const std::size_t k = std::min<std::size_t>(kNeighbours, by_distance.size());
    std::partial_sort(by_distance.begin(), by_distance.begin() + static_cast<std::ptrdiff_t>(k), by_distance.end());
    for (std::size_t m = 0; m < k; ++m) neighbours_[i].push_back(by_distance[m].second);
  }
  // phi10's term of each end point: how close the nearest end point of a segment beyond it
  // lies (beyond: the other segment's centre is on the outer side of this end).
  free_end_.assign(2 * n, 0.0);
  const double radius_m = kFreeEndRadiusDiameters * segments.rope_diameter_m;
  for (int i = 0; i < n; ++i)
    for (int e = 0; e < 2; ++e) {
      const Vec3& p = entry_[2 * i + e];
      const Vec2 outward = (p - entry_[2 * i + 1 - e]).head<2>();
      double nearest = radius_m;
      for (int j = 0; j < n; ++j) {
        if (j == i || (center_[j] - p.head<2>()).dot(outward) <= 0) continue;
        nearest = std::min({nearest, (entry_[2 * j] - p).norm(), (entry_[2 * j + 1] - p).norm()});
      }
      free_end_[2 * i + e] = 1.0 - nearest / radius_m;
    }
}

template <class View>
double Scorer::Phi4(const View& view, int k) const {
  double cached;
  if (view.Cached(k, &cached)) return cached;
  const int n = view.size();
  if (n == 1) return 1.0;
  const OrderedSegment s = view.at(k);
  double value;
  if (k == 0) {
    value = Cosine(Direction(s), center_[view.at(1).segment] - center_[s.segment]);
  } else if (k == n - 1) {
    value = Cosine(Direction(s), center_[s.segment] - center_[view.at(n - 2).segment]);
  } else {
    const Vec2& c = center_[s.segment];
    value = Cosine(c - center_[view.at(k - 1).segment], center_[view.at(k + 1).segment] - c);
  }
  view.Remember(k, value);
  return value;
}

template <class View>
void Scorer::AddNode(const View& view, int k, double sign, FeatureSums* sums) const {
  AccumulateNode(Phi4(view, k), sign, sums);
}

template <class View>
void Scorer::AddEdge(const View& view, int k, double sign, FeatureSums* sums) const {
  AddLink(view.at(k), view.at(k + 1), Phi4(view, k), Phi4(view, k + 1), sign, sums);
}

void Scorer::AddLink(const OrderedSegment& from, const OrderedSegment& to, double turn_from, double turn_to,
                     double sign, FeatureSums* sums) const {
  AccumulateEdge((Entry(to) - Exit(from)) * inverse_diameter_, std::abs(turn_to - turn_from),
                 0.5 * (1.0 - Direction(from).dot(Direction(to))), sign, sums);
}

void Scorer::TakeOutAround(const Ordering& base, const std::vector<double>& phi4, int place, FeatureSums* sums,
                           int* lo, int* hi) const {
  const int m = static_cast<int>(base.size());
  *lo = std::max(0, place - 2);
  *hi = std::min(m - 1, place + 1);
  for (int k = std::max(0, place - 1); k <= std::min(m - 1, place); ++k) AccumulateNode(phi4[k], -1, sums);
  for (int k = *lo; k < *hi; ++k) AddLink(base[k], base[k + 1], phi4[k], phi4[k + 1], -1, sums);
}

FeatureSums Scorer::Sums(const Ordering& ordering) const {
  const VectorView view{ordering};
  FeatureSums sums;
  const int n = view.size();
  for (int k = 0; k < n; ++k) AddNode(view, k, +1, &sums);
  for (int k = 0; k + 1 < n; ++k) AddEdge(view, k, +1, &sums);
  if (n > 0) sums.phi10 = EndsFeature(ordering.front(), ordering.back());
  return sums;
}

std::array<double, kNumFeatures> Scorer::JointFeatures(const FeatureSums& s) const {
  const double inv_v = 1.0 / std::max(1, num_segments());
  const double inv_e = s.included > 1 ? 1.0 / (s.included - 1) : 0.0;
  return {s.included * inv_v, s.phi2 * inv_e, s.phi3 * inv_e, s.phi4 * inv_v, s.phi5 * inv_v,  s.phi6 * inv_e,
          s.phi7 * inv_e,     1.0,            s.phi9 * inv_e, s.phi10,         s.phi11 * inv_e};
}

std::array<double, kNumFeatures> Scorer::JointFeatures(const Ordering& ordering) const {
  return JointFeatures(Sums(ordering));
}


std::vector<double> Scorer::Phi4Cache(const Ordering& ordering) const {
  const VectorView view{ordering};
  std::vector<double> phi4(ordering.size());
  for (int k = 0; k < view.size(); ++k) phi4[k] = Phi4(view, k);
  return phi4;
}

double Scorer::Turn(const OrderedSegment* prev, const OrderedSegment& s, const OrderedSegment* next) const {
  // As Phi4 (the same cases in the same order, so both give the same value).
  if (!prev && !next) return 1.0;
  if (!prev) return Cosine(Direction(s), center_[next->segment] - center_[s.segment]);
  if (!next) return Cosine(Direction(s), center_[s.segment] - center_[prev->segment]);
  const Vec2& c = center_[s.segment];
  return Cosine(c - center_[prev->segment], center_[next->segment] - c);
}

FeatureSums Scorer::SumsAfterInsert(const Ordering& base, const FeatureSums& base_sums,
                                    const std::vector<double>& phi4, int place, const OrderedSegment& s) const {
  const int m = static_cast<int>(base.size());
  TANGLED_CHECK(place >= 0 && place <= m, "SumsAfterInsert: place out of range");
  FeatureSums sums = base_sums;
  // Old: the nodes place - 1 and place (the new segment's neighbours) and the edges that
  // touch them, from place - 2 to place + 1.
  int lo = 0, hi = 0;
  TakeOutAround(base, phi4, place, &sums, &lo, &hi);
  // New: items lo..hi of base with s between place - 1 and place; the turns of s and its
  // neighbours are new, the others' are the cached ones.
  std::array<OrderedSegment, 5> items;
  std::array<double, 5> turns;
  int count = 0, at = -1;
  for (int k = lo; k <= hi + 1; ++k) {
    if (k == place) {
      at = count;
      items[count++] = s;
    }
    if (k <= hi) items[count++] = base[k];
  }
  const int first = lo, new_size = m + 1;  // items[i] is at position first + i of the new ordering
  for (int i = 0; i < count; ++i) {
    if (i < at - 1 || i > at + 1) {
      turns[i] = phi4[first + i - (i > at ? 1 : 0)];
      continue;
    }
    const int pos = first + i;
    const OrderedSegment* prev = pos > 0 ? &items[i - 1] : nullptr;
    const OrderedSegment* next = pos + 1 < new_size ? &items[i + 1] : nullptr;
    turns[i] = Turn(prev, items[i], next);
    AccumulateNode(turns[i], +1, &sums);
  }
  for (int i = 0; i + 1 < count; ++i) AddLink(items[i], items[i + 1], turns[i], turns[i + 1], +1, &sums);
  sums.phi10 = EndsFeature(place == 0 ? s : base.front(), place == m ? s : base.back());
  return sums;
}

Scorer::Run Scorer::MakeRun(const Ordering& source, const std::vector<double>& source_phi4, int begin, int end,
                            bool reversed) const {
  TANGLED_CHECK(begin >= 0 && begin < end && end <= static_cast<int>(source.size()), "MakeRun: bad run");
  Run run{&source, &source_phi4, begin, end, reversed, {}};
  // Interior nodes begin + 1 .. end - 2 keep their turns (reversal flips both chords of a
  // turn, which leaves its cosine), and the edges between two of them their gaps and
  // turn changes.
  for (int k = begin + 1; k <= end - 2; ++k) AccumulateNode(source_phi4[k], +1, &run.core);
  for (int k = begin + 1; k + 1 <= end - 2; ++k)
    AddLink(source[k], source[k + 1], source_phi4[k], source_phi4[k + 1], +1, &run.core);
  return run;
}

FeatureSums Scorer::SumsAfterInsertRun(const Ordering& rest, const FeatureSums& rest_sums,
                                       const std::vector<double>& phi4, int place, const Run& run) const {
  const int m = static_cast<int>(rest.size()), len = run.size();
  TANGLED_CHECK(place >= 0 && place <= m, "SumsAfterInsertRun: place out of range");
  FeatureSums sums = rest_sums;
  sums += run.core;
  // Old: the nodes place - 1 and place of `rest` and the edges that touch them.
  int lo = 0, hi = 0;
  TakeOutAround(rest, phi4, place, &sums, &lo, &hi);
  // New: one window around each end of the run (one window for runs of 1-2 segments):
  // items whose turn is known (cached) or recomputed, their edges recomputed.
  auto run_item = [&](int k) {
    if (!run.reversed) return (*run.source)[run.begin + k];
    OrderedSegment s = (*run.source)[run.end - 1 - k];
    s.reversed = !s.reversed;
    return s;
  };
  auto run_turn = [&](int k) { return (*run.source_phi4)[run.reversed ? run.end - 1 - k : run.begin + k]; };
  struct Item {
    OrderedSegment s;
    double turn;
    bool known;
  };
  auto score_window = [&](const Item* items, int count) {
    std::array<double, 8> turns;
    for (int i = 0; i < count; ++i) {
      if (items[i].known) {
        turns[i] = items[i].turn;
        continue;
      }
      turns[i] = Turn(i > 0 ? &items[i - 1].s : nullptr, items[i].s, i + 1 < count ? &items[i + 1].s : nullptr);
      AccumulateNode(turns[i], +1, &sums);
    }
    for (int i = 0; i + 1 < count; ++i) AddLink(items[i].s, items[i + 1].s, turns[i], turns[i + 1], +1, &sums);
  };
  std::array<Item, 8> window;
  int count = 0;
  // rest[lo, place) before the run: rest[place - 1] turns anew, rest[place - 2] as before.
  for (int k = lo; k < place; ++k) window[count++] = {rest[k], phi4[k], k < place - 1};
  if (len <= 2) {
    for (int k = 0; k < len; ++k) window[count++] = {run_item(k), 0, false};
  } else {
    window[count++] = {run_item(0), 0, false};
    window[count++] = {run_item(1), run_turn(1), true};
    score_window(window.data(), count);
    count = 0;
    window[count++] = {run_item(len - 2), run_turn(len - 2), true};
    window[count++] = {run_item(len - 1), 0, false};
  }
  for (int k = place; k <= hi; ++k) window[count++] = {rest[k], phi4[k], k > place};
  score_window(window.data(), count);
  sums.phi10 = EndsFeature(place == 0 ? run_item(0) : rest.front(), place == m ? run_item(len - 1) : rest.back());
  return sums;
}

double Scorer::Phi4At(const Ordering& ordering, int k) const { return Phi4(VectorView{ordering}, k); }

FeatureSums Scorer::SumsAfter(const Ordering& base, const FeatureSums& base_sums, const std::vector<Piece>& pieces,
                              const std::vector<double>* phi4_cache) const {
  // A node's features depend on its neighbours, an edge's on the nodes next to its two
  // ends. Inside a run (forward or reversed) at least one item away from its ends, a
  // node keeps its features; an edge keeps them two items away. Everything else is
  // subtracted as it was in `base` and added as it is in the new ordering.
  FeatureSums sums = base_sums;
  const int n_old = static_cast<int>(base.size());
  const VectorView old_view{base, phi4_cache};
  SmallVector<std::pair<int, int>> kept_nodes, kept_edges;  // [from, to) in base
  for (const auto& p : pieces) {
    if (p.segment >= 0) continue;
    if (p.end - p.begin >= 3) kept_nodes.push_back({p.begin + 1, p.end - 1});
    if (p.end - p.begin >= 4) kept_edges.push_back({p.begin + 1, p.end - 2});
  }
  std::sort(kept_nodes.begin(), kept_nodes.end());
  std::sort(kept_edges.begin(), kept_edges.end());
  auto subtract_outside = [&](SmallVector<std::pair<int, int>>& kept, int count, bool nodes) {
    int k = 0;
    for (const auto& [from, to] : kept) {  // sorted, disjoint
      for (; k < from; ++k) nodes ? AddNode(old_view, k, -1, &sums) : AddEdge(old_view, k, -1, &sums);
      k = std::max(k, to);
    }
    for (; k < count; ++k) nodes ? AddNode(old_view, k, -1, &sums) : AddEdge(old_view, k, -1, &sums);
  };
  subtract_outside(kept_nodes, n_old, true);
  subtract_outside(kept_edges, n_old - 1, false);

  // New: only the ends of each piece (two items at each end of a run, the single
  // segments) are listed, in order; an item inside a run keeps its turn, so only the
  // listed ends get new turns (from their list neighbours, which are their neighbours in
  // the new ordering) and only the edges touching a new turn are added: the mirror of
  // what was subtracted.
  struct Item {
    OrderedSegment s;
    double turn;
    bool known;  // inside a run: turn as in base, node kept
    bool next_adjacent = false;  // the next listed item follows it in the new ordering
  };
  SmallVector<Item, 32> items;
  const VectorView base_view{base, phi4_cache};
  for (const auto& p : pieces) {
    if (p.segment >= 0) {
      items.push_back({{p.segment, p.segment_reversed}, 0.0, false, true});
      continue;
    }
    const int len = p.end - p.begin;
    int listed[4], count = 0;
    for (int o : {0, 1, len - 2, len - 1})
      if (o >= 0 && o < len && (count == 0 || o > listed[count - 1])) listed[count++] = o;
    for (int c = 0; c < count; ++c) {
      const int o = listed[c];
      const int k = p.reversed ? p.end - 1 - o : p.begin + o;
      OrderedSegment s = base[k];
      if (p.reversed) s.reversed = !s.reversed;
      const bool known = o >= 1 && o <= len - 2;
      // The last listed item of a piece is followed by the next piece's first.
      const bool adjacent = c + 1 == count || listed[c + 1] == o + 1;
      items.push_back({s, known ? Phi4(base_view, k) : 0.0, known, adjacent});
    }
  }
  const int count = static_cast<int>(items.size());
  for (int i = 0; i < count; ++i) {
    Item& it = items[i];
    if (it.known) continue;
    it.turn = Turn(i > 0 ? &items[i - 1].s : nullptr, it.s, i + 1 < count ? &items[i + 1].s : nullptr);
    AccumulateNode(it.turn, +1, &sums);
  }
  for (int i = 0; i + 1 < count; ++i) {
    const Item &a = items[i], &b = items[i + 1];
    if (!a.next_adjacent || (a.known && b.known)) continue;
    AddLink(a.s, b.s, a.turn, b.turn, +1, &sums);
  }
  sums.phi10 = count > 0 ? EndsFeature(items[0].s, items.back().s) : 0.0;
  return sums;
}

Ordering Scorer::Assemble(const Ordering& base, const std::vector<Piece>& pieces) {
  Ordering out;
  int total = 0;
  for (const auto& p : pieces) total += p.size();
  out.reserve(total);
  for (const auto& p : pieces) {
    if (p.segment >= 0) {
      out.push_back({p.segment, p.segment_reversed});
    } else if (!p.reversed) {
      out.insert(out.end(), base.begin() + p.begin, base.begin() + p.end);
    } else {
      for (int k = p.end - 1; k >= p.begin; --k) out.push_back({base[k].segment, !base[k].reversed});
    }
  }
  return out;
}

}  // namespace tangled::inference
