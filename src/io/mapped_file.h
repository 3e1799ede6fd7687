// A whole file's bytes for the readers: mapped into memory (prefaulted, no copy) when
// it is a regular file, read into a buffer otherwise (pipes, /dev/stdin). Mapping saves
// the copy and the zero-fill of a read buffer, most of the cost of reading a binary
// cloud. Like PCL's reader, a file truncated by another process while it is mapped ends
// the process with SIGBUS; tangled does not guard against concurrent writers.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

namespace tangled::io::internal {

class MappedFile {
 public:
  // Throws tangled::Error naming `path` when it is missing, a folder or unreadable.
  explicit MappedFile(const std::filesystem::path& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  std::string_view bytes() const { return bytes_; }

 private:
  void* map_ = nullptr;
  std::size_t map_size_ = 0;
  std::string buffer_;  // when not mapped
  std::string_view bytes_;
};

}  // namespace tangled::io::internal
