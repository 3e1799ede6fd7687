// The rope x knot grid of the commands that run over the paper's design (dataset,
// experiment): comma-separated lists of rope types and knot configurations.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "tangled/core/error.h"
#include "tangled/knot/polyline_csv.h"
#include "tangled/sim/knot_library.h"
#include "tangled/sim/rope_type.h"
#include "tangled/sim/scene.h"

namespace tangled::cli {

// Splits "a,b,,c" into {"a", "b", "c"}.
inline std::vector<std::string> SplitList(const std::string& list) {
  std::vector<std::string> items;
  std::string item;
  for (char c : list + ",") {
    if (c == ',') {
      if (!item.empty()) items.push_back(item);
      item.clear();
    } else {
      item += c;
    }
  }
  return items;
}

// Rope types named in `list` ("nylon,power"); all five when empty. Throws tangled::Error
// naming an unknown type.
inline std::vector<sim::RopeType> RopeList(const std::string& list) {
  std::vector<sim::RopeType> ropes;
  for (const auto& name : SplitList(list)) ropes.push_back(sim::ParseRopeType(name));
  return ropes.empty() ? sim::AllRopeTypes() : ropes;
}

// Configuration ids named in `list` ("1,figure-eight"); all ten when empty. Throws
// tangled::Error naming an unknown configuration.
inline std::vector<int> ConfigurationList(const std::string& list) {
  std::vector<int> ids;
  for (const auto& name : SplitList(list)) ids.push_back(sim::FindConfiguration(name).id);
  if (ids.empty())
    for (const auto& c : sim::KnotConfigurations()) ids.push_back(c.id);
  return ids;
}

// The scene of `--knot N|NAME` or `--curve FILE.csv` (exactly one), `--rope`, `--seed`.
// Throws tangled::Error naming `command` when both or neither are given, or for an
// unknown knot, rope or a bad curve file.
inline sim::SceneSpec SceneSpecOf(const std::string& knot, const std::string& curve, const std::string& rope,
                                  std::uint64_t seed, const std::string& command) {
  if (knot.empty() == curve.empty())
    throw Error(command + " needs exactly one of --knot N|NAME and --curve FILE.csv");
  sim::SceneSpec spec;
  spec.rope = sim::ParseRopeType(rope);
  spec.seed = seed;
  if (!knot.empty()) {
    spec.configuration = sim::FindConfiguration(knot).id;
  } else {
    spec.configuration = 0;
    spec.curve_W = knot::ReadPolylineCsv(curve);
  }
  return spec;
}

// One cell of the grid: a rope type, a configuration and the index of the scene in it.
struct GridCell {
  sim::RopeType rope;
  int configuration = 0;
  int index = 0;
  // The cell's scene: its seed derived from `seed` (sim::CellSeed), so that a grid is
  // reproducible cell by cell whatever the order or the number of jobs.
  sim::SceneSpec Spec(std::uint64_t seed) const {
    sim::SceneSpec spec;
    spec.rope = rope;
    spec.configuration = configuration;
    spec.seed = sim::CellSeed(seed, rope, configuration, index);
    return spec;
  }
  // The cell's folder in a dataset: <rope>/<NN-knot>/<index>, e.g. "nylon/01-loose-overhand/0".
  std::string Folder() const {
    const auto& config = sim::FindConfiguration(std::to_string(configuration));
    char name[64];
    std::snprintf(name, sizeof(name), "%02d-%s", config.id, config.slug.c_str());
    return sim::ToString(rope) + "/" + name + "/" + std::to_string(index);
  }
};

// Every cell of ropes x configurations x per_cell, in that order.
inline std::vector<GridCell> GridCells(const std::string& ropes, const std::string& knots, int per_cell) {
  std::vector<GridCell> cells;
  for (sim::RopeType rope : RopeList(ropes))
    for (int id : ConfigurationList(knots))
      for (int k = 0; k < per_cell; ++k) cells.push_back({rope, id, k});
  return cells;
}

}  // namespace tangled::cli
