#include "tangled/inference/overlay_svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace tangled::inference {

namespace {

std::string Num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.1f", v);
  return buffer;
}

// Blue at end A to red at end B.
std::string PathColour(double t) {
  const int r = static_cast<int>(std::lround(40 + 215 * t)), b = static_cast<int>(std::lround(255 - 215 * t));
  char buffer[16];
  std::snprintf(buffer, sizeof(buffer), "#%02x40%02x", r, b);
  return buffer;
}

}  // namespace

std::string OverlaySvg(const InferResult& result, const OverlaySvgOptions& options) {
  std::ostringstream svg;
  const auto& points = result.perception.rope_points_W;
  if (points.empty()) {
    svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"400\" height=\"60\">"
        << "<text x=\"10\" y=\"35\" font-family=\"sans-serif\" font-size=\"16\">no rope: "
        << perception::ToString(result.perception.status) << "</text></svg>\n";
    return svg.str();
  }
  // Framed on the segments (the rope), not on every rope point: a few stray points far
  // from the rope would otherwise shrink it to a corner of the figure.
  Vec2 lo = points.front().head<2>(), hi = lo;
  const auto& segments = result.perception.segments.segments;
  if (!segments.empty()) lo = hi = segments.front().a_W.head<2>();
  auto grow = [&](const Vec3& p) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  };
  for (const auto& seg : segments) grow(seg.a_W), grow(seg.b_W);
  if (segments.empty())
    for (const auto& p : points) grow(p);
  lo -= Vec2::Constant(options.margin_m);
  hi += Vec2::Constant(options.margin_m);
  const double scale = options.width_px / std::max(hi.x() - lo.x(), 1e-6);
  const int height_px = static_cast<int>(std::ceil((hi.y() - lo.y()) * scale)) + 40;
  auto X = [&](double x) { return Num((x - lo.x()) * scale); };
  auto Y = [&](double y) { return Num((hi.y() - y) * scale + 40); };
  const double d = result.perception.segments.rope_diameter_m;

  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << options.width_px << "\" height=\"" << height_px
      << "\" font-family=\"sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  svg << "<text x=\"8\" y=\"18\" font-size=\"14\">tangled infer: " << result.perception.segments.segments.size()
      << " segments, " << result.filter.best.size() << " ordered, knot " << result.knot.knot << ", Gauss code "
      << (result.knot.gauss_code.empty() ? "(none)" : result.knot.gauss_code) << "</text>\n";
  svg << "<text x=\"8\" y=\"34\" font-size=\"11\" fill=\"#555\">top view of the table frame (x right, y up); "
         "path from end A (blue) to end B (red); O = over strand, U = under strand</text>\n";

  svg << "<g fill=\"#9a9a9a\">\n";
  const std::size_t step = std::max<std::size_t>(1, points.size() / std::max(1, options.max_points));
  const std::string r_dot = Num(std::max(0.8, 0.12 * d * scale));
  for (std::size_t i = 0; i < points.size(); i += step)
    svg << "<circle cx=\"" << X(points[i].x()) << "\" cy=\"" << Y(points[i].y()) << "\" r=\"" << r_dot << "\"/>";
  svg << "\n</g>\n<g stroke=\"black\" stroke-width=\"1\">\n";
  for (const auto& s : result.perception.segments.segments)
    svg << "<line x1=\"" << X(s.a_W.x()) << "\" y1=\"" << Y(s.a_W.y()) << "\" x2=\"" << X(s.b_W.x()) << "\" y2=\""
        << Y(s.b_W.y()) << "\"/>";
  svg << "\n</g>\n";

  const auto& rope = result.rope_W;
  if (rope.size() >= 2) {
    svg << "<g stroke-width=\"2.5\" stroke-linecap=\"round\">\n";
    for (std::size_t i = 0; i + 1 < rope.size(); ++i)
      svg << "<line x1=\"" << X(rope[i].x()) << "\" y1=\"" << Y(rope[i].y()) << "\" x2=\"" << X(rope[i + 1].x())
          << "\" y2=\"" << Y(rope[i + 1].y()) << "\" stroke=\"" << PathColour(static_cast<double>(i) / (rope.size() - 2))
          << "\"/>";
    svg << "\n</g>\n";
    for (int end = 0; end < 2; ++end) {
      const Vec3& p = end == 0 ? rope.front() : rope.back();
      svg << "<circle cx=\"" << X(p.x()) << "\" cy=\"" << Y(p.y()) << "\" r=\"6\" fill=\""
          << (end == 0 ? PathColour(0) : PathColour(1)) << "\"/><text x=\"" << X(p.x()) << "\" y=\"" << Y(p.y())
          << "\" dx=\"8\" dy=\"-6\" font-size=\"14\" font-weight=\"bold\">" << (end == 0 ? "A" : "B") << "</text>\n";
    }
  }

  // Crossings: the over strand's direction drawn through, the under strand's broken.
  std::vector<double> arc(rope.size(), 0);
  for (std::size_t i = 1; i < rope.size(); ++i) arc[i] = arc[i - 1] + (rope[i] - rope[i - 1]).norm();
  auto direction_at = [&](double s) {
    std::size_t i = 1;
    while (i + 1 < rope.size() && arc[i] < s) ++i;
    Vec2 v = rope[i].head<2>() - rope[i - 1].head<2>();
    return v.norm() > 0 ? Vec2(v.normalized()) : Vec2(1, 0);
  };
  const double mark = 1.6 * d;
  for (const auto& c : result.knot.crossings) {
    const Vec2 over = direction_at(c.s_over_m), under = direction_at(c.s_under_m);
    const Vec2 p = c.p_xy_m;
    for (int side = -1; side <= 1; side += 2) {
      const Vec2 u0 = p + side * 0.7 * mark * under, u1 = p + side * 1.4 * mark * under;
      svg << "<line x1=\"" << X(u0.x()) << "\" y1=\"" << Y(u0.y()) << "\" x2=\"" << X(u1.x()) << "\" y2=\""
          << Y(u1.y()) << "\" stroke=\"#2a9d3a\" stroke-width=\"3\"/>";
    }
    const Vec2 o0 = p - 1.4 * mark * over, o1 = p + 1.4 * mark * over;
    svg << "<line x1=\"" << X(o0.x()) << "\" y1=\"" << Y(o0.y()) << "\" x2=\"" << X(o1.x()) << "\" y2=\""
        << Y(o1.y()) << "\" stroke=\"#e07b00\" stroke-width=\"4\"/>";
    const Vec2 o_label = p + 1.9 * mark * over, u_label = p + 1.9 * mark * under;
    svg << "<text x=\"" << X(o_label.x()) << "\" y=\"" << Y(o_label.y()) << "\" font-size=\"11\" fill=\"#e07b00\">O</text>"
        << "<text x=\"" << X(u_label.x()) << "\" y=\"" << Y(u_label.y()) << "\" font-size=\"11\" fill=\"#2a9d3a\">U</text>"
        << "<circle cx=\"" << X(p.x()) << "\" cy=\"" << Y(p.y()) << "\" r=\"9\" fill=\"white\" stroke=\"black\"/>"
        << "<text x=\"" << X(p.x()) << "\" y=\"" << Y(p.y())
        << "\" dy=\"4\" text-anchor=\"middle\" font-size=\"11\" font-weight=\"bold\">" << c.label << "</text>\n";
  }
  svg << "</svg>\n";
  return svg.str();
}

}  // namespace tangled::inference
