// The five rope types of the Tangled paper (nylon, hose, manila, poly, power) with the
// physical and sensor parameters the simulator uses for each. The numbers start from
// the table in docs/DESIGN.md ("Simulation"); docs/SIMULATION.md states what they give.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace tangled::sim {

enum class RopeType { kNylon, kHose, kManila, kPoly, kPower };

struct RopeParameters {
  RopeType type = RopeType::kNylon;
  // Diameter of the rope (meters).
  double diameter_m = 0.006;
  // Colour of the rope in the RGB image (0..255).
  std::array<std::uint8_t, 3> color_rgb = {235, 235, 228};
  // Mass per length (kg/m).
  double linear_density_kg_per_m = 0.025;
  // Bending stiffness EI (N m^2): the torque between two links is EI / link length
  // times their bend angle.
  double bending_stiffness_Nm2 = 2e-5;
  // Damping of the bend rate between two links, as a fraction of critical damping of the
  // bend spring (dimensionless, > 0).
  double bending_damping_ratio = 0.7;
  // Plastic memory (s): the rest shape of the bend springs relaxes toward the current
  // shape with this time constant, as real ropes keep the shape they were laid in;
  // 0 = perfectly elastic with a straight rest shape.
  double plastic_relaxation_s = 0.3;
  // Coulomb friction coefficient against the table and against itself.
  double friction = 0.6;
  // Multiplies the Kinect axial depth noise (1 = a matte, smooth surface).
  double depth_noise_factor = 1.0;
  // Probability that a pixel seeing this rope gets no depth reading (IR absorbed by
  // dark surfaces), before edge dropout.
  double surface_dropout = 0.0;
};

// nylon, hose, manila, poly, power: the order of the paper's Table III.
const std::vector<RopeType>& AllRopeTypes();
const RopeParameters& GetRopeParameters(RopeType type);
std::string ToString(RopeType type);
// Parses "nylon", "hose", "manila", "poly" or "power"; throws tangled::Error otherwise.
RopeType ParseRopeType(std::string_view name);

}  // namespace tangled::sim
