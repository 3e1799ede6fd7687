#include "tangled/experiments/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "tangled/core/atomic_file.h"
#include "tangled/core/error.h"
#include "tangled/io/depth_image.h"

namespace tangled::experiments {
namespace {

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Num(double v, int decimals = 1) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string Code(const std::string& gauss) { return gauss.empty() ? "(no crossing)" : gauss; }

// The RGB view with the action on it: an arrow from the pick point to the drop point (along
// the carry's waypoints) and a square at the hold point, in the image's pixel coordinates.
std::string ActionOnImage(const std::string& image, const StepFigures& f, int width, int height) {
  std::ostringstream s;
  s << "<svg class=\"view\" viewBox=\"0 0 " << width << ' ' << height << "\" xmlns=\"http://www.w3.org/2000/svg\">"
    << "<defs><marker id=\"arrow\" viewBox=\"0 0 10 10\" refX=\"8\" refY=\"5\" markerWidth=\"5\" markerHeight=\"5\" "
       "orient=\"auto-start-reverse\"><path d=\"M0,0 L10,5 L0,10 z\" fill=\"#ffd000\"/></marker></defs>"
    << "<image href=\"" << image << "\" width=\"" << width << "\" height=\"" << height << "\"/>";
  if (f.pick_px && f.drop_px) {
    // Along the carry's waypoints, when it has any.
    s << "<polyline points=\"" << Num(f.pick_px->x()) << ',' << Num(f.pick_px->y());
    for (const Vec2& v : f.via_px) s << ' ' << Num(v.x()) << ',' << Num(v.y());
    s << ' ' << Num(f.drop_px->x()) << ',' << Num(f.drop_px->y())
      << "\" fill=\"none\" stroke=\"#ffd000\" stroke-width=\"3\" marker-end=\"url(#arrow)\"/>";
  }
  // Labels beside their marks, on the side away from the nearer image edge; the hold's
  // on the other side of the pick's so that they do not overlap.
  auto label = [&](const Vec2& p, const char* text, const char* colour, bool left) {
    left = left ? p.x() > 60 : p.x() > width - 60;
    s << "<text x=\"" << Num(p.x() + (left ? -11 : 11)) << "\" y=\"" << Num(p.y() + 5) << "\" text-anchor=\""
      << (left ? "end" : "start") << "\" fill=\"" << colour
      << "\" stroke=\"black\" stroke-width=\"0.6\" font-size=\"15\" font-family=\"sans-serif\" "
         "font-weight=\"bold\">"
      << text << "</text>";
  };
  if (f.pick_px) {
    s << "<circle cx=\"" << Num(f.pick_px->x()) << "\" cy=\"" << Num(f.pick_px->y())
      << "\" r=\"7\" fill=\"none\" stroke=\"#ffd000\" stroke-width=\"3\"/>";
    label(*f.pick_px, "pick", "#ffd000", f.hold_px && f.hold_px->x() > f.pick_px->x());
  }
  if (f.drop_px) label(*f.drop_px, "drop", "#ffd000", false);
  if (f.hold_px) {
    s << "<rect x=\"" << Num(f.hold_px->x() - 7) << "\" y=\"" << Num(f.hold_px->y() - 7)
      << "\" width=\"14\" height=\"14\" fill=\"none\" stroke=\"#00e0ff\" stroke-width=\"3\"/>";
    label(*f.hold_px, "hold", "#00e0ff", !(f.pick_px && f.hold_px->x() > f.pick_px->x()));
  }
  s << "</svg>";
  return s.str();
}

// The part of `image` inside [lo, hi] (pixels, inclusive, clamped to the image).
io::RgbImage Crop(const io::RgbImage& image, Eigen::Vector2i lo, Eigen::Vector2i hi) {
  lo = lo.cwiseMax(0);
  hi = hi.cwiseMin(Eigen::Vector2i(image.width - 1, image.height - 1));
  io::RgbImage out;
  out.width = std::max(hi.x() - lo.x() + 1, 1);
  out.height = std::max(hi.y() - lo.y() + 1, 1);
  out.rgb.resize(static_cast<std::size_t>(out.width) * out.height * 3);
  for (int v = 0; v < out.height; ++v)
    for (int u = 0; u < out.width; ++u)
      for (int c = 0; c < 3; ++c)
        out.rgb[(static_cast<std::size_t>(v) * out.width + u) * 3 + c] =
            image.rgb[(static_cast<std::size_t>(v + lo.y()) * image.width + u + lo.x()) * 3 + c];
  return out;
}

const char* kStyle = R"(
body { font-family: sans-serif; margin: 24px; color: #222; max-width: 1400px; }
h1 { font-size: 22px; } h2 { font-size: 18px; margin-top: 32px; border-top: 1px solid #ccc; padding-top: 12px; }
table { border-collapse: collapse; font-size: 13px; }
td, th { border: 1px solid #ccc; padding: 3px 7px; text-align: left; vertical-align: top; }
th { background: #f0f0f0; }
.grid { display: grid; grid-template-columns: repeat(4, 1fr); gap: 10px; }
.grid figure { margin: 0; } .grid figcaption { font-size: 12px; color: #555; margin-top: 3px; }
.view, .grid img { width: 100%; height: auto; border: 1px solid #ddd; background: #fafafa; }
.ok { color: #116611; font-weight: bold; } .bad { color: #aa1111; font-weight: bold; }
code { font-size: 12px; }
)";

}  // namespace

std::string MoveStripSvg(const std::vector<StepFigures::MoveFrame>& move, double diameter_m) {
  if (move.empty()) return "";
  Vec2 lo = move.front().rope_W.front().head<2>(), hi = lo;
  for (const auto& frame : move)
    for (const Vec3& p : frame.rope_W) {
      lo = lo.cwiseMin(p.head<2>());
      hi = hi.cwiseMax(p.head<2>());
    }
  lo -= Vec2::Constant(0.02);
  hi += Vec2::Constant(0.02);
  const double cell = 220;  // px per frame, the longer side
  const double scale = cell / std::max({hi.x() - lo.x(), hi.y() - lo.y(), 1e-3});
  const double w = (hi.x() - lo.x()) * scale, h = (hi.y() - lo.y()) * scale + 16;
  const int n = static_cast<int>(move.size()), columns = std::min(n, 8);
  const int rows = (n + columns - 1) / columns;
  std::ostringstream svg;
  svg << "<svg class=\"view\" viewBox=\"0 0 " << Num(columns * w) << ' ' << Num(rows * h)
      << "\" xmlns=\"http://www.w3.org/2000/svg\" font-family=\"sans-serif\" font-size=\"11\">";
  const double stroke = std::max(1.5, diameter_m * scale);
  for (int k = 0; k < n; ++k) {
    const StepFigures::MoveFrame& frame = move[k];
    const double ox = (k % columns) * w, oy = (k / columns) * h + 16;
    auto X = [&](double x) { return Num(ox + (x - lo.x()) * scale); };
    auto Y = [&](double y) { return Num(oy + (hi.y() - y) * scale); };
    svg << "<text x=\"" << Num(ox + 4) << "\" y=\"" << Num(oy - 3) << "\">t = " << Num(frame.time_s) << " s</text>";
    const Polyline3& r = frame.rope_W;
    std::vector<int> order(r.size() > 1 ? r.size() - 1 : 0);
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return r[a].z() + r[a + 1].z() < r[b].z() + r[b + 1].z(); });
    for (int i : order) {
      const double t = static_cast<double>(i) / std::max<std::size_t>(order.size(), 1);
      const std::string line = "<line x1=\"" + X(r[i].x()) + "\" y1=\"" + Y(r[i].y()) + "\" x2=\"" +
                               X(r[i + 1].x()) + "\" y2=\"" + Y(r[i + 1].y()) + "\" stroke-linecap=\"round\" ";
      svg << line << "stroke=\"#333\" stroke-width=\"" << Num(stroke + 1.2) << "\"/>" << line << "stroke=\"rgb("
          << static_cast<int>(40 + 200 * t) << ",70," << static_cast<int>(240 - 200 * t) << ")\" stroke-width=\""
          << Num(stroke) << "\"/>";
    }
    if (k + 1 < n) {
      svg << "<circle cx=\"" << X(frame.pick_W.x()) << "\" cy=\"" << Y(frame.pick_W.y())
          << "\" r=\"4\" fill=\"#ffd000\" stroke=\"black\"/>";
      svg << "<rect x=\"" << Num(ox + (frame.hold_W.x() - lo.x()) * scale - 4) << "\" y=\""
          << Num(oy + (hi.y() - frame.hold_W.y()) * scale - 4)
          << "\" width=\"8\" height=\"8\" fill=\"none\" stroke=\"#00c8e0\" stroke-width=\"2\"/>";
    }
  }
  svg << "</svg>";
  return svg.str();
}

namespace {

std::string YesNo(bool v) { return v ? "<span class=\"ok\">yes</span>" : "<span class=\"bad\">no</span>"; }

}  // namespace

io::RgbImage DepthColormap(const io::DepthImage& depth) {
  io::RgbImage out;
  out.width = depth.width;
  out.height = depth.height;
  out.rgb.assign(static_cast<std::size_t>(depth.width) * depth.height * 3, 0);
  // The table seen by a tilted camera is a depth ramp far larger than the rope's few
  // millimetres: fit a plane z = a u + b v + c to every reading (the table dominates)
  // and colour the height above it, so the rope stands out whatever the tilt.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (int v = 0; v < depth.height; v += 2)
    for (int u = 0; u < depth.width; u += 2) {
      const std::uint16_t z = depth.depth[static_cast<std::size_t>(v) * depth.width + u];
      if (!z) continue;
      const Eigen::Vector3d x(u, v, 1);
      A += x * x.transpose();
      rhs += x * z;
    }
  const Eigen::Vector3d plane = A.determinant() > 0 ? Eigen::Vector3d(A.ldlt().solve(rhs)) : Eigen::Vector3d::Zero();
  std::vector<double> above(depth.depth.size(), 0.0);
  std::vector<double> positive;
  for (int v = 0; v < depth.height; ++v)
    for (int u = 0; u < depth.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * depth.width + u;
      if (!depth.depth[i]) continue;
      above[i] = plane.dot(Eigen::Vector3d(u, v, 1)) - depth.depth[i];
      if (above[i] > 0) positive.push_back(above[i]);
    }
  double top = 10;  // mm
  if (!positive.empty()) {
    std::sort(positive.begin(), positive.end());
    top = std::max(3.0, positive[positive.size() - 1 - positive.size() / 200]);
  }
  // Colour stops from the table (dark blue) to the highest rope (yellow).
  static const double stops[][3] = {{20, 30, 70}, {40, 90, 160}, {200, 60, 90}, {250, 150, 40}, {255, 240, 110}};
  for (std::size_t i = 0; i < depth.depth.size(); ++i) {
    std::uint8_t* px = &out.rgb[3 * i];
    if (!depth.depth[i]) {
      px[0] = px[1] = px[2] = 150;
      continue;
    }
    const double t = std::clamp(above[i] / top, 0.0, 1.0) * 4.0;
    const int k = std::min(static_cast<int>(t), 3);
    const double f = t - k;
    for (int c = 0; c < 3; ++c) px[c] = static_cast<std::uint8_t>(stops[k][c] + f * (stops[k + 1][c] - stops[k][c]));
  }
  return out;
}

void WriteEpisodeReport(const std::filesystem::path& folder, const EpisodeResult& e) {
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) throw Error(folder.string() + ": cannot create the report folder (" + ec.message() + ")");

  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>tangled: untangling "
       << Escape(e.configuration_name) << " in " << e.rope << " rope</title><style>" << kStyle
       << "</style></head><body>\n";
  html << "<h1>Untangling a " << Escape(e.configuration_name) << " (" << Escape(e.initial_knot) << ") in "
       << e.rope << " rope, seed " << e.seed << "</h1>\n";
  html << "<table><tr><th>result (ground truth)</th><td>" << (e.untangled ? "<span class=\"ok\">untangled</span>"
                                                                              : "<span class=\"bad\">not untangled</span>")
       << " after " << e.moves << " move" << (e.moves == 1 ? "" : "s") << "; stopped: " << Escape(e.stop_reason)
       << "</td></tr>\n<tr><th>fewest moves (knot planner on the initial truth)</th><td>"
       << (e.optimal_moves >= 0 ? std::to_string(e.optimal_moves) : "not found") << "</td></tr>\n"
       << "<tr><th>initial rope</th><td>" << e.initial_crossings << " crossings, <code>"
       << Escape(Code(e.initial_gauss_code)) << "</code>, knot " << Escape(e.initial_knot) << "</td></tr>\n"
       << "<tr><th>final rope</th><td><code>" << Escape(Code(e.final_gauss_code)) << "</code>, knot "
       << Escape(e.final_knot) << (e.untangled_paper ? " (untangled by the paper's test too)" : "")
       << "</td></tr>\n";
  if (!e.after_move_weights.empty())
    html << "<tr><th>weights reading the frames after a move</th><td>" << Escape(e.after_move_weights)
         << " (the first frame: the episode's model)</td></tr>\n";
  html << "<tr><th>time</th><td>" << Num(e.wall_s) << " s</td></tr></table>\n";

  html << "<h2>Steps</h2>\n<table><tr><th>step</th><th>moves so far</th><th>perceived</th><th>truth</th>"
          "<th>nodes right</th><th>graph right</th><th>decision</th><th>action</th><th>move correct</th>"
          "<th>executed</th></tr>\n";
  for (const StepRecord& s : e.steps) {
    html << "<tr><td><a href=\"#step" << s.index << "\">" << s.index << "</a></td><td>" << s.move << "</td><td>"
         << (s.perception_status == "ok" ? "<code>" + Escape(Code(s.perceived_gauss_code)) + "</code> " +
                                               Escape(s.perceived_knot)
                                         : Escape(s.perception_status))
         << "</td><td><code>" << Escape(Code(s.true_gauss_code)) << "</code> " << Escape(s.true_knot) << "</td><td>"
         << s.match.nodes_right << " / " << s.match.nodes_total << "</td><td>" << YesNo(s.match.int_graph)
         << "</td><td>" << Escape(s.decision) << "</td><td>";
    if (s.action) {
      html << manipulation::Describe(*s.action) << "</td><td>" << YesNo(s.move_correct)
           << (s.move_correct ? "" : " <small>" + Escape(s.move_judgement) + "</small>") << "</td><td>"
           << YesNo(s.execution_ok) << " <small>" << s.true_crossings << " &rarr; " << s.true_crossings_after
           << " true crossings</small></td>";
    } else {
      html << "</td><td></td><td></td>";
    }
    html << "</tr>\n";
  }
  html << "</table>\n";

  for (std::size_t i = 0; i < e.steps.size(); ++i) {
    const StepRecord& s = e.steps[i];
    // After a move whose twin came out untangled: the stop, or the frame after seen knotted
    // and the loop going on (EpisodeOptions::check_foreseen_stop).
    const char* const twin_untied = i + 1 < e.steps.size() && e.steps[i + 1].foreseen_stop_overruled
                                        ? ": the loop would stop after it, but goes on: the next frame is seen knotted."
                                        : ": the loop stops after it.";
    html << "<h2 id=\"step" << s.index << "\">Step " << s.index << ": " << Escape(s.decision) << "</h2>\n<p>";
    if (s.perception_status == "ok") {
      html << "Perceived " << s.perceived_crossings << " crossings <code>" << Escape(Code(s.perceived_gauss_code))
           << "</code> (" << Escape(s.perceived_knot) << ", untangled: " << knot::ToString(s.perceived_untangled)
           << ") in " << Num(s.infer_ms, 0) << " ms; ";
    } else {
      html << "Perception failed: " << Escape(s.perception_status) << "; ";
    }
    html << "truth: " << s.true_crossings << " crossings <code>" << Escape(Code(s.true_gauss_code)) << "</code> ("
         << Escape(s.true_knot) << ").";
    if (!s.action && s.refusals > 0) {
      html << " The simulator refused all " << s.refusals << " candidates offered (the first: "
           << Escape(s.first_refusal) << ").";
    }
    if (s.action) {
      const manipulation::Action& a = *s.action;
      html << " Chosen: <b>" << manipulation::ToString(a.type) << (a.end ? std::string(" at ") + a.end : "")
           << "</b>, score " << Num(a.score, 2) << " (best of " << s.candidates << " candidates, "
           << s.attempts << " offered to the simulator); " << (s.move_correct ? "correct on the truth"
                                                                             : Escape(s.move_judgement))
           << "; executed: " << sim::ToString(s.outcome.status)
           << (s.outcome.grasp_slipped ? ", grasp slipped" : "")
           << (s.outcome.target_reached ? ", drop reached" : ", drop missed by " + Num(100 * s.outcome.drop_error_m) + " cm")
           << (s.outcome.rope_in_view ? "" : ", rope left the view") << ".";
    }
    if (s.other_end_first)
      html << " The other end's move kept from the first frame no longer had its grasps on the rope seen here, "
              "so this frame's thread-backs at that end were offered first.";
    if (s.planned_on_first_frame) {
      html << " The move is the other end's, planned on the first frame and kept since: the rope it grasps "
              "still lay where it did then (its crossings are numbered as on the first frame).";
      if (s.foresight.choice == 0)
        html << " On the first move's twin it left " << s.foresight.predicted_crossings << " crossings ("
             << Escape(s.foresight.predicted_knot) << (s.foresight.predicted_untangled ? ", untangled" : "") << ")"
             << (s.foresight.predicted_untangled && !s.outcome.grasp_slipped ? twin_untied
                                                                              : ": the loop reads the next frame.");
      else if (!s.foresight.note.empty())
        html << " Its twin could not make it (" << Escape(s.foresight.note) << ").";
    } else if (s.planned_on_twin) {
      html << " The move was planned on the twin the loop follows (the first move's, as the moves left it), not on this frame";
      if (s.foresight.choice == 0)
        html << "; there it left " << s.foresight.predicted_crossings << " crossings ("
             << Escape(s.foresight.predicted_knot) << (s.foresight.predicted_untangled ? ", untangled" : "") << ")"
             << (s.foresight.predicted_untangled && !s.outcome.grasp_slipped ? ": the loop stops after it."
                 : s.outcome.grasp_slipped ? "; the scene's grasp slipped, so the loop reads the frames again." : ".");
      else
        html << "; the twin could not follow (" << Escape(s.foresight.note) << "): the loop reads the frames again.";
    } else if (s.foresight.choice == 0) {
      html << " On a twin of the rope as seen here, the move left " << s.foresight.predicted_crossings
           << " crossings (" << Escape(s.foresight.predicted_knot) << (s.foresight.predicted_untangled ? ", untangled" : "")
           << ")" << (s.foresight.predicted_untangled ? twin_untied : ": the loop reads the next frame.");
    } else if (!s.foresight.note.empty()) {
      html << " No twin foresaw the move (" << Escape(s.foresight.note) << ").";
    }
    if (!s.foreseen_rereads.empty()) {
      html << " This frame shows the knot seen before the move, so the scene was perceived again "
           << s.foreseen_rereads.size() << " more time" << (s.foreseen_rereads.size() == 1 ? "" : "s") << " (seen:";
      for (const std::string& label : s.foreseen_rereads) html << ' ' << Escape(label.empty() ? "not perceived" : label);
      html << ").";
    }
    if (s.decision == "foreseen untangled")
      html << (s.foreseen_rereads.empty() ? " The move before this frame untied its twin, so the loop stops here whatever it sees."
                                          : " The move before this frame untied its twin, and not every frame showed that knot "
                                            "again, so the loop stops here.");
    if (s.foreseen_stop_overruled)
      html << " The move before this frame untied its twin, but this frame is seen knotted"
           << (s.foreseen_rereads.empty() ? "" : ", every frame with the knot seen before the move,")
           << " so the loop goes on from it.";
    html << "</p>\n";
    if (!s.figures) continue;
    const StepFigures& f = *s.figures;
    const std::string stem = "step" + std::to_string(s.index);
    // Both views cropped to the rope and the action, with a margin.
    Eigen::Vector2i lo = f.rope_min_px, hi = f.rope_max_px;
    for (const auto& p : {f.pick_px, f.drop_px, f.hold_px})
      if (p) {
        lo = lo.cwiseMin(p->cast<int>());
        hi = hi.cwiseMax(p->cast<int>());
      }
    for (const Vec2& v : f.via_px) {
      lo = lo.cwiseMin(v.cast<int>());
      hi = hi.cwiseMax(v.cast<int>());
    }
    lo = (lo.array() - 30).max(0).matrix();
    hi = (hi.array() + 30).min(Eigen::Array2i(f.rgb.width - 1, f.rgb.height - 1)).matrix();
    const io::RgbImage rgb = Crop(f.rgb, lo, hi);
    io::WriteRgbPng(folder / (stem + "_rgb.png"), rgb);
    io::WriteRgbPng(folder / (stem + "_depth.png"), Crop(DepthColormap(f.depth), lo, hi));
    StepFigures shifted = f;  // the action's pixels in the cropped view
    for (auto* p : {&shifted.pick_px, &shifted.drop_px, &shifted.hold_px})
      if (*p) **p -= lo.cast<double>();
    for (Vec2& v : shifted.via_px) v -= lo.cast<double>();
    WriteFileAtomically(folder / (stem + "_inferred.svg"), f.inferred_svg);
    WriteFileAtomically(folder / (stem + "_truth.svg"), f.truth_svg);
    html << "<div class=\"grid\">"
         << "<figure>" << ActionOnImage(stem + "_rgb.png", shifted, rgb.width, rgb.height)
         << "<figcaption>RGB view" << (s.action ? "; the action: pick (circle) carried to drop (arrow, along its path), hold (square)" : "")
         << "</figcaption></figure>"
         << "<figure><img src=\"" << stem << "_depth.png\" alt=\"depth\"><figcaption>depth: height above the table "
            "(blue = table, yellow = highest; grey = no reading)</figcaption></figure>"
         << "<figure><img src=\"" << stem
         << "_inferred.svg\" alt=\"inferred rope\"><figcaption>inferred rope (blue = end A to red = end B) and "
            "crossings (O/U)</figcaption></figure>"
         << "<figure><img src=\"" << stem
         << "_truth.svg\" alt=\"ground truth\"><figcaption>ground truth (top view, gaps at under-crossings)"
            "</figcaption></figure></div>\n";
    if (!f.move.empty()) {
      html << "<figure style=\"margin: 10px 0 0 0\">" << MoveStripSvg(f.move, f.rope_diameter_m)
           << "<figcaption style=\"font-size: 12px; color: #555\">the move as simulated, every "
           << Num(StepFigures::kMoveFrameInterval_s) << " s and at rest (truth, top view of the simulator's table; "
              "pick gripper: yellow dot, hold gripper: cyan square)</figcaption></figure>\n";
    }
  }
  html << "<p><small>Written by tangled. Perception never sees the ground truth; the truth is shown only to "
          "judge it.</small></p></body></html>\n";
  WriteFileAtomically(folder / "report.html", html.str());
}

}  // namespace tangled::experiments
