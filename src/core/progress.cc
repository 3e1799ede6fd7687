#include "tangled/core/progress.h"

#include <unistd.h>

#include <algorithm>

namespace tangled {

namespace {
std::string Clock(double seconds) {
  const long s = static_cast<long>(seconds + 0.5);
  char text[32];
  std::snprintf(text, sizeof text, "%ld:%02ld", s / 60, s % 60);
  return text;
}
}  // namespace

Progress::Progress(std::string label, long total, bool enabled, std::FILE* out)
    : label_(std::move(label)),
      total_(std::max(total, 1L)),
      enabled_(enabled),
      terminal_(::isatty(::fileno(out)) == 1),
      out_(out),
      start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() { Finish(); }

void Progress::Advance(long steps, const std::string& note) {
  done_ = std::min(done_ + steps, total_);
  Draw(note);
}

void Progress::Draw(const std::string& note) {
  if (!enabled_ || finished_) return;
  const double fraction = static_cast<double>(done_) / static_cast<double>(total_);
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double left = done_ > 0 ? elapsed / fraction - elapsed : 0.0;
  if (terminal_) {
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(fraction * kWidth);
    std::string bar(static_cast<std::size_t>(filled), '=');
    bar.resize(kWidth, ' ');
    std::fprintf(out_, "\r%s %ld/%ld [%s] %s left %s\033[K", label_.c_str(), done_, total_,
                 bar.c_str(), Clock(left).c_str(), note.c_str());
    std::fflush(out_);
    return;
  }
  const int decile = static_cast<int>(fraction * 10.0);
  if (decile != last_decile_) {
    last_decile_ = decile;
    std::fprintf(out_, "%s %ld/%ld (%s elapsed) %s\n", label_.c_str(), done_, total_,
                 Clock(elapsed).c_str(), note.c_str());
    std::fflush(out_);
  }
}

void Progress::Finish() {
  if (finished_) return;
  if (enabled_ && terminal_) {
    std::fprintf(out_, "\n");
    std::fflush(out_);
  }
  finished_ = true;
}

}  // namespace tangled
