#include "tangled/sim/scene.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "curve_util.h"
#include "tangled/core/atomic_file.h"
#include "tangled/core/error.h"
#include "tangled/io/depth_image.h"
#include "tangled/io/point_cloud.h"

namespace tangled::sim {
namespace {

std::uint64_t Mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

std::string Fmt(double v, int precision = 6) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*g", precision, v);
  return buffer;
}

// Purposes of derived seeds, so that e.g. the camera does not change when the diagram does.
enum : std::uint64_t { kSeedDiagram = 1, kSeedCamera = 2, kSeedFrame = 3 };

}  // namespace

std::uint64_t CellSeed(std::uint64_t seed, RopeType rope, int configuration, int index) {
  return Mix(Mix(Mix(seed) ^ (static_cast<std::uint64_t>(rope) + 1) * 0x100000001B3ull) ^
             (static_cast<std::uint64_t>(configuration) << 20) ^ static_cast<std::uint64_t>(index));
}

Scene::Scene(const SceneSpec& spec, const SceneOptions& options) : spec_(spec), options_(options) {
  const RopeParameters& rope = GetRopeParameters(spec.rope);
  Polyline3 curve;
  if (spec.configuration == 0) {
    if (spec.curve_W.size() < 2) throw Error("rope curve has fewer than 2 points");
    curve = spec.curve_W;
    for (const Vec3& p : curve) {
      if (!p.allFinite()) throw Error("rope curve has a non-finite point");
    }
    Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
    for (const Vec3& p : curve) {
      lo = lo.cwiseMin(p.head<2>());
      hi = hi.cwiseMax(p.head<2>());
    }
    const Vec2 extent = hi - lo;
    if (extent.x() > options.diagram_extent_x_m + 0.1 || extent.y() > options.diagram_extent_y_m + 0.1) {
      throw Error("rope curve spans " + Fmt(extent.x(), 3) + " x " + Fmt(extent.y(), 3) +
                  " m in the table plane; the camera sees at most about " +
                  Fmt(options.diagram_extent_x_m + 0.1, 3) + " x " +
                  Fmt(options.diagram_extent_y_m + 0.1, 3) + " m");
    }
    curve_shift_m_ = -0.5 * (lo + hi);
    for (Vec3& p : curve) p.head<2>() += curve_shift_m_;
    intended_knot_ = knot::AnalyzeRope(curve).knot;
  } else {
    const KnotConfiguration& config = FindConfiguration(std::to_string(spec.configuration));
    DiagramOptions diagram;
    diagram.rope_diameter_m = rope.diameter_m;
    diagram.seed = Mix(spec.seed ^ (kSeedDiagram << 56));
    diagram.max_extent_x_m = options.diagram_extent_x_m;
    diagram.max_extent_y_m = options.diagram_extent_y_m;
    curve = ConfigurationCurve(config.id, diagram);
    intended_knot_ = config.knot;
  }
  const LaidRope laid = LayOnTable(curve, rope, options.lay);
  physics_ = std::make_unique<RopePhysics>(rope, laid.joints_W, options.physics);
  settle_ = physics_->Settle(options.settle);

  // The camera looks at the middle of the settled rope; if the sampled pose does not
  // show all of it, it is turned (image x along the rope's longer side first) and raised
  // to the top of the allowed range, straight down.
  Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const Vec3& p : physics_->JointPoints()) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  const Vec3 target(0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), 0.0);
  camera_ = SampleCamera(options.camera, Mix(spec.seed ^ (kSeedCamera << 56)), target);
  const double long_side = (hi.x() - lo.x()) >= (hi.y() - lo.y()) ? 0.0 : M_PI / 2;
  for (int attempt = 0; attempt < 8 && !RopeInView(20); ++attempt) {
    const double height = attempt < 4 ? 0.5 * (options.camera.min_height_m + options.camera.max_height_m)
                                      : options.camera.max_height_m;
    const double yaw = long_side + (attempt % 4) * M_PI / 4;
    camera_ = LookDownAt(options.camera, height, 0.0, 0.0, yaw, target);
  }
}

Scene::~Scene() = default;

void Scene::RestoreState(const State& state) {
  if (!state.physics) throw Error("Scene::RestoreState: an empty state");
  physics_->RestoreState(*state.physics);
  actions_ = state.actions;
}

bool Scene::RopeInView(double margin_px) const {
  const auto& K = camera_.intrinsics;
  for (const Vec3& p : physics_->JointPoints()) {
    Vec2 px;
    if (!ProjectToPixel(camera_, p, &px)) return false;
    if (px.x() < margin_px || px.y() < margin_px || px.x() > K.width - 1 - margin_px ||
        px.y() > K.height - 1 - margin_px) {
      return false;
    }
  }
  return true;
}

RenderedFrame Scene::Render(int frame) const {
  FrameRenderer renderer;
  RenderedFrame out;
  Render(frame, &renderer, &out);
  return out;
}

void Scene::Render(int frame, FrameRenderer* renderer, RenderedFrame* out) const {
  TANGLED_CHECK(renderer != nullptr && out != nullptr, "Scene::Render needs a renderer and a frame");
  const std::uint64_t seed = Mix(spec_.seed ^ (kSeedFrame << 56) ^ static_cast<std::uint64_t>(frame + actions_ * 1000003));
  renderer->Render(physics_->Capsules(), rope(), camera_, options_.camera, seed, out);
}

SceneTruth Scene::Truth() const {
  SceneTruth truth;
  truth.centerline_W = physics_->JointPoints();
  truth.knot = knot::AnalyzeRope(truth.centerline_W);
  const auto& K = camera_.intrinsics;
  const double d = rope().diameter_m;
  truth.ends_in_view = true;
  truth.ends_on_table = true;
  for (const Vec3& end : {truth.centerline_W.front(), truth.centerline_W.back()}) {
    Vec2 px;
    const bool seen = ProjectToPixel(camera_, end, &px) && px.x() >= 5 && px.y() >= 5 &&
                      px.x() <= K.width - 6 && px.y() <= K.height - 6;
    truth.ends_in_view = truth.ends_in_view && seen;
    // Resting on the table, or on one strand lying there, is "on the table".
    truth.ends_on_table = truth.ends_on_table && end.z() >= 0 && end.z() < 2.2 * d;
  }
  return truth;
}

nlohmann::json Scene::TruthJson(const SceneTruth& truth, const RenderedFrame& frame) const {
  using nlohmann::json;
  json j;
  j["knot"] = truth.knot.knot;
  j["intended_knot"] = intended_knot_;
  json crossings = json::array();
  for (const auto& c : truth.knot.crossings) {
    crossings.push_back({{"label", c.label},
                         {"p_xy_m", {c.p_xy_m.x(), c.p_xy_m.y()}},
                         {"s_over_m", c.s_over_m},
                         {"s_under_m", c.s_under_m},
                         {"z_over_m", c.z_over_m},
                         {"z_under_m", c.z_under_m},
                         {"sign", c.sign}});
  }
  j["crossings"] = crossings;
  j["gauss_code"] = truth.knot.gauss_code;
  json centerline = json::array();
  for (const Vec3& p : truth.centerline_W) centerline.push_back({p.x(), p.y(), p.z()});
  j["centerline_m"] = centerline;
  j["rope"] = ToString(spec_.rope);
  j["rope_diameter_m"] = rope().diameter_m;
  j["rope_length_m"] = physics_->rope_length_m();
  if (spec_.configuration == 0) {
    j["configuration"] = "curve";
    j["configuration_name"] = "curve";
    j["difficulty"] = "curve";
  } else {
    const KnotConfiguration& c = FindConfiguration(std::to_string(spec_.configuration));
    j["configuration"] = c.id;
    j["configuration_name"] = c.name;
    j["difficulty"] = c.difficulty;
  }
  j["seed"] = spec_.seed;
  json X = json::array();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) X.push_back(frame.camera.X_WC(r, c));
  }
  j["X_WC"] = X;
  json pixels = json::array();
  for (const auto& [index, s] : frame.rope_pixels) pixels.push_back({index, s});
  j["rope_pixels"] = pixels;
  j["untangled"] = {{"paper", truth.knot.untangled_paper},
                    {"rigorous", knot::ToString(truth.knot.untangled_rigorous)}};
  j["optimal_moves"] = truth.knot.optimal_moves;
  j["ends_in_view"] = truth.ends_in_view;
  j["ends_on_table"] = truth.ends_on_table;
  j["rgb_offset_px"] = {frame.rgb_offset_px.first, frame.rgb_offset_px.second};
  j["settle"] = {{"settled", settle_.settled},
                 {"time_s", settle_.time_s},
                 {"max_speed_mps", settle_.max_speed_mps}};
  return j;
}

std::string Scene::TopViewSvg(const SceneTruth& truth) const {
  const Polyline3& c = truth.centerline_W;
  const double d = rope().diameter_m;
  // Millimetres, y flipped so that the table's y points up on the page.
  Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const Vec3& p : c) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  const double margin = 0.04;
  lo.array() -= margin;
  hi.array() += margin;
  const double title_h = 30;  // mm of space above the drawing for the title
  const double width = (hi.x() - lo.x()) * 1000, height = (hi.y() - lo.y()) * 1000 + title_h;
  auto X = [&](double x) { return (x - lo.x()) * 1000; };
  auto Y = [&](double y) { return (hi.y() - y) * 1000 + title_h; };
  std::vector<double> s(c.size(), 0);
  for (std::size_t i = 1; i < c.size(); ++i) s[i] = s[i - 1] + (c[i] - c[i - 1]).norm();
  const double gap = std::max(1.6 * d, 0.007);
  auto in_gap = [&](double si) {
    for (const auto& x : truth.knot.crossings) {
      if (std::abs(si - x.s_under_m) < gap) return true;
    }
    return false;
  };
  // Resample finely so gaps are placed accurately.
  std::vector<std::pair<Vec2, double>> fine;
  for (std::size_t i = 0; i + 1 < c.size(); ++i) {
    const int steps = 4;
    for (int k = 0; k < steps; ++k) {
      const double t = static_cast<double>(k) / steps;
      fine.emplace_back(((1 - t) * c[i] + t * c[i + 1]).head<2>(), (1 - t) * s[i] + t * s[i + 1]);
    }
  }
  fine.emplace_back(c.back().head<2>(), s.back());
  std::ostringstream svg;
  const auto& rgb = rope().color_rgb;
  char colour[16];
  std::snprintf(colour, sizeof(colour), "#%02x%02x%02x", rgb[0], rgb[1], rgb[2]);
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << Fmt(width * 0.6, 5)
      << "\" height=\"" << Fmt(height * 0.6, 5) << "\" viewBox=\"0 0 " << Fmt(width, 6) << " "
      << Fmt(height, 6) << "\">\n"
      << "<rect width=\"100%\" height=\"100%\" fill=\"#f4efe6\"/>\n";
  std::string title;
  if (spec_.configuration == 0) {
    title = "curve";
  } else {
    const KnotConfiguration& cfg = FindConfiguration(std::to_string(spec_.configuration));
    title = std::to_string(cfg.id) + ". " + cfg.name;
  }
  title += " | " + ToString(spec_.rope) + " | knot " + truth.knot.knot + " | " +
           std::to_string(truth.knot.crossings.size()) + " crossings";
  // The title fits the drawing's width (about 0.55 em per character).
  const double title_size = std::min(15.0, (width - 12) / (0.55 * static_cast<double>(title.size())));
  svg << "<text x=\"6\" y=\"20\" font-family=\"sans-serif\" font-size=\"" << Fmt(title_size, 3)
      << "\" fill=\"#222\">" << title << "</text>\n";
  const double w_mm = std::max(d * 1000, 3.0);
  auto emit_piece = [&](const std::vector<Vec2>& piece) {
    if (piece.size() < 2) return;
    std::ostringstream path;
    for (std::size_t i = 0; i < piece.size(); ++i) {
      path << (i == 0 ? "M" : " L") << Fmt(X(piece[i].x()), 6) << " " << Fmt(Y(piece[i].y()), 6);
    }
    svg << "<path d=\"" << path.str() << "\" fill=\"none\" stroke=\"#222\" stroke-width=\""
        << Fmt(w_mm + 2.0, 4) << "\" stroke-linecap=\"round\" stroke-linejoin=\"round\"/>\n";
    svg << "<path d=\"" << path.str() << "\" fill=\"none\" stroke=\"" << colour
        << "\" stroke-width=\"" << Fmt(w_mm, 4)
        << "\" stroke-linecap=\"round\" stroke-linejoin=\"round\"/>\n";
  };
  std::vector<Vec2> piece;
  for (const auto& [p, si] : fine) {
    if (in_gap(si)) {
      emit_piece(piece);
      piece.clear();
    } else {
      piece.push_back(p);
    }
  }
  emit_piece(piece);
  for (const auto& x : truth.knot.crossings) {
    svg << "<circle cx=\"" << Fmt(X(x.p_xy_m.x()) + 11, 6) << "\" cy=\"" << Fmt(Y(x.p_xy_m.y()) - 11, 6)
        << "\" r=\"8\" fill=\"#c0392b\"/>"
        << "<text x=\"" << Fmt(X(x.p_xy_m.x()) + 11, 6) << "\" y=\"" << Fmt(Y(x.p_xy_m.y()) - 7, 6)
        << "\" font-family=\"sans-serif\" font-size=\"11\" fill=\"white\" text-anchor=\"middle\">"
        << x.label << "</text>\n";
  }
  const char* names[2] = {"A", "B"};
  const Vec3 ends[2] = {c.front(), c.back()};
  for (int e = 0; e < 2; ++e) {
    svg << "<text x=\"" << Fmt(X(ends[e].x()) + 6, 6) << "\" y=\"" << Fmt(Y(ends[e].y()) + 16, 6)
        << "\" font-family=\"sans-serif\" font-size=\"15\" font-weight=\"bold\" fill=\"#1f4e9e\">"
        << names[e] << "</text>\n";
  }
  svg << "</svg>\n";
  return svg.str();
}

SceneTruth Scene::WriteFolder(const std::filesystem::path& folder, int frame_index) const {
  const SceneTruth truth = Truth();
  WriteFolder(folder, Render(frame_index), truth);
  return truth;
}

void Scene::WriteFolder(const std::filesystem::path& folder, const RenderedFrame& frame,
                        const SceneTruth& truth) const {
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec || !std::filesystem::is_directory(folder)) {
    throw Error("cannot create output folder '" + folder.string() + "': " + ec.message());
  }
  io::WritePcd(folder / "cloud.pcd", frame.cloud, io::Encoding::kBinary);
  io::WriteDepthPng(folder / "depth.png", frame.depth);
  io::WriteRgbPng(folder / "rgb.png", frame.rgb);
  io::WriteCameraJson(folder / "camera.json", frame.camera.intrinsics);
  WriteFileAtomically(folder / "truth.json", TruthJson(truth, frame).dump(1) + "\n");
  WriteFileAtomically(folder / "scene.svg", TopViewSvg(truth));
}

}  // namespace tangled::sim
