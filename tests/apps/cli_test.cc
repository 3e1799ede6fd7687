// The command line as a whole: version, help, and usage errors (each subcommand's own
// behaviour is tested beside its module).
#include <gtest/gtest.h>

#include "test_util.h"

namespace tangled {
namespace {

using testing_util::RunCli;

int Lines(const std::string& text) {
  int n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

TEST(Cli, VersionPrintsTheVersionAndSucceeds) {
  const auto r = RunCli("--version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out, "0.1.0\n");
}

TEST(Cli, HelpListsEverySubcommand) {
  const auto r = RunCli("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* name : {"cloud-info", "cloud-convert", "knot", "simulate", "dataset", "infer",
                           "train", "eval"}) {
    EXPECT_NE(r.out.find(name), std::string::npos) << name;
  }
}

TEST(Cli, UnknownSubcommandIsAOneLineUsageErrorNamingIt) {
  const auto r = RunCli("untangle-everything");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(Lines(r.err), 1);
  EXPECT_NE(r.err.find("'untangle-everything'"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty());
}

TEST(Cli, NoSubcommandIsAUsageError) {
  const auto r = RunCli("");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(Lines(r.err), 1);
}

TEST(Cli, UnknownOptionIsAUsageError) {
  const auto r = RunCli("knot --no-such-option");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(Lines(r.err), 1);
}

}  // namespace
}  // namespace tangled
