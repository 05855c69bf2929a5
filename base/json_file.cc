#include "base/json_file.h"

#include <fstream>

#include "base/errors.h"
#include "base/file_io.h"

namespace hair {

nlohmann::json ReadJsonFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path.string() + ": cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw FormatError(path.string() + ": not valid JSON (" + e.what() + ")");
  }
}

void WriteJsonFile(const std::filesystem::path& path, const nlohmann::json& value, int indent) { WriteFileAtomically(path, value.dump(indent)); }

}  // namespace hair
