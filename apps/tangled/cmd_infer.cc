// tangled infer CLOUD: the rope's ordering, crossings, Gauss code, knot type and untangled
// tests from one point cloud (.pcd, .ply, or a folder with depth.png + camera.json).
#include <cstdio>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "tangled/core/atomic_file.h"
#include "tangled/core/error.h"
#include "tangled/inference/infer.h"
#include "tangled/inference/overlay_svg.h"
#include "tangled/io/point_cloud.h"

namespace tangled::cli {
namespace {

struct InferCliOptions {
  std::string cloud;
  std::string model;
  std::string svg;
  bool json = false;
  std::uint32_t seed = 1;
  bool extend_ends = inference::ParticleFilterOptions{}.extend_ends;
  bool polish_extend_ends = inference::ParticleFilterOptions{}.polish_extend_ends;
};

nlohmann::json ToJson(const inference::InferResult& r, const std::string& cloud_name) {
  using nlohmann::json;
  const auto& segments = r.perception.segments;
  json j;
  j["cloud"] = cloud_name;
  j["status"] = perception::ToString(r.perception.status);
  j["input_in_millimetres"] = r.perception.input_in_millimetres;
  j["rope_diameter_m"] = segments.rope_diameter_m;
  j["rope_points"] = r.perception.rope_points_W.size();
  j["segments"] = segments.segments.size();
  json ordering = json::array();
  for (const auto& s : r.filter.best) ordering.push_back({s.segment, s.reversed});
  j["ordering"] = ordering;
  // Segments left out of the rope: outliers, clutter, or a second rope.
  j["excluded_segments"] = segments.segments.size() - r.filter.best.size();
  // The longest jump between consecutive segments: a few diameters at an under-crossing,
  // decimetres when two ropes (or rope and clutter) were joined.
  double max_link = 0;
  for (std::size_t k = 0; k + 1 < r.filter.best.size(); ++k) {
    const auto& s0 = segments.segments[r.filter.best[k].segment];
    const auto& s1 = segments.segments[r.filter.best[k + 1].segment];
    const Vec3 exit = r.filter.best[k].reversed ? s0.a_W : s0.b_W;
    const Vec3 entry = r.filter.best[k + 1].reversed ? s1.b_W : s1.a_W;
    max_link = std::max(max_link, (entry - exit).norm());
  }
  j["max_link_m"] = max_link;
  json rope = json::array();
  for (const auto& p : r.rope_W) rope.push_back({p.x(), p.y(), p.z()});
  j["rope_m"] = rope;
  json crossings = json::array();
  for (std::size_t k = 0; k < r.knot.crossings.size(); ++k) {
    const auto& c = r.knot.crossings[k];
    const auto& ev = r.evidence[k];
    crossings.push_back({{"label", c.label},
                         {"p_m", {c.p_xy_m.x(), c.p_xy_m.y()}},
                         {"over", {{"s_m", c.s_over_m}, {"z_m", c.z_over_m}, {"segment", ev.over_segment}}},
                         {"under", {{"s_m", c.s_under_m}, {"z_m", c.z_under_m}, {"segment", ev.under_segment}}},
                         {"over_strand", c.s_over_m < c.s_under_m ? "first" : "second"},
                         {"sign", c.sign},
                         {"judged_from_points", ev.from_points},
                         {"judged_from_top", ev.from_top},
                         {"top_votes", {ev.top_votes_first, ev.top_votes_second}},
                         {"heights_beside_m", {ev.height_first_m, ev.height_second_m}}});
  }
  j["crossings"] = crossings;
  j["gauss_code"] = r.knot.gauss_code;
  j["knot"] = r.knot.knot;
  j["untangled"] = {{"paper", r.knot.untangled_paper}, {"rigorous", knot::ToString(r.knot.untangled_rigorous)}};
  j["stop_reason"] = inference::ToString(r.filter.summary.stop_reason);
  j["iterations"] = r.filter.summary.iterations;
  j["score"] = r.filter.best_score;
  const Eigen::Matrix4d X = r.perception.table.X_WC.matrix();
  json x_wc = json::array();
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) x_wc.push_back(X(row, col));
  j["X_WC"] = x_wc;
  j["timing_ms"] = {{"table", r.perception.table_ms},
                    {"rope_points", r.perception.rope_points_ms},
                    {"segmentation", r.perception.segmentation_ms},
                    {"ordering", r.ordering_ms},
                    {"crossings", r.crossings_ms},
                    {"total", r.total_ms}};
  return j;
}

int RunInfer(const InferCliOptions& options) {
  const io::PointCloud cloud = io::ReadCloud(options.cloud);
  const inference::Model model =
      options.model.empty() ? inference::DefaultModel() : inference::ReadModel(options.model);
  inference::InferOptions infer_options;
  infer_options.filter.seed = options.seed;
  infer_options.filter.extend_ends = options.extend_ends;
  infer_options.filter.polish_extend_ends = options.polish_extend_ends;
  infer_options.perception.table.seed = options.seed;
  const inference::InferResult result = inference::InferRope(cloud, model, infer_options);
  switch (result.perception.status) {
    case perception::PerceptionStatus::kOk: break;
    case perception::PerceptionStatus::kEmptyCloud:
      throw Error(options.cloud + ": no finite points (empty cloud)");
    case perception::PerceptionStatus::kNoTable:
      throw Error(options.cloud + ": no table plane found (no plane holds 20% of the points)");
    case perception::PerceptionStatus::kNoRope:
      throw Error(options.cloud + ": no rope found on the table (" +
                  std::to_string(result.perception.rope_points_W.size()) + " points above it)");
    case perception::PerceptionStatus::kNotRun: throw Error(options.cloud + ": perception did not run");
  }
  if (!options.svg.empty()) WriteFileAtomically(options.svg, inference::OverlaySvg(result));
  if (options.json) {
    PrintJson(ToJson(result, options.cloud));
    return 0;
  }
  std::ostringstream out;
  if (result.perception.input_in_millimetres) out << "note:       the cloud is in millimetres; read as meters / 1000\n";
  out << "segments:   " << result.perception.segments.segments.size() << " (rope diameter "
      << result.perception.segments.rope_diameter_m * 1000 << " mm), " << result.filter.best.size() << " ordered\n";
  out << "crossings:  " << result.knot.crossings.size() << "\n";
  out << "gauss code: " << (result.knot.gauss_code.empty() ? "(none)" : result.knot.gauss_code) << "\n";
  out << "knot:       " << result.knot.knot << "\n";
  out << "untangled:  paper " << (result.knot.untangled_paper ? "yes" : "no") << ", rigorous "
      << knot::ToString(result.knot.untangled_rigorous) << "\n";
  out << "inference:  " << result.filter.summary.Describe() << "\n";
  out << "time:       " << result.total_ms << " ms\n";
  std::cout << out.str();
  return 0;
}

}  // namespace

void AddInferCommands(CLI::App& app, Action& action) {
  auto options = std::make_shared<InferCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "infer", "Infer the rope's ordering, crossings, Gauss code, knot type and untangled tests from a cloud");
  cmd->add_option("CLOUD", options->cloud, "a .pcd, a .ply, or a folder with depth.png + camera.json (+ rgb.png)")
      ->required();
  cmd->add_option("--model", options->model, "inference weights (JSON, docs/PERCEPTION.md); default: built in");
  cmd->add_flag("--json", options->json, "print one JSON object");
  cmd->add_option("--svg", options->svg, "write a top-view overlay figure (SVG)");
  cmd->add_option("--seed", options->seed, "seed of the random choices (same seed, same result)");
  AddSearchFlags(cmd, &options->extend_ends, &options->polish_extend_ends);
  cmd->callback([options, &action] { action = [options] { return RunInfer(*options); }; });
}

}  // namespace tangled::cli
