// The rope x knot grid of the commands that run over the paper's design (dataset,
// experiment): comma-separated lists of rope types and knot configurations.
#pragma once

#include <string>
#include <vector>

#include "tangled/sim/knot_library.h"
#include "tangled/sim/rope_type.h"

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

}  // namespace tangled::cli
