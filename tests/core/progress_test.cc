#include "tangled/core/progress.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace tangled {
namespace {

std::string Captured(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string text;
  char buffer[256];
  while (std::fgets(buffer, sizeof buffer, f)) text += buffer;
  return text;
}

TEST(Progress, OffTerminalPrintsAboutTenLinesWhateverTheTotal) {
  std::FILE* f = std::tmpfile();
  {
    Progress progress("scenes", 1000, true, f);
    for (int i = 0; i < 1000; ++i) progress.Advance();
  }
  const std::string text = Captured(f);
  std::fclose(f);
  int lines = 0;
  for (char c : text) lines += c == '\n';
  EXPECT_GE(lines, 10);
  EXPECT_LE(lines, 11);
  EXPECT_NE(text.find("scenes 1000/1000"), std::string::npos);
}

TEST(Progress, DisabledPrintsNothing) {
  std::FILE* f = std::tmpfile();
  {
    Progress progress("quiet", 10, false, f);
    for (int i = 0; i < 10; ++i) progress.Advance();
  }
  EXPECT_TRUE(Captured(f).empty());
  std::fclose(f);
}

}  // namespace
}  // namespace tangled
