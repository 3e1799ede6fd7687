// simulate and dataset: scenes of the simulator (rope on a table seen by a Kinect-like
// camera, with ground truth), one at a time or as the paper's 5 ropes x 10 knots grid.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.h"
#include "grid.h"
#include "tangled/core/atomic_file.h"
#include "tangled/core/error.h"
#include "tangled/core/parallel.h"
#include "tangled/sim/layout_metrics.h"
#include "tangled/sim/scene.h"

namespace tangled::cli {
namespace {

struct SimulateOptions {
  std::string knot;
  std::string curve;
  std::string rope = "nylon";
  std::uint64_t seed = 1;
  std::string out;
  bool json = false;
};

struct DatasetOptions {
  std::string out;
  int per_cell = 1;
  std::uint64_t seed = 1;
  int jobs = 2;
  std::string ropes;  // comma-separated subset, empty = all five
  std::string knots;  // comma-separated subset of 1..10 or names, empty = all ten
  bool check = false;
  bool json = false;
};

// A finite number, or null (JSON has no infinity).
std::string Fmt3(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.3g", v);
  return buffer;
}

nlohmann::json Finite(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json LayoutJson(const sim::LayoutMetrics& m) {
  return {{"min_crossing_spacing_d", Finite(m.min_crossing_spacing_d())},
          {"min_crossing_angle_deg", Finite(m.min_crossing_angle_deg())},
          {"closest_gap_d", Finite(m.closest_gap_d)},
          {"nearest_crossing_d", m.nearest_crossing_d},
          {"crossing_angle_deg", m.crossing_angle_deg}};
}

nlohmann::json SceneSummary(const sim::Scene& scene, const sim::SceneTruth& truth) {
  const sim::LayoutMetrics layout =
      sim::MeasureLayout(truth.centerline_W, truth.knot.crossings, scene.rope().diameter_m);
  return {{"knot", truth.knot.knot},
          {"layout", LayoutJson(layout)},
          {"intended_knot", scene.intended_knot()},
          {"knot_as_intended", truth.knot.knot == scene.intended_knot()},
          {"crossings", truth.knot.crossings.size()},
          {"gauss_code", truth.knot.gauss_code},
          {"ends_in_view", truth.ends_in_view},
          {"ends_on_table", truth.ends_on_table},
          {"settled", scene.initial_settle().settled},
          {"rope", sim::ToString(scene.spec().rope)},
          {"seed", scene.spec().seed}};
}

int RunSimulate(const SimulateOptions& o) {
  const sim::SceneSpec spec = SceneSpecOf(o.knot, o.curve, o.rope, o.seed, "simulate");
  const sim::Scene scene(spec);
  const sim::SceneTruth truth = scene.WriteFolder(o.out);
  nlohmann::json summary = SceneSummary(scene, truth);
  summary["out"] = o.out;
  if (o.json) {
    PrintJson(summary);
  } else {
    std::cout << "knot " << truth.knot.knot << " (intended " << scene.intended_knot() << "), "
              << truth.knot.crossings.size() << " crossings, " << sim::ToString(spec.rope)
              << " rope; wrote " << o.out << "\n";
  }
  return 0;
}

int RunDataset(const DatasetOptions& o) {
  if (o.per_cell < 1 || o.per_cell > 1000) {
    throw Error("--per-cell " + std::to_string(o.per_cell) + " must be in 1..1000");
  }
  if (o.jobs < 1 || o.jobs > 64) throw Error("--jobs " + std::to_string(o.jobs) + " must be in 1..64");
  const std::filesystem::path out = o.out;
  CreateFolder(o.out, "output");
  const std::vector<GridCell> cells = GridCells(o.ropes, o.knots, o.per_cell);
  std::vector<nlohmann::json> results(cells.size());
  ParallelFor(cells.size(), o.jobs, "dataset", true, [&](std::size_t i) {
    const GridCell& cell = cells[i];
    const auto& config = sim::FindConfiguration(std::to_string(cell.configuration));
    const std::string rel = cell.Folder();
    const sim::SceneSpec spec = cell.Spec(o.seed);
    nlohmann::json r;
    try {
      const sim::Scene scene(spec);
      const sim::SceneTruth truth = scene.WriteFolder(out / rel);
      r = SceneSummary(scene, truth);
    } catch (const sim::SimulationError& e) {
      // One scene's physics failure is reported in the index, not fatal for the rest.
      r = {{"error", e.what()}, {"knot_as_intended", false}, {"ends_in_view", false},
           {"ends_on_table", false}, {"rope", sim::ToString(cell.rope)}, {"seed", spec.seed}};
    }
    r["path"] = rel;
    r["configuration"] = config.id;
    r["configuration_name"] = config.name;
    r["difficulty"] = config.difficulty;
    results[i] = r;
    return rel;
  });

  int as_intended = 0, in_view = 0, ok = 0;
  nlohmann::json failures = nlohmann::json::array();
  for (const auto& r : results) {
    const bool knot_ok = r.value("knot_as_intended", false);
    const bool view_ok = r.value("ends_in_view", false) && r.value("ends_on_table", false);
    as_intended += knot_ok;
    in_view += view_ok;
    ok += knot_ok && view_ok;
    if (!(knot_ok && view_ok)) {
      failures.push_back({{"path", r["path"]},
                          {"reason", r.contains("error") ? r["error"].get<std::string>()
                                     : !knot_ok ? "knot " + r.value("knot", std::string("?")) +
                                                      " instead of " + r.value("intended_knot", std::string("?"))
                                                : "an end left the table or the camera's view"}});
    }
  }
  // How loose the scenes lie: per crossing the distance to the nearest other crossing and
  // the crossing angle, per scene the closest gap between pieces that do not cross.
  std::vector<double> spacing, angle, gap;
  for (const auto& r : results) {
    if (!r.contains("layout")) continue;
    const auto& l = r["layout"];
    for (const auto& v : l["nearest_crossing_d"]) {
      if (v.is_number()) spacing.push_back(v.get<double>());
    }
    for (const auto& v : l["crossing_angle_deg"]) angle.push_back(v.get<double>());
    if (l["closest_gap_d"].is_number()) gap.push_back(l["closest_gap_d"].get<double>());
  }
  auto distribution = [](const std::vector<double>& v) {
    return nlohmann::json{{"n", v.size()},
                          {"min", Finite(sim::Quantile(v, 0.0))},
                          {"p5", Finite(sim::Quantile(v, 0.05))},
                          {"median", Finite(sim::Quantile(v, 0.5))}};
  };
  const nlohmann::json layout = {{"crossing_spacing_d", distribution(spacing)},
                                 {"crossing_angle_deg", distribution(angle)},
                                 {"closest_gap_d", distribution(gap)}};
  nlohmann::json summary = {{"scenes", results.size()},
                            {"layout", layout},
                            {"knot_as_intended", as_intended},
                            {"ends_in_view_on_table", in_view},
                            {"all_checks_pass", ok},
                            {"failures", failures}};
  nlohmann::json index = {{"seed", o.seed}, {"per_cell", o.per_cell}, {"summary", summary},
                          {"scenes", results}};
  WriteFileAtomically(out / "index.json", index.dump(1) + "\n");
  if (o.json) {
    PrintJson(summary);
  } else {
    std::cout << results.size() << " scenes in " << o.out << ": knot type as intended "
              << as_intended << "/" << results.size() << ", ends on the table in view " << in_view
              << "/" << results.size() << ", both " << ok << "/" << results.size() << "\n";
    auto line = [&](const char* what, const char* key, const char* unit) {
      const auto& v = layout[key];
      auto num = [](const nlohmann::json& x) { return x.is_number() ? Fmt3(x.get<double>()) : std::string("-"); };
      std::cout << "  " << what << " (" << unit << "): min " << num(v["min"]) << ", 5th percentile "
                << num(v["p5"]) << ", median " << num(v["median"]) << " (n = " << v["n"].get<int>() << ")\n";
    };
    line("crossing to nearest crossing", "crossing_spacing_d", "rope diameters");
    line("crossing angle", "crossing_angle_deg", "deg");
    line("closest gap between pieces that do not cross, per scene", "closest_gap_d", "rope diameters");
    for (const auto& f : failures) {
      std::cout << "  " << f["path"].get<std::string>() << ": " << f["reason"].get<std::string>() << "\n";
    }
  }
  return (o.check && ok != static_cast<int>(results.size())) ? 1 : 0;
}

}  // namespace

void AddSimCommands(CLI::App& app, Action& action) {
  auto simulate_options = std::make_shared<SimulateOptions>();
  CLI::App* simulate = app.add_subcommand(
      "simulate",
      "Simulate one rope on the table (a knot configuration or a curve) and write what the "
      "Kinect-like camera sees with the ground truth: cloud.pcd depth.png rgb.png camera.json "
      "truth.json scene.svg");
  auto* knot = simulate->add_option("--knot", simulate_options->knot,
                                    "Knot configuration: 1..10 or its name (e.g. figure-eight)");
  auto* curve = simulate->add_option("--curve", simulate_options->curve,
                                     "Rope curve CSV: x,y,z rows in meters from end A to end B");
  knot->excludes(curve);
  simulate->add_option("--rope", simulate_options->rope, "nylon | hose | manila | poly | power")
      ->capture_default_str();
  simulate->add_option("--seed", simulate_options->seed, "Seed of every random choice")
      ->capture_default_str();
  simulate->add_option("--out", simulate_options->out, "Output folder (created if missing)")
      ->required();
  simulate->add_flag("--json", simulate_options->json, "Print the summary as JSON");
  simulate->callback([simulate_options, &action] {
    action = [simulate_options] { return RunSimulate(*simulate_options); };
  });

  auto dataset_options = std::make_shared<DatasetOptions>();
  CLI::App* dataset = app.add_subcommand(
      "dataset",
      "Simulate 5 ropes x 10 knot configurations x K scenes into OUT/<rope>/<NN-knot>/<k>/ "
      "with an index.json; prints how many kept their intended knot type with both ends on "
      "the table in view");
  dataset->add_option("--out", dataset_options->out, "Output folder (created if missing)")
      ->required();
  dataset->add_option("--per-cell", dataset_options->per_cell, "Scenes per rope x knot cell (K)")
      ->capture_default_str();
  dataset->add_option("--seed", dataset_options->seed,
                      "Dataset seed; each scene's seed is derived from it and its cell")
      ->capture_default_str();
  dataset->add_option("--jobs", dataset_options->jobs, "Scenes simulated in parallel")
      ->capture_default_str();
  dataset->add_option("--ropes", dataset_options->ropes,
                      "Only these rope types (comma-separated; default all five)");
  dataset->add_option("--knots", dataset_options->knots,
                      "Only these configurations (comma-separated 1..10 or names; default all ten)");
  dataset->add_flag("--check", dataset_options->check,
                    "Exit 1 unless every scene kept its knot type with its ends in view");
  dataset->add_flag("--json", dataset_options->json, "Print the summary as JSON");
  dataset->callback([dataset_options, &action] {
    action = [dataset_options] { return RunDataset(*dataset_options); };
  });
}

}  // namespace tangled::cli
