#include "base/file_io.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <system_error>

#include "base/errors.h"

namespace hair {
namespace {

std::string ErrnoText() { return std::strerror(errno); }

std::filesystem::path TemporaryNameFor(const std::filesystem::path& target) {
  static std::atomic<unsigned> counter{0};
  std::filesystem::path tmp = target;
  tmp += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  return tmp;
}

}  // namespace

std::vector<std::uint8_t> ReadFileBytes(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw IoError(path.string() + ": is a folder, expected a file");
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) throw IoError(path.string() + ": cannot open for reading: " + ErrnoText());
  std::vector<std::uint8_t> bytes;
  if (std::fseek(file, 0, SEEK_END) == 0) {
    const long size = std::ftell(file);
    if (size > 0) bytes.reserve(static_cast<std::size_t>(size));
    std::rewind(file);
  }
  std::uint8_t buffer[1 << 16];
  std::size_t got;
  while ((got = std::fread(buffer, 1, sizeof(buffer), file)) > 0) bytes.insert(bytes.end(), buffer, buffer + got);
  const bool failed = std::ferror(file);
  std::fclose(file);
  if (failed) throw IoError(path.string() + ": read failed: " + ErrnoText());
  return bytes;
}

void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents) {
  AtomicOutputPath output(path);
  const int fd = ::open(output.temporary_path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw IoError(path.string() + ": cannot create " + output.temporary_path().string() + ": " + ErrnoText());
  std::size_t written = 0;
  while (written < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + written, contents.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = ErrnoText();
      ::close(fd);
      throw IoError(path.string() + ": write failed: " + why);
    }
    written += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) throw IoError(path.string() + ": close failed: " + ErrnoText());
  output.Commit();
}

AtomicOutputPath::AtomicOutputPath(std::filesystem::path target)
    : target_(std::move(target)), temporary_(TemporaryNameFor(target_)) {
  std::error_code ec;
  const auto parent = target_.parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent, ec)) {
    throw IoError(target_.string() + ": folder " + parent.string() + " does not exist");
  }
}

AtomicOutputPath::~AtomicOutputPath() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(temporary_, ec);
  }
}

void AtomicOutputPath::Commit() {
  std::error_code ec;
  std::filesystem::rename(temporary_, target_, ec);
  if (ec) throw IoError(target_.string() + ": cannot rename " + temporary_.string() + " into place: " + ec.message());
  committed_ = true;
}

}  // namespace hair
