#include "tangled/knot/rope.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "tangled/core/error.h"
#include "tangled/knot/analysis.h"

namespace tangled::knot {

namespace {

// Projected coordinates are snapped to a 1 nm grid after a deterministic perturbation of
// at most 0.1 µm per vertex (far below any rope's scale). On the grid every orientation
// test is exact (__int128), and the perturbation makes exact degeneracies (a crossing on
// a vertex, collinear overlapping strands) vanish; what remains is the exact diagram of a
// rope within 0.1 µm of the given one.
constexpr double kGridM = 1e-9;
constexpr double kPerturbationM = 1e-7;
constexpr double kMaxCoordinateM = 1e6;

struct GridPoint {
  std::int64_t x = 0, y = 0;
  bool operator==(const GridPoint&) const = default;
};

struct CurvePoint {
  GridPoint g;   // perturbed, snapped projection
  Vec2 xy;       // unperturbed projection (m)
  double z = 0;  // height (m)
};

double Hash01(std::uint64_t i, std::uint64_t salt) {
  std::uint64_t x =
      i * 0x9E3779B97F4A7C15ull + salt * 0xBF58476D1CE4E5B9ull + 0x94D049BB133111EBull;
  x ^= x >> 30;
  x *= 0xBF58476D1CE4E5B9ull;
  x ^= x >> 27;
  x *= 0x94D049BB133111EBull;
  x ^= x >> 31;
  return static_cast<double>(x >> 11) * (1.0 / 9007199254740992.0);
}

GridPoint Snap(double x, double y) { return {std::llround(x / kGridM), std::llround(y / kGridM)}; }

CurvePoint MakePoint(const Vec3& p, std::uint64_t index) {
  CurvePoint c;
  c.xy = p.head<2>();
  c.z = p.z();
  const double dx = (2 * Hash01(index, 1) - 1) * kPerturbationM;
  const double dy = (2 * Hash01(index, 2) - 1) * kPerturbationM;
  c.g = Snap(p.x() + dx, p.y() + dy);
  return c;
}

void ValidateRope(const Polyline3& rope_W) {
  if (rope_W.size() < 2) {
    throw Error("rope polyline has " + std::to_string(rope_W.size()) +
                " point(s); need at least 2");
  }
  for (std::size_t i = 0; i < rope_W.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const double v = rope_W[i][k];
      if (!std::isfinite(v)) {
        throw Error("rope polyline point " + std::to_string(i + 1) +
                    " has a non-finite coordinate");
      }
      if (std::abs(v) > kMaxCoordinateM) {
        throw Error("rope polyline point " + std::to_string(i + 1) +
                    " has a coordinate beyond ±1e6 m");
      }
    }
  }
}

__extension__ typedef __int128 Int128;

Int128 Orient(const GridPoint& a, const GridPoint& b, const GridPoint& c) {
  return static_cast<Int128>(b.x - a.x) * (c.y - a.y) -
         static_cast<Int128>(b.y - a.y) * (c.x - a.x);
}

// Treating 0 as positive keeps the side of a shared vertex the same for both of its
// segments, so a strand through a vertex is counted exactly once.
int Side(Int128 v) { return v >= 0 ? 1 : -1; }

// One crossing found on the curve: segment indices and parameters of both strands.
struct RawCrossing {
  int seg[2];
  double t[2];
  int over;  // 0 or 1: which strand is over
  int sign;
};

std::vector<RawCrossing> FindRawCrossings(const std::vector<CurvePoint>& pts, bool closed) {
  const int m = static_cast<int>(pts.size());
  const int num_segs = closed ? m : m - 1;
  auto end_of = [&](int s) { return (s + 1) % m; };
  struct Box {
    std::int64_t x0, x1, y0, y1;
  };
  std::vector<Box> boxes(num_segs);
  for (int s = 0; s < num_segs; ++s) {
    const GridPoint &a = pts[s].g, &b = pts[end_of(s)].g;
    boxes[s] = {std::min(a.x, b.x), std::max(a.x, b.x), std::min(a.y, b.y), std::max(a.y, b.y)};
  }
  // Sweep by x-extent so long ropes stay fast.
  std::vector<int> order(num_segs);
  for (int s = 0; s < num_segs; ++s) order[s] = s;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return boxes[a].x0 < boxes[b].x0; });
  std::vector<RawCrossing> out;
  for (int oi = 0; oi < num_segs; ++oi) {
    const int i = order[oi];
    for (int oj = oi + 1; oj < num_segs && boxes[order[oj]].x0 <= boxes[i].x1; ++oj) {
      const int j = order[oj];
      if (boxes[j].y0 > boxes[i].y1 || boxes[j].y1 < boxes[i].y0) continue;
      const int s1 = std::min(i, j), s2 = std::max(i, j);
      if (s2 == s1 + 1 || (closed && s1 == 0 && s2 == num_segs - 1)) continue;  // neighbours
      const GridPoint &a = pts[s1].g, &b = pts[end_of(s1)].g;
      const GridPoint &c = pts[s2].g, &d = pts[end_of(s2)].g;
      // Segments meeting only through a zero-length (vertical) piece share an endpoint.
      if (a == c || a == d || b == c || b == d) continue;
      const Int128 o1 = Orient(a, b, c), o2 = Orient(a, b, d);
      if (Side(o1) == Side(o2)) continue;
      const Int128 o3 = Orient(c, d, a), o4 = Orient(c, d, b);
      if (Side(o3) == Side(o4)) continue;
      RawCrossing rc;
      rc.seg[0] = s1;
      rc.seg[1] = s2;
      const long double t1 = static_cast<long double>(o3) / static_cast<long double>(o3 - o4);
      const long double t2 = static_cast<long double>(o1) / static_cast<long double>(o1 - o2);
      rc.t[0] = std::clamp(static_cast<double>(t1), 0.0, 1.0);
      rc.t[1] = std::clamp(static_cast<double>(t2), 0.0, 1.0);
      const double z1 = pts[s1].z + rc.t[0] * (pts[end_of(s1)].z - pts[s1].z);
      const double z2 = pts[s2].z + rc.t[1] * (pts[end_of(s2)].z - pts[s2].z);
      // Equal heights cannot happen for a physical rope; the later strand is then over.
      rc.over = z1 > z2 ? 0 : 1;
      // cross(over direction, under direction) > 0  <=>  positive crossing.
      const Int128 cross12 = static_cast<Int128>(b.x - a.x) * (d.y - c.y) -
                             static_cast<Int128>(b.y - a.y) * (d.x - c.x);
      const int s12 = cross12 > 0 ? 1 : -1;
      rc.sign = rc.over == 0 ? s12 : -s12;
      out.push_back(rc);
    }
  }
  return out;
}

// Visits in curve order and the Gauss code they make; crossing ids follow `raw` order.
struct CurveVisit {
  int seg;
  double t;
  int raw;
  int strand;  // 0 or 1 within raw
};

std::vector<CurveVisit> SortedVisits(const std::vector<RawCrossing>& raw) {
  std::vector<CurveVisit> visits;
  for (int r = 0; r < static_cast<int>(raw.size()); ++r)
    for (int k = 0; k < 2; ++k) visits.push_back({raw[r].seg[k], raw[r].t[k], r, k});
  std::sort(visits.begin(), visits.end(), [](const CurveVisit& a, const CurveVisit& b) {
    return a.seg != b.seg ? a.seg < b.seg : a.t < b.t;
  });
  return visits;
}

GaussCode CodeFromRaw(const std::vector<RawCrossing>& raw, bool closed) {
  GaussCode code;
  code.closed = closed;
  code.signs.resize(raw.size());
  for (std::size_t r = 0; r < raw.size(); ++r) code.signs[r] = raw[r].sign;
  for (const CurveVisit& v : SortedVisits(raw))
    code.visits.push_back({v.raw, raw[v.raw].over == v.strand});
  return Canonical(code);
}

std::vector<CurvePoint> RopePoints(const Polyline3& rope_W) {
  ValidateRope(rope_W);
  std::vector<CurvePoint> pts;
  pts.reserve(rope_W.size());
  for (std::size_t i = 0; i < rope_W.size(); ++i) pts.push_back(MakePoint(rope_W[i], i));
  return pts;
}

}  // namespace

std::vector<RopeCrossing> FindRopeCrossings(const Polyline3& rope_W) {
  const std::vector<CurvePoint> pts = RopePoints(rope_W);
  const std::vector<RawCrossing> raw = FindRawCrossings(pts, /*closed=*/false);
  std::vector<double> s_start(pts.size(), 0.0);
  for (std::size_t i = 1; i < rope_W.size(); ++i)
    s_start[i] = s_start[i - 1] + (rope_W[i] - rope_W[i - 1]).norm();
  std::vector<int> label(raw.size(), 0);
  int next = 1;
  for (const CurveVisit& v : SortedVisits(raw))
    if (label[v.raw] == 0) label[v.raw] = next++;
  std::vector<RopeCrossing> out(raw.size());
  for (std::size_t r = 0; r < raw.size(); ++r) {
    const RawCrossing& rc = raw[r];
    RopeCrossing& c = out[label[r] - 1];
    c.label = label[r];
    c.sign = rc.sign;
    auto at = [&](int k, double* s, double* z) {
      const int i = rc.seg[k];
      const double t = rc.t[k];
      *s = s_start[i] + t * (s_start[i + 1] - s_start[i]);
      *z = rope_W[i].z() + t * (rope_W[i + 1].z() - rope_W[i].z());
    };
    at(rc.over, &c.s_over_m, &c.z_over_m);
    at(1 - rc.over, &c.s_under_m, &c.z_under_m);
    const int i = rc.seg[0];
    c.p_xy_m = pts[i].xy + rc.t[0] * (pts[i + 1].xy - pts[i].xy);
  }
  return out;
}

GaussCode RopeGaussCode(const Polyline3& rope_W) {
  const std::vector<CurvePoint> pts = RopePoints(rope_W);
  return CodeFromRaw(FindRawCrossings(pts, false), false);
}

GaussCode LabelledGaussCode(const RopeKnotSummary& summary) {
  struct Passage {
    double s;
    int id;
    bool over;
  };
  std::vector<Passage> passages;
  GaussCode code;
  code.signs.resize(summary.crossings.size());
  for (const RopeCrossing& c : summary.crossings) {
    TANGLED_CHECK(c.label >= 1 && c.label <= static_cast<int>(summary.crossings.size()),
                  "crossing labels must be 1..n");
    passages.push_back({c.s_over_m, c.label - 1, true});
    passages.push_back({c.s_under_m, c.label - 1, false});
    code.signs[c.label - 1] = c.sign;
  }
  std::sort(passages.begin(), passages.end(), [](const Passage& a, const Passage& b) { return a.s < b.s; });
  for (const Passage& p : passages) code.visits.push_back({p.id, p.over});
  return code;
}

IntersectionGraph BuildIntersectionGraph(const Polyline3& rope_W,
                                         const std::vector<RopeCrossing>& crossings) {
  ValidateRope(rope_W);
  IntersectionGraph g;
  const int n = static_cast<int>(crossings.size());
  g.vertices.push_back({0, true, rope_W.front().head<2>()});
  for (const RopeCrossing& c : crossings) g.vertices.push_back({c.label, false, c.p_xy_m});
  g.vertices.push_back({n + 1, true, rope_W.back().head<2>()});
  // Passages in arc-length order: (s, label, over).
  struct Passage {
    double s;
    int label;
    bool over;
  };
  std::vector<Passage> passages;
  for (const RopeCrossing& c : crossings) {
    passages.push_back({c.s_over_m, c.label, true});
    passages.push_back({c.s_under_m, c.label, false});
  }
  std::sort(passages.begin(), passages.end(),
            [](const Passage& a, const Passage& b) { return a.s < b.s; });
  int prev_label = 0;
  int prev_x = 1;  // an end counts as over (paper: X = 1 if v is a rope end)
  for (const Passage& p : passages) {
    g.edges.push_back({prev_label, p.label, prev_x, p.over ? 1 : -1});
    prev_label = p.label;
    prev_x = p.over ? 1 : -1;
  }
  g.edges.push_back({prev_label, n + 1, prev_x, 1});
  return g;
}

GaussCode RopeClosure(const Polyline3& rope_W, char lifted_end) {
  if (lifted_end != 'A' && lifted_end != 'B')
    throw Error("RopeClosure: lifted end must be 'A' or 'B'");
  std::vector<CurvePoint> pts = RopePoints(rope_W);
  const CurvePoint a = pts.front(), b = pts.back();
  double z_min = a.z, z_max = a.z;
  Vec2 centre = Vec2::Zero();
  for (const CurvePoint& p : pts) {
    z_min = std::min(z_min, p.z);
    z_max = std::max(z_max, p.z);
    centre += p.xy;
  }
  centre /= static_cast<double>(pts.size());
  double radius = 0;
  for (const CurvePoint& p : pts) radius = std::max(radius, (p.xy - centre).norm());
  const double far_r = 2 * radius + 1.0;  // well outside the rope's projection (m)
  const double z_high = z_max + 1.0, z_low = z_min - 1.0;
  auto angle_of = [&](const CurvePoint& p) {
    const Vec2 g(static_cast<double>(p.g.x) * kGridM, static_cast<double>(p.g.y) * kGridM);
    const Vec2 d = g - centre;
    return d.norm() < 1e-9 ? 0.0 : std::atan2(d.y(), d.x());
  };
  const double angle_a = angle_of(a), angle_b = angle_of(b);
  auto far_point = [&](double angle, double z) {
    CurvePoint p;
    p.xy = centre + far_r * Vec2(std::cos(angle), std::sin(angle));
    p.z = z;
    p.g = Snap(p.xy.x(), p.xy.y());
    return p;
  };
  auto above = [](CurvePoint p, double z) {
    p.z = z;
    return p;
  };
  const double z_at_b = lifted_end == 'A' ? z_low : z_high;
  const double z_at_a = lifted_end == 'A' ? z_high : z_low;
  pts.push_back(above(b, z_at_b));
  // Around the far circle from B's angle to A's angle, at B's closing height.
  double delta = angle_a - angle_b;
  while (delta > std::numbers::pi) delta -= 2 * std::numbers::pi;
  while (delta < -std::numbers::pi) delta += 2 * std::numbers::pi;
  const int steps =
      std::max(2, static_cast<int>(std::ceil(std::abs(delta) / (std::numbers::pi / 18))));
  for (int k = 0; k <= steps; ++k) pts.push_back(far_point(angle_b + delta * k / steps, z_at_b));
  pts.push_back(above(pts.back(), z_at_a));  // change height far outside everything
  pts.push_back(above(a, z_at_a));           // then the closing segment drops onto A
  return CodeFromRaw(FindRawCrossings(pts, /*closed=*/true), true);
}

bool SameGaussCodeUpToReversal(const std::string& a, const std::string& b) {
  const GaussCode ca = Canonical(ParseGaussCode(a, false));
  const GaussCode cb = Canonical(ParseGaussCode(b, false));
  return ca == cb || ca == Reversed(cb);
}

RopeKnotSummary AnalyzeRope(const Polyline3& rope_W) {
  RopeKnotSummary summary;
  summary.crossings = FindRopeCrossings(rope_W);
  const GaussCode code = RopeGaussCode(rope_W);
  summary.gauss_code = ToString(code);
  summary.graph = BuildIntersectionGraph(rope_W, summary.crossings);
  const OpenRopeAnalysis analysis =
      AnalyzeOpenRope(code, RopeClosure(rope_W, 'A'), RopeClosure(rope_W, 'B'));
  summary.knot = analysis.closure_a.knot;
  summary.knot_from_b = analysis.closure_b.knot;
  summary.untangled_paper = analysis.untangled_paper;
  summary.untangled_rigorous = analysis.untangled_rigorous;
  summary.optimal_moves = analysis.plan.moves;
  summary.optimal_plan = analysis.plan.steps;
  return summary;
}

}  // namespace tangled::knot
