// The `tangled knot` command: JSON keys, human output, exit codes and messages.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>

#include "test_util.h"

namespace {

using tangled::testing_util::FreshDir;
using tangled::testing_util::RunCli;

nlohmann::json Json(const std::string& args) {
  const auto r = RunCli("knot " + args + " --json");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return nlohmann::json::parse(r.out);
}

TEST(KnotCli, PdCodeInBothSyntaxesGivesTheTrefoil) {
  for (const char* pd :
       {"'X[1,5,2,4] X[3,1,4,6] X[5,3,6,2]'", "'[[1,5,2,4],[3,1,4,6],[5,3,6,2]]'"}) {
    const nlohmann::json j = Json(std::string("--pd ") + pd);
    EXPECT_EQ(j["crossings"], 3);
    EXPECT_EQ(j["knot"], "3_1");
    EXPECT_EQ(j["jones"]["lowest_power"], 1);
    EXPECT_EQ(j["jones"]["coefficients"], nlohmann::json({1, 0, 1, -1}));
    EXPECT_EQ(j["alexander"]["lowest_power"], 0);
    EXPECT_EQ(j["alexander"]["coefficients"], nlohmann::json({1, -1, 1}));
    EXPECT_TRUE(j["untangled"]["paper"].is_null());
    EXPECT_EQ(j["untangled"]["rigorous"], "no");
  }
}

TEST(KnotCli, GaussCodeOfAnOpenRopeHasGaussCodeAndMoves) {
  nlohmann::json j = Json("--gauss 'O1+ U2+ O3+ U1+ O2+ U3+'");
  EXPECT_EQ(j["gauss_code"], "O1+ U2+ O3+ U1+ O2+ U3+");
  EXPECT_EQ(j["knot"], "3_1");
  EXPECT_EQ(j["untangled"]["paper"], false);
  EXPECT_EQ(j["untangled"]["rigorous"], "no");
  EXPECT_EQ(j["optimal_moves"], 1);
  j = Json("--gauss 'O1+ U1+ U2+ O2+'");
  EXPECT_EQ(j["untangled"]["paper"], false);
  EXPECT_EQ(j["untangled"]["rigorous"], "yes");
  EXPECT_EQ(j["knot"], "unknot");
  j = Json("--gauss ''");
  EXPECT_EQ(j["crossings"], 0);
  EXPECT_EQ(j["untangled"]["paper"], true);
  EXPECT_EQ(j["optimal_moves"], 0);
}

TEST(KnotCli, HumanOutputSaysTheSame) {
  const auto r = RunCli("knot --gauss 'O1+ U2+ O3+ U1+ O2+ U3+'");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("knot (closure lifting end A): 3_1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("optimal untangling plan: 1 move"), std::string::npos) << r.out;
}

TEST(KnotCli, PolylineCsvOfATrefoilRope) {
  const auto dir = FreshDir("knot_cli_polyline");
  const auto path = dir / "rope.csv";
  {
    std::ofstream out(path);
    out << "x,y,z\n";
    // The trefoil cut open at t = π (farthest from the centre) between t = π + 0.1 and
    // 3π - 0.1, both ends pulled outward to y = -0.3.
    auto p = [](double t) {
      return std::array<double, 3>{0.05 * (std::sin(t) + 2 * std::sin(2 * t)),
                                   0.05 * (std::cos(t) - 2 * std::cos(2 * t)),
                                   0.02 - 0.01 * std::sin(3 * t)};
    };
    const double t0 = std::numbers::pi + 0.1, t1 = 3 * std::numbers::pi - 0.1;
    out << p(t0)[0] << ",-0.3," << p(t0)[2] << "\n";
    for (int i = 0; i <= 400; ++i) {
      const auto q = p(t0 + (t1 - t0) * i / 400);
      out << q[0] << "," << q[1] << "," << q[2] << "\n";
    }
    out << p(t1)[0] << ",-0.3," << p(t1)[2] << "\n";
  }
  const nlohmann::json j = Json("--polyline " + path.string());
  EXPECT_EQ(j["crossings"], 3);
  EXPECT_TRUE(j["knot"] == "3_1" || j["knot"] == "3_1*") << j["knot"];
  EXPECT_EQ(j["untangled"]["paper"], false);
  EXPECT_EQ(j["untangled"]["rigorous"], "no");
  EXPECT_EQ(j["crossing_details"].size(), 3u);
}

TEST(KnotCli, BadInputExitsOneWithTheProblem) {
  const auto dir = FreshDir("knot_cli_bad");
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {"--pd 'X[1,5,2,4] X[3,1,4,6] X[5,3,6,7]'", "exactly twice"},
      {"--pd 'X[1,5,2'", "PD code"},
      {"--pd 'X[3,1,4,2] X[4,2,1,3]'", "planar"},
      {"--gauss 'O1+ U2+'", "exactly twice"},
      {"--gauss 'O1+ U1-'", "different signs"},
      {"--gauss 'Q1+'", "O or U"},
      {"--polyline " + write("short.csv", "x,y,z\n0,0,0\n"), "at least 2"},
      {"--polyline " + write("nan.csv", "0,0,0\n1,nan,0\n"), "line 2: non-finite"},
      {"--polyline " + write("row.csv", "x,y,z\n0,0,0\n1,2\n"), "line 3"},
      {"--polyline " + write("text.csv", "0,0,0\n1,a,2\n"), "line 2"},
      {"--polyline " + (dir / "missing.csv").string(), "missing.csv"},
  };
  for (const Case& c : cases) {
    const auto r = RunCli("knot " + c.args + " --json");
    EXPECT_EQ(r.exit_code, 1) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

TEST(KnotCli, UsageErrorsExitTwo) {
  EXPECT_EQ(RunCli("knot").exit_code, 2);
  EXPECT_EQ(RunCli("knot --pd '[]' --gauss ''").exit_code, 2);
}

}  // namespace
