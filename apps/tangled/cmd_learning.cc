// tangled train DATASET --out MODEL: structural SVM training of the score weights w
// (§IV-B of the Tangled paper) on a simulator dataset; tangled eval DATASET: the offline
// evaluation of §VII-A (Table II), of one model or by k-fold cross-validation.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.h"
#include "tangled/core/atomic_file.h"
#include "tangled/core/error.h"
#include "tangled/inference/score.h"
#include "tangled/learning/dataset.h"
#include "tangled/learning/evaluation.h"
#include "tangled/learning/training.h"

namespace tangled::cli {
namespace {

struct LearningCliOptions {
  std::string dataset;
  std::string out;
  std::string model;
  int folds = 0;
  double c = 10.0;
  double epsilon = 1e-3;
  int iterations = 60;
  int threads = 2;
  std::uint32_t seed = 1;
  bool oracle_inference = false;
  std::string loss = "eq2";
  std::string surrogate = "jumps";  // --loss graph: the search's loss
  int finalists = 8;                // --loss graph: orderings judged by the graph per oracle call
  std::string prior;  // model file, "default" for the shipped model; empty = none
  std::string weight_scale;  // "phi10=5,phi11=5": TrainOptions::weight_scale; empty = all 1
  bool extend_ends = inference::ParticleFilterOptions{}.extend_ends;  // eval: m9 in the filter ...
  bool polish_extend_ends = inference::ParticleFilterOptions{}.polish_extend_ends;  // ... and in the polish
  bool json = false;
};

bool Terminal() { return ::isatty(::fileno(stderr)) == 1; }

std::string Number(double v) {
  char text[40];
  std::snprintf(text, sizeof(text), "%g", v);
  return text;
}

learning::TrainOptions TrainOptionsFrom(const LearningCliOptions& o) {
  if (!(o.c > 0) || !std::isfinite(o.c)) throw Error("--c = " + Number(o.c) + "; must be > 0");
  if (!(o.epsilon > 0) || !std::isfinite(o.epsilon))
    throw Error("--epsilon = " + Number(o.epsilon) + "; must be > 0");
  if (o.iterations < 1) throw Error("--iterations = " + std::to_string(o.iterations) + "; must be >= 1");
  if (o.threads < 1) throw Error("--threads = " + std::to_string(o.threads) + "; must be >= 1");
  learning::TrainOptions t;
  t.svm.c = o.c;
  t.svm.epsilon = o.epsilon;
  t.svm.max_iterations = o.iterations;
  t.svm.threads = o.threads;
  t.svm.progress = Terminal();
  t.seed = o.seed;
  t.oracle_adds_inference = o.oracle_inference;
  try {
    t.loss = learning::ParseTrainingLoss(o.loss);
  } catch (const Error&) {
    throw Error("--loss = " + o.loss + "; must be eq2, jumps or graph");
  }
  if (o.surrogate != "eq2" && o.surrogate != "jumps")
    throw Error("--surrogate = " + o.surrogate + "; must be eq2 or jumps");
  t.graph_surrogate = learning::ParseTrainingLoss(o.surrogate);
  if (o.finalists < 1) throw Error("--finalists = " + std::to_string(o.finalists) + "; must be >= 1");
  t.graph_finalists = o.finalists;
  if (!o.prior.empty()) t.prior = o.prior == "default" ? inference::DefaultModel() : inference::ReadModel(o.prior);
  if (t.prior && t.prior->description.empty()) t.prior->description = o.prior;
  // --weight-scale phiK=S[,phiK=S...]
  std::size_t at = 0;
  while (at < o.weight_scale.size()) {
    std::size_t end = o.weight_scale.find(',', at);
    if (end == std::string::npos) end = o.weight_scale.size();
    const std::string item = o.weight_scale.substr(at, end - at);
    at = end + 1;
    const std::size_t eq = item.find('=');
    const std::string name = item.substr(0, eq);
    const int k = inference::FeatureIndex(name);
    double scale = 0;
    try {
      std::size_t used = 0;
      if (eq != std::string::npos) scale = std::stod(item.substr(eq + 1), &used);
      if (eq == std::string::npos || used != item.size() - eq - 1) scale = 0;
    } catch (const std::exception&) {
      scale = 0;
    }
    if (k < 0 || !(scale > 0) || !std::isfinite(scale))
      throw Error("--weight-scale: '" + item + "'; must be phiK=S with K in 1.." +
                  std::to_string(inference::kNumFeatures) + " and S > 0");
    t.weight_scale[k] = scale;
  }
  return t;
}

learning::Dataset Load(const LearningCliOptions& o) {
  learning::DatasetOptions d;
  d.threads = o.threads;
  d.progress = Terminal();
  learning::Dataset dataset = learning::LoadDataset(o.dataset, d);
  for (const auto& s : dataset.skipped) std::fprintf(stderr, "skipped %s\n", s.c_str());
  for (const auto& s : dataset.unlabelled) std::fprintf(stderr, "no ground truth for %s\n", s.c_str());
  return dataset;
}

nlohmann::json WeightsJson(const inference::Model& m) {
  nlohmann::json w = nlohmann::json::object();
  for (int k = 0; k < inference::kNumFeatures; ++k) w[inference::FeatureName(k)] = m.w[k];
  return w;
}

int RunTrain(const LearningCliOptions& o) {
  const learning::TrainOptions train = TrainOptionsFrom(o);
  // Fail on an unwritable output before minutes of training.
  const std::filesystem::path out(o.out);
  const auto parent = out.has_parent_path() ? out.parent_path() : std::filesystem::path(".");
  if (!std::filesystem::is_directory(parent)) throw Error(o.out + ": the folder " + parent.string() + " does not exist");
  if (std::filesystem::is_directory(out)) throw Error(o.out + ": is a folder, not a model file");
  const learning::Dataset dataset = Load(o);
  std::vector<const learning::LabelledScene*> scenes;
  for (const auto& s : dataset.scenes) scenes.push_back(&s);
  learning::TrainResult r = learning::TrainModel(scenes, train);
  r.model.description += ", dataset " + o.dataset;
  WriteFileAtomically(out, inference::ModelToJson(r.model));
  if (o.json) {
    PrintJson({{"model", o.out},
               {"weights", WeightsJson(r.model)},
               {"scenes", scenes.size()},
               {"seconds", r.seconds},
               {"objective", r.svm.objective},
               {"oracle_calls", r.svm.oracle_calls},
               {"summary", r.svm.summary}});
  } else {
    std::cout << "trained on " << scenes.size() << " scenes in " << r.seconds << " s: " << r.svm.summary << "\n"
              << "wrote " << o.out << "\n";
  }
  return 0;
}

int RunEval(const LearningCliOptions& o) {
  learning::EvaluationOptions eval;
  eval.threads = o.threads;
  eval.infer.filter.extend_ends = o.extend_ends;
  eval.infer.filter.polish_extend_ends = o.polish_extend_ends;
  eval.progress = Terminal();
  nlohmann::json j;
  std::string how;
  if (o.folds > 0) {
    const learning::TrainOptions train = TrainOptionsFrom(o);
    const learning::Dataset dataset = Load(o);
    const auto cv = learning::CrossValidate(dataset, o.folds, o.seed, train, eval);
    j = learning::ScoresJson(cv.scores);
    nlohmann::json models = nlohmann::json::array();
    for (const auto& m : cv.models) models.push_back(WeightsJson(m));
    j["cross_validation"] = {{"folds", o.folds},
                             {"seed", o.seed},
                             {"c", o.c},
                             {"loss", o.loss},
                             {"prior", o.prior.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.prior)},
                             {"weight_scale", o.weight_scale},
                             {"fold_scenes", cv.folds},
                             {"fold_weights", models},
                             {"train_seconds", cv.train_seconds}};
    if (o.loss == "graph") {
      j["cross_validation"]["surrogate"] = o.surrogate;
      j["cross_validation"]["finalists"] = o.finalists;
    }
    char line[256];
    std::snprintf(line, sizeof(line), "%d-fold cross-validation (seed %u, C = %g, training loss %s%s, held-out folds)",
                  o.folds, static_cast<unsigned>(o.seed), o.c, o.loss.c_str(),
                  o.prior.empty() ? "" : (", prior " + o.prior).c_str());
    how = line;
    if (!o.json) std::cout << "Table II, " << how << ":\n\n" << learning::ScoresMarkdown(cv.scores);
  } else {
    const inference::Model model = o.model.empty() ? inference::DefaultModel() : inference::ReadModel(o.model);
    const learning::Dataset dataset = Load(o);
    const auto scores = learning::EvaluateModel(dataset, model, eval);
    j = learning::ScoresJson(scores);
    j["model"] = o.model.empty() ? "default" : o.model;
    how = "model " + (o.model.empty() ? std::string("default (data/models/default.json)") : o.model);
    if (!o.json) std::cout << "Table II, " << how << ":\n\n" << learning::ScoresMarkdown(scores);
  }
  j["dataset"] = o.dataset;
  if (o.json) PrintJson(j);
  return 0;
}

// --loss and --prior, the same for `train` and for the training of `eval --folds`.
void AddLossOptions(CLI::App* cmd, LearningCliOptions* o) {
  cmd->add_option("--loss", o->loss,
                  "Training loss: eq2 (the paper's Eq. 2) or jumps (links that jump between strands, "
                  "left-out stretches and misplaced ends: aligned with the intersection graph) or graph "
                  "(the intersection graph's own error, Int. Graph and Nodes, on the oracle's finalists)")
      ->capture_default_str();
  cmd->add_option("--surrogate", o->surrogate,
                  "With --loss graph: the loss (eq2 or jumps) the separation oracle's search adds to w.phi "
                  "to find its finalists")
      ->capture_default_str();
  cmd->add_option("--finalists", o->finalists,
                  "With --loss graph: the search's best distinct orderings judged by the graph per oracle call "
                  "(inference's own answer is always added)")
      ->capture_default_str();
  cmd->add_option("--prior", o->prior,
                  "Regularise towards these weights (a model file, or 'default' for the shipped "
                  "model) instead of towards 0")
      ->capture_default_str();
  cmd->add_option("--weight-scale", o->weight_scale,
                  "phiK=S[,phiK=S...]: let training move weight K S times as far for the same cost "
                  "(regulariser ((w_K - prior_K) / S)^2; e.g. phi10=5,phi11=5 for the new features)");
}

}  // namespace

void AddLearningCommands(CLI::App& app, Action& action) {
  auto train_options = std::make_shared<LearningCliOptions>();
  CLI::App* train = app.add_subcommand(
      "train",
      "Learn the score weights w (structural SVM, Eq. 3 of the paper) from a dataset written by "
      "`tangled dataset`, and write them as a model file for `tangled infer --model`");
  train->add_option("dataset", train_options->dataset, "Dataset folder (with index.json)")->required();
  train->add_option("--out", train_options->out, "Model file to write (JSON)")->required();
  train->add_option("--c", train_options->c, "SVM C: weight of the slack against |w|^2")->capture_default_str();
  train->add_option("--epsilon", train_options->epsilon, "Stop when the risk gap is below this")
      ->capture_default_str();
  train->add_option("--iterations", train_options->iterations, "Most cutting-plane iterations")
      ->capture_default_str();
  train->add_option("--seed", train_options->seed, "Seed of the separation oracle's search")->capture_default_str();
  train->add_option("--threads", train_options->threads, "Threads")->capture_default_str();
  train->add_flag("--oracle-inference", train_options->oracle_inference,
                  "Also offer the separation oracle inference's own answer under w");
  AddLossOptions(train, train_options.get());
  train->add_flag("--json", train_options->json, "Print the summary as JSON");
  train->callback([train_options, &action] { action = [train_options] { return RunTrain(*train_options); }; });

  auto eval_options = std::make_shared<LearningCliOptions>();
  CLI::App* eval = app.add_subcommand(
      "eval",
      "Table II of the paper on a dataset written by `tangled dataset`: loss (Eq. 2), intersection "
      "graph and nodes right, by rope and difficulty; of one model (default: the shipped one) or "
      "by k-fold cross-validation (--folds: train on k-1 folds, test on the held-out one)");
  eval->add_option("dataset", eval_options->dataset, "Dataset folder (with index.json)")->required();
  auto* model = eval->add_option("--model", eval_options->model, "Model file to test on every scene");
  auto* folds = eval->add_option("--folds", eval_options->folds, "Cross-validate with this many folds");
  model->excludes(folds);
  eval->add_option("--c", eval_options->c, "SVM C for --folds training")->capture_default_str();
  eval->add_option("--epsilon", eval_options->epsilon, "SVM epsilon for --folds training")->capture_default_str();
  eval->add_option("--iterations", eval_options->iterations, "Most cutting-plane iterations for --folds training")
      ->capture_default_str();
  eval->add_option("--seed", eval_options->seed, "Seed of the fold assignment and of training")
      ->capture_default_str();
  eval->add_option("--threads", eval_options->threads, "Threads")->capture_default_str();
  eval->add_flag("--oracle-inference", eval_options->oracle_inference,
                 "For --folds training: also offer the separation oracle inference's own answer under w");
  AddLossOptions(eval, eval_options.get());
  AddSearchFlags(eval, &eval_options->extend_ends, &eval_options->polish_extend_ends);
  eval->add_flag("--json", eval_options->json, "Print the results as JSON");
  eval->callback([eval_options, &action] {
    action = [eval_options] {
      if (eval_options->folds < 0 || eval_options->folds == 1)
        throw Error("--folds = " + std::to_string(eval_options->folds) + "; must be >= 2");
      return RunEval(*eval_options);
    };
  });
}

}  // namespace tangled::cli
