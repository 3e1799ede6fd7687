// Progress of a long run, for a person watching a terminal. On a terminal it redraws
// one line ("label  37/200 [=====     ] 0:42 left"); elsewhere (CI, a pipe) it prints a
// line at every tenth of the way, so logs stay short. Silent when disabled.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace tangled {

class Progress {
 public:
  // `total` steps; writes to `out` (stderr by default). `enabled` = false silences it.
  Progress(std::string label, long total, bool enabled = true, std::FILE* out = stderr);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Marks `steps` more steps done, with an optional note shown at the end of the line.
  void Advance(long steps = 1, const std::string& note = "");
  // Ends the line (called by the destructor if not called before).
  void Finish();

  long done() const { return done_; }

 private:
  void Draw(const std::string& note);

  std::string label_;
  long total_;
  long done_ = 0;
  int last_decile_ = -1;
  bool enabled_;
  bool terminal_;
  bool finished_ = false;
  std::FILE* out_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace tangled
