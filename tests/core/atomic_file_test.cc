#include "tangled/core/atomic_file.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "tangled/core/error.h"
#include "test_util.h"

namespace tangled {
namespace {
namespace fs = std::filesystem;

TEST(AtomicFile, CommitReplacesTargetAndLeavesNoTemporary) {
  const fs::path dir = testing_util::FreshDir("atomic_commit");
  const fs::path target = dir / "out.txt";
  WriteFileAtomically(target, "old");
  WriteFileAtomically(target, "new contents");
  EXPECT_EQ(ReadFile(target), "new contents");
  EXPECT_EQ(testing_util::CountFiles(dir), 1);
}

TEST(AtomicFile, FailedWriteKeepsOldTargetAndRemovesTemporary) {
  const fs::path dir = testing_util::FreshDir("atomic_fail");
  const fs::path target = dir / "out.txt";
  WriteFileAtomically(target, "old");
  EXPECT_THROW(WriteFileAtomically(target,
                                   [](std::ostream& out) {
                                     out << "half";
                                     throw Error("writer gave up");
                                   }),
               Error);
  EXPECT_EQ(ReadFile(target), "old");
  EXPECT_EQ(testing_util::CountFiles(dir), 1);
}

TEST(AtomicFile, MissingFolderIsAnErrorNamingIt) {
  try {
    WriteFileAtomically("/nonexistent-folder-for-test/x.txt", "x");
    FAIL() << "expected tangled::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nonexistent-folder-for-test"), std::string::npos);
  }
}

TEST(ReadFile, MissingFileAndFolderAreErrors) {
  const fs::path dir = testing_util::FreshDir("read_file");
  EXPECT_THROW(ReadFile(dir / "absent"), Error);
  EXPECT_THROW(ReadFile(dir), Error);
}

TEST(ReadFile, RefusesFilesOverTheLimit) {
  const fs::path dir = testing_util::FreshDir("read_limit");
  WriteFileAtomically(dir / "big", std::string(100, 'x'));
  EXPECT_THROW(ReadFile(dir / "big", 99), Error);
  EXPECT_EQ(ReadFile(dir / "big", 100).size(), 100u);
}

}  // namespace
}  // namespace tangled
