// tangled simulate and tangled dataset through the command line.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "tangled/core/atomic_file.h"
#include "test_util.h"

namespace {

using tangled::testing_util::FreshDir;
using tangled::testing_util::RunCli;

TEST(SimulateCommand, WritesTheSceneFolderAndSameSeedSameBytes) {
  const auto a = FreshDir("sim_cli_a") / "new" / "folder";  // created if missing
  const auto b = FreshDir("sim_cli_b");
  auto r = RunCli("simulate --knot figure-eight --rope hose --seed 4 --out " + a.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli("simulate --knot 4 --rope hose --seed 4 --out " + b.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"cloud.pcd", "depth.png", "rgb.png", "camera.json", "truth.json", "scene.svg"}) {
    ASSERT_TRUE(std::filesystem::exists(a / f)) << f;
    EXPECT_EQ(tangled::ReadFile(a / f), tangled::ReadFile(b / f)) << f;
  }
  EXPECT_EQ(tangled::testing_util::CountFiles(a), 6);  // no temporaries left behind
  const auto truth = nlohmann::json::parse(tangled::ReadFile(a / "truth.json"));
  EXPECT_EQ(truth["knot"], "4_1");
  EXPECT_EQ(truth["rope"], "hose");
  EXPECT_EQ(truth["configuration"], 4);
  // The folder reads back as a depth folder with the io engineer's reader.
  r = RunCli("cloud-info " + a.string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST(SimulateCommand, CurveFileKeepsItsKnotType) {
  const auto dir = FreshDir("sim_cli_curve");
  // Write the centreline of a simulated overhand as a curve, then simulate that curve.
  auto r = RunCli("simulate --knot 1 --rope poly --seed 2 --out " + (dir / "a").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto truth = nlohmann::json::parse(tangled::ReadFile(dir / "a" / "truth.json"));
  std::ofstream csv(dir / "rope.csv");
  csv << "x,y,z\n";
  for (const auto& p : truth["centerline_m"]) csv << p[0] << "," << p[1] << "," << p[2] << "\n";
  csv.close();
  r = RunCli("simulate --curve " + (dir / "rope.csv").string() + " --rope manila --out " +
             (dir / "b").string() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["knot"], "3_1");
  EXPECT_EQ(summary["intended_knot"], "3_1");
  const auto truth_b = nlohmann::json::parse(tangled::ReadFile(dir / "b" / "truth.json"));
  EXPECT_EQ(truth_b["configuration"], "curve");
}

TEST(SimulateCommand, BadInputIsAOneLineErrorAndNoOutput) {
  const auto dir = FreshDir("sim_cli_bad");
  auto r = RunCli("simulate --knot 11 --out " + (dir / "x").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("knot configuration '11'"), std::string::npos) << r.err;
  r = RunCli("simulate --knot 1 --rope silk --out " + (dir / "x").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("silk"), std::string::npos) << r.err;
  r = RunCli("simulate --curve " + (dir / "missing.csv").string() + " --out " + (dir / "x").string());
  EXPECT_EQ(r.exit_code, 1);
  r = RunCli("simulate --out " + (dir / "x").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("exactly one of"), std::string::npos) << r.err;
  r = RunCli("simulate --knot 1 --curve a.csv --out " + (dir / "x").string());
  EXPECT_EQ(r.exit_code, 2);  // CLI11: --knot excludes --curve
  EXPECT_FALSE(std::filesystem::exists(dir / "x" / "truth.json"));
  std::ofstream(dir / "bad.csv") << "x,y,z\n0,0,0\n1,2\n";
  r = RunCli("simulate --curve " + (dir / "bad.csv").string() + " --out " + (dir / "x").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("bad.csv line 3"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;  // one line
}

TEST(DatasetCommand, SubsetWritesIndexAndIsReproducible) {
  const auto a = FreshDir("sim_cli_ds_a"), b = FreshDir("sim_cli_ds_b");
  const std::string args = " --ropes nylon,power --knots 1,8 --per-cell 1 --seed 3 --check --out ";
  auto r = RunCli("dataset" + args + a.string());
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  r = RunCli("dataset" + args + b.string() + " --jobs 1");
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const auto index = nlohmann::json::parse(tangled::ReadFile(a / "index.json"));
  EXPECT_EQ(index["summary"]["scenes"], 4);
  EXPECT_EQ(index["summary"]["all_checks_pass"], 4);
  ASSERT_EQ(index["scenes"].size(), 4u);
  for (const auto& s : index["scenes"]) {
    const std::string path = s["path"];
    EXPECT_EQ(tangled::ReadFile(a / path / "depth.png"), tangled::ReadFile(b / path / "depth.png"))
        << path;
    EXPECT_EQ(tangled::ReadFile(a / path / "truth.json"), tangled::ReadFile(b / path / "truth.json"));
  }
  EXPECT_EQ(tangled::ReadFile(a / "index.json"), tangled::ReadFile(b / "index.json"));
  r = RunCli("dataset --ropes nylon --knots 12 --out " + a.string());
  EXPECT_EQ(r.exit_code, 1);
}

}  // namespace
