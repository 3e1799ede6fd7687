#include "mapped_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "tangled/core/atomic_file.h"
#include "tangled/core/error.h"

namespace tangled::io::internal {

MappedFile::MappedFile(const std::filesystem::path& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw Error(path.string() + ": no such file");
  if (std::filesystem::is_directory(status)) throw Error(path.string() + ": is a folder, not a file");
  if (std::filesystem::is_regular_file(status)) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw Error(path.string() + ": cannot open: " + std::strerror(errno));
    struct stat info {};
    if (::fstat(fd, &info) == 0 && info.st_size > 0) {
      void* map = ::mmap(nullptr, static_cast<std::size_t>(info.st_size), PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
      if (map != MAP_FAILED) {
        map_ = map;
        map_size_ = static_cast<std::size_t>(info.st_size);
        bytes_ = std::string_view(static_cast<const char*>(map_), map_size_);
      }
    }
    ::close(fd);
    if (map_ != nullptr || (::stat(path.c_str(), &info) == 0 && info.st_size == 0)) return;
  }
  buffer_ = ReadFile(path);
  bytes_ = buffer_;
}

MappedFile::~MappedFile() {
  if (map_ != nullptr) ::munmap(map_, map_size_);
}

}  // namespace tangled::io::internal
