// tangled train / tangled eval: bad input gets one-line errors and no model file; a tiny
// simulated dataset trains, writes a model `tangled infer` can read, and evaluates.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "../test_util.h"
#include "tangled/core/atomic_file.h"
#include "tangled/inference/score.h"

namespace tangled {
namespace {

using testing_util::FreshDir;
using testing_util::RunCli;

// Cutting-plane iterations of the end-to-end run: fewer under AddressSanitizer (5x slower),
// where the point is memory errors, not the fit.
#ifdef __SANITIZE_ADDRESS__
constexpr int kTrainIterations = 2, kFoldIterations = 1;
#else
constexpr int kTrainIterations = 5, kFoldIterations = 3;
#endif

TEST(LearningCli, MissingDatasetIsAnErrorNamingIt) {
  const auto dir = FreshDir("learning_cli_missing");
  const auto r = RunCli("train " + (dir / "nope").string() + " --out " + (dir / "m.json").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("nope"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "m.json"));
  const auto e = RunCli("eval " + (dir / "nope").string());
  EXPECT_EQ(e.exit_code, 1);
  EXPECT_NE(e.err.find("no such dataset folder"), std::string::npos) << e.err;
}

TEST(LearningCli, FolderWithoutIndexOrScenesIsAnError) {
  const auto dir = FreshDir("learning_cli_empty");
  auto r = RunCli("train " + dir.string() + " --out " + (dir / "m.json").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("index.json"), std::string::npos) << r.err;
  WriteFileAtomically(dir / "index.json", R"({"seed": 1, "scenes": []})");
  r = RunCli("eval " + dir.string() + " --json");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no scenes"), std::string::npos) << r.err;
  WriteFileAtomically(dir / "index.json", "{not json");
  r = RunCli("eval " + dir.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("not valid JSON"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
}

TEST(LearningCli, BadOptionsAreRefused) {
  const auto dir = FreshDir("learning_cli_options");
  WriteFileAtomically(dir / "index.json", R"({"seed": 1, "scenes": []})");
  auto r = RunCli("train " + dir.string() + " --out " + (dir / "m.json").string() + " --c -1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--c"), std::string::npos) << r.err;
  r = RunCli("train " + dir.string() + " --out " + (dir / "m.json").string() + " --c abc");
  EXPECT_EQ(r.exit_code, 2);
  r = RunCli("eval " + dir.string() + " --folds 1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--folds"), std::string::npos) << r.err;
  r = RunCli("eval " + dir.string() + " --folds 5 --model m.json");
  EXPECT_EQ(r.exit_code, 2);
  r = RunCli("train " + dir.string() + " --out " + (dir / "m.json").string() + " --loss hinge");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--loss = hinge"), std::string::npos) << r.err;
  r = RunCli("eval " + dir.string() + " --folds 2 --loss graph --surrogate graph");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--surrogate = graph"), std::string::npos) << r.err;
  r = RunCli("eval " + dir.string() + " --folds 2 --loss graph --finalists 0");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--finalists = 0"), std::string::npos) << r.err;
  r = RunCli("eval " + dir.string() + " --folds 2 --prior " + (dir / "no_model.json").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no_model.json"), std::string::npos) << r.err;
  for (const char* scale : {"phi12=3", "phi10=0", "phi10=x", "phi10", "phi10=5,phi11=-1"}) {
    r = RunCli("eval " + dir.string() + " --folds 2 --weight-scale " + scale);
    EXPECT_EQ(r.exit_code, 1) << scale;
    EXPECT_NE(r.err.find("--weight-scale"), std::string::npos) << r.err;
  }
  r = RunCli("train " + dir.string() + " --out " + (dir / "no_folder" / "m.json").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "m.json"));
}

void ExpectTableJson(const nlohmann::json& j, int scenes) {
  for (const char* key : {"loss", "int_graph", "nodes", "purity"}) {
    ASSERT_TRUE(j.contains(key)) << key;
    EXPECT_GE(j[key].get<double>(), 0.0);
    EXPECT_LE(j[key].get<double>(), 1.0);
  }
  EXPECT_EQ(j["scenes"].get<int>(), scenes);
  EXPECT_TRUE(j["by_rope"].contains("nylon"));
  EXPECT_TRUE(j["by_difficulty"].contains("easy"));
  EXPECT_TRUE(j["by_difficulty"].contains("medium"));
  EXPECT_EQ(j["per_scene"].size(), static_cast<std::size_t>(scenes));
  // Every simulated scene has rope segments, so purity is measured on some.
  EXPECT_GT(j["rope_segments"].get<long>(), 0);
}

// Two scenes (nylon, configurations 1 and 4): train, read the model back, evaluate it and
// cross-validate with two folds, each scene tested by the model trained on the other.
TEST(LearningCli, TinyDatasetTrainsAndEvaluates) {
  const auto dir = FreshDir("learning_cli_tiny");
  const auto data = dir / "data";
  auto r = RunCli("dataset --out " + data.string() + " --per-cell 1 --ropes nylon --knots 1,4 --seed 9071");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto model = dir / "model.json";
  r = RunCli("train " + data.string() + " --out " + model.string() + " --iterations " + std::to_string(kTrainIterations) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["scenes"].get<int>(), 2);
  const inference::Model m = inference::ReadModel(model);
  EXPECT_GT(m.w[0], 0.0);  // including a rope segment must pay: phi1 has a positive weight

  r = RunCli("eval " + data.string() + " --model " + model.string() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ExpectTableJson(nlohmann::json::parse(r.out), 2);

  r = RunCli("eval " + data.string() + " --folds 2 --iterations " + std::to_string(kFoldIterations) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto cv = nlohmann::json::parse(r.out);
  ExpectTableJson(cv, 2);
  ASSERT_EQ(cv["cross_validation"]["fold_scenes"].size(), 2u);
  EXPECT_EQ(cv["cross_validation"]["fold_scenes"][0].size(), 1u);
  for (const auto& s : cv["per_scene"]) EXPECT_TRUE(s.contains("fold"));
  EXPECT_EQ(cv["cross_validation"]["loss"], "eq2");
  EXPECT_TRUE(cv["cross_validation"]["prior"].is_null());

  // The graph loss (its search's surrogate the strand-jump loss) from the shipped weights:
  // each fold's weights start from them.
  r = RunCli("eval " + data.string() + " --folds 2 --loss graph --surrogate jumps --finalists 3 --prior default "
             "--c 0.001 --iterations " + std::to_string(kFoldIterations) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto cv_prior = nlohmann::json::parse(r.out);
  ExpectTableJson(cv_prior, 2);
  EXPECT_EQ(cv_prior["cross_validation"]["loss"], "graph");
  EXPECT_EQ(cv_prior["cross_validation"]["surrogate"], "jumps");
  EXPECT_EQ(cv_prior["cross_validation"]["finalists"], 3);
  EXPECT_EQ(cv_prior["cross_validation"]["prior"], "default");
  const inference::Model shipped = inference::DefaultModel();
  for (const auto& w : cv_prior["cross_validation"]["fold_weights"])
    EXPECT_NEAR(w["phi1"].get<double>(), shipped.w[0], 0.05) << w;  // a small C keeps them near the prior

  r = RunCli("eval " + data.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| **average** |"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace tangled
