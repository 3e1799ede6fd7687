// Running independent items (scenes, episodes) on a few threads, with a progress bar.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "tangled/core/error.h"
#include "tangled/core/progress.h"

namespace tangled {

// Runs work(i) for i in [0, n) on `jobs` threads (at least 1, at most n), with a progress
// bar `label` (shown when `show_progress`) advanced by each finished i and noted with the
// string work returns. A tangled::Error thrown by work is kept (the other threads finish
// their items) and the first one, in item order, is rethrown at the end, so no exception
// escapes a thread.
template <typename Work>
void ParallelFor(std::size_t n, int jobs, const std::string& label, bool show_progress, Work work) {
  Progress progress(label, static_cast<long>(n), show_progress);
  std::mutex mutex;
  std::atomic<std::size_t> next{0};
  std::vector<std::string> errors(n);
  auto loop = [&] {
    for (;;) {
      const std::size_t i = next++;
      if (i >= n) return;
      std::string note;
      try {
        note = work(i);
      } catch (const Error& e) {
        errors[i] = e.what();
      }
      std::lock_guard<std::mutex> lock(mutex);
      progress.Advance(1, note);
    }
  };
  std::vector<std::thread> threads;
  const int count = std::clamp<int>(jobs, 1, static_cast<int>(std::max<std::size_t>(n, 1)));
  for (int t = 0; t < count; ++t) threads.emplace_back(loop);
  for (auto& t : threads) t.join();
  progress.Finish();
  for (const std::string& e : errors)
    if (!e.empty()) throw Error(e);
}

}  // namespace tangled
