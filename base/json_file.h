// JSON files of the tools' own outputs (run.json, frames.json, faces.json, stages.json, ...).
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>

namespace hair {

/// Throws IoError when `path` cannot be opened, FormatError naming it when it is not valid JSON.
nlohmann::json ReadJsonFile(const std::filesystem::path& path);

/// Writes `value` to `path` atomically (file_io.h), as nlohmann::json::dump(indent) writes it
/// (-1: one line). Throws IoError.
void WriteJsonFile(const std::filesystem::path& path, const nlohmann::json& value, int indent = -1);

}  // namespace hair
