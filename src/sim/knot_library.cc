#include "tangled/sim/knot_library.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include "tangled/core/error.h"
#include "curve_util.h"

namespace tangled::sim {
namespace {

// One half twist of a 4-plat: strands at positions `pair` and `pair + 1` (0 = top)
// exchange; with sign +1 the strand moving down (left to right) passes over.
struct Twist {
  int pair = 1;
  int sign = +1;
};

// A prime 2-bridge piece: its braid word in Conway normal form.
struct Piece {
  std::vector<Twist> word;
};

Piece Twists(std::initializer_list<std::pair<int, int>> runs, bool mirror) {
  // runs: (number of half twists, pair); signs alternate between runs so that the
  // diagram is alternating (Conway's C(a1, a2, ...)).
  Piece p;
  int sign = mirror ? -1 : +1;
  for (const auto& [count, pair] : runs) {
    for (int i = 0; i < count; ++i) p.word.push_back({pair, sign});
    sign = -sign;
  }
  return p;
}

Piece Trefoil(bool mirror) { return Twists({{3, 1}}, mirror); }
Piece FigureEight(bool mirror) { return Twists({{2, 1}, {1, 0}, {1, 1}}, mirror); }
Piece Cinquefoil(bool mirror) { return Twists({{5, 1}}, mirror); }
Piece ThreeTwist(bool mirror) { return Twists({{3, 1}, {1, 0}, {1, 1}}, mirror); }

struct Layout {
  std::vector<Piece> pieces;
  bool twist_loop = false;   // + R1 on the tail of end A
  bool tail_over = false;    // + R2: tail of end B lies over the bottom strand and back
};

Layout LayoutOf(int id) {
  Layout l;
  switch (id) {
    case 1: l.pieces = {Trefoil(false)}; break;
    case 2: l.pieces = {Trefoil(false)}; l.twist_loop = true; break;
    case 3: l.pieces = {Trefoil(false)}; l.tail_over = true; break;
    case 4: l.pieces = {FigureEight(false)}; break;
    case 5: l.pieces = {FigureEight(false)}; l.tail_over = true; break;
    case 6: l.pieces = {ThreeTwist(true)}; break;  // KnotInfo's 5_2, not its mirror
    case 7: l.pieces = {Cinquefoil(false)}; break;
    case 8: l.pieces = {Trefoil(false), Trefoil(false)}; break;
    case 9: l.pieces = {Trefoil(false), Trefoil(true)}; break;
    case 10: l.pieces = {Trefoil(false), FigureEight(false)}; break;
    default: TANGLED_CHECK(false, "configuration id out of range");
  }
  return l;
}

// Looseness (see docs/SIMULATION.md, "How loose"): strands of a diagram lie at least
// kMinSpacingDiameters diameters (and kMinSpacingM) apart, times a slack of U(1, kSlack),
// and consecutive crossings of a twist run kCrossingSpacingDiameters apart, so that once
// settled the crossings stay >= 5 d apart and the strands' gaps >= 2 d.
constexpr double kMinSpacingM = 0.034;
constexpr double kMinSpacingDiameters = 3.6;
constexpr double kSlack = 1.12;
constexpr double kCrossingSpacingDiameters = 6.2;

// Control points in diagram units (strand spacing 1), z = intent (+1 over, -1 under).
struct Builder {
  std::vector<Vec3> points;
  std::mt19937_64* rng = nullptr;
  double jitter = 0.0;

  void Add(double x, double y, double z = 0) {
    std::normal_distribution<double> n(0.0, 1.0);
    const double jx = jitter * n(*rng), jy = jitter * n(*rng);
    points.emplace_back(x + (z == 0 ? jx : 0), y + (z == 0 ? jy : 0), z);
  }
  void Arc(double cx, double cy, double radius, double from_rad, double to_rad, int steps) {
    for (int i = 1; i < steps; ++i) {
      const double a = from_rad + (to_rad - from_rad) * i / steps;
      Add(cx + radius * std::cos(a), cy + radius * std::sin(a));
    }
  }
};

// Traces a piece as a long knot: enter at position 0 on the left going right, leave at
// position 1 on the left going left. Columns are at x0 + k * pitch.
void TracePiece(const Piece& piece, double x0, double pitch, double bottom_gap, Builder& b) {
  const int n = static_cast<int>(piece.word.size());
  // Strand heights: 0, -1, -2, and the bottom strand (never twisted) `bottom_gap` lower.
  auto y_of = [bottom_gap](double position) {
    return position <= 2 ? -position : -position - (position - 2) * bottom_gap;
  };
  auto column_x = [&](int k) { return x0 + k * pitch; };
  int position = 0, column = 0, direction = +1;
  int visited = 0;
  b.Add(column_x(0), y_of(0));
  while (true) {
    if (direction > 0 && column == n) {
      // Right cap: 0 <-> 1, 2 <-> 3.
      const int partner = position ^ 1;
      const double top = y_of(std::min(position, partner)), low = y_of(std::max(position, partner));
      const double cy = 0.5 * (top + low), radius = 0.5 * (top - low);
      const double from = position < partner ? M_PI / 2 : -M_PI / 2;
      // The arc from +90 deg down through 0 deg to -90 deg, or back up.
      b.Arc(column_x(n), cy, radius, from, -from, 6);
      position = partner;
      direction = -1;
      b.Add(column_x(n), y_of(position));
      continue;
    }
    if (direction < 0 && column == 0) {
      if (position == 1) break;  // back at the opened cap: end B leaves here
      TANGLED_CHECK(position >= 2, "4-plat traced into the opened cap from below");
      const int partner = position ^ 1;
      const double cy = 0.5 * (y_of(2) + y_of(3)), radius = 0.5 * (y_of(2) - y_of(3));
      const double from = position == 2 ? M_PI / 2 : 3 * M_PI / 2;
      const double to = position == 2 ? 3 * M_PI / 2 : M_PI / 2;
      b.Arc(column_x(0), cy, radius, from, to, 6);
      position = partner;
      direction = +1;
      b.Add(column_x(0), y_of(position));
      continue;
    }
    const int k = direction > 0 ? column : column - 1;  // crossing between columns k, k+1
    const Twist& t = piece.word[k];
    const double x_mid = 0.5 * (column_x(k) + column_x(k + 1));
    int next = position;
    if (position == t.pair || position == t.pair + 1) {
      next = position == t.pair ? t.pair + 1 : t.pair;
      // The strand from (left, pair) to (right, pair + 1) is the one moving down.
      const int left_pos = direction > 0 ? position : next;
      const bool moving_down = left_pos == t.pair;
      const bool over = moving_down == (t.sign > 0);
      b.Add(x_mid, y_of(t.pair + 0.5), over ? +1 : -1);
    } else {
      b.Add(x_mid, y_of(position));
    }
    position = next;
    column += direction;
    b.Add(column_x(column), y_of(position));
    ++visited;
    TANGLED_CHECK(visited <= 4 * n, "4-plat does not close into one component");
  }
  TANGLED_CHECK(visited == 4 * n, "4-plat is a link of several components, not a knot");
}

// Catmull-Rom (centripetal) through the control points, sampled `per_segment` times.
Polyline3 Smooth(const std::vector<Vec3>& c, int per_segment) {
  Polyline3 out;
  const int n = static_cast<int>(c.size());
  for (int i = 0; i + 1 < n; ++i) {
    const Vec3 p0 = c[std::max(i - 1, 0)], p1 = c[i], p2 = c[i + 1], p3 = c[std::min(i + 2, n - 1)];
    auto knot = [](const Vec3& a, const Vec3& b, double t) {
      return t + std::max(std::sqrt((b - a).head<2>().norm()), 1e-6);
    };
    const double t0 = 0, t1 = knot(p0, p1, t0), t2 = knot(p1, p2, t1), t3 = knot(p2, p3, t2);
    for (int s = 0; s < per_segment; ++s) {
      const double t = t1 + (t2 - t1) * s / per_segment;
      const Vec3 a1 = (t1 - t) / (t1 - t0) * p0 + (t - t0) / (t1 - t0) * p1;
      const Vec3 a2 = (t2 - t) / (t2 - t1) * p1 + (t - t1) / (t2 - t1) * p2;
      const Vec3 a3 = (t3 - t) / (t3 - t2) * p2 + (t - t2) / (t3 - t2) * p3;
      const Vec3 b1 = (t2 - t) / (t2 - t0) * a1 + (t - t0) / (t2 - t0) * a2;
      const Vec3 b2 = (t3 - t) / (t3 - t1) * a2 + (t - t1) / (t3 - t1) * a3;
      out.push_back((t2 - t) / (t2 - t1) * b1 + (t - t1) / (t2 - t1) * b2);
    }
  }
  out.push_back(c.back());
  return out;
}

}  // namespace

const std::vector<KnotConfiguration>& KnotConfigurations() {
  static const std::vector<KnotConfiguration> all = {
      {1, "loose overhand", "loose-overhand", "3_1", "easy", 3},
      {2, "overhand with a twist loop", "overhand-twist-loop", "3_1", "easy", 4},
      {3, "overhand with the tail lying over the rope", "overhand-tail-over", "3_1", "easy", 5},
      {4, "figure-eight", "figure-eight", "4_1", "medium", 4},
      {5, "figure-eight with an overlap", "figure-eight-overlap", "4_1", "medium", 6},
      {6, "double overhand", "double-overhand", "5_2", "medium", 5},
      {7, "cinquefoil", "cinquefoil", "5_1", "medium", 5},
      {8, "granny", "granny", "3_1#3_1", "hard", 6},
      {9, "square", "square", "3_1#3_1*", "hard", 6},
      {10, "overhand then figure-eight", "overhand-figure-eight", "3_1#4_1", "hard", 7},
  };
  return all;
}

const KnotConfiguration& FindConfiguration(std::string_view id_or_name) {
  for (const auto& c : KnotConfigurations()) {
    if (std::to_string(c.id) == id_or_name || c.slug == id_or_name || c.name == id_or_name) {
      return c;
    }
  }
  std::string names;
  for (const auto& c : KnotConfigurations()) names += (names.empty() ? "" : ", ") + c.slug;
  throw Error("knot configuration '" + std::string(id_or_name) +
              "' is unknown; expected 1..10 or one of " + names);
}

Polyline3 ConfigurationCurve(int id, const DiagramOptions& options) {
  if (id < 1 || id > 10) {
    throw Error("knot configuration " + std::to_string(id) + " is unknown; expected 1..10");
  }
  if (!(options.rope_diameter_m > 0.001 && options.rope_diameter_m < 0.05)) {
    throw Error("DiagramOptions::rope_diameter_m = " + std::to_string(options.rope_diameter_m) +
                "; must be in (0.001, 0.05)");
  }
  if (!(options.max_extent_x_m > 0.1 && options.max_extent_y_m > 0.1)) {
    throw Error("DiagramOptions::max_extent_x_m/max_extent_y_m must be > 0.1 m");
  }
  std::mt19937_64 rng(options.seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(id));
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto uniform = [&](double a, double b) { return a + (b - a) * u01(rng); };

  const Layout layout = LayoutOf(id);
  Builder b;
  b.rng = &rng;
  b.jitter = 0.04;

  // Tail of end A, coming in from the left to the first piece's top-left column.
  // Size first: the strand spacing (m) sets how many diameters a diagram unit is, and the
  // twist pitch is chosen so that consecutive crossings of a twist run lie at least
  // kCrossingSpacing diameters apart, whatever the rope's thickness.
  const double d = options.rope_diameter_m;
  const double min_spacing_m = std::max(kMinSpacingM, kMinSpacingDiameters * d);
  const double spacing_m = min_spacing_m * uniform(1.0, kSlack);
  const double min_pitch = std::max(1.05, kCrossingSpacingDiameters * d / spacing_m);

  const double tail_a = uniform(1.3, 2.0);
  const double rise_a = uniform(-0.3, 0.6);
  double x0 = 0;
  b.Add(x0 - tail_a - (layout.twist_loop ? 2.4 : 0), rise_a);
  if (layout.twist_loop) {
    // A prolate cycloid x = xc + a (t - pi) + c sin t, y = h (1 - cos t) loops once; the
    // pass through t = pi - delta is over (z = sin t > 0 there).
    const double xc = x0 - tail_a - 0.6, a = 0.32, c = 0.64, h = uniform(0.8, 1.0);
    const int steps = 16;
    for (int i = 0; i <= steps; ++i) {
      const double t = 2 * M_PI * i / steps;
      const double z = std::abs(std::sin(t)) > 0.35 ? (std::sin(t) > 0 ? 1.0 : -1.0) : 0.0;
      b.points.emplace_back(xc + a * (t - M_PI) + c * std::sin(t), rise_a * 0.5 + h * (1 - std::cos(t)), z);
    }
  }
  b.Add(x0 - 1.0, 0.08);

  const int num_pieces = static_cast<int>(layout.pieces.size());
  for (int p = 0; p < num_pieces; ++p) {
    const Piece& piece = layout.pieces[p];
    const double pitch = min_pitch * uniform(1.0, 1.15);
    const bool tail_over = layout.tail_over && p == num_pieces - 1;
    // Room for the tail lying over the bottom strand: it reaches 1 unit into the gap.
    const double bottom_gap = tail_over ? 1.0 : 0.0;
    TracePiece(piece, x0, pitch, bottom_gap, b);
    const double x_end = x0 + pitch * static_cast<double>(piece.word.size());
    // End of this piece leaves at its top-left (position 1) going left: route it down
    // around the bottom-left cap and right along underneath the piece.
    const double y3 = -3.0 - bottom_gap;
    const double bottom = y3 - 1.0 - uniform(0.0, 0.2);
    // Wide of the bottom-left cap (which reaches x0 - 0.5), so the two lie well apart.
    b.Add(x0 - 1.1, -1.25);
    b.Add(x0 - 1.6, -2.2 - 0.5 * bottom_gap);
    b.Add(x0 - 1.45, y3 - 0.35);
    b.Add(x0 - 0.7, bottom + 0.1);
    if (tail_over) {
      // The tail lies over the bottom strand (position 3, straight all along) and back,
      // a hairpin 1.6 units wide reaching 1 unit past the strand.
      const double xf = 0.5 * (x0 + x_end);
      b.Add(xf - 1.1, bottom);
      b.Add(xf - 0.85, y3 - 0.5);
      b.points.emplace_back(xf - 0.75, y3, +1.0);
      b.Add(xf - 0.55, y3 + 0.75);
      b.Add(xf, y3 + 1.0);
      b.Add(xf + 0.55, y3 + 0.75);
      b.points.emplace_back(xf + 0.75, y3, +1.0);
      b.Add(xf + 0.85, y3 - 0.5);
      b.Add(xf + 1.1, bottom);
    } else {
      b.Add(0.5 * (x0 + x_end), bottom);
    }
    if (p + 1 < num_pieces) {
      // Rise between this piece and the next one, whose top-left column is 3 units on.
      // Midway between this piece's right caps (to x_end + 0.5) and the next piece's
      // route of end B (from x0 - 1.6).
      const double x_rise = x_end + 1.35;
      b.Add(x_end + 0.3, bottom + 0.05);
      b.Add(x_rise, -3.3);
      b.Add(x_rise + 0.1, -1.5);
      b.Add(x_rise + 0.6, -0.1);
      x0 = x_end + 4.0;
      b.Add(x0 - 0.8, 0.0);
    } else {
      b.Add(x_end + 0.5, bottom);
      const double tail_b = uniform(1.2, 1.8);
      b.Add(x_end + 0.5 + tail_b, bottom + uniform(-0.4, 0.8));
    }
  }

  Polyline3 curve = Smooth(b.points, 8);
  // Bend the whole diagram along a gentle arc (shape variation), then scale to meters.
  const double bend = uniform(-1.0, 1.0) / 14.0;  // 1/radius in diagram units
  Vec2 lo(1e9, 1e9), hi(-1e9, -1e9);
  for (const Vec3& p : curve) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  const Vec2 mid = 0.5 * (lo + hi);
  for (Vec3& p : curve) {
    double x = p.x() - mid.x(), y = p.y() - mid.y();
    if (std::abs(bend) > 1e-6) {
      const double radius = 1.0 / bend;
      const double angle = x / radius;
      const double r = radius - y;
      x = r * std::sin(angle);
      y = radius - r * std::cos(angle);
    }
    p = Vec3(x * spacing_m, y * spacing_m, 0.01 * p.z());
  }
  // Pose: a random rotation, redrawn (up to 64 times) while the rotated diagram does not
  // fit the table area; shrunk only if no drawn rotation fits.
  auto fit_of = [&](double a, Vec2* lo_out, Vec2* hi_out) {
    const Eigen::Rotation2Dd r(a);
    Vec2 lo2(1e9, 1e9), hi2(-1e9, -1e9);
    for (const Vec3& p : curve) {
      const Vec2 q = r * p.head<2>();
      lo2 = lo2.cwiseMin(q);
      hi2 = hi2.cwiseMax(q);
    }
    *lo_out = lo2;
    *hi_out = hi2;
    const Vec2 e = hi2 - lo2;
    return std::min(options.max_extent_x_m / e.x(), options.max_extent_y_m / e.y());
  };
  double angle = uniform(-M_PI, M_PI);
  Vec2 rlo, rhi;
  double best_fit = fit_of(angle, &rlo, &rhi);
  for (int attempt = 0; attempt < 64 && best_fit < 1.0; ++attempt) {
    const double candidate = uniform(-M_PI, M_PI);
    Vec2 clo, chi;
    const double f = fit_of(candidate, &clo, &chi);
    if (f > best_fit) {
      best_fit = f;
      angle = candidate;
    }
  }
  best_fit = fit_of(angle, &rlo, &rhi);
  const Eigen::Rotation2Dd rot(angle);
  for (Vec3& p : curve) {
    const Vec2 q = rot * p.head<2>();
    p.x() = q.x();
    p.y() = q.y();
  }
  const Vec2 extent = rhi - rlo;
  // Shrinking takes away slack, never below the smallest strand spacing: a diagram that
  // still does not fit overhangs the area (the camera then backs off, see Scene).
  const double fit = std::max(min_spacing_m / spacing_m,
                              std::min({1.0, options.max_extent_x_m / extent.x(),
                                        options.max_extent_y_m / extent.y()}));
  const Vec2 centre = 0.5 * (rlo + rhi);
  const Vec2 room = (Vec2(options.max_extent_x_m, options.max_extent_y_m) - fit * extent).cwiseMax(0.0);
  const Vec2 shift(uniform(-0.5, 0.5) * room.x(), uniform(-0.5, 0.5) * room.y());
  for (Vec3& p : curve) {
    const Vec2 q = fit * (p.head<2>() - centre) + shift;
    p.x() = q.x();
    p.y() = q.y();
  }
  return curve;
}

}  // namespace tangled::sim
