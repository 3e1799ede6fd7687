#include "tangled/learning/dataset.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "tangled/core/json.h"
#include "tangled/core/error.h"
#include "tangled/core/parallel.h"
#include "tangled/io/point_cloud.h"

namespace tangled::learning {
namespace {

double Number(const nlohmann::json& j, const char* key, const std::string& name) {
  if (!j.contains(key) || !j[key].is_number()) throw Error(name + ": missing number \"" + key + "\"");
  const double v = j[key].get<double>();
  if (!std::isfinite(v)) throw Error(name + ": \"" + key + "\" is not finite");
  return v;
}

// Fills the simulator-truth fields of `scene` from its truth.json.
void ReadTruth(const nlohmann::json& truth, const std::string& name, LabelledScene* scene) {
  scene->rope_diameter_m = Number(truth, "rope_diameter_m", name);
  if (!(scene->rope_diameter_m > 0)) throw Error(name + ": rope_diameter_m must be > 0");
  if (!truth.contains("gauss_code") || !truth["gauss_code"].is_string())
    throw Error(name + ": missing string \"gauss_code\"");
  scene->gauss_code = truth["gauss_code"].get<std::string>();
  if (!truth.contains("X_WC") || !truth["X_WC"].is_array() || truth["X_WC"].size() != 16)
    throw Error(name + ": \"X_WC\" is not 16 numbers");
  Eigen::Matrix4d m;
  for (int k = 0; k < 16; ++k) {
    if (!truth["X_WC"][k].is_number()) throw Error(name + ": \"X_WC\" is not 16 numbers");
    m(k / 4, k % 4) = truth["X_WC"][k].get<double>();
  }
  scene->X_TC.matrix() = m;
  if (!truth.contains("centerline_m") || !truth["centerline_m"].is_array() || truth["centerline_m"].size() < 2)
    throw Error(name + ": \"centerline_m\" needs at least 2 points");
  for (const auto& p : truth["centerline_m"]) {
    if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() || !p[2].is_number())
      throw Error(name + ": a \"centerline_m\" point is not [x, y, z]");
    scene->centerline_T.emplace_back(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
  }
  if (!truth.contains("crossings") || !truth["crossings"].is_array()) throw Error(name + ": missing \"crossings\"");
  for (const auto& c : truth["crossings"]) {
    knot::RopeCrossing x;
    if (!c.is_object() || !c.contains("p_xy_m") || !c["p_xy_m"].is_array() || c["p_xy_m"].size() != 2 ||
        !c["p_xy_m"][0].is_number() || !c["p_xy_m"][1].is_number())
      throw Error(name + ": a crossing has no \"p_xy_m\" [x, y]");
    x.p_xy_m = Vec2(c["p_xy_m"][0].get<double>(), c["p_xy_m"][1].get<double>());
    x.s_over_m = Number(c, "s_over_m", name);
    x.s_under_m = Number(c, "s_under_m", name);
    x.label = c.value("label", 0);
    x.sign = c.value("sign", 0);
    scene->crossings.push_back(x);
  }
}

}  // namespace

std::string DifficultyOf(int configuration) {
  if (configuration >= 1 && configuration <= 3) return "easy";
  if (configuration >= 4 && configuration <= 7) return "medium";
  if (configuration >= 8 && configuration <= 10) return "hard";
  return "curve";
}

Dataset LoadDataset(const std::filesystem::path& folder, const DatasetOptions& options) {
  if (options.threads < 1) throw Error("DatasetOptions::threads = " + std::to_string(options.threads) + "; must be >= 1");
  Validate(options.ground_truth);
  perception::Validate(options.perception.rope);
  perception::Validate(options.perception.segmentation);
  perception::Validate(options.perception.table);
  if (!std::filesystem::is_directory(folder)) throw Error(folder.string() + ": no such dataset folder");
  const auto index_path = folder / "index.json";
  if (!std::filesystem::is_regular_file(index_path))
    throw Error(folder.string() + ": no index.json (not a folder written by `tangled dataset`)");
  const nlohmann::json index = ReadJsonFile(index_path);
  const std::string index_name = index_path.string();
  if (!index.is_object() || !index.contains("scenes") || !index["scenes"].is_array())
    throw Error(index_name + ": no \"scenes\" array");
  Dataset dataset;
  dataset.folder = folder;
  if (index.contains("seed") && index["seed"].is_number_unsigned()) dataset.seed = index["seed"].get<std::uint64_t>();

  // Entries to load, validated up front so that a malformed index fails before any work.
  struct Entry {
    std::string path, rope;
    int configuration = 0;
  };
  std::vector<Entry> entries;
  for (const auto& s : index["scenes"]) {
    if (!s.is_object() || !s.contains("path") || !s["path"].is_string())
      throw Error(index_name + ": a scene has no \"path\"");
    const std::string path = s["path"].get<std::string>();
    if (s.contains("error")) {
      dataset.skipped.push_back(path + ": simulation failed");
      continue;
    }
    if (!s.contains("configuration") || !s["configuration"].is_number_integer())
      throw Error(index_name + ": scene " + path + " has no integer \"configuration\"");
    entries.push_back({path, s.value("rope", std::string("?")), s["configuration"].get<int>()});
  }
  if (entries.empty()) throw Error(index_name + ": the dataset has no scenes");

  std::vector<LabelledScene> scenes(entries.size());
  std::vector<std::string> problems(entries.size());
  ParallelFor(entries.size(), options.threads, "perceive", options.progress, [&](std::size_t i) {
    LabelledScene& scene = scenes[i];
    scene.path = entries[i].path;
    scene.folder = folder / entries[i].path;
    scene.rope = entries[i].rope;
    scene.configuration = entries[i].configuration;
    scene.difficulty = DifficultyOf(scene.configuration);
    const auto truth_path = scene.folder / "truth.json";
    const nlohmann::json truth = ReadJsonFile(truth_path);
    ReadTruth(truth, truth_path.string(), &scene);
    const auto cloud_path = scene.folder / "cloud.pcd";
    if (!std::filesystem::is_regular_file(cloud_path)) throw Error(cloud_path.string() + ": no such file");
    const io::PointCloud cloud = io::ReadCloud(cloud_path);
    scene.perception = perception::Perceive(cloud, options.perception);
    if (scene.perception.status != perception::PerceptionStatus::kOk) {
      problems[i] = "perception: " + perception::ToString(scene.perception.status);
    } else {
      scene.truth = TrueOrdering(scene.perception, ParseRopePixels(truth, truth_path.string()), options.ground_truth);
      if (scene.truth.ordering.empty()) problems[i] = "no segment is rope";
    }
    return entries[i].path;
  });
  int usable = 0;
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    if (problems[i].empty()) {
      ++usable;
    } else {
      dataset.unlabelled.push_back(entries[i].path + ": " + problems[i]);
    }
    dataset.scenes.push_back(std::move(scenes[i]));
  }
  if (usable == 0) throw Error(index_name + ": no scene of the dataset has a usable rope");
  return dataset;
}

}  // namespace tangled::learning
