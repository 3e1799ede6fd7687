// A simulated scene: one rope of a given type laid on the table from a knot
// configuration (or a user's curve), settled, seen by the Kinect-like camera, with its
// ground truth; and the pick-and-place moves the closed loop asks for.
//
// Same spec and seed, same bytes: everything random is drawn from the spec's seed.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "tangled/core/geometry.h"
#include "tangled/knot/rope.h"
#include "tangled/sim/camera.h"
#include "tangled/sim/knot_library.h"
#include "tangled/sim/lay_on_table.h"
#include "tangled/sim/manipulation.h"
#include "tangled/sim/rope_physics.h"
#include "tangled/sim/rope_type.h"

namespace tangled::sim {

struct SceneSpec {
  RopeType rope = RopeType::kNylon;
  // 1..10 (KnotConfigurations()), or 0 for `curve_W`.
  int configuration = 1;
  // The user's curve when configuration == 0: end A to end B, meters; only which strand
  // is higher at each crossing of its top view matters. It is centred on the table.
  Polyline3 curve_W;
  std::uint64_t seed = 1;
};

struct SceneOptions {
  PhysicsOptions physics;
  SettleOptions settle;
  LayOptions lay;
  CameraOptions camera;
  ExecutionOptions execution;
  // Largest extent of the knot diagrams on the table (m).
  double diagram_extent_x_m = 0.84;
  double diagram_extent_y_m = 0.62;
};

// The ground truth of the scene as it is now.
struct SceneTruth {
  Polyline3 centerline_W;         // joint points, end A to end B
  knot::RopeKnotSummary knot;     // crossings, Gauss code, knot type, ... of the centreline
  bool ends_in_view = false;      // both ends project into the image (margin 5 px) ...
  bool ends_on_table = false;     // ... and lie on the table (or on the rope), not in the air
};

class Scene {
 public:
  // Builds the rope, lays it on the table and settles it; places the camera. Throws
  // tangled::Error for an invalid spec (unknown configuration, a curve too short or too
  // big for the table), SimulationError for a physics failure.
  explicit Scene(const SceneSpec& spec, const SceneOptions& options = {});
  ~Scene();

  const SceneSpec& spec() const { return spec_; }
  const RopeParameters& rope() const { return physics_->rope(); }
  const CameraSetup& camera() const { return camera_; }
  // Puts the camera where `camera` says (its pose in this scene's table frame): a twin of
  // another scene seen from where that scene's camera is. Moves refused as leaving the
  // camera's view are then the same in both.
  void SetCamera(const CameraSetup& camera) { camera_ = camera; }
  RopePhysics& physics() { return *physics_; }
  const RopePhysics& physics() const { return *physics_; }
  const SettleSummary& initial_settle() const { return settle_; }
  // The configuration's intended knot type ("3_1", ...), or that of the input curve.
  const std::string& intended_knot() const { return intended_knot_; }
  // What was added to the user's curve (configuration 0) to centre it on the table
  // (table plane, m): a point p of that curve lies at p + curve_shift_m() in the scene.
  // Zero for a configuration.
  const Vec2& curve_shift_m() const { return curve_shift_m_; }

  // Renders frame number `frame` (its noise is seeded by the spec's seed and `frame`).
  RenderedFrame Render(int frame = 0) const;
  // The same frame into *out with `renderer`'s and *out's buffers reused (no allocation
  // per frame once the sizes are set); bit for bit the same as Render(frame). Both not null.
  void Render(int frame, FrameRenderer* renderer, RenderedFrame* out) const;
  SceneTruth Truth() const;
  // truth.json of the folder format (docs/SIMULATION.md, "truth.json").
  nlohmann::json TruthJson(const SceneTruth& truth, const RenderedFrame& frame) const;
  // scene.svg: top view, rope with gaps at under-crossings, crossings numbered.
  std::string TopViewSvg(const SceneTruth& truth) const;
  // Writes cloud.pcd, depth.png, rgb.png, camera.json, truth.json and scene.svg into
  // `folder` (created if missing), each file atomically. Returns the truth written.
  SceneTruth WriteFolder(const std::filesystem::path& folder, int frame = 0) const;
  // The same for a frame already rendered and the truth already computed (of the scene as
  // it lies now), so that neither is done twice.
  void WriteFolder(const std::filesystem::path& folder, const RenderedFrame& frame, const SceneTruth& truth) const;

  // Called during a move with the simulated time since the move began (s), every
  // `observe_every_s` of it and once at rest; may read physics() (e.g. to record the move).
  using MoveObserver = std::function<void(double move_time_s)>;
  // Executes a pick-and-place (see manipulation.h). Refusals and outcomes are in the
  // result; a physics failure throws SimulationError and leaves the scene unusable.
  ActionOutcome Execute(const PickPlaceAction& action, const MoveObserver& observer = {},
                        double observe_every_s = 0.1);
  // The scene's state (the rope's, see RopePhysics::SaveState, and the count of moves that
  // seeds each frame's noise), and putting it back: a move tried from a restored state
  // does exactly what it would have done from the saved one. Only this scene's states.
  struct State {
    std::shared_ptr<const RopePhysics::State> physics;
    int actions = 0;
  };
  State SaveState() const { return {physics_->SaveState(), actions_}; }
  // Throws tangled::Error for a state of another scene.
  void RestoreState(const State& state);
  // Whether every link projects into the image with `margin_px` to spare.
  bool RopeInView(double margin_px) const;

 private:
  SceneSpec spec_;
  SceneOptions options_;
  std::unique_ptr<RopePhysics> physics_;
  CameraSetup camera_;
  SettleSummary settle_;
  std::string intended_knot_;
  int actions_ = 0;
  Vec2 curve_shift_m_ = Vec2::Zero();
};

// A seed for one cell of a dataset: the same (seed, rope, configuration, index) always
// gives the same value, and different cells give unrelated ones.
std::uint64_t CellSeed(std::uint64_t seed, RopeType rope, int configuration, int index);

// Rope curves (--curve) are read with knot::ReadPolylineCsv (tangled/knot/polyline_csv.h).

}  // namespace tangled::sim
