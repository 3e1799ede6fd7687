#include "tangled/sim/rope_type.h"

#include <map>

#include "tangled/core/error.h"

namespace tangled::sim {
namespace {

// Linear densities are those of the real ropes (solid braid nylon ~0.025 kg/m at 6 mm,
// a 14 mm garden hose ~0.12 kg/m, 10 mm manila ~0.07 kg/m, 8 mm polypropylene, which
// floats, ~0.03 kg/m, an 8 mm two-core power cord ~0.08 kg/m). EI is chosen so the
// types rank as the design table says: nylon/poly low, manila/power medium, hose high.
std::map<RopeType, RopeParameters> MakeTable() {
  std::map<RopeType, RopeParameters> t;
  RopeParameters p;
  p.type = RopeType::kNylon;
  p.plastic_relaxation_s = 0.3;
  p.diameter_m = 0.006;
  p.color_rgb = {236, 236, 228};
  p.linear_density_kg_per_m = 0.025;
  p.bending_stiffness_Nm2 = 1.5e-5;
  p.friction = 0.6;
  p.depth_noise_factor = 1.0;
  p.surface_dropout = 0.0;
  t[p.type] = p;

  p = {};
  p.type = RopeType::kHose;
  p.plastic_relaxation_s = 1.5;
  p.diameter_m = 0.014;
  p.color_rgb = {40, 150, 60};
  p.linear_density_kg_per_m = 0.12;
  p.bending_stiffness_Nm2 = 6e-4;
  p.friction = 0.9;
  p.depth_noise_factor = 1.0;
  p.surface_dropout = 0.0;
  t[p.type] = p;

  p = {};
  p.type = RopeType::kManila;
  p.plastic_relaxation_s = 0.4;
  p.diameter_m = 0.010;
  p.color_rgb = {196, 160, 104};
  p.linear_density_kg_per_m = 0.07;
  p.bending_stiffness_Nm2 = 1.5e-4;
  p.friction = 1.0;
  p.depth_noise_factor = 1.6;  // rough, hairy fibres scatter the IR pattern
  p.surface_dropout = 0.02;
  t[p.type] = p;

  p = {};
  p.type = RopeType::kPoly;
  p.plastic_relaxation_s = 0.3;
  p.diameter_m = 0.008;
  p.color_rgb = {40, 80, 200};
  p.linear_density_kg_per_m = 0.03;
  p.bending_stiffness_Nm2 = 2e-5;
  p.friction = 0.4;
  p.depth_noise_factor = 1.0;
  p.surface_dropout = 0.0;
  t[p.type] = p;

  p = {};
  p.type = RopeType::kPower;
  p.plastic_relaxation_s = 0.6;
  p.diameter_m = 0.008;
  p.color_rgb = {22, 22, 24};
  p.linear_density_kg_per_m = 0.08;
  p.bending_stiffness_Nm2 = 1.2e-4;
  p.friction = 0.7;
  p.depth_noise_factor = 1.2;
  p.surface_dropout = 0.35;  // black PVC absorbs much of the Kinect's IR pattern
  t[p.type] = p;
  return t;
}

}  // namespace

const std::vector<RopeType>& AllRopeTypes() {
  static const std::vector<RopeType> all = {RopeType::kNylon, RopeType::kHose,
                                            RopeType::kManila, RopeType::kPoly,
                                            RopeType::kPower};
  return all;
}

const RopeParameters& GetRopeParameters(RopeType type) {
  static const std::map<RopeType, RopeParameters> table = MakeTable();
  return table.at(type);
}

std::string ToString(RopeType type) {
  switch (type) {
    case RopeType::kNylon: return "nylon";
    case RopeType::kHose: return "hose";
    case RopeType::kManila: return "manila";
    case RopeType::kPoly: return "poly";
    case RopeType::kPower: return "power";
  }
  return "unknown";
}

RopeType ParseRopeType(std::string_view name) {
  for (RopeType t : AllRopeTypes()) {
    if (ToString(t) == name) return t;
  }
  throw Error("rope type '" + std::string(name) +
              "' is unknown; expected nylon, hose, manila, poly or power");
}

}  // namespace tangled::sim
