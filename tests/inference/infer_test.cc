// The whole inference on synthetic views of ropes (tests/perception/synthetic_scene.h):
// Gauss codes, crossing positions and over/under against the truth, and the command line
// on good and bad input.
#include "tangled/inference/infer.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <nlohmann/json.hpp>

#include "perception/synthetic_scene.h"
#include "tangled/core/error.h"
#include "tangled/inference/overlay_svg.h"
#include "tangled/io/point_cloud.h"
#include "tangled/knot/rope.h"
#include "tangled/learning/ground_truth.h"
#include "test_util.h"

namespace tangled::inference {
namespace {

using synthetic::Stacking;

struct TestScene {
  synthetic::Scene scene;
  Polyline3 centerline;
  std::string kind;
};

// Scene `seed` of a mix: loops, open overhand knots (trefoil projections) and random
// smooth curves with random over/under at up to six crossings; rope diameters 6-14 mm,
// camera tilts 0-25 degrees.
TestScene MakeScene(std::uint32_t seed) {
  TestScene t;
  synthetic::SceneOptions o;
  o.seed = seed;
  o.rope_diameter_m = 0.006 + 0.002 * (seed % 5);
  o.camera_tilt_deg = 5.0 * (seed % 6);
  synthetic::Curve2 curve;
  const int kind = seed % 3;
  if (kind == 0) {
    curve = synthetic::Loop(0.1 + 0.005 * (seed % 4));
    t.kind = "loop";
  } else if (kind == 1) {
    curve = synthetic::Trefoil(0.045 + 0.003 * (seed % 4));
    t.kind = "overhand";
  } else {
    for (std::uint32_t s = seed * 1000;; ++s) {
      curve = synthetic::RandomCurve(s, 0.8 + 0.05 * (seed % 5));
      const auto crossings = synthetic::SelfCrossings(curve.points);
      if (!crossings.empty() && crossings.size() <= 6 && synthetic::WellSeparated(curve.points, o.rope_diameter_m))
        break;
    }
    t.kind = "random curve";
  }
  t.centerline = synthetic::LayOnTable(curve, o.rope_diameter_m,
                                       kind == 2 ? Stacking::kRandom : Stacking::kAlternating, seed);
  t.scene = synthetic::Render(t.centerline, o);
  return t;
}

// Over 30 seeded scenes never used while developing (seeds 1000-1029), the inferred Gauss
// code equals the truth up to reversal in at least 27 (we saw 40 of 40 on seeds 500-539),
// and in those every crossing lies within two rope diameters of its true position.
// Under AddressSanitizer (5-10x slower) a third of the scenes, with the same rate.
#ifdef __SANITIZE_ADDRESS__
constexpr int kScenes = 10, kRequired = 9;
#else
constexpr int kScenes = 30, kRequired = 27;
#endif

TEST(InferRope, GaussCodesMatchTheTruthOverSeededSyntheticScenes) {
  int same = 0, scenes = 0;
  for (std::uint32_t seed = 1000; seed < 1000 + kScenes; ++seed) {
    const TestScene t = MakeScene(seed);
    const auto truth = knot::AnalyzeRope(t.centerline);
    InferOptions options;
    options.filter.seed = seed;
    const InferResult r = InferRope(t.scene.cloud, DefaultModel(), options);
    ++scenes;
    ASSERT_TRUE(r.ok()) << seed;
    if (!knot::SameGaussCodeUpToReversal(r.knot.gauss_code, truth.gauss_code)) {
      ADD_FAILURE() << "seed " << seed << " (" << t.kind << "): " << r.knot.gauss_code << " vs " << truth.gauss_code
                    << " (not fatal alone)";
      continue;
    }
    ++same;
    // Our table frame differs from the scene's by a rigid motion in the plane: map
    // through the camera frame.
    const Eigen::Isometry3d X_truth_ours = t.scene.X_WC * r.perception.table.X_WC.inverse();
    for (const auto& c : r.knot.crossings) {
      const Vec3 p = X_truth_ours * Vec3(c.p_xy_m.x(), c.p_xy_m.y(), 0);
      double nearest = 1e9;
      for (const auto& tc : truth.crossings) nearest = std::min(nearest, (tc.p_xy_m - p.head<2>()).norm());
      EXPECT_LT(nearest, 2 * t.scene.rope_diameter_m) << "seed " << seed << " crossing " << c.label;
    }
  }
  EXPECT_EQ(scenes, kScenes);
  EXPECT_GE(same, kRequired);
}

// The "bounce" (docs/PERCEPTION.md): an ordering that comes in on one strand of a
// crossing and leaves on the other, at two crossings at once (at one alone the rope would
// close a loop). Over seeded synthetic knots, every such double bounce of the true
// ordering y (the two links at each of two true crossings swap their ends) must score
// below y with the default model (phi9: the bounce's links step up onto the over strand
// and down again), and the final local search (PolishOrdering) must take it back to a
// score at least y's; so must it when the stretch between the two crossings is left out
// (as the filter left loops of knots out). Before phi9 and the polish, the filter's
// bounces beat y in about half the failing simulator scenes and were not undone in the
// other half (docs/PERCEPTION.md).
TEST(InferRope, ThePolishUndoesDoubleBouncesAndPutsLeftOutStretchesBackOverSeededScenes) {
#ifdef __SANITIZE_ADDRESS__
  constexpr std::uint32_t kSeeds = 8;
#else
  constexpr std::uint32_t kSeeds = 24;
#endif
  int bounces = 0, below = 0, undone = 0, below_without_phi9 = 0, left_out = 0, put_back = 0;
  Model without_phi9 = DefaultModel();
  without_phi9.w[8] = 0;
  for (std::uint32_t k = 0; k < kSeeds; ++k) {
    const std::uint32_t seed = 3000 + 3 * (k / 2) + 1 + k % 2;  // overhand knots and random curves
    const TestScene t = MakeScene(seed);
    const auto perceived = perception::Perceive(t.scene.cloud);
    ASSERT_EQ(perceived.status, perception::PerceptionStatus::kOk) << seed;
    learning::PixelArcLengths pixels;
    for (int i = 0; i < static_cast<int>(t.scene.pixel_arclength.size()); ++i)
      if (t.scene.pixel_arclength[i] >= 0) pixels[i] = t.scene.pixel_arclength[i];
    const Ordering y = learning::TrueOrdering(perceived, pixels).ordering;
    const auto& segments = perceived.segments;
    const double d = segments.rope_diameter_m;
    const Scorer scorer(segments, DefaultModel()), plain(segments, without_phi9);
    const double y_score = scorer.Score(y);
    // The links of y beside each true crossing (the table frames differ by a rigid motion
    // in the plane: map the crossings through the camera frame), and pairs of them whose
    // ends could swap (within 6 d, as the polish's junctions).
    const auto truth = knot::AnalyzeRope(t.centerline);
    const Eigen::Isometry3d X_ours_truth = perceived.table.X_WC * t.scene.X_WC.inverse();
    const int n = static_cast<int>(y.size());
    auto near_crossing = [&](int x) {
      const Vec2 mid = ((scorer.Exit(y[x]) + scorer.Entry(y[x + 1])) / 2).head<2>();
      for (std::size_t c = 0; c < truth.crossings.size(); ++c) {
        const Vec3 p = X_ours_truth * Vec3(truth.crossings[c].p_xy_m.x(), truth.crossings[c].p_xy_m.y(), 0);
        if ((p.head<2>() - mid).norm() < 2.5 * d) return static_cast<int>(c);
      }
      return -1;
    };
    struct Junction {
      int x, y, crossing;
    };
    std::vector<Junction> junctions;
    for (int a = 0; a + 1 < n; ++a)
      for (int b = a + 2; b + 1 < n; ++b) {
        const int c = near_crossing(a);
        if (c < 0 || near_crossing(b) != c) continue;
        if ((scorer.Entry(y[b + 1]) - scorer.Exit(y[a])).norm() < 6 * d &&
            (scorer.Exit(y[b]) - scorer.Entry(y[a + 1])).norm() < 6 * d)
          junctions.push_back({a, b, c});
      }
    std::set<std::pair<int, int>> done;  // one double bounce per pair of crossings
    for (const auto& j1 : junctions)
      for (const auto& j2 : junctions) {
        if (j1.crossing == j2.crossing || !(j1.x < j2.x && j2.x < j1.y && j1.y < j2.y)) continue;
        if (!done.insert({j1.crossing, j2.crossing}).second) continue;
        Ordering bounced(y.begin(), y.begin() + j1.x + 1);
        bounced.insert(bounced.end(), y.begin() + j1.y + 1, y.begin() + j2.y + 1);
        bounced.insert(bounced.end(), y.begin() + j2.x + 1, y.begin() + j1.y + 1);
        bounced.insert(bounced.end(), y.begin() + j1.x + 1, y.begin() + j2.x + 1);
        bounced.insert(bounced.end(), y.begin() + j2.y + 1, y.end());
        ++bounces;
        below += scorer.Score(bounced) < y_score;
        below_without_phi9 += plain.Score(bounced) < plain.Score(y);
        undone += PolishOrdering(scorer, bounced, ParticleFilterOptions{}).score >= y_score - 1e-9;
        // The stretch of rope between the two crossings left out (as the filter did with
        // loops of knots): the polish puts it back.
        Ordering gapped(y.begin(), y.begin() + j1.x + 1);
        gapped.insert(gapped.end(), y.begin() + j2.x + 1, y.end());
        ++left_out;
        put_back += PolishOrdering(scorer, gapped, ParticleFilterOptions{}).score >= y_score - 1e-9;
      }
  }
  std::printf("%d double bounces: %d below y (%d without phi9), %d undone by the polish; %d of %d left-out "
              "stretches put back\n", bounces, below, below_without_phi9, undone, put_back, left_out);
  ASSERT_GE(bounces, static_cast<int>(kSeeds));
  EXPECT_GE(below, 0.9 * bounces);
  EXPECT_GE(undone, 0.9 * bounces);
  EXPECT_GE(put_back, 0.9 * left_out);
  EXPECT_TRUE(ParticleFilterOptions{}.polish);  // and the filter polishes its result
}

// Two ropes in view (the issue's "several ropes"): the filter orders one rope; it does not
// separate them, and either leaves the second out or joins both by a jump of decimetres,
// which the result shows (the longest link). Never a crash or an error.
TEST(InferRope, TwoRopesGiveOneOrderingWithTheJumpVisible) {
  for (std::uint32_t seed = 1; seed <= 3; ++seed) {
    synthetic::SceneOptions o;
    o.seed = 700 + seed;
    const Polyline3 first = synthetic::LayOnTable(synthetic::SCurve(0.3, 0.04), o.rope_diameter_m, Stacking::kAlternating);
    Polyline3 second = synthetic::LayOnTable(synthetic::Straight(0.25), o.rope_diameter_m, Stacking::kAlternating);
    for (auto& p : second) p.y() += 0.15;  // 15 cm beside the first
    const auto a = synthetic::Render(first, o), b = synthetic::Render(second, o);
    // One camera, one table: each pixel sees the nearer of the two scenes' surfaces.
    io::PointCloud both = a.cloud;
    for (std::size_t i = 0; i < both.xyz.size(); ++i)
      if (std::isfinite(b.cloud.xyz[i].z()) && !(both.xyz[i].z() <= b.cloud.xyz[i].z())) both.xyz[i] = b.cloud.xyz[i];
    const InferResult r = InferRope(both, DefaultModel());
    ASSERT_TRUE(r.ok()) << seed;
    const auto& segs = r.perception.segments.segments;
    // Both ropes were seen: more segments than of the first rope alone.
    EXPECT_GT(segs.size(), perception::Perceive(a.cloud).segments.segments.size() + 5) << seed;
    const Scorer scorer(r.perception.segments, DefaultModel());
    double max_link = 0;
    for (std::size_t k = 0; k + 1 < r.filter.best.size(); ++k)
      max_link = std::max(max_link, (scorer.Entry(r.filter.best[k + 1]) - scorer.Exit(r.filter.best[k])).norm());
    const bool joined = max_link > 0.05;
    const bool left_out = r.filter.best.size() < segs.size();
    EXPECT_TRUE(joined || left_out) << seed << ": " << r.filter.best.size() << " of " << segs.size();
    EXPECT_GE(r.rope_W.size(), 2u);
  }
}

// A wrong ordering that zig-zags across the rope can cross itself a thousand times, where
// the knot type's search would take minutes: such a rope gets its crossings and Gauss code
// but knot "unknown"; a rope with few crossings gets the full analysis.
TEST(InferRope, RopesWithTooManyCrossingsAreNotKnotTyped) {
  Polyline3 rope;
  for (int k = 0; k <= 10; ++k) {  // 11 strands along x, low
    rope.emplace_back(k % 2 ? 0.1 : 0.0, 0.01 * k, 0.005);
    rope.emplace_back(k % 2 ? 0.0 : 0.1, 0.01 * k, 0.005);
  }
  rope.emplace_back(0.12, 0.12, 0.005);
  for (int k = 0; k <= 10; ++k) {  // 11 strands along y over them
    const double x = 0.005 + 0.009 * k;
    rope.emplace_back(x, k % 2 ? -0.005 : 0.105, 0.015);
    rope.emplace_back(x, k % 2 ? 0.105 : -0.005, 0.015);
  }
  const auto many = AnalyzeInferredRope(rope);
  EXPECT_GE(many.crossings.size(), 121u);
  EXPECT_EQ(many.knot, "unknown");
  EXPECT_EQ(many.untangled_rigorous, knot::Verdict::kUndecided);
  EXPECT_EQ(knot::ParseGaussCode(many.gauss_code, false).NumCrossings(), static_cast<int>(many.crossings.size()));
  // A piece of it with no crossing is analysed fully.
  const auto few = AnalyzeInferredRope(Polyline3(rope.begin(), rope.begin() + 6));
  EXPECT_EQ(few.knot, knot::AnalyzeRope(Polyline3(rope.begin(), rope.begin() + 6)).knot);
  EXPECT_NE(few.knot, "unknown");
}

TEST(InferRope, ReportsSceneOutcomesWithoutThrowing) {
  io::PointCloud empty;
  EXPECT_EQ(InferRope(empty, DefaultModel()).perception.status, perception::PerceptionStatus::kEmptyCloud);
  synthetic::SceneOptions o;
  o.table_only = true;
  const auto table = synthetic::Render({}, o);
  const InferResult r = InferRope(table.cloud, DefaultModel());
  EXPECT_EQ(r.perception.status, perception::PerceptionStatus::kNoRope);
  EXPECT_TRUE(r.rope_W.empty());
  EXPECT_NE(OverlaySvg(r).find("no rope"), std::string::npos);
}

TEST(InferRope, OverlayShowsTheOrderingAndEveryCrossing) {
  const TestScene t = MakeScene(1000);  // an overhand knot
  const InferResult r = InferRope(t.scene.cloud, DefaultModel());
  const auto truth = knot::AnalyzeRope(t.centerline);
  const std::string svg = OverlaySvg(r);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find(">A</text>"), std::string::npos);
  EXPECT_NE(svg.find(">B</text>"), std::string::npos);
  for (const auto& c : r.knot.crossings)
    EXPECT_NE(svg.find(std::string(">").append(std::to_string(c.label)).append("</text>")), std::string::npos) << c.label;
  EXPECT_EQ(r.knot.crossings.size(), truth.crossings.size());
  EXPECT_GE(r.knot.crossings.size(), 3u);
}

class InferCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::filesystem::path(testing_util::FreshDir("infer_cli"));
    const TestScene t = MakeScene(1000);
    truth_crossings_ = knot::AnalyzeRope(t.centerline).crossings.size();
    io::WritePcd(*dir_ / "knot.pcd", t.scene.cloud, io::Encoding::kBinary);
    io::PointCloud mm = t.scene.cloud;
    for (auto& p : mm.xyz) p *= 1000.0f;
    io::WritePcd(*dir_ / "knot_mm.pcd", mm, io::Encoding::kBinary);
    synthetic::SceneOptions o;
    o.table_only = true;
    io::WritePcd(*dir_ / "table.pcd", synthetic::Render({}, o).cloud, io::Encoding::kBinary);
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
  }
  static std::string Path(const std::string& name) { return (*dir_ / name).string(); }
  static std::filesystem::path* dir_;
  static std::size_t truth_crossings_;
};
std::filesystem::path* InferCli::dir_ = nullptr;
std::size_t InferCli::truth_crossings_ = 0;

TEST_F(InferCli, JsonHasTheDocumentedKeysAndTheOverlayIsWritten) {
  const auto r = testing_util::RunCli("infer " + Path("knot.pcd") + " --json --svg " + Path("knot.svg") + " --seed 4");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"segments", "ordering", "rope_m", "crossings", "gauss_code", "knot", "untangled",
                          "stop_reason", "timing_ms", "excluded_segments", "max_link_m"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["crossings"].size(), truth_crossings_);
  EXPECT_TRUE(j["crossings"][0].contains("p_m"));
  EXPECT_TRUE(j["crossings"][0].contains("over"));
  EXPECT_EQ(j["ordering"][0].size(), 2u);
  EXPECT_TRUE(j["timing_ms"].contains("total"));
  EXPECT_TRUE(std::filesystem::exists(Path("knot.svg")));
  // Same seed, same bytes.
  const auto again = testing_util::RunCli("infer " + Path("knot.pcd") + " --json --seed 4");
  auto a = nlohmann::json::parse(again.out), b = j;
  a.erase("timing_ms");
  b.erase("timing_ms");
  a.erase("cloud");
  b.erase("cloud");
  EXPECT_EQ(a, b);
}

TEST_F(InferCli, MillimetreCloudsGiveTheSameKnot) {
  const auto m = testing_util::RunCli("infer " + Path("knot.pcd") + " --json");
  const auto mm = testing_util::RunCli("infer " + Path("knot_mm.pcd") + " --json");
  ASSERT_EQ(mm.exit_code, 0) << mm.err;
  const auto jm = nlohmann::json::parse(m.out), jmm = nlohmann::json::parse(mm.out);
  EXPECT_TRUE(jmm["input_in_millimetres"].get<bool>());
  // Which end is A is a free choice, decided by float rounding that differs between the
  // two unit systems: the same diagram, read from either end.
  EXPECT_TRUE(knot::SameGaussCodeUpToReversal(jm["gauss_code"].get<std::string>(),
                                              jmm["gauss_code"].get<std::string>()))
      << jm["gauss_code"] << " vs " << jmm["gauss_code"];
  EXPECT_EQ(jm["knot"], jmm["knot"]);
  EXPECT_EQ(jm["crossings"].size(), jmm["crossings"].size());
}

TEST_F(InferCli, BadInputFailsWithOneLineAndNoOutputFile) {
  auto expect_error = [](const std::string& args, const std::string& words) {
    const auto r = testing_util::RunCli(args);
    EXPECT_EQ(r.exit_code, 1) << args;
    EXPECT_NE(r.err.find(words), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  };
  expect_error("infer " + Path("table.pcd") + " --svg " + Path("table.svg"), "no rope");
  EXPECT_FALSE(std::filesystem::exists(Path("table.svg")));
  expect_error("infer " + Path("missing.pcd"), "missing.pcd");
  {
    std::ofstream(Path("bad_model.json")) << R"({"format":"tangled-inference-model","version":1,"weights":{}})";
  }
  expect_error("infer " + Path("knot.pcd") + " --model " + Path("bad_model.json"), "phi1");
  EXPECT_EQ(testing_util::RunCli("infer").exit_code, 2);
}

}  // namespace
}  // namespace tangled::inference
