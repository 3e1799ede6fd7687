// The evaluation of issue 5 on a simulator dataset (`tangled dataset --out DIR
// --per-cell 4 --seed S`: 5 ropes x 10 knots x 4 scenes), with the default model:
// intersection graph correct, the paper's Nodes metric and segment purity, by rope and
// difficulty like Table II. The metrics are the learning module's (`tangled eval`), the
// one implementation of them; this test asserts the issue's targets on them.
//
// Needs the dataset: set TANGLED_SIM_EVAL_DIR to its folder, else the test is skipped
// (simulating 200 scenes takes minutes, too long for the unit tests).
#include <gtest/gtest.h>

#include <cstdlib>

#include "tangled/inference/score.h"
#include "tangled/learning/dataset.h"
#include "tangled/learning/evaluation.h"

namespace tangled::inference {
namespace {

TEST(SimulatorEvaluation, MeetsTheIssueTargetsOnAFreshDataset) {
  const char* dir = std::getenv("TANGLED_SIM_EVAL_DIR");
  if (!dir) GTEST_SKIP() << "set TANGLED_SIM_EVAL_DIR to a `tangled dataset` folder";
  const learning::Dataset dataset = learning::LoadDataset(dir);
  ASSERT_FALSE(dataset.scenes.empty()) << "no scene in " << dir;
  learning::EvaluationOptions options;
  options.threads = 2;
  const auto scores = learning::EvaluateModel(dataset, DefaultModel(), options);
  const std::string table = learning::ScoresMarkdown(scores);
  std::printf("\n%s", table.c_str());
  RecordProperty("table", table);
  const auto all = learning::ScoresJson(scores);
  EXPECT_GE(all["int_graph"].get<double>(), 0.85);
  EXPECT_GE(all["nodes"].get<double>(), 0.95);
  EXPECT_GE(all["purity"].get<double>(), 0.95);
}

}  // namespace
}  // namespace tangled::inference
