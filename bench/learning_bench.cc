// Time of structural SVM training (Eq. 3 of the Tangled paper) on 40 simulated scenes, the
// training set of one fold of the paper's 5-fold cross-validation; issue 6 asks for it to
// take under 5 minutes on the 2-core development machine. Training runs as `tangled
// train` runs it (its defaults: C = 10, 60 cutting-plane iterations, 2 threads), once: one
// iteration takes minutes, so the benchmark is one iteration of wall time.
//
// The 40 scenes: TANGLED_LEARNING_BENCH_DATASET names a `tangled dataset` folder (its first
// 40 labelled scenes), else they are simulated here from fixed seeds (every rope, every
// configuration; that setup is not timed).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>

#include "tangled/learning/dataset.h"
#include "tangled/learning/ground_truth.h"
#include "tangled/learning/training.h"
#include "tangled/perception/perception.h"
#include "tangled/sim/scene.h"

namespace tangled {
namespace {

constexpr int kScenes = 40;

std::vector<learning::LabelledScene> SimulatedScenes() {
  const sim::RopeType ropes[] = {sim::RopeType::kNylon, sim::RopeType::kHose, sim::RopeType::kManila,
                                 sim::RopeType::kPoly, sim::RopeType::kPower};
  std::vector<learning::LabelledScene> scenes;
  for (int k = 0; scenes.size() < kScenes && k < 4 * kScenes; ++k) {
    sim::SceneSpec spec;
    spec.rope = ropes[k % 5];
    spec.configuration = 1 + (k / 5 + k) % 10;  // 8 configurations per rope, all ten covered
    spec.seed = 6100 + static_cast<std::uint64_t>(k);
    learning::LabelledScene s;
    try {
      const sim::Scene scene(spec);
      const sim::RenderedFrame frame = scene.Render();
      const sim::SceneTruth truth = scene.Truth();
      s.perception = perception::Perceive(frame.cloud);
      s.truth = learning::TrueOrdering(s.perception, learning::ParseRopePixels(scene.TruthJson(truth, frame), "truth"));
    } catch (const sim::SimulationError&) {
      continue;
    }
    if (s.truth.ordering.empty()) continue;
    s.path = sim::ToString(spec.rope) + "/" + std::to_string(spec.configuration);
    scenes.push_back(std::move(s));
  }
  return scenes;
}

const std::vector<learning::LabelledScene>& Scenes() {
  static const auto scenes = [] {
    std::vector<learning::LabelledScene> out;
    if (const char* folder = std::getenv("TANGLED_LEARNING_BENCH_DATASET")) {
      learning::DatasetOptions options;
      options.threads = 2;
      learning::Dataset d = learning::LoadDataset(folder, options);
      for (auto& s : d.scenes)
        if (!s.truth.ordering.empty() && out.size() < kScenes) out.push_back(std::move(s));
    } else {
      out = SimulatedScenes();
    }
    return out;
  }();
  return scenes;
}

void TrainBenchmark(benchmark::State& state, const learning::TrainOptions& options) {
  const auto& scenes = Scenes();
  std::vector<const learning::LabelledScene*> pointers;
  for (const auto& s : scenes) pointers.push_back(&s);
  long oracle_calls = 0, passes = 0;
  for (auto _ : state) {
    const learning::TrainResult r = learning::TrainModel(pointers, options);
    oracle_calls = r.svm.oracle_calls;
    passes = r.svm.passes;
    benchmark::DoNotOptimize(r.model.w);
  }
  state.counters["scenes"] = static_cast<double>(pointers.size());
  state.counters["oracle_calls"] = static_cast<double>(oracle_calls);
  state.counters["passes"] = static_cast<double>(passes);
}
learning::TrainOptions CliTrainOptions() {
  learning::TrainOptions options;  // the library's defaults, then `tangled train`'s
  options.svm.max_iterations = 60;
  options.svm.threads = 2;
  return options;
}

void BM_Train40Scenes(benchmark::State& state) { TrainBenchmark(state, CliTrainOptions()); }
BENCHMARK(BM_Train40Scenes)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

// --loss graph --finalists 3 --prior default --c 100 (the configuration docs/LEARNING.md
// reports): the oracle also runs inference's search and judges the graph of its finalists.
void BM_Train40ScenesGraphLoss(benchmark::State& state) {
  learning::TrainOptions options = CliTrainOptions();
  options.loss = learning::TrainingLoss::kGraph;
  options.graph_finalists = 3;
  options.prior = inference::DefaultModel();
  options.svm.c = 100;
  TrainBenchmark(state, options);
}
BENCHMARK(BM_Train40ScenesGraphLoss)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace
}  // namespace tangled
