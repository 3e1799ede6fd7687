// Writing a file so that readers never see it half-written: the bytes go to a
// temporary file beside the target, which is renamed over the target only once
// everything has been written and flushed. An interrupted or failed write leaves the
// target as it was and removes the temporary.
#pragma once

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <string_view>

namespace tangled {

class AtomicFile {
 public:
  // Opens a temporary file in the target's folder. Throws tangled::Error when the
  // folder does not exist or is not writable.
  explicit AtomicFile(std::filesystem::path target);
  // Removes the temporary unless Commit() succeeded.
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ofstream& stream() { return stream_; }
  const std::filesystem::path& target() const { return target_; }

  // Flushes, closes and renames the temporary over the target. Throws tangled::Error
  // when any write failed (disk full, I/O error).
  void Commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path temporary_;
  std::ofstream stream_;
  bool committed_ = false;
};

// Writes `contents` to `target` atomically.
void WriteFileAtomically(const std::filesystem::path& target, std::string_view contents);

// Calls `write` with a stream to a temporary beside `target`, then commits it.
void WriteFileAtomically(const std::filesystem::path& target,
                         const std::function<void(std::ostream&)>& write);

// Reads a whole file. Throws tangled::Error naming the file when it is missing, a
// folder, unreadable, or larger than `max_bytes`.
std::string ReadFile(const std::filesystem::path& path, std::size_t max_bytes = std::size_t{1} << 32);

}  // namespace tangled
