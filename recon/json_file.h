// Reading a JSON file of the reconstruction's own outputs (run.json, frames.json, faces.json, ...).
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>

namespace hair {

/// Throws IoError when `path` cannot be opened, FormatError naming it when it is not valid JSON.
nlohmann::json ReadJsonFile(const std::filesystem::path& path);

}  // namespace hair
