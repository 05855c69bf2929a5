// Every strand file format: detection by content, readers over untrusted bytes, writers.
//
// Byte-level layouts are documented in formats/README.md. Readers take the whole file as bytes
// (so fuzzers and tests call them directly), check every count against the bytes left before
// allocating, reject NaN/Inf, and throw FormatError("name: byte N: what was expected").
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "formats/hair_model.h"

namespace hair {

enum class StrandFormat {
  kUscData,        // USC-HairSalon .data
  kCemYukselHair,  // Cem Yuksel .hair
  kPly,            // PLY strands (ascii, binary LE/BE)
  kObj,            // OBJ polylines ("l" elements)
  kTressFx,        // AMD TressFX .tfx v3/v4 (read only)
  kCt2HairBin,     // CT2Hair .bin (read only)
  kUsda,           // USD ASCII BasisCurves
  kNumpy,          // NumPy .npy array of shape (strands, vertices, 3) (read only)
};

/// A short stable name: "data", "hair", "ply", "obj", "tfx", "bin", "usda", "npy".
std::string_view StrandFormatName(StrandFormat format);

/// The format a file extension stands for (".data", ".hair", ...); throws ValueError otherwise.
StrandFormat StrandFormatFromExtension(const std::filesystem::path& path);

/// True for formats this project writes (data, hair, ply, obj, usda).
bool CanWriteStrandFormat(StrandFormat format);

/// Detects the format from the first bytes and the layout (magic numbers, headers, counts that
/// add up to the file size); the extension only breaks ties between layouts that fit equally.
/// Throws FormatError when nothing fits.
StrandFormat DetectStrandFormat(std::span<const std::uint8_t> bytes, const std::string& name);

// Readers. `name` is how errors name the input.
HairModel ReadUscData(std::span<const std::uint8_t> bytes, const std::string& name);
HairModel ReadCemYukselHair(std::span<const std::uint8_t> bytes, const std::string& name);
HairModel ReadPlyStrands(std::span<const std::uint8_t> bytes, const std::string& name);
HairModel ReadObjStrands(std::span<const std::uint8_t> bytes, const std::string& name);
HairModel ReadTressFx(std::span<const std::uint8_t> bytes, const std::string& name);
HairModel ReadCt2HairBin(std::span<const std::uint8_t> bytes, const std::string& name);
HairModel ReadUsdaCurves(std::span<const std::uint8_t> bytes, const std::string& name);
HairModel ReadNumpyStrands(std::span<const std::uint8_t> bytes, const std::string& name);

HairModel ReadStrands(std::span<const std::uint8_t> bytes, StrandFormat format, const std::string& name);

/// Reads any supported file, detecting its format by content.
HairModel ReadHairModel(const std::filesystem::path& path);

// Writers return the file's bytes; WriteHairModel writes them atomically.
std::string WriteUscData(const HairModel& model);
std::string WriteCemYukselHair(const HairModel& model);
std::string WritePlyStrands(const HairModel& model);
std::string WriteObjStrands(const HairModel& model);
std::string WriteUsdaCurves(const HairModel& model);

std::string WriteStrands(const HairModel& model, StrandFormat format);

/// Writes `model` to `path` in `format` (temporary name, then rename). Throws IoError/ValueError.
void WriteHairModel(const HairModel& model, const std::filesystem::path& path, StrandFormat format);

}  // namespace hair
