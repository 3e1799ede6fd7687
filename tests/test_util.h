// Helpers shared by the tests: scratch folders and running the command line.
#pragma once

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include <system_error>
#include <vector>

namespace tangled::testing_util {

// Removes the folders FreshDir made when the test process ends.
struct ScratchFolders {
  std::vector<std::filesystem::path> folders;
  ~ScratchFolders() {
    std::error_code ec;
    for (const auto& dir : folders) std::filesystem::remove_all(dir, ec);
  }
};

// An empty folder under the system's temporary folder, unique to `name` and to this
// process: CTest runs tests in parallel processes, so tests of one suite that share a
// name must not share (and wipe) one folder. Removed when the process ends.
inline std::filesystem::path FreshDir(const std::string& name) {
  static ScratchFolders scratch;
  const auto dir = std::filesystem::temp_directory_path() /
                   ("tangled_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  scratch.folders.push_back(dir);
  return dir;
}

inline int CountFiles(const std::filesystem::path& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

// Runs `tangled ARGS` (a shell-quoted argument string) and captures its output.
inline CommandResult RunCli(const std::string& args) {
  const auto dir = std::filesystem::temp_directory_path();
  static int counter = 0;
  const std::string stem = (dir / ("tangled_cli_" + std::to_string(::getpid()) + "_" +
                                   std::to_string(counter++)))
                               .string();
  const std::string command = std::string(TANGLED_CLI) + " " + args + " >" + stem +
                              ".out 2>" + stem + ".err </dev/null";
  CommandResult result;
  const int status = std::system(command.c_str());
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  auto slurp = [](const std::string& path) {
    std::string text;
    if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
      std::array<char, 4096> buffer;
      std::size_t n;
      while ((n = std::fread(buffer.data(), 1, buffer.size(), f)) > 0) text.append(buffer.data(), n);
      std::fclose(f);
    }
    return text;
  };
  result.out = slurp(stem + ".out");
  result.err = slurp(stem + ".err");
  std::filesystem::remove(stem + ".out");
  std::filesystem::remove(stem + ".err");
  return result;
}

}  // namespace tangled::testing_util
