// Timing of `tangled infer` on 640x480 synthetic frames (tests/perception/synthetic_scene.h)
// and on frames of the simulator,
// single thread: each stage alone, the whole pipeline, and how the ordering's time grows
// with the rope's length (segment count). The target is 33 ms per frame (a 30 Hz camera).
// Counters: segments, ordered segments, particle-filter iterations, peak resident memory.
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <map>
#include <vector>

#include "perception/synthetic_scene.h"
#include "tangled/inference/infer.h"
#include "tangled/perception/perception.h"
#include "tangled/sim/scene.h"

namespace tangled {
namespace {

const synthetic::Scene& Frame(int kind) {
  static std::map<int, synthetic::Scene> frames;
  auto it = frames.find(kind);
  if (it != frames.end()) return it->second;
  synthetic::SceneOptions o;
  o.seed = 7;
  o.rope_diameter_m = 0.008;
  o.camera_tilt_deg = 10;
  synthetic::Curve2 curve;
  if (kind == 0) {
    curve = synthetic::Trefoil(0.05);
  } else {
    // Random curves of growing length (kind x 0.4 m) with well separated crossings.
    for (std::uint32_t s = 100 * kind;; ++s) {
      curve = synthetic::RandomCurve(s, 0.4 * kind);
      if (synthetic::WellSeparated(curve.points, o.rope_diameter_m)) break;
    }
  }
  return frames[kind] = synthetic::Render(
             synthetic::LayOnTable(curve, o.rope_diameter_m, synthetic::Stacking::kRandom), o);
}

double PeakRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;  // Linux reports kilobytes
}

void BM_TablePlane(benchmark::State& state) {
  const auto& frame = Frame(0);
  for (auto _ : state) benchmark::DoNotOptimize(perception::FitTablePlane(frame.cloud.xyz));
}
BENCHMARK(BM_TablePlane)->Unit(benchmark::kMillisecond);

// Table + rope points + segmentation, with each stage's own time as a counter.
void BM_Perception(benchmark::State& state) {
  const auto& frame = Frame(0);
  double table = 0, points = 0, segmentation = 0, segments = 0;
  for (auto _ : state) {
    const auto r = perception::Perceive(frame.cloud);
    table += r.table_ms;
    points += r.rope_points_ms;
    segmentation += r.segmentation_ms;
    segments = static_cast<double>(r.segments.segments.size());
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["table_ms"] = table / n;
  state.counters["rope_points_ms"] = points / n;
  state.counters["segmentation_ms"] = segmentation / n;
  state.counters["segments"] = segments;
}
BENCHMARK(BM_Perception)->Unit(benchmark::kMillisecond);

// The particle filter alone on the frame's segments.
void BM_Ordering(benchmark::State& state) {
  const auto& frame = Frame(static_cast<int>(state.range(0)));
  const auto perceived = perception::Perceive(frame.cloud);
  const inference::Scorer scorer(perceived.segments, inference::DefaultModel());
  double iterations = 0, ordered = 0;
  for (auto _ : state) {
    const auto r = inference::RunParticleFilter(scorer, perceived.segments);
    iterations += r.summary.iterations;
    ordered = static_cast<double>(r.best.size());
  }
  state.counters["segments"] = static_cast<double>(perceived.segments.segments.size());
  state.counters["ordered"] = ordered;
  state.counters["iterations"] = iterations / static_cast<double>(state.iterations());
}
// 0: the overhand knot; 1..5: random ropes 0.4 m .. 2.0 m long.
BENCHMARK(BM_Ordering)->Arg(0)->Arg(1)->Arg(2)->Arg(3)->Arg(4)->Arg(5)->Unit(benchmark::kMillisecond);

// Everything `tangled infer` does after reading the file.
void BM_InferTotal(benchmark::State& state) {
  const auto& frame = Frame(0);
  double crossings = 0;
  for (auto _ : state) {
    const auto r = inference::InferRope(frame.cloud, inference::DefaultModel());
    crossings = static_cast<double>(r.knot.crossings.size());
  }
  state.counters["crossings"] = crossings;
  state.counters["peak_rss_MB"] = PeakRssMb();
}
BENCHMARK(BM_InferTotal)->Unit(benchmark::kMillisecond);

const io::PointCloud& SimulatedCloud(int configuration, int rope) {
  static std::map<std::pair<int, int>, sim::RenderedFrame> frames;
  const auto key = std::make_pair(configuration, rope);
  if (!frames.count(key)) {
    sim::SceneSpec spec;
    spec.configuration = configuration;
    spec.rope = sim::AllRopeTypes()[rope];
    spec.seed = 1;
    frames[key] = sim::Scene(spec).Render(0);
  }
  return frames[key].cloud;
}

// CPU time of this thread (ms): the machine is shared, and wall time there counts the
// waits for the other jobs too.
double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// `tangled infer` on frames of the simulator (settled scenes seen by its Kinect-like
// camera, 640x480): configuration (1..10) x rope (0 nylon, 1 hose, 4 power), seed 1.
// The benchmark's time is InferRope's; the counters are the median CPU time of each
// stage over the runs (the stages run once more each, separately, to time them: table =
// FitTablePlane, segmentation = SegmentRope on the rope points, rope_points = the rest of
// Perceive; ordering = Scorer + RunParticleFilter; crossings = polyline, over/under and
// knot analysis), the scene's size, the filter's iterations, and the time of each move
// (m1..m9, CPU of the last run's filter, from its summary; m9 is 0 unless
// ParticleFilterOptions::extend_ends) and of the greedy start.
void BM_InferSimulatedFrame(benchmark::State& state) {
  const io::PointCloud& cloud = SimulatedCloud(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const inference::Model model = inference::DefaultModel();
  std::vector<double> table, rope_points, segmentation, ordering, crossings, total;
  inference::InferResult r;
  for (auto _ : state) {
    double t = ThreadCpuMs();
    r = inference::InferRope(cloud, model);
    total.push_back(ThreadCpuMs() - t);
    state.PauseTiming();
    t = ThreadCpuMs();
    const auto perceived = perception::Perceive(cloud);
    const double perceive = ThreadCpuMs() - t;
    t = ThreadCpuMs();
    benchmark::DoNotOptimize(perception::FitTablePlane(cloud.xyz));
    table.push_back(ThreadCpuMs() - t);
    perception::SegmentationOptions so;
    so.height_noise_m = perceived.height_noise_m;
    t = ThreadCpuMs();
    benchmark::DoNotOptimize(perception::SegmentRope(perceived.rope_points_W, so));
    segmentation.push_back(ThreadCpuMs() - t);
    rope_points.push_back(perceive - table.back() - segmentation.back());
    t = ThreadCpuMs();
    const inference::Scorer scorer(perceived.segments, model);
    const auto filtered = inference::RunParticleFilter(scorer, perceived.segments);
    ordering.push_back(ThreadCpuMs() - t);
    t = ThreadCpuMs();
    Polyline3 rope = inference::RopePolyline(perceived.segments, filtered.best);
    std::vector<inference::CrossingEvidence> evidence;
    benchmark::DoNotOptimize(inference::JudgeCrossings(
        &rope, perceived.rope_points_W, perceived.segments.rope_diameter_m, {}, &evidence));
    crossings.push_back(ThreadCpuMs() - t);
    state.ResumeTiming();
  }
  state.counters["table_ms"] = Median(table);
  state.counters["rope_points_ms"] = Median(rope_points);
  state.counters["segmentation_ms"] = Median(segmentation);
  state.counters["ordering_ms"] = Median(ordering);
  state.counters["crossings_ms"] = Median(crossings);
  state.counters["total_ms"] = Median(total);
  state.counters["iterations"] = r.filter.summary.iterations;
  state.counters["initial_ms"] = r.filter.summary.initial_ms;
  state.counters["polish_ms"] = r.filter.summary.polish_ms;
  for (int m = 0; m < inference::kNumMoves; ++m) {
    // Appended, not "m" + ... + "_ms": GCC 12 warns (-Wrestrict) on that inlined concatenation.
    std::string name = "m";
    name += std::to_string(m + 1);
    name += "_ms";
    state.counters[name] = r.filter.summary.move_ms[m];
  }
  state.counters["segments"] = static_cast<double>(r.perception.segments.segments.size());
  state.counters["rope_pts"] = static_cast<double>(r.perception.rope_points_W.size());
  state.counters["crossings"] = static_cast<double>(r.knot.crossings.size());
  state.counters["peak_rss_MB"] = PeakRssMb();
}
BENCHMARK(BM_InferSimulatedFrame)
    ->Args({1, 0})->Args({4, 0})->Args({7, 0})->Args({10, 0})->Args({1, 1})->Args({10, 1})->Args({1, 4})->Args({10, 4})
    ->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

}  // namespace
}  // namespace tangled
