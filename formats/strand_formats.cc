#include "formats/strand_formats.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <optional>

#include "base/errors.h"
#include "base/file_io.h"

namespace hair {
namespace {

// True when the int32-count layout "n; per strand m then m records of `record_size` bytes"
// consumes the bytes exactly (USC .data: 12, CT2Hair .bin: 28).
bool CountedLayoutFits(std::span<const std::uint8_t> bytes, std::uint64_t record_size) {
  if (bytes.size() < 4) return false;
  auto read_i32 = [&](std::uint64_t at) {
    std::int32_t v;
    std::memcpy(&v, bytes.data() + at, 4);
    return v;
  };
  const std::int32_t n = read_i32(0);
  if (n < 0) return false;
  std::uint64_t at = 4;
  for (std::int32_t s = 0; s < n; ++s) {
    if (at + 4 > bytes.size()) return false;
    const std::int32_t m = read_i32(at);
    if (m < 1) return false;
    at += 4 + std::uint64_t(m) * record_size;
    if (at > bytes.size()) return false;
  }
  return at == bytes.size();
}

bool StartsWith(std::span<const std::uint8_t> bytes, std::string_view prefix) {
  return bytes.size() >= prefix.size() && std::memcmp(bytes.data(), prefix.data(), prefix.size()) == 0;
}

bool LooksLikeObjText(std::span<const std::uint8_t> bytes) {
  const std::size_t n = std::min<std::size_t>(bytes.size(), 4096);
  if (n == 0) return false;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char c = bytes[i];
    if (c == 0 || (c < 32 && c != '\n' && c != '\r' && c != '\t')) return false;
  }
  const std::string_view head(reinterpret_cast<const char*>(bytes.data()), n);
  return head.starts_with("v ") || head.starts_with("l ") || head.starts_with("#") || head.find("\nv ") != std::string_view::npos ||
         head.find("\nl ") != std::string_view::npos;
}

}  // namespace

std::string_view StrandFormatName(StrandFormat format) {
  switch (format) {
    case StrandFormat::kUscData: return "data";
    case StrandFormat::kCemYukselHair: return "hair";
    case StrandFormat::kPly: return "ply";
    case StrandFormat::kObj: return "obj";
    case StrandFormat::kTressFx: return "tfx";
    case StrandFormat::kCt2HairBin: return "bin";
    case StrandFormat::kUsda: return "usda";
    case StrandFormat::kNumpy: return "npy";
  }
  return "unknown";
}

StrandFormat StrandFormatFromExtension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".data") return StrandFormat::kUscData;
  if (ext == ".hair") return StrandFormat::kCemYukselHair;
  if (ext == ".ply") return StrandFormat::kPly;
  if (ext == ".obj") return StrandFormat::kObj;
  if (ext == ".tfx") return StrandFormat::kTressFx;
  if (ext == ".bin") return StrandFormat::kCt2HairBin;
  if (ext == ".usda") return StrandFormat::kUsda;
  if (ext == ".npy") return StrandFormat::kNumpy;
  throw ValueError(path.string() + ": unknown strand file extension \"" + ext +
                   "\"; expected .data, .hair, .ply, .obj, .usda (read and write) or .tfx, .bin, .npy (read)");
}

bool CanWriteStrandFormat(StrandFormat format) {
  return format != StrandFormat::kTressFx && format != StrandFormat::kCt2HairBin && format != StrandFormat::kNumpy;
}

StrandFormat DetectStrandFormat(std::span<const std::uint8_t> bytes, const std::string& name) {
  if (bytes.size() >= 4) {
    bool hair_magic = true;
    for (int i = 0; i < 4; ++i) hair_magic = hair_magic && std::toupper(bytes[i]) == "HAIR"[i];
    if (hair_magic) return StrandFormat::kCemYukselHair;
  }
  if (StartsWith(bytes, "ply\n") || StartsWith(bytes, "ply\r\n")) return StrandFormat::kPly;
  if (StartsWith(bytes, "#usda")) return StrandFormat::kUsda;
  if (StartsWith(bytes, "\x93NUMPY")) return StrandFormat::kNumpy;
  if (bytes.size() >= 12) {
    float version;
    std::memcpy(&version, bytes.data(), 4);
    // 3.0f and 4.0f read as int32 strand counts of over 10^9, impossible for .data/.bin.
    if (version == 3.0f || version == 4.0f) return StrandFormat::kTressFx;
  }
  const bool data_fits = CountedLayoutFits(bytes, 12);
  const bool bin_fits = CountedLayoutFits(bytes, 28);
  std::optional<StrandFormat> by_extension;
  try {
    by_extension = StrandFormatFromExtension(name);
  } catch (const ValueError&) {
  }
  if (data_fits && bin_fits) {
    // Only tiny files fit both (no strands at all, say): the extension decides.
    return by_extension == StrandFormat::kCt2HairBin ? StrandFormat::kCt2HairBin : StrandFormat::kUscData;
  }
  if (data_fits) return StrandFormat::kUscData;
  if (bin_fits) return StrandFormat::kCt2HairBin;
  if (LooksLikeObjText(bytes)) return StrandFormat::kObj;
  // Nothing fits: let the extension's reader say precisely what is wrong.
  if (by_extension) return *by_extension;
  ThrowFormatErrorAt(name, 0, "not a recognised strand file: expected Cem Yuksel .hair (\"HAIR\"), PLY (\"ply\"), USD "
                              "(\"#usda\"), NumPy, TressFX (version 3.0/4.0), USC .data or CT2Hair .bin (counts that add up to "
                              "the file size) or OBJ polylines");
}

HairModel ReadStrands(std::span<const std::uint8_t> bytes, StrandFormat format, const std::string& name) {
  HairModel model;
  switch (format) {
    case StrandFormat::kUscData: model = ReadUscData(bytes, name); break;
    case StrandFormat::kCemYukselHair: model = ReadCemYukselHair(bytes, name); break;
    case StrandFormat::kPly: model = ReadPlyStrands(bytes, name); break;
    case StrandFormat::kObj: model = ReadObjStrands(bytes, name); break;
    case StrandFormat::kTressFx: model = ReadTressFx(bytes, name); break;
    case StrandFormat::kCt2HairBin: model = ReadCt2HairBin(bytes, name); break;
    case StrandFormat::kUsda: model = ReadUsdaCurves(bytes, name); break;
    case StrandFormat::kNumpy: model = ReadNumpyStrands(bytes, name); break;
  }
  return model;
}

HairModel ReadHairModel(const std::filesystem::path& path) {
  const std::vector<std::uint8_t> bytes = ReadFileBytes(path);
  const std::string name = path.string();
  return ReadStrands(bytes, DetectStrandFormat(bytes, name), name);
}

std::string WriteStrands(const HairModel& model, StrandFormat format) {
  switch (format) {
    case StrandFormat::kUscData: return WriteUscData(model);
    case StrandFormat::kCemYukselHair: return WriteCemYukselHair(model);
    case StrandFormat::kPly: return WritePlyStrands(model);
    case StrandFormat::kObj: return WriteObjStrands(model);
    case StrandFormat::kUsda: return WriteUsdaCurves(model);
    case StrandFormat::kTressFx:
    case StrandFormat::kCt2HairBin:
    case StrandFormat::kNumpy: break;
  }
  throw ValueError("writing ." + std::string(StrandFormatName(format)) + " is not supported; write .data, .hair, .ply, .obj or .usda");
}

void WriteHairModel(const HairModel& model, const std::filesystem::path& path, StrandFormat format) {
  model.Validate(path.string());
  WriteFileAtomically(path, WriteStrands(model, format));
}

}  // namespace hair
