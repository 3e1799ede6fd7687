// The evaluation of issue 5 on a simulator dataset (`tangled dataset --out DIR
// --per-cell 4 --seed S`: 5 ropes x 10 knots x 4 scenes): intersection graph correct
// (Gauss code equal up to reversal and every crossing matched by position), the paper's
// Nodes metric, and segment purity, broken down by rope and difficulty like Table II.
//
// Needs the dataset: set TANGLED_SIM_EVAL_DIR to its folder, else the test is skipped
// (simulating 200 scenes takes minutes, too long for the unit tests).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "tangled/core/atomic_file.h"
#include "tangled/inference/infer.h"
#include "tangled/io/point_cloud.h"
#include "tangled/knot/rope.h"

namespace tangled::inference {
namespace {

struct Tally {
  int scenes = 0, graph_correct = 0;
  double nodes = 0;
  int segments = 0, pure_segments = 0;
  void Add(const Tally& o) {
    scenes += o.scenes;
    graph_correct += o.graph_correct;
    nodes += o.nodes;
    segments += o.segments;
    pure_segments += o.pure_segments;
  }
  std::string Row(const std::string& name) const {
    char line[200];
    std::snprintf(line, sizeof(line), "%-10s %4d scenes  Int.Graph %5.1f %%  Nodes %5.1f %%  purity %5.1f %%",
                  name.c_str(), scenes, 100.0 * graph_correct / std::max(1, scenes), 100.0 * nodes / std::max(1, scenes),
                  100.0 * pure_segments / std::max(1, segments));
    return line;
  }
};

// Arc length along a polyline of the point nearest to p (table plane).
double NearestArcLength(const Polyline3& line, const Vec2& p) {
  double best = 1e300, best_s = 0, s = 0;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const Vec2 a = line[i].head<2>(), b = line[i + 1].head<2>();
    const double len = (b - a).norm();
    const double t = len > 0 ? std::clamp((p - a).dot(b - a) / (len * len), 0.0, 1.0) : 0.0;
    const double dist = (a + t * (b - a) - p).norm();
    if (dist < best) {
      best = dist;
      best_s = s + t * len;
    }
    s += len;
  }
  return best_s;
}

Vec3 PointAtArcLength(const Polyline3& line, double s) {
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const double len = (line[i + 1] - line[i]).norm();
    if (s <= len || i + 2 == line.size()) return line[i] + std::clamp(s / std::max(len, 1e-12), 0.0, 1.0) * (line[i + 1] - line[i]);
    s -= len;
  }
  return line.empty() ? Vec3::Zero() : line.back();
}

Tally Evaluate(const std::filesystem::path& folder) {
  Tally t;
  t.scenes = 1;
  const auto truth = nlohmann::json::parse(ReadFile(folder / "truth.json"));
  const io::PointCloud cloud = io::ReadCloud(folder / "cloud.pcd");
  const InferResult r = InferRope(cloud, DefaultModel());
  const double d = truth["rope_diameter_m"].get<double>();
  Eigen::Matrix4d m;
  for (int k = 0; k < 16; ++k) m(k / 4, k % 4) = truth["X_WC"][k].get<double>();
  Eigen::Isometry3d X_truth_C;
  X_truth_C.matrix() = m;
  Polyline3 centerline;
  for (const auto& p : truth["centerline_m"]) centerline.emplace_back(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());

  // Purity: truth arc length of every rope point through rope_pixels.
  std::map<int, double> pixel_s;
  for (const auto& e : truth["rope_pixels"]) pixel_s[e[0].get<int>()] = e[1].get<double>();
  if (r.ok()) {
    for (const auto& seg : r.perception.segments.segments) {
      std::vector<double> s;
      for (int k : seg.point_indices) {
        const auto it = pixel_s.find(r.perception.rope_cloud_index[k]);
        if (it != pixel_s.end()) s.push_back(it->second);
      }
      if (s.size() < seg.point_indices.size() / 2) continue;  // not rope
      ++t.segments;
      std::sort(s.begin(), s.end());
      std::size_t best = 1, run = 1;
      for (std::size_t k = 1; k < s.size(); ++k) {
        run = s[k] - s[k - 1] > 2 * d ? 1 : run + 1;
        best = std::max(best, run);
      }
      t.pure_segments += best >= 0.9 * s.size();
    }
  }

  // Nodes: crossings and ends matched by position (within 3 diameters) and, for
  // crossings, by which strand is over.
  const auto& truth_crossings = truth["crossings"];
  const int truth_nodes = static_cast<int>(truth_crossings.size()) + 2;
  int inferred_nodes = 0, matched = 0;
  bool all_crossings_matched = true;
  if (r.ok() && r.rope_W.size() >= 2) {
    const Eigen::Isometry3d X_truth_ours = X_truth_C * r.perception.table.X_WC.inverse();
    inferred_nodes = static_cast<int>(r.knot.crossings.size()) + 2;
    const double tolerance = 3 * d;
    for (const Vec3& end : {r.rope_W.front(), r.rope_W.back()}) {
      const Vec2 p = (X_truth_ours * end).head<2>();
      if ((p - centerline.front().head<2>()).norm() < tolerance || (p - centerline.back().head<2>()).norm() < tolerance)
        ++matched;
    }
    std::vector<char> used(truth_crossings.size(), 0);
    for (const auto& c : r.knot.crossings) {
      const Vec2 p = (X_truth_ours * Vec3(c.p_xy_m.x(), c.p_xy_m.y(), 0)).head<2>();
      int best = -1;
      double best_d = tolerance;
      for (std::size_t k = 0; k < truth_crossings.size(); ++k) {
        const Vec2 q(truth_crossings[k]["p_xy_m"][0].get<double>(), truth_crossings[k]["p_xy_m"][1].get<double>());
        if (!used[k] && (p - q).norm() < best_d) {
          best_d = (p - q).norm();
          best = static_cast<int>(k);
        }
      }
      if (best < 0) {
        all_crossings_matched = false;
        continue;
      }
      used[best] = 1;
      // Our over strand beside the crossing, located on the true centreline.
      const Vec3 over_ours = PointAtArcLength(r.rope_W, c.s_over_m + (c.s_over_m > d ? -d : d));
      const double s_true = NearestArcLength(centerline, (X_truth_ours * over_ours).head<2>());
      const double so = truth_crossings[best]["s_over_m"].get<double>(), su = truth_crossings[best]["s_under_m"].get<double>();
      if (std::abs(s_true - so) < std::abs(s_true - su)) ++matched;
    }
    if (std::count(used.begin(), used.end(), 1) != static_cast<long>(truth_crossings.size())) all_crossings_matched = false;
  }
  t.nodes = static_cast<double>(matched) / std::max(truth_nodes, std::max(inferred_nodes, 1));
  t.graph_correct = r.ok() && all_crossings_matched &&
                    knot::SameGaussCodeUpToReversal(r.knot.gauss_code, truth["gauss_code"].get<std::string>());
  return t;
}

TEST(SimulatorEvaluation, MeetsTheIssueTargetsOnAFreshDataset) {
  const char* dir = std::getenv("TANGLED_SIM_EVAL_DIR");
  if (!dir) GTEST_SKIP() << "set TANGLED_SIM_EVAL_DIR to a `tangled dataset` folder";
  std::map<std::string, Tally> by_rope, by_difficulty;
  Tally all;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(
           dir, std::filesystem::directory_options::follow_directory_symlink)) {
    if (entry.path().filename() != "truth.json") continue;
    const auto folder = entry.path().parent_path();
    const auto truth = nlohmann::json::parse(ReadFile(entry.path()));
    const Tally t = Evaluate(folder);
    by_rope[truth["rope"].get<std::string>()].Add(t);
    by_difficulty[truth["difficulty"].get<std::string>()].Add(t);
    all.Add(t);
  }
  ASSERT_GT(all.scenes, 0) << "no truth.json under " << dir;
  std::string table = "\n";
  for (const auto& [name, t] : by_rope) table += t.Row(name) + "\n";
  for (const auto& [name, t] : by_difficulty) table += t.Row(name) + "\n";
  table += all.Row("all") + "\n";
  std::printf("%s", table.c_str());
  RecordProperty("table", table);
  EXPECT_GE(all.graph_correct, 0.85 * all.scenes);
  EXPECT_GE(all.nodes, 0.95 * all.scenes);
  EXPECT_GE(all.pure_segments, 0.95 * all.segments);
}

}  // namespace
}  // namespace tangled::inference
