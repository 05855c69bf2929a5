// Whole-file reads and atomic writes. Outputs are written to a temporary name beside the target
// and renamed into place only when complete, so an interrupted or failed write never leaves a
// partial or corrupt file under the final name.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace hair {

/// Reads a whole file. Throws IoError naming the path when it cannot be opened or read.
std::vector<std::uint8_t> ReadFileBytes(const std::filesystem::path& path);

/// Writes `contents` to `path` atomically (temporary file in the same folder, then rename).
/// Throws IoError; on failure the target is left as it was.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);

/// A temporary file beside `target` that becomes `target` on Commit(); removed if never
/// committed (for writers that stream, such as HDF5 shards).
class AtomicOutputPath {
 public:
  explicit AtomicOutputPath(std::filesystem::path target);
  ~AtomicOutputPath();
  AtomicOutputPath(const AtomicOutputPath&) = delete;
  AtomicOutputPath& operator=(const AtomicOutputPath&) = delete;

  /// Where to write the data before committing.
  const std::filesystem::path& temporary_path() const { return temporary_; }
  const std::filesystem::path& target_path() const { return target_; }
  /// Renames the temporary file onto the target. Throws IoError.
  void Commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path temporary_;
  bool committed_ = false;
};

}  // namespace hair
