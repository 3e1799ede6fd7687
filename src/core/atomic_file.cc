#include "tangled/core/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <system_error>

#include "tangled/core/error.h"

namespace tangled {
namespace fs = std::filesystem;

namespace {
fs::path TemporaryBeside(const fs::path& target) {
  static std::atomic<unsigned> counter{0};
  fs::path name = target.filename();
  name += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  return target.parent_path() / name;
}
}  // namespace

AtomicFile::AtomicFile(fs::path target) : target_(std::move(target)) {
  if (target_.empty()) throw Error("output path is empty");
  const fs::path folder = target_.parent_path().empty() ? fs::path(".") : target_.parent_path();
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw Error(target_.string() + ": folder '" + folder.string() + "' does not exist");
  }
  if (fs::is_directory(target_, ec)) throw Error(target_.string() + ": is a folder");
  temporary_ = TemporaryBeside(target_);
  stream_.open(temporary_, std::ios::binary | std::ios::trunc);
  if (!stream_) {
    throw Error(target_.string() + ": cannot write: " + std::strerror(errno));
  }
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    stream_.close();
    std::error_code ec;
    fs::remove(temporary_, ec);
  }
}

void AtomicFile::Commit() {
  TANGLED_CHECK(!committed_, "AtomicFile committed twice");
  stream_.flush();
  const bool ok = static_cast<bool>(stream_);
  stream_.close();
  if (!ok || stream_.fail()) {
    throw Error(target_.string() + ": write failed (disk full or I/O error)");
  }
  std::error_code ec;
  fs::rename(temporary_, target_, ec);
  if (ec) throw Error(target_.string() + ": cannot rename temporary into place: " + ec.message());
  committed_ = true;
}

void WriteFileAtomically(const fs::path& target, std::string_view contents) {
  AtomicFile file(target);
  file.stream().write(contents.data(), static_cast<std::streamsize>(contents.size()));
  file.Commit();
}

void WriteFileAtomically(const fs::path& target, const std::function<void(std::ostream&)>& write) {
  AtomicFile file(target);
  write(file.stream());
  file.Commit();
}

std::string ReadFile(const fs::path& path, std::size_t max_bytes) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (ec || !fs::exists(status)) throw Error(path.string() + ": no such file");
  if (fs::is_directory(status)) throw Error(path.string() + ": is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot open: " + std::strerror(errno));
  const auto size = fs::file_size(path, ec);
  if (!ec && size > max_bytes) {
    throw Error(path.string() + ": file is " + std::to_string(size) + " bytes; the limit is " +
                std::to_string(max_bytes));
  }
  std::string contents;
  if (!ec) contents.resize(size);
  in.read(contents.data(), static_cast<std::streamsize>(contents.size()));
  if (static_cast<std::size_t>(in.gcount()) != contents.size()) {
    throw Error(path.string() + ": read failed");
  }
  return contents;
}

}  // namespace tangled
