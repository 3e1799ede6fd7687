// Speed of the simulator: the rope's real-time factor per rope type, building and
// settling a scene, ray casting and rendering a Kinect frame; and the sensor's numbers
// (noise at 0.9 m, dropout per rope type, rope width in pixels) as counters, so one run
// gives every figure of docs/SIMULATION.md.
#include <benchmark/benchmark.h>

#include <cmath>

#include "tangled/sim/camera.h"
#include "tangled/sim/scene.h"

namespace tangled::sim {
namespace {

// Real-time factor of a settled configuration-4 (figure-eight) rope being dragged by one
// gripper: simulated seconds per CPU second (> 1 is faster than real time).
void BM_RopeRealTimeFactor(benchmark::State& state) {
  const RopeType rope = AllRopeTypes()[state.range(0)];
  SceneSpec spec;
  spec.rope = rope;
  spec.configuration = 4;
  spec.seed = 3;
  Scene scene(spec);
  RopePhysics& physics = scene.physics();
  physics.Attach(0, 0.5 * physics.rope_length_m());
  const Vec3 start = physics.GripperPosition(0);
  const int steps = 250;  // 0.5 s of simulated time per iteration
  double simulated = 0;
  int k = 0;
  for (auto _ : state) {
    for (int s = 0; s < steps; ++s, ++k) {
      // A slow circle (2 cm radius, 4 s period) keeps the rope moving and in contact.
      const double a = 2 * M_PI * k * 0.002 / 4.0;
      physics.SetGripperPosition(0, start + Vec3(0.02 * std::cos(a) - 0.02, 0.02 * std::sin(a), 0.02));
      physics.Step(1);
    }
    simulated += steps * 0.002;
  }
  state.counters["links"] = physics.num_links();
  state.counters["sim_s_per_cpu_s"] =
      benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.SetLabel(ToString(rope));
}
BENCHMARK(BM_RopeRealTimeFactor)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);

// Building, laying and settling one scene (what `tangled dataset` does per scene, less
// the file writing).
void BM_BuildScene(benchmark::State& state) {
  const int configuration = static_cast<int>(state.range(0));
  std::uint64_t seed = 1;
  for (auto _ : state) {
    SceneSpec spec;
    spec.rope = RopeType::kManila;
    spec.configuration = configuration;
    spec.seed = seed++;
    Scene scene(spec);
    benchmark::DoNotOptimize(scene.physics().time_s());
  }
}
BENCHMARK(BM_BuildScene)->Arg(1)->Arg(6)->Arg(10)->Unit(benchmark::kMillisecond)->Iterations(3);

struct Frame {
  Scene scene;
  std::vector<Capsule> capsules;
  Frame() : scene(MakeSpec()), capsules(scene.physics().Capsules()) {}
  static SceneSpec MakeSpec() {
    SceneSpec spec;
    spec.rope = RopeType::kHose;
    spec.configuration = 10;
    spec.seed = 2;
    return spec;
  }
};
const Frame& SharedFrame() {
  static const Frame frame;
  return frame;
}

void BM_RayCast640x480(benchmark::State& state) {
  const Frame& f = SharedFrame();
  for (auto _ : state) benchmark::DoNotOptimize(RayCast(f.capsules, f.scene.camera()));
  state.counters["capsules"] = static_cast<double>(f.capsules.size());
}
BENCHMARK(BM_RayCast640x480)->Unit(benchmark::kMillisecond);

// The whole frame: ray cast, Kinect noise, dropout, RGB, organised cloud.
void BM_RenderFrame640x480(benchmark::State& state) {
  const Frame& f = SharedFrame();
  std::uint64_t seed = 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(RenderFrame(f.capsules, f.scene.rope(), f.scene.camera(), {}, seed++));
  }
}
BENCHMARK(BM_RenderFrame640x480)->Unit(benchmark::kMillisecond);

// The same frames with a FrameRenderer and one RenderedFrame reused from frame to frame,
// as the closed loop and the dataset render (bit for bit the same output).
void BM_RenderFrameReused640x480(benchmark::State& state) {
  const Frame& f = SharedFrame();
  FrameRenderer renderer;
  RenderedFrame frame;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    renderer.Render(f.capsules, f.scene.rope(), f.scene.camera(), {}, seed++, &frame);
    benchmark::DoNotOptimize(frame.depth.depth.data());
  }
}
BENCHMARK(BM_RenderFrameReused640x480)->Unit(benchmark::kMillisecond);

// Sensor numbers. A straight rope of each type on the table, camera 0.9 m straight down.
std::vector<Capsule> StraightRope(double diameter_m) {
  std::vector<Capsule> capsules;
  for (int i = 0; i < 20; ++i) {
    Capsule c;
    c.radius_m = 0.5 * diameter_m;
    c.length_m = 0.02;
    c.s0_m = 0.02 * i;
    c.p0_W = Vec3(-0.2 + 0.02 * i, 0, c.radius_m);
    c.p1_W = c.p0_W + Vec3(0.02, 0, 0);
    capsules.push_back(c);
  }
  return capsules;
}

void BM_SensorNumbers(benchmark::State& state) {
  const RopeType type = AllRopeTypes()[state.range(0)];
  const RopeParameters& rope = GetRopeParameters(type);
  const CameraSetup camera = LookDownAt(CameraOptions{}, 0.9, 0.0, 0.0, 0.0, Vec3::Zero());
  const auto capsules = StraightRope(rope.diameter_m);
  const RayCastImage cast = RayCast(capsules, camera);
  double table_sum = 0, table_sum2 = 0, rope_missing = 0, rope_seen = 0;
  std::uint64_t seed = 1;
  long table_n = 0;
  for (auto _ : state) {
    const RenderedFrame f = RenderFrame(capsules, rope, camera, {}, seed++);
    for (std::size_t i = 0; i < cast.link.size(); ++i) {
      if (cast.link[i] >= 0) {
        ++rope_seen;
        rope_missing += f.depth.depth[i] == 0;
      } else if (cast.link[i] == -1 && f.depth.depth[i] != 0 && i % 640 < 200) {
        const double e = f.depth.depth[i] - cast.depth_m[i] * 1000.0;  // mm
        table_sum += e;
        table_sum2 += e * e;
        ++table_n;
      }
    }
  }
  // Width across the rope (pixels) in the column through the rope's middle.
  int width = 0;
  for (int v = 0; v < cast.height; ++v) width += cast.link[static_cast<std::size_t>(v) * cast.width + 320] >= 0;
  const double mean = table_sum / table_n;
  state.counters["table_sigma_mm_at_0.9m"] = std::sqrt(table_sum2 / table_n - mean * mean);
  state.counters["model_sigma_mm"] = 1.425e-3 * 0.81 * 1000;
  state.counters["rope_dropout"] = rope_missing / rope_seen;
  state.counters["rope_width_px"] = width;
  state.SetLabel(ToString(type));
}
BENCHMARK(BM_SensorNumbers)->DenseRange(0, 4)->Iterations(20)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace tangled::sim
